#!/usr/bin/env bash
# `mpirun -np 2 viabsolve` against one process: the same kernel (sign of V at every node,
# max |dV| within a stated tolerance) on a 2-D, a 3-D ring-cut and a 7-D problem, and the
# stop reasons, checkpoints and errors a distributed solve shares with a single one.
# Usage: viabsolve_mpi_test.sh VIABSOLVE MPIEXEC SOURCE_DIR
set -uo pipefail
bin=$1
mpiexec=$2
src=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
. "$src/tests/lib/checks.sh"
# Root in CI containers; two ranks on however many cores; no ptrace-based single copy
# (not allowed in most containers).
export OMPI_MCA_btl_vader_single_copy_mechanism=none OMPI_MCA_rmaps_base_oversubscribe=1
mpi() { "$mpiexec" --allow-run-as-root --oversubscribe -np "$@"; }

# spec FILE JQ-like python edit: writes a variant of a spec.
variant() {  # variant IN OUT PYTHON-EXPRESSION-ON-d
  /usr/bin/python3 -c "import json,sys; d=json.load(open('$1')); $3; json.dump(d, open('$2','w'))"
}

# Converged solves stop at the tolerance, not at the fixed point: one process (Gauss-Seidel
# over the whole grid) and two (Gauss-Seidel per slab, Jacobi across the cut) stop a few
# sweeps apart at iterates that differ by about the distance left to go (3e-5 on the double
# integrator at the default 1e-6), well below the stated max |dV|.
cp "$src/examples/double_integrator.json" "$tmp/di.json"
cat >"$tmp/ring.json" <<'JSON'
{"model": "linear_chain", "parameters": {"states": 3},
 "axes": [{"lower": -1, "upper": 1, "nodes": 12, "boundary": "PERIODIC"},
          {"lower": -1, "upper": 1, "nodes": 21}, {"lower": -1, "upper": 1, "nodes": 17}],
 "controls": [{"lower": -1, "upper": 1, "count": 3}, {"values": [-0.2, 0.2]}, {"values": [-0.3, 0.3]}],
 "disturbances": [{"lower": -0.3, "upper": 0.3, "count": 2}, {"values": [-0.1, 0.1]}, {"values": [0.1]}],
 "solver": {"tolerance": 1e-6}}
JSON
# The 7-D aircraft at a finite horizon: Jacobi steps in both, so the iterates agree to
# float rounding.
cp "$src/examples/reduced_aircraft_small.json" "$tmp/reduced.json"

for case in "di 1e-4" "ring 1e-4" "reduced 1e-5"; do
  set -- $case
  name=$1 tol=$2
  "$bin" "$tmp/$name.json" -o "$tmp/$name.1.h5" --threads 1 -q >"$tmp/$name.1.out" 2>&1
  check "$name: one process exits 0" test $? -eq 0
  mpi 2 "$bin" "$tmp/$name.json" -o "$tmp/$name.2.h5" --threads 1 >"$tmp/$name.2.out" 2>"$tmp/$name.2.err"
  rc=$?
  check "$name: mpirun -np 2 exits 0" test $rc -eq 0
  [ $rc -eq 0 ] || cat "$tmp/$name.2.err" "$tmp/$name.2.out" >&2
  check "$name: the scheme says MPI" grep -q "MPI: 2 ranks" "$tmp/$name.2.err"
  check "$name: progress reported once" test "$(grep -c 'MPI ranks' "$tmp/$name.2.err")" -eq 1
  check "$name: same kernel" /usr/bin/python3 "$src/tests/cli/compare_kernels.py" \
    "$tmp/$name.1.h5" "$tmp/$name.2.h5" "$tol"
