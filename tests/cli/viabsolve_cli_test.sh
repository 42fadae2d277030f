#!/usr/bin/env bash
# viabsolve end to end: solve, info, slice, h5py, bad input, SIGINT checkpoint and resume.
# Usage: viabsolve_cli_test.sh VIABSOLVE SOURCE_DIR
set -uo pipefail
bin=$1
src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
. "$src/tests/lib/checks.sh"

# Solve the shipped example; summary, file, picture.
"$bin" "$src/examples/double_integrator.json" -o "$tmp/di.h5" >"$tmp/solve.out" 2>"$tmp/solve.err"
check "solve exits 0" test $? -eq 0
check "summary names the stop reason" contains "$tmp/solve.out" "stopped    converged"
check "plain progress lines off a terminal" contains "$tmp/solve.err" "viabsolve: it 1 "
check "no temporary file left" test -z "$(ls -A "$tmp" | grep -v -e '^di.h5$' -e '^solve.out$' -e '^solve.err$')"
"$bin" info "$tmp/di.h5" --json >"$tmp/info.json"
check "info --json" contains "$tmp/info.json" '"stop_reason": "converged"'
check "h5py opens the kernel" /usr/bin/python3 "$src/tests/cli/check_kernel_h5py.py" "$tmp/di.h5" 0.5
"$bin" slice "$tmp/di.h5" --x x --y y -o "$tmp/di.png" >/dev/null
check "slice writes a PNG" test "$(head -c 4 "$tmp/di.png" | tail -c 3)" = "PNG"
"$bin" history "$tmp/di.h5" -o "$tmp/hist.png" >"$tmp/hist.out"
check "history writes a PNG" test "$(head -c 4 "$tmp/hist.png" | tail -c 3)" = "PNG"
check "history names the sweeps" contains "$tmp/hist.out" "sweeps, stopped: converged"

# Bad input: clear errors, non-zero exit, nothing written.
echo '{"model": "double_integrator", "axes": [], "bogus": 1}' >"$tmp/bad.json"
"$bin" "$tmp/bad.json" -o "$tmp/bad.h5" 2>"$tmp/bad.err"
check "unknown field exits 2" test $? -eq 2
check "unknown field is named" contains "$tmp/bad.err" "bogus"
check "nothing written for a bad spec" test ! -e "$tmp/bad.h5"
sed 's/"nodes": 101}/"nodes": 1}/' "$src/examples/double_integrator.json" >"$tmp/bad2.json"
"$bin" "$tmp/bad2.json" -o "$tmp/bad2.h5" 2>"$tmp/bad2.err"
check "one-node axis is named" contains "$tmp/bad2.err" "axes\[0\].nodes: must be >= 2"
"$bin" "$tmp/missing.json" -o "$tmp/x.h5" 2>"$tmp/missing.err"
check "missing spec file" contains "$tmp/missing.err" "missing.json: cannot open"
"$bin" "$src/examples/double_integrator.json" -o "$tmp/no/such/dir/k.h5" 2>"$tmp/nodir.err"
check "missing output directory" contains "$tmp/nodir.err" "does not exist"
head -c 3000 "$tmp/di.h5" >"$tmp/trunc.h5"
"$bin" info "$tmp/trunc.h5" 2>"$tmp/trunc.err"
check "truncated kernel refused" test $? -ne 0
check "truncated kernel named" contains "$tmp/trunc.err" "trunc.h5"
# A file whose values hold a NaN, its checksums made to match (issue 26, defect 2):
# no kernel with non-finite values is ever loaded; the error names the node.
/usr/bin/python3 - "$tmp/di.h5" "$tmp/nan.h5" <<'PY'
import shutil, struct, sys, zlib
import h5py, numpy as np
shutil.copy(sys.argv[1], sys.argv[2])
with h5py.File(sys.argv[2], "r+") as f:
    v = f["value"][...]
    v.flat[7] = np.nan
    f["value"][...] = v
    f["value"].attrs.modify("crc32", np.uint32(zlib.crc32(v.astype("<f4").tobytes())))
