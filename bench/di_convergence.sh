#!/usr/bin/env bash
# OUTER and INNER on the double integrator (x' = y, y' = u + v, |u| <= 1, |v| <= 0.5) against
# its exact kernel, under refinement: vertex controls, 21 candidates and the interval control
# (solver.interval_controls). A benchmark of accuracy, not a test (minutes at 1601 nodes).
# Usage: bench/di_convergence.sh [VIABSOLVE] [NODES...]   (default: build/apps/viabsolve/viabsolve)
#        VARIANTS="OUTER,21,false OUTER,2,true" picks variants (algorithm, candidates, interval).
set -euo pipefail
bin=${1:-build/apps/viabsolve/viabsolve}
shift || true
nodes=${*:-101 201 401 801 1601}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
printf '| nodes per axis | algorithm | controls | viable %% | exact %% | outside exact %% | missed %% | delta (s) | windows | wall (s) |\n'
printf '|---|---|---|---|---|---|---|---|---|---|\n'
for n in $nodes; do
  for variant in ${VARIANTS:-OUTER,2,false OUTER,21,false OUTER,2,true INNER,2,false INNER,21,false}; do
    set -- ${variant//,/ }
    alg=$1 count=$2 interval=$3
    spec="$tmp/di_${n}_${alg}_${count}_${interval}.json"
    cat >"$spec" <<JSON
{"model": "double_integrator",
 "axes": [{"name": "x", "lower": -1, "upper": 1, "nodes": $n}, {"name": "y", "lower": -1, "upper": 1, "nodes": $n}],
 "controls": [{"name": "u", "lower": -1, "upper": 1, "count": $count}],
 "disturbances": [{"name": "v", "lower": -0.5, "upper": 0.5, "count": 2}],
 "solver": {"algorithm": "$alg", "interval_controls": $interval}}
JSON
    start=$(date +%s.%N)
    "$bin" "$spec" -o "$spec.h5" -q >/dev/null 2>&1
    wall=$(echo "$(date +%s.%N) - $start" | bc)
    label="$count candidates"
    [ "$interval" = true ] && label="interval"
    /usr/bin/python3 - "$spec.h5" "$n" "$alg" "$label" "$wall" <<'PY'
import re, sys
import h5py, numpy as np
f = h5py.File(sys.argv[1])
n = int(sys.argv[2])
v = np.asarray(f["value"]).reshape(n, n)
x = np.linspace(-1, 1, n)
X, Y = np.meshgrid(x, x, indexing="ij")
stop = X + Y * np.abs(Y) / (2 * 0.5)
exact = (np.abs(X) <= 1) & (np.abs(Y) <= 1) & (stop <= 1) & (stop >= -1)
viable = v <= 0
d = f["stats"].attrs["description"]
d = d.decode() if isinstance(d, bytes) else d
delta = re.search(r"delta ([0-9.e-]+) s", d).group(1)
windows = re.search(r"windows \[([^\]]*)\]", d).group(1)
N = v.size
print("| %d | %s | %s | %.2f | %.2f | %.2f | %.2f | %s | %s | %.1f |" % (
    n, sys.argv[3], sys.argv[4], 100 * viable.mean(), 100 * exact.mean(),
    100 * (viable & ~exact).sum() / N, 100 * (exact & ~viable).sum() / N, delta, windows,
    float(sys.argv[5])))
PY
  done
done
