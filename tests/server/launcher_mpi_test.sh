#!/usr/bin/env bash
# viabd --launcher=mpirun against real processes: a job solved by `mpirun -n 2 viabsolve`
# serves the same kernel as one viabsolve process; progress reaches GetJob while the command
# runs; a cancel, a SIGTERM of viabd and a kill -9 of viabd leave no mpirun or viabsolve
# behind; the SIGTERM's checkpoint is resumed by the next viabd (here with 3 ranks); a
# command that fails gives FAILED with its stderr; bad launcher flags exit 2 before serving.
# Usage: launcher_mpi_test.sh VIABD VIABCTL VIABSOLVE MPIEXEC SOURCE_DIR
set -uo pipefail
viabd=$1 viabctl=$2 viabsolve=$3 mpiexec=$4 src=$5
work=$(mktemp -d)
pid=
cleanup() {
  [ -n "$pid" ] && kill -9 "$pid" 2>/dev/null
  # Whatever a failed check left running under this store (only this test's paths match).
  pgrep -f "$work/store/.jobs/" | xargs -r kill -9 2>/dev/null
  rm -rf "$work"
}
trap cleanup EXIT
. "$src/tests/lib/checks.sh"
# As in tests/cli/viabsolve_mpi_test.sh: no ptrace single copy in containers; root in CI.
export OMPI_MCA_btl_vader_single_copy_mechanism=none
mpirun_args="--oversubscribe"
[ "$(id -u)" = 0 ] && mpirun_args="$mpirun_args --allow-run-as-root"

start() {  # start EXTRA-FLAGS...: viabd with the mpirun launcher on a free port
  rm -f "$work/port"
  "$viabd" --store "$work/store" --listen 127.0.0.1:0 --port-file "$work/port" --threads 1 \
    --checkpoint-every 1 --launcher=mpirun --mpirun "$mpiexec" --mpirun-args "$mpirun_args" \
    --viabsolve "$viabsolve" "$@" >>"$work/viabd.log" 2>&1 &
  pid=$!
  for _ in $(seq 100); do [ -s "$work/port" ] && break; sleep 0.1; done
  [ -s "$work/port" ] || { echo "FAIL: viabd did not start" >&2; cat "$work/viabd.log" >&2; exit 1; }
}
ctl() { "$viabctl" --server "127.0.0.1:$(cat "$work/port")" "$@"; }
field() {  # field ID KEY: state, or a progress key (iteration, ...)
  ctl --json job "$1" | python3 -c "
import json, sys
j = json.load(sys.stdin)
print(j['state'] if sys.argv[1] == 'state' else j.get(sys.argv[1], j['progress'].get(sys.argv[1])))" "$2"
}
wait_for() {  # wait_for SECONDS COMMAND...: polls every 0.2 s
  local end=$((SECONDS + $1))
  shift
  until "$@"; do [ $SECONDS -ge $end ] && return 1; sleep 0.2; done
}
state_is() { [ "$(field "$1" state)" = "$2" ]; }
progressing() { state_is "$1" RUNNING && [ "$(field "$1" iteration)" -gt 0 ]; }
# No mpirun or rank of this store's jobs alive (both carry .jobs/ID.spec.json in their argv).
no_children() { ! pgrep -f "$work/store/.jobs/" >/dev/null; }

phase() { echo "[${SECONDS} s] $*"; }

# Bad flags: a message naming the flag, exit 2, nothing served.
expect_usage() {  # expect_usage FLAG-IN-MESSAGE ARGS...
  local want=$1 rc=0
  shift
  "$viabd" --store "$work/bad" --listen 127.0.0.1:0 "$@" >"$work/bad.log" 2>&1 || rc=$?
  check "bad flags ($*): exit 2" test "$rc" = 2
  check "bad flags ($*): names $want" contains "$work/bad.log" "event=start_failed msg=\"$want"
}
expect_usage "--mpirun $work/none/mpirun: not an executable file" --launcher=mpirun \
  --mpirun "$work/none/mpirun"
expect_usage "--mpirun no-such-mpirun-here: not found on PATH" --launcher=mpirun \
  --mpirun no-such-mpirun-here
expect_usage "--viabsolve $work/none/viabsolve" --launcher=mpirun --mpirun "$mpiexec" \
  --viabsolve "$work/none/viabsolve"