with open(sys.argv[2], "r+b") as f:  # the 512-byte user block: magic, length (8), crc32 (4)
    body = f.read()[512:]
    f.seek(8)
    f.write(struct.pack("<Q", len(body)))
    f.write(struct.pack("<I", zlib.crc32(body) & 0xFFFFFFFF))
PY
"$bin" info "$tmp/nan.h5" >/dev/null 2>"$tmp/nan.err"
check "a NaN value is refused on loading" test $? -ne 0
check "the NaN's node is named" contains "$tmp/nan.err" "value: node 7"
"$bin" slice "$tmp/di.h5" --x x --y nope -o "$tmp/s.png" 2>"$tmp/slice.err"
check "slice names a bad axis" contains "$tmp/slice.err" "no axis 'nope'"
# The double integrator's kernel: the origin is inside, (0.9, 0.9) cannot stop before x = 1.
"$bin" value "$tmp/di.h5" --at x=0 --at y=0 >"$tmp/value.out"
check "value inside at the origin" contains "$tmp/value.out" "inside the kernel"
"$bin" value "$tmp/di.h5" --at x=0.9 --at y=0.9 >"$tmp/value2.out"
check "value outside at (0.9, 0.9)" contains "$tmp/value2.out" "outside the kernel"
"$bin" value "$tmp/di.h5" --at x=0 2>"$tmp/value.err"
check "value names a missing axis" contains "$tmp/value.err" "axis 'y' \\[m/s\\] not given"

# A composite (two INNER parts of coupled_integrators): parts solved in turn, progress lines
# name the part, info lists the parts, V and slices over the whole game's axes.
"$bin" "$src/examples/coupled_integrators_composite.json" -o "$tmp/ci.h5" --progress-format lines \
  >"$tmp/ci.out" 2>"$tmp/ci.err"
check "composite: solve exits 0" test $? -eq 0
check "composite: progress names part 1" contains "$tmp/ci.out" "part=0 parts=2 part_model=coupled_integrators_1"
check "composite: progress names part 2" contains "$tmp/ci.out" "part=1 parts=2 part_model=coupled_integrators_2"
"$bin" info "$tmp/ci.h5" >"$tmp/ci_info.out"
check "composite: info lists the parts" contains "$tmp/ci_info.out" "\[1\] second: model coupled_integrators_2 on x2"
check "composite: inner" contains "$tmp/ci_info.out" "algorithm  inner, soundness inner"
"$bin" info "$tmp/ci.h5" --json >"$tmp/ci_info.json"
check "composite: info --json has the parts" /usr/bin/python3 -c "
import json, sys; d = json.load(open('$tmp/ci_info.json'))
sys.exit(0 if [p['model'] for p in d['parts']] == ['coupled_integrators_1', 'coupled_integrators_2'] else 1)"
"$bin" value "$tmp/ci.h5" --at x1=0 --at y1=0 --at x2=0 --at y2=0 >"$tmp/ci_v.out"
check "composite: the origin is inside" contains "$tmp/ci_v.out" "inside the kernel"
"$bin" value "$tmp/ci.h5" --at x1=0 --at y1=0 --at x2=0.9 --at y2=0.9 >"$tmp/ci_v2.out"
check "composite: one part outside is outside" contains "$tmp/ci_v2.out" "outside the kernel"
"$bin" slice "$tmp/ci.h5" --x x1 --y x2 -o "$tmp/ci.png" >/dev/null
check "composite: slice writes a PNG" test "$(head -c 4 "$tmp/ci.png" | tail -c 3)" = "PNG"
"$bin" history "$tmp/ci.h5" -o "$tmp/ci_hist.png" >"$tmp/ci_hist.out"
check "composite: history plots the parts' sweeps" contains "$tmp/ci_hist.out" "stopped: fixed_point"
"$bin" geometry "$src/examples/coupled_integrators_composite.json" >"$tmp/ci_geo.out"
check "composite: geometry per part" contains "$tmp/ci_geo.out" "part 1: coupled_integrators_2"
/usr/bin/python3 - "$tmp/ci.h5" <<'PY'
import sys, h5py, numpy as np
with h5py.File(sys.argv[1]) as f:  # docs/kernel-format.md, "Composite kernels"
    assert int(f.attrs["format_version"]) == 3 and "value" not in f
    assert int(f["parts"].attrs["count"]) == 2
    v = [f["parts/%d/value" % i][()] for i in range(2)]
    fraction = np.mean(v[0] <= 0) * np.mean(v[1] <= 0)
    assert abs(fraction - float(f["stats"].attrs["kernel_fraction"])) < 1e-9, fraction
    assert f["parts/1/axes/names"][0].decode() == "x2"
    assert f["stats"].attrs["soundness"].decode() == "inner"