done
# OUTER and INNER under MPI (ghost layers as deep as a landing plus its window): the same exact
# fixed point as one process, value for value (every sweep filters the previous iterate, so the
# slabs' iterates are the single process's), and the same on three uneven slabs.
# INNER_LOCAL: INNER with node-local windows (its block bounds and window classes are the
# whole grid's on every rank).
for alg in OUTER INNER INNER_LOCAL; do
  variant "$src/examples/double_integrator.json" "$tmp/di_$alg.json" \
    "d['solver']={'algorithm': '${alg%_LOCAL}', 'local_bounds': '$alg' == 'INNER_LOCAL'}; d['controls'][0]['count']=21"
  "$bin" "$tmp/di_$alg.json" -o "$tmp/di_$alg.1.h5" --threads 1 -q >/dev/null 2>&1
  check "$alg: one process exits 0" test $? -eq 0
  for np in 2 3; do
    mpi $np "$bin" "$tmp/di_$alg.json" -o "$tmp/di_$alg.$np.h5" --threads 1 >"$tmp/di_$alg.$np.out" 2>&1
    check "$alg: mpirun -np $np exits 0" test $? -eq 0
    check "$alg: $np ranks reach the fixed point" grep -q "fixed point reached" "$tmp/di_$alg.$np.out"
    check "$alg: $np ranks, the same values" /usr/bin/python3 "$src/tests/cli/compare_kernels.py" \
      "$tmp/di_$alg.1.h5" "$tmp/di_$alg.$np.h5" 0
  done
done
# A composite (examples/coupled_integrators_composite.json: two INNER parts): the MPI driver
# solves each part in turn, value for value as one process.
"$bin" "$src/examples/coupled_integrators_composite.json" -o "$tmp/ci.1.h5" --threads 1 -q >/dev/null 2>&1
check "composite: one process exits 0" test $? -eq 0
mpi 2 "$bin" "$src/examples/coupled_integrators_composite.json" -o "$tmp/ci.2.h5" --threads 1 \
  >"$tmp/ci.2.out" 2>&1
check "composite: mpirun -np 2 exits 0" test $? -eq 0
check "composite: 2 ranks list the parts" grep -q "parts      2, V the largest" "$tmp/ci.2.out"
check "composite: 2 ranks, the same values" /usr/bin/python3 "$src/tests/cli/compare_kernels.py" \
  "$tmp/ci.1.h5" "$tmp/ci.2.h5" 0
# A PERIODIC axis 0 (the cut runs round a ring): a slab is cut NOT_VIABLE, but g must not
# constrain the angle (issue 25, D4: INNER held 77.63 % in one process and 38.81 % on 2 ranks),
# and the windows and INNER's emptiness certificate are the whole grid's, not a slab's (D5).
cat >"$tmp/chain_ring.json" <<'JSON'
{"model": "linear_chain", "parameters": {"states": 3, "damping": 0.5},
 "axes": [{"lower": -1, "upper": 1, "nodes": 41, "boundary": "PERIODIC"},
          {"lower": -1, "upper": 1, "nodes": 41}, {"lower": -1, "upper": 1, "nodes": 41}],
 "controls": [{"lower": -1, "upper": 1, "count": 11}, {"lower": -0.2, "upper": 0.2, "count": 3},
              {"lower": -0.2, "upper": 0.2, "count": 3}],
 "disturbances": [{"lower": -0.2, "upper": 0.2, "count": 2}, {"values": [0]}, {"values": [0]}],
 "solver": {"time_step": "FIXED", "fixed_delta_s": 0.2}}
JSON
for alg in OUTER INNER INNER_LOCAL; do
  variant "$tmp/chain_ring.json" "$tmp/ring_$alg.json" \
    "d['solver']['algorithm']='${alg%_LOCAL}'; d['solver']['local_bounds']='$alg' == 'INNER_LOCAL'"
  "$bin" "$tmp/ring_$alg.json" -o "$tmp/ring_$alg.1.h5" --threads 1 -q >"$tmp/ring_$alg.1.out" 2>&1
  check "ring $alg: one process exits 0" test $? -eq 0
  mpi 2 "$bin" "$tmp/ring_$alg.json" -o "$tmp/ring_$alg.2.h5" --threads 1 -q >"$tmp/ring_$alg.2.out" 2>&1
  check "ring $alg: mpirun -np 2 exits 0" test $? -eq 0
  check "ring $alg: 2 ranks, the same values" /usr/bin/python3 "$src/tests/cli/compare_kernels.py" \
    "$tmp/ring_$alg.1.h5" "$tmp/ring_$alg.2.h5" 0
done
# The certificate of an empty INNER kernel: the same text from one process and from 2 ranks.
variant "$tmp/ring_INNER.json" "$tmp/ring_empty.json" "d['solver']['fixed_delta_s']=0.01"
"$bin" "$tmp/ring_empty.json" -o "$tmp/ring_empty.1.h5" --threads 1 -q >/dev/null 2>&1
mpi 2 "$bin" "$tmp/ring_empty.json" -o "$tmp/ring_empty.2.h5" --threads 1 -q >/dev/null 2>&1
/usr/bin/python3 - "$tmp/ring_empty.1.h5" "$tmp/ring_empty.2.h5" >"$tmp/ring_empty.txt" <<'PY'
import re, sys, h5py
for f in sys.argv[1:]:
    d = h5py.File(f)["stats"].attrs["description"]
    d = d.decode() if isinstance(d, bytes) else d
    m = re.search(r"empty: [^;]*", d)
    print(m.group(0) if m else "no certificate")
