#!/usr/bin/env bash
# A distributed viabsolve on a Slurm cluster: one MPI rank per node (a slab of the grid's
# axis 0 each), OpenMP threads over the node's cores. Module-free: runs the installed
# binary (VIABSOLVE, default: viabsolve on PATH) with the cluster's OpenMPI.
#
#   sbatch deploy/slurm/viabsolve.sbatch examples/reduced_aircraft_paper.json out/paper.h5
#   sbatch --nodes=8 --time=02:00:00 deploy/slurm/viabsolve.sbatch SPEC.json OUT.h5
#
# To serve solves from an allocation instead (viabd starting `mpirun -n N viabsolve` per job:
# viabd --launcher=mpirun), see docs/deployment.md, "viabd with mpirun on a cluster allocation".
#
# Sizing (docs/performance.md has the measured figures):
# - Memory per rank ~ (nodes / ranks) x (4 B for V + the f table; 9e7 nodes in one process:
#   2.3 GB peak) plus, on rank 0 only, 4 B x nodes for the gathered kernel and the file.
#   The paper's grid needs no more than ~3 GB per rank at any rank count; --mem below has room.
# - Ranks: at most the number of nodes along the spec's first axis (30 for the paper's h);
#   each rank exchanges two layers (the other axes' product x 4 B: 12 MB for the paper) per
#   sweep, so keep slabs several layers thick: 30 layers -> up to ~8-10 ranks pay off.
# - Time: sweeps x (nodes / ranks) / (node-updates per second per rank, ~30-60 M/s on 2
#   cores, roughly linear in cores) + setup (tabulating f, ~1 us per node per core).
# - Threads: --cpus-per-task cores per rank; OMP_NUM_THREADS follows it.
#SBATCH --job-name=viabsolve
#SBATCH --nodes=4
#SBATCH --ntasks-per-node=1
#SBATCH --cpus-per-task=16
#SBATCH --mem=8G
#SBATCH --time=01:00:00
#SBATCH --output=viabsolve-%j.out
# SIGTERM to the ranks 2 minutes before the limit: viabsolve stops every rank at the same
# sweep and rank 0 writes OUT.h5.checkpoint.h5 (resume with --resume, with or without MPI).
#SBATCH --signal=TERM@120
set -euo pipefail
spec=${1:?usage: sbatch viabsolve.sbatch SPEC.json OUT.h5 [viabsolve options]}
out=${2:?usage: sbatch viabsolve.sbatch SPEC.json OUT.h5 [viabsolve options]}
shift 2
bin=${VIABSOLVE:-viabsolve}
export OMP_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
export OMP_PROC_BIND=close OMP_PLACES=cores
echo "viabsolve.sbatch: $SLURM_NTASKS ranks x $OMP_NUM_THREADS threads on $SLURM_JOB_NODELIST"
# srun starts the ranks (PMIx/PMI: viabsolve sees it runs under MPI); the binding gives each
# rank its node's cores. Where srun has no MPI plugin, use
#   mpirun -np "$SLURM_NTASKS" --map-by ppr:1:node:pe="$OMP_NUM_THREADS" "$bin" ...
srun --cpu-bind=cores "$bin" "$spec" -o "$out" --threads "$OMP_NUM_THREADS" \
  --checkpoint-every 1800 "$@"