expect_usage "--mpi-ranks 0: expected a whole number" --launcher=mpirun --mpi-ranks 0
expect_usage "--mpi-ranks: only with --launcher=mpirun" --mpi-ranks 2
expect_usage "--launcher srun: expected in-process or mpirun" --launcher srun
check "bad flags: no store created" test ! -e "$work/bad"

phase di
# The double integrator through mpirun -n 2, against one viabsolve process.
mkdir "$work/store"
start
cp "$src/examples/double_integrator.json" "$work/di.json"
ctl solve "$work/di.json" --name di --wait >"$work/di.out" 2>&1
check "di: solve --wait SUCCEEDED" contains "$work/di.out" "SUCCEEDED"
check "di: launched with mpirun -n 2" grep -Eq "event=job_launched .*command=\".*mpi(run|exec).* -n 2 .*viabsolve .*/store/.jobs/1.spec.json -o .*/store/.jobs/1.result.h5 --checkpoint .*/store/.jobs/1.checkpoint.h5 --checkpoint-every 1 --progress-format lines\"" "$work/viabd.log"
check "di: nothing left in .jobs" test -z "$(ls "$work/store/.jobs" | grep -v -e '^jobs.db' -e '^lock$')"
ctl download di -o "$work/di.served.h5" >/dev/null
check "di: download" test -s "$work/di.served.h5"
# The distributed driver ran: it says so in the kernel's stats (a sweep count would tie the
# test to the scheme's convergence speed).
check "di: the distributed scheme ran (2 ranks, cut along x)" /usr/bin/python3 -c '
import sys, h5py
d = h5py.File(sys.argv[1], "r")["stats"].attrs["description"]
d = d.decode() if isinstance(d, bytes) else d
sys.exit(0 if "MPI: 2 ranks, axis x cut" in d else 1)' "$work/di.served.h5"
"$viabsolve" "$work/di.json" -o "$work/di.ref.h5" --threads 1 -q >/dev/null 2>&1
check "di: one process exits 0" test $? -eq 0
# Every node: the sign of V agrees and max |dV| <= 1e-4 (both stop at the tolerance, a few
# sweeps apart, ~3e-5: docs/solver.md).
check "di: served kernel = one-process kernel (every node)" \
  /usr/bin/python3 "$src/tests/cli/compare_kernels.py" "$work/di.ref.h5" "$work/di.served.h5" 1e-4
# And off the grid, through the Value RPC against the local file.
for at in "0 0" "0.5 0.2" "-0.7 0.65" "0.93 -0.41" "0.123 0.456"; do
  set -- $at
  served=$(ctl --json value di --at "x=$1" --at "y=$2" | python3 -c 'import json,sys; print(json.load(sys.stdin)["value"])')
  local_v=$("$viabsolve" value "$work/di.ref.h5" --at "x=$1" --at "y=$2" | sed 's/V = \([^ ]*\).*/\1/')
  check "di: V($1, $2) served $served vs local $local_v (same sign, |dV| <= 1e-4)" python3 -c "
import sys; a, b = float(sys.argv[1]), float(sys.argv[2])
sys.exit(0 if (a <= 0) == (b <= 0) and abs(a - b) <= 1e-4 else 1)" "$served" "$local_v"
done

phase cancel
# A longer solve (the 7-D aircraft at 12x12x5^5: ~1 s setup, tens of ms a sweep): progress flows
# from the command's lines to GetJob; cancel ends it CANCELLED with nothing left behind. Its
# tolerance is out of reach, so that it runs until a phase ends it: at its default it converged
# in ~550 sweeps, and on a quiet machine the resumed job 3 could finish before "resume" cancels it.
python3 -c "
import json, sys
d = json.load(open(sys.argv[1]))
[a.update(nodes=n) for a, n in zip(d['axes'], [12, 12, 5, 5, 5, 5, 5])]
d.setdefault('solver', {})['tolerance'] = 1e-15
json.dump(d, open(sys.argv[2], 'w'))" "$src/examples/reduced_aircraft_paper.json" "$work/long.json"
ctl solve "$work/long.json" --name long >/dev/null
check "cancel: progress reaches GetJob" wait_for 30 progressing 2
check "cancel: a residual is reported" python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) > 0 else 1)" "$(field 2 residual)"
t0=$SECONDS
ctl cancel 2 >/dev/null
check "cancel: CANCELLED" wait_for 15 state_is 2 CANCELLED
echo "cancel: CANCELLED after $((SECONDS - t0)) s"
check "cancel: no mpirun or viabsolve left" wait_for 2 no_children
check "cancel: error says so" test "$(field 2 error)" = "cancelled while running"
check "cancel: checkpoint and spec removed" test ! -e "$work/store/.jobs/2.checkpoint.h5" -a ! -e "$work/store/.jobs/2.spec.json"
check "cancel: still serving" test "$(ctl health)" = SERVING