PY
check "ring INNER, empty: one process certifies it" grep -q "^empty: along" "$tmp/ring_empty.txt"
check "ring INNER, empty: 2 ranks certify the same" test "$(sort -u "$tmp/ring_empty.txt" | wc -l)" -eq 1
# An INNER stopped early keeps no claim, under MPI as in one process (D2).
variant "$tmp/ring_INNER.json" "$tmp/ring_early.json" "d['solver']['max_iterations']=2"
mpi 2 "$bin" "$tmp/ring_early.json" -o "$tmp/ring_early.h5" --threads 1 >"$tmp/ring_early.out" 2>&1
check "INNER stopped early under MPI: soundness none" grep -q "soundness none" "$tmp/ring_early.out"
check "INNER stopped early under MPI: says why" grep -q "not a fixed point" "$tmp/ring_early.out"

# Too thin a grid for the ghost layers: refused, naming the axis and the depth.
variant "$tmp/di_OUTER.json" "$tmp/di_thin.json" "d['axes'][0]['nodes']=11"
mpi 3 "$bin" "$tmp/di_thin.json" -o "$tmp/di_thin.h5" -q >"$tmp/di_thin.out" 2>&1
check "OUTER, too few layers: fails" test $? -ne 0
check "OUTER, too few layers: says why" grep -q "ghost layers per cut need at least" "$tmp/di_thin.out"

# Three ranks: uneven slabs (12 layers of the ring cut 4/4/4, 101 of the double integrator 33/34/34).
mpi 3 "$bin" "$tmp/di.json" -o "$tmp/di.3.h5" --threads 1 -q >/dev/null 2>&1
check "di: mpirun -np 3 exits 0" test $? -eq 0
check "di: 3 ranks, same kernel" /usr/bin/python3 "$src/tests/cli/compare_kernels.py" \
  "$tmp/di.1.h5" "$tmp/di.3.h5" 1e-4

# The stops a user relies on: max_iterations is honoured exactly.
variant "$src/examples/double_integrator.json" "$tmp/di5.json" "d['solver']['max_iterations']=5"
mpi 2 "$bin" "$tmp/di5.json" -o "$tmp/di5.h5" --threads 1 -q >"$tmp/di5.out" 2>&1
check "max_iterations: exits 0" test $? -eq 0
check "max_iterations: stops after 5" grep -q "stopped    max_iterations after 5 iterations" "$tmp/di5.out"

# Resume under MPI from a whole-grid kernel (each rank takes its slab of it): continues the
# iteration count and reaches the same kernel.
mpi 2 "$bin" "$tmp/di.json" -o "$tmp/di.resumed.h5" --resume "$tmp/di5.h5" --threads 1 -q \
  >"$tmp/resume.out" 2>&1
check "resume: exits 0" test $? -eq 0
check "resume: converged" grep -q "stopped    converged" "$tmp/resume.out"
check "resume: same kernel" /usr/bin/python3 "$src/tests/cli/compare_kernels.py" \
  "$tmp/di.1.h5" "$tmp/di.resumed.h5" 1e-4

# SIGTERM to mpirun: every rank stops at the same sweep, rank 0 writes a whole-grid
# checkpoint, and one process resumes from it. (The 7-D aircraft at 12x12x6^5: ~1 s setup,
# ~830 sweeps, long enough to interrupt.)
variant "$src/examples/reduced_aircraft_paper.json" "$tmp/long.json" \
  "[a.update(nodes=n) for a, n in zip(d['axes'], [12, 12, 6, 6, 6, 6, 6])]"
# mpirun itself in the background (not through the function: $! would be a subshell).
"$mpiexec" --allow-run-as-root --oversubscribe -np 2 "$bin" "$tmp/long.json" -o "$tmp/long.h5" \
  --threads 1 >"$tmp/long.out" 2>&1 &