PY
check "composite: h5py reads the layout" test $? -eq 0
# Interrupted in its second part, a composite writes a checkpoint (the first part done, the
# second's iterate); --resume finishes it, value for value as an uninterrupted solve.
/usr/bin/python3 - "$src/examples/coupled_integrators_composite.json" "$tmp/cbig.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
for p in d["parts"]:
    p["solver"] = {"max_iterations": 1200, "tolerance": 1e-12, "acceleration": "NO_ACCELERATION"}
    for a in p["axes"]:
        a["nodes"] = 161
json.dump(d, open(sys.argv[2], "w"))
PY
"$bin" "$tmp/cbig.json" -o "$tmp/cbig_ref.h5" -q >/dev/null
"$bin" "$tmp/cbig.json" -o "$tmp/cbig.h5" --progress-format lines >"$tmp/cint.out" 2>"$tmp/cint.err" &
interrupt_when $! "$tmp/cint.out" 'part=1 parts=2' INT
check "composite: SIGINT in part 2 exits 130" test $? -eq 130
"$bin" info "$tmp/cbig.h5.checkpoint.h5" >"$tmp/ccp.out"
check "composite: checkpoint of 1 of 2 parts" contains "$tmp/ccp.out" "a checkpoint: 1 of 2 parts solved"
"$bin" "$tmp/cbig.json" -o "$tmp/cbig.h5" --resume -q >/dev/null 2>"$tmp/cres.err"
check "composite: resume exits 0" test $? -eq 0
check "composite: resumed equals uninterrupted" /usr/bin/python3 "$src/tests/cli/compare_kernels.py" \
  "$tmp/cbig_ref.h5" "$tmp/cbig.h5" 0

# SIGINT writes a checkpoint; --resume finishes; the kernel agrees with an uninterrupted run.
cat >"$tmp/big.json" <<'JSON'
{"model": "linear_chain", "parameters": {"states": 3},
 "axes": [{"lower": -1, "upper": 1, "nodes": 81}, {"lower": -1, "upper": 1, "nodes": 81},
          {"lower": -1, "upper": 1, "nodes": 81}],
 "controls": [{"lower": -1, "upper": 1, "count": 2}, {"values": [0]}, {"values": [0]}],
 "disturbances": [{"lower": -0.3, "upper": 0.3, "count": 2}, {"values": [0]}, {"values": [0]}],
 "solver": {"max_iterations": 3000, "tolerance": 1e-9}}
JSON
"$bin" "$tmp/big.json" -o "$tmp/big_ref.h5" -q >/dev/null
# Interrupt once sweeps run (the first progress line), not after a fixed time: 3000 sweeps
# at a tolerance the float32 iterate never reaches leave seconds to spare at any speed.
"$bin" "$tmp/big.json" -o "$tmp/big.h5" --progress-format lines >"$tmp/int.out" 2>"$tmp/int.err" &
interrupt_when $! "$tmp/int.out" '^progress iteration=' INT
rc=$?
check "SIGINT exits 130" test $rc -eq 130
check "checkpoint written" test -e "$tmp/big.h5.checkpoint.h5"
check "no kernel written on interrupt" test ! -e "$tmp/big.h5"
"$bin" info "$tmp/big.h5.checkpoint.h5" >"$tmp/cp.out"
check "checkpoint marked incomplete" contains "$tmp/cp.out" "CHECKPOINT"
"$bin" "$tmp/big.json" -o "$tmp/big.h5" --resume -q >"$tmp/resume.out" 2>"$tmp/resume.err"
check "resume exits 0" test $? -eq 0
check "resume says where it starts" contains "$tmp/resume.err" "resuming from"
check "checkpoint removed after completion" test ! -e "$tmp/big.h5.checkpoint.h5"
/usr/bin/python3 - "$tmp/big_ref.h5" "$tmp/big.h5" <<'PY'
import sys, h5py, numpy as np
a = h5py.File(sys.argv[1])["value"][()]
b = h5py.File(sys.argv[2])["value"][()]
mismatch = np.mean((a <= 0) != (b <= 0))
print("resume vs uninterrupted: sign mismatch %.5f, max |dV| %.2e" % (mismatch, np.abs(a - b).max()))
sys.exit(0 if mismatch < 0.005 else 1)
PY
check "resumed kernel equals the uninterrupted one" test $? -eq 0