phase sigterm
# SIGTERM of viabd: the command checkpoints (SIGUSR1, forwarded by mpirun to every rank),
# the job goes back to QUEUED, viabd exits 0, and no process is left.
ctl solve "$work/long.json" --name long >/dev/null
check "sigterm: running with progress" wait_for 30 progressing 3
kill -TERM "$pid"
wait "$pid"
check "sigterm: viabd exits 0" test $? -eq 0
pid=
check "sigterm: no mpirun or viabsolve left" wait_for 2 no_children
check "sigterm: checkpointed" grep -q "event=job_checkpointed .*job=3" "$work/viabd.log"
check "sigterm: checkpoint file" test -s "$work/store/.jobs/3.checkpoint.h5"
check "sigterm: the checkpoint is an incomplete kernel" \
  sh -c "'$viabsolve' info --json '$work/store/.jobs/3.checkpoint.h5' | grep -q '\"complete\": false'"

phase resume
# The next viabd (3 ranks now: checkpoints are whole grids) resumes it with --resume.
checkpointed_at=$(sed -n 's/.*event=job_checkpointed .*job=3 iteration=\([0-9]*\).*/\1/p' "$work/viabd.log")
echo "sigterm: checkpointed at iteration ${checkpointed_at:-?}"
start --mpi-ranks 3
check "resume: launched with -n 3 --resume" wait_for 10 grep -q "event=job_launched .*job=3 .* -n 3 .*--resume .*3.checkpoint.h5" "$work/viabd.log"
check "resume: resumed from the checkpoint" grep -q "event=job_resumed .*job=3 .*iteration=${checkpointed_at:-x}$" "$work/viabd.log"
past_checkpoint() { state_is 3 RUNNING && [ "$(field 3 iteration)" -gt "${checkpointed_at:-0}" ]; }
check "resume: progress goes on past the checkpoint's iteration" wait_for 30 past_checkpoint
# A command that fails: more ranks than layers along axis 0 passes the server's checks (it
# knows no ranks) and is refused by viabsolve; the job is FAILED with its stderr.
python3 -c "
import json, sys
d = json.load(open(sys.argv[1])); d['axes'][0]['nodes'] = 2
json.dump(d, open(sys.argv[2], 'w'))" "$src/examples/double_integrator.json" "$work/thin.json"
ctl solve "$work/thin.json" --name thin >/dev/null
ctl cancel 3 >/dev/null
check "resume: cancelled" wait_for 15 state_is 3 CANCELLED
check "failure: FAILED" wait_for 30 state_is 4 FAILED
field 4 error >"$work/thin.err"
echo "failure: error = $(cat "$work/thin.err")"
check "failure: the error quotes viabsolve's stderr" contains "$work/thin.err" "viabsolve: error: .*axis 0 ('x') has 2 nodes"
check "failure: the error names the exit" contains "$work/thin.err" "exited with status"
check "failure: the error is a few hundred bytes" test "$(wc -c <"$work/thin.err")" -lt 700
no_kernel() { ! ctl info "$1" >/dev/null 2>&1; }
check "failure: no kernel" no_kernel thin

phase kill -9
# kill -9 of viabd: its orphaned mpirun aborts the job at the next progress line it cannot
# write (SIGPIPE), so no rank outlives the server for more than a few seconds.
ctl solve "$work/long.json" --name long >/dev/null
check "kill -9: running with progress" wait_for 30 progressing 5
kill -9 "$pid"
{ wait "$pid"; } 2>/dev/null
pid=
t0=$SECONDS
check "kill -9: the orphaned mpirun and ranks end" wait_for 10 no_children
echo "kill -9: no process left after $((SECONDS - t0)) s"
pgrep -af "$work/store/.jobs/" >&2

phase done
checks_summary server_launcher_mpi || { echo "--- viabd.log" >&2; cat "$work/viabd.log" >&2; exit 1; }