# Interrupt once sweeps run (setup done, the handlers installed), not after a fixed time: the
# solve's length depends on the machine and on how fast the scheme converges.
interrupt_when $! "$tmp/long.out" "viabsolve: it " TERM 0.5
check "SIGTERM: the job fails (interrupted)" test $? -ne 0
check "SIGTERM: rank 0 says where the checkpoint is" grep -q "checkpoint written to" "$tmp/long.out"
check "SIGTERM: checkpoint written" test -f "$tmp/long.h5.checkpoint.h5"
variant "$tmp/long.json" "$tmp/long_more.json" "d['solver']['max_iterations']=3000"
"$bin" "$tmp/long_more.json" -o "$tmp/long.h5" --resume -q --threads 2 >"$tmp/long_resume.out" 2>&1
check "SIGTERM: one process resumes the MPI checkpoint" test $? -eq 0

# A composite stopped by SIGTERM in its second part: every rank stops (rank 0's word), rank 0
# writes the composite checkpoint (the first part, the second's iterate), and 2 ranks resume it
# to the uninterrupted 2-rank kernel, value for value. The second part is the longer (361^2,
# 20,000 sweeps: seconds), so that on a quiet machine it cannot finish between its first
# progress line and the signal (at 141^2 and 2,500 sweeps it took under a second and did: the
# run wrote its kernel instead of a checkpoint).
variant "$src/examples/coupled_integrators_composite.json" "$tmp/cl.json" \
  "[p.update(solver={'max_iterations': 2500 if i == 0 else 20000, 'tolerance': 1e-12, 'acceleration': 'NO_ACCELERATION'}) for i, p in enumerate(d['parts'])]; [a.update(nodes=141 if i == 0 else 361) for i, p in enumerate(d['parts']) for a in p['axes']]"
mpi 2 "$bin" "$tmp/cl.json" -o "$tmp/cl_ref.h5" --threads 1 -q >/dev/null 2>&1
check "composite SIGTERM: the uninterrupted run exits 0" test $? -eq 0
"$mpiexec" --allow-run-as-root --oversubscribe -np 2 "$bin" "$tmp/cl.json" -o "$tmp/cl.h5" \
  --threads 1 --progress-format lines >"$tmp/cl.out" 2>&1 &
interrupt_when $! "$tmp/cl.out" "part=1 parts=2" TERM
check "composite SIGTERM: the job fails (interrupted)" test $? -ne 0
"$bin" info "$tmp/cl.h5.checkpoint.h5" >"$tmp/cl_cp.out" 2>&1
check "composite SIGTERM: checkpoint of 1 of 2 parts" grep -q "a checkpoint: 1 of 2 parts solved" "$tmp/cl_cp.out"
mpi 2 "$bin" "$tmp/cl.json" -o "$tmp/cl.h5" --resume --threads 1 -q >"$tmp/cl_resume.out" 2>&1
check "composite SIGTERM: 2 ranks resume it" test $? -eq 0
check "composite SIGTERM: resumed equals uninterrupted" /usr/bin/python3 \
  "$src/tests/cli/compare_kernels.py" "$tmp/cl_ref.h5" "$tmp/cl.h5" 0

# The reference scheme takes the same ghosts (Problem::subdomain) as the fast one.
variant "$tmp/ring.json" "$tmp/ring_ref.json" "d['solver']['scheme']='REFERENCE'"
"$bin" "$tmp/ring_ref.json" -o "$tmp/ring_ref.1.h5" --threads 1 -q >/dev/null 2>&1
check "reference: one process exits 0" test $? -eq 0
mpi 2 "$bin" "$tmp/ring_ref.json" -o "$tmp/ring_ref.2.h5" --threads 1 -q >/dev/null 2>&1
check "reference: mpirun -np 2 exits 0" test $? -eq 0
check "reference: same kernel" /usr/bin/python3 "$src/tests/cli/compare_kernels.py" \
  "$tmp/ring_ref.1.h5" "$tmp/ring_ref.2.h5" 1e-4

# More ranks than layers along axis 0: refused with a message naming the axis.
variant "$src/examples/double_integrator.json" "$tmp/thin.json" "d['axes'][0]['nodes']=2"
mpi 3 "$bin" "$tmp/thin.json" -o "$tmp/thin.h5" -q >"$tmp/thin.out" 2>&1
check "too many ranks: fails" test $? -ne 0
check "too many ranks: names the axis" grep -q "axis 0 ('x') has 2 nodes" "$tmp/thin.out"

checks_summary viabsolve_mpi