# A spec's verify section: the solve flies the finished kernel and the file carries the figures
# (info shows them); a bad section is refused by name before any solve.
sed -e 's/"nodes": 101}/"nodes": 41}/' -e 's/"solver": {"tolerance": 1e-6}/"solver": {"tolerance": 1e-4},\n  "verify": {"samples": 40, "horizon_s": 5, "seed": 3}/' \
  "$src/examples/double_integrator.json" >"$tmp/verify.json"
"$bin" "$tmp/verify.json" -o "$tmp/verify.h5" -q >"$tmp/verify.out" 2>"$tmp/verify.err"
check "solve with a verify section exits 0" test $? -eq 0
"$bin" info "$tmp/verify.h5" >"$tmp/verify_info.out"
check "the file carries the spec's verification" \
  contains "$tmp/verify_info.out" "verify     40 viable + 40 non-viable starts (with replacement), 5 s, .* seed 3"
check "the verification has its cases" contains "$tmp/verify_info.out" "plain      adversary         40"
"$bin" info "$tmp/verify.h5" --json >"$tmp/verify_info.json"
check "info --json carries the verification" /usr/bin/python3 -c "
import json, sys; d = json.load(open('$tmp/verify_info.json'))['verification']
sys.exit(0 if d['samples'] == 40 and d['seed'] == 3 and d['cases'][0]['viable_starts'] == 40 else 1)"
# Names come from users: info --json stays valid JSON whatever they hold.
/usr/bin/python3 -c "import json; d=json.load(open('$tmp/verify.json')); d['name']='a \"quoted\" \\\\ name\twith a tab'; \
d.pop('verify'); json.dump(d, open('$tmp/quoted.json', 'w'))"
"$bin" "$tmp/quoted.json" -o "$tmp/quoted.h5" -q >/dev/null 2>&1
"$bin" info "$tmp/quoted.h5" --json >"$tmp/quoted_info.json"
check "info --json escapes a name's quotes, backslash and tab" /usr/bin/python3 -c "
import json, sys; d = json.load(open('$tmp/quoted_info.json'))
sys.exit(0 if d['name'] == 'a \"quoted\" \\\\ name\twith a tab' and 'verification' not in d else 1)"
sed 's/"samples": 40/"samples": 0/' "$tmp/verify.json" >"$tmp/verify_bad.json"
"$bin" "$tmp/verify_bad.json" -o "$tmp/verify_bad.h5" 2>"$tmp/verify_bad.err"
check "a bad verify section exits 2" test $? -eq 2
check "a bad verify section is named" contains "$tmp/verify_bad.err" "verify.samples: must be in"
check "nothing written for a bad verify section" test ! -e "$tmp/verify_bad.h5"
# A composite's verify section: starts on the product of the parts' grids; with the parts on one
# delta, the certified case flies each part's certified command (no leak).
/usr/bin/python3 -c "import json; d=json.load(open('$src/examples/coupled_integrators_composite.json')); \
[p['solver'].update(time_step='FIXED', fixed_delta_s=0.12) for p in d['parts']]; \
d['verify']={'samples': 100, 'horizon_s': 5}; json.dump(d, open('$tmp/verify_composite.json', 'w'))"
"$bin" "$tmp/verify_composite.json" -o "$tmp/verify_composite.h5" -q >"$tmp/verify_composite.out" 2>&1
check "a composite's verify section runs" test $? -eq 0
check "a composite's certified case: no leak" grep -Eq "certified  adversary +100 +0 " "$tmp/verify_composite.out"

checks_summary viabsolve_cli_test
