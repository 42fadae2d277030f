#!/usr/bin/env bash
# Disk full during a solve: the store on a 2 MiB tmpfs, a solve whose kernel (801 x 801 nodes,
# 2.5 MB of values) cannot fit. The job must end FAILED with the reason, no temporary left
# behind, the server alive and answering, and a small solve afterwards must succeed.
# Needs mount(2) (root, or a user namespace that allows tmpfs): exits 77 (skipped) otherwise.
# Usage: disk_full_test.sh VIABD VIABCTL SOURCE_DIR
set -euo pipefail
viabd=$1 viabctl=$2 src=$3
work=$(mktemp -d)
pid=
mounted=
cleanup() {
  if [ -n "$pid" ]; then kill "$pid" 2>/dev/null && wait "$pid" 2>/dev/null; fi
  [ -n "$mounted" ] && umount "$work/store" 2>/dev/null
  rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; [ -f "$work/viabd.log" ] && cat "$work/viabd.log"; exit 1; }

mkdir "$work/store"
if ! mount -t tmpfs -o size=2m tmpfs "$work/store" 2>"$work/mount.err"; then
  echo "SKIP: cannot mount a tmpfs here ($(cat "$work/mount.err")); run as root to test disk full"
  exit 77
fi
mounted=1

"$viabd" --store "$work/store" --listen 127.0.0.1:0 --port-file "$work/port" --threads 2 \
  --checkpoint-every 600 >"$work/viabd.log" 2>&1 &
pid=$!
for _ in $(seq 100); do [ -s "$work/port" ] && break; sleep 0.1; done
[ -s "$work/port" ] || fail "viabd did not start"
ctl() { "$viabctl" --server "127.0.0.1:$(cat "$work/port")" "$@"; }

python3 - "$src/examples/double_integrator.json" "$work" <<'PY'
import json, sys
spec = json.load(open(sys.argv[1]))
big = json.loads(json.dumps(spec))
for a in big["axes"]: a["nodes"] = 801
big["solver"] = {"tolerance": 1e-12, "max_iterations": 3}
json.dump(big, open(sys.argv[2] + "/big.json", "w"))
for a in spec["axes"]: a["nodes"] = 41
json.dump(spec, open(sys.argv[2] + "/small.json", "w"))
PY

rc=0
ctl solve "$work/big.json" --name big --wait >"$work/out" 2>&1 || rc=$?
[ "$rc" = 1 ] || fail "solve on a full disk: rc $rc, $(cat "$work/out")"
ctl job 1 >"$work/job" || fail "job 1"
grep -q FAILED "$work/job" || fail "job not FAILED: $(cat "$work/job")"
grep -qi "disk full\|no space" "$work/job" || fail "no reason in the job: $(cat "$work/job")"
grep -q 'event=job_finished.*state=FAILED' "$work/viabd.log" || fail "no job_finished FAILED line"
ls -A "$work/store" | grep -q '\.h5\.tmp\.' && fail "a temporary was left: $(ls -A "$work/store")"
[ -e "$work/store/big.h5" ] && fail "big.h5 exists"

# The server lives and answers; with the space back, a small solve succeeds.
[ "$(ctl health)" = SERVING ] || fail "health after the failure"
ctl solve "$work/small.json" --name di --wait >/dev/null || fail "small solve after the failure"
ctl value di --at x=0 --at y=0 | grep -q "inside the kernel" || fail "value after the failure"
kill -TERM "$pid"
wait "$pid" || fail "viabd exit status $?"
pid=
echo "disk full: $(head -1 "$work/job")"
echo "disk_full: all checks passed"
