#!/usr/bin/env bash
# viabctl against a real viabd on a free loopback port: every subcommand, --json, and the exit
# status and message of errors. Usage: viabctl_test.sh VIABD VIABCTL SOURCE_DIR
set -euo pipefail
viabd=$1 viabctl=$2 src=$3
work=$(mktemp -d)
pid=
cleanup() { [ -n "$pid" ] && kill "$pid" 2>/dev/null && wait "$pid" 2>/dev/null; rm -rf "$work"; }
trap cleanup EXIT
fail() { echo "FAIL: $*"; [ -f "$work/viabd.log" ] && cat "$work/viabd.log"; exit 1; }

mkdir "$work/store"
"$viabd" --store "$work/store" --listen 127.0.0.1:0 --port-file "$work/port" --token tok \
  --threads 1 >"$work/viabd.log" 2>&1 &
pid=$!
for _ in $(seq 100); do [ -s "$work/port" ] && break; sleep 0.1; done
[ -s "$work/port" ] || fail "viabd did not start"
ctl() { "$viabctl" --server "127.0.0.1:$(cat "$work/port")" "$@"; }

[ "$(ctl health)" = SERVING ] || fail health
ctl --json health | grep -q '"status": "SERVING"' || fail "health --json"

# Submitting without the token: UNAUTHENTICATED, exit 1.
if ctl solve "$src/examples/double_integrator.json" --name di 2>"$work/err"; then fail "solve without token"; fi
grep -q "viabctl: error: UNAUTHENTICATED" "$work/err" || fail "no UNAUTHENTICATED: $(cat "$work/err")"

ctl --token tok solve "$src/examples/double_integrator.json" --name di --wait >"$work/out" 2>"$work/progress"
grep -q "SUCCEEDED" "$work/out" || fail "solve --wait: $(cat "$work/out")"
grep -q "RUNNING\|SUCCEEDED" "$work/progress" || fail "no progress lines"

ctl kernels | grep -q "^di .*double_integrator" || fail kernels
ctl --json kernels | grep -q '"name":"di"' || fail "kernels --json"
ctl info di | grep -q "stopped: converged" || fail info
ctl --json info di | grep -q '"model":"double_integrator"' || fail "info --json"
ctl info di | grep -q "algorithm  upwind, soundness none" || fail "info: eq. (9)'s soundness"
# A remote OUTER solve: GetKernel carries the algorithm, the soundness class and the bounds.
/usr/bin/python3 -c "import json; d=json.load(open('$src/examples/double_integrator.json')); \
d['solver']={'algorithm': 'OUTER'}; d['controls'][0]['count']=11; \
json.dump(d, open('$work/outer.json', 'w'))"
ctl --token tok solve "$work/outer.json" --name outer --wait >"$work/out" 2>/dev/null
grep -q "SUCCEEDED" "$work/out" || fail "OUTER solve: $(cat "$work/out")"
ctl info outer | grep -q "algorithm  outer, soundness outer, bounds declared" || fail "info: OUTER"
ctl info outer | grep -q "stopped: fixed_point" || fail "info: OUTER's fixed point"
ctl --json info outer | grep -q '"soundness":"outer"' || fail "info --json: soundness"
# A spec's verify section, solved through viabd: info shows the figures, the starts each class
# really had (|v| beyond |u|: the kernel is empty, so no viable start at all).
/usr/bin/python3 -c "import json; d=json.load(open('$src/examples/double_integrator.json')); \
d['controls'][0].update(lower=-0.1, upper=0.1); d['solver']={'tolerance': 1e-3}; \
d['verify']={'samples': 20, 'horizon_s': 2}; json.dump(d, open('$work/verify.json', 'w'))"
ctl --token tok solve "$work/verify.json" --name verified --wait >"$work/out" 2>/dev/null
grep -q "SUCCEEDED" "$work/out" || fail "verify solve: $(cat "$work/out")"
ctl info verified >"$work/info"
grep -q "verify     0 viable + 20 non-viable starts, 2 s" "$work/info" || fail "info: verify: $(cat "$work/info")"
grep -q "plain      adversary   leak 0 of 0" "$work/info" || fail "info: verify cases: $(cat "$work/info")"
ctl value di --at x=0 --at y=0 | grep -q "inside the kernel" || fail value
ctl --json value di --at x=0.99 --at y=0.99 | grep -q '"inside": false' || fail "value --json"
ctl feedback di --at x=0.5 --at y=0.2 --tau 0.05 | grep -q "u\* u *= -1" || fail feedback
ctl --json feedback di --at x=0.5 --at y=0.2 | grep -q '"u": \[-1\]' || fail "feedback --json"
ctl slice di --x x --y y --png "$work/s.png" >/dev/null || fail slice
[ "$(head -c 4 "$work/s.png" | tail -c 3)" = PNG ] || fail "slice is not a PNG"
ctl download di -o "$work/d.h5" >/dev/null || fail download
cmp -s "$work/d.h5" "$work/store/di.h5" || fail "download differs from the store file"
ctl jobs | grep -q "job 1 .*SUCCEEDED" || fail jobs
ctl job 1 | grep -q SUCCEEDED || fail job
ctl watch 1 | grep -q SUCCEEDED || fail watch
ctl --json job 1 | grep -q '"state":"SUCCEEDED"' || fail "job --json"

# Errors: the gRPC code and message, exit status 1.
expect_error() {
  local code=$1; shift
  if ctl "$@" >/dev/null 2>"$work/err"; then fail "$* succeeded"; fi
  grep -q "viabctl: error: $code" "$work/err" || fail "$*: expected $code, got $(cat "$work/err")"
}
# The feedback policies (solver/feedback.h) through the service.
ctl feedback di --at x=0.5 --at y=0.2 --tau 0.05 --rule lookahead --lookahead 0.5 \
  --screen-tolerance 0.05 --tie-tolerance 0.003 | grep -q "rule lookahead: worst V along" \
  || fail "feedback --rule lookahead"
ctl --json feedback di --at x=0 --at y=0 --tau 0.05 --rule safety-filter --lookahead 0.5 \
  --nominal 1 | grep -q '"u": \[1\].*"overriding": false' || fail "feedback --rule safety-filter"
# rollout: the kernel's model flown through the service, a table named by axis and unit.
ctl rollout di --at x=0.2 --at y=-0.1 --horizon 2 --tau 0.2 --wind vertex --vertex 1 >"$work/out" \
  || fail rollout
head -1 "$work/out" | grep -q "^t \[s\].x \[m\].y \[m/s\].u \[m/s^2\].v \[m/s^2\].V$" \
  || fail "rollout header: $(head -1 "$work/out")"
[ "$(grep -c '^[0-9]' "$work/out")" = 11 ] || fail "rollout: 10 decisions and the end: $(cat "$work/out")"
grep -q "inside the box for 2 s (10 decisions of 0.2 s)" "$work/out" || fail "rollout: $(tail -1 "$work/out")"
ctl rollout di --at x=0.9 --at y=0.9 --horizon 2 --tau 0.1 | grep -q "left the box through x upper at 0.1" \
  || fail "rollout: the adversary's exit"
ctl --json rollout di --at x=0 --at y=0 --horizon 1 --wind random --seed 3 | grep -q '"rk4_steps":"100"' \
  || fail "rollout --json"
expect_error INVALID_ARGUMENT rollout di --at x=0 --at y=0 --wind gale
expect_error INVALID_ARGUMENT rollout di --at x=0 --at y=0 --horizon 1e6
grep -q "horizon_s" "$work/err" || fail "rollout: the horizon is named: $(cat "$work/err")"
expect_error FAILED_PRECONDITION rollout di --at x=0 --at y=0 --rule certified
expect_error INVALID_ARGUMENT feedback di --at x=0 --at y=0 --rule lookahead
grep -q "policy.lookahead" "$work/err" || fail "the missing look-ahead is named: $(cat "$work/err")"
expect_error INVALID_ARGUMENT feedback di --at x=0 --at y=0 --rule storm
expect_error NOT_FOUND info nope
expect_error NOT_FOUND value nope --at x=0 --at y=0
expect_error INVALID_ARGUMENT value di --at x=0
expect_error INVALID_ARGUMENT value di --at x=0 --at y=0 --at z=1
expect_error INVALID_ARGUMENT feedback di --at x=0 --at y=0 --tau 0
expect_error INVALID_ARGUMENT slice di --x x --y q --png "$work/q.png"
expect_error NOT_FOUND job 42
expect_error FAILED_PRECONDITION --token tok cancel 1
expect_error UNAUTHENTICATED delete di
expect_error UNAUTHENTICATED --token wrong delete di
ctl --token tok delete di >/dev/null || fail delete
expect_error NOT_FOUND info di

# Every token-guarded call leaves one audit line: who (peer, token), what (method, kernel or
# job), when (the line's time) and the outcome, refused calls included.
expect_audit() {  # PATTERN...: one audit line must hold them all
  local lines; lines=$(grep 'event=audit ' "$work/viabd.log" || true)
  for p in "$@"; do lines=$(printf '%s\n' "$lines" | grep -F -- "$p" || true); done
  [ -n "$lines" ] || fail "no audit line with: $*"
}
expect_audit "level=warn" "method=viab.v1.SolveService/SubmitSolve" "peer=ipv4:127.0.0.1:" "token=missing" "kernel=di" "code=UNAUTHENTICATED"
expect_audit "level=info" "method=viab.v1.SolveService/SubmitSolve" "token=valid" "kernel=di" "job=1" "code=OK"
expect_audit "method=viab.v1.SolveService/SubmitSolve" "kernel=outer" "job=2" "code=OK"
expect_audit "method=viab.v1.SolveService/SubmitSolve" "kernel=verified" "job=3" "code=OK"
expect_audit "method=viab.v1.SolveService/CancelJob" "token=valid" "job=1" "code=FAILED_PRECONDITION"
expect_audit "method=viab.v1.KernelService/DeleteKernel" "token=missing" "kernel=di" "code=UNAUTHENTICATED"
expect_audit "method=viab.v1.KernelService/DeleteKernel" "token=invalid" "kernel=di" "code=UNAUTHENTICATED"
expect_audit "level=info" "method=viab.v1.KernelService/DeleteKernel" "token=valid" "kernel=di" "code=OK"
grep -q '^time=[0-9T:.-]*Z level=[a-z]* event=audit ' "$work/viabd.log" || fail "audit lines carry their time"
# Queries are not audited (they need no token).
grep 'event=audit ' "$work/viabd.log" | grep -q 'KernelService/Value' && fail "a query was audited"
[ "$(grep -c 'event=audit ' "$work/viabd.log")" = 8 ] || fail "expected 8 audit lines: $(grep 'event=audit ' "$work/viabd.log")"
# A composite spec (two INNER sub-games): info lists the parts; value and feedback over the
# whole game's axes and controls.
ctl --token tok solve "$src/examples/coupled_integrators_composite.json" --name composite --wait >"$work/out" 2>/dev/null
grep -q "SUCCEEDED" "$work/out" || fail "composite solve: $(cat "$work/out")"
ctl info composite >"$work/info"
grep -q "parts      2, V the largest of their values" "$work/info" || fail "info: parts: $(cat "$work/info")"
grep -q "\[1\] second: model coupled_integrators_2 on x2 \[-1, 1\] 81 x y2 \[-1, 1\] 81 = 6561 nodes; inner, soundness inner" \
  "$work/info" || fail "info: part 1: $(cat "$work/info")"
ctl --json info composite | grep -q '"model":"coupled_integrators_1"' || fail "info --json: parts"
ctl value composite --at x1=0 --at y1=0 --at x2=0 --at y2=0 | grep -q "inside the kernel" || fail "composite value"
ctl --json feedback composite --at x1=0 --at y1=0 --at x2=0.3 --at y2=0.2 | grep -q '"u": \[' || fail "composite feedback"

# delete-job: a finished job's row goes (token), its kernel stays; then it is unknown.
expect_error UNAUTHENTICATED delete-job 1
ctl --token tok delete-job 1 | grep -q "deleted job 1" || fail delete-job
expect_error NOT_FOUND job 1
ctl jobs | grep -q "job 1 " && fail "job 1 still listed after delete-job"
expect_audit "level=info" "method=viab.v1.SolveService/DeleteJob" "token=valid" "job=1" "code=OK"
# A second server on the same store is refused (it would run the same jobs), before it reads
# the store: no kernel loaded or checksummed, and the message names the holder's pid.
rc=0; "$viabd" --store "$work/store" --listen 127.0.0.1:0 2>"$work/err" || rc=$?
[ "$rc" = 1 ] && grep -q "another viabd serves this store" "$work/err" || fail "second viabd: rc $rc $(cat "$work/err")"
grep -q "event=kernel_loaded\|event=kernel_skipped" "$work/err" && fail "second viabd read the store first: $(cat "$work/err")"
grep -q "pid $pid" "$work/err" || fail "second viabd: the holder's pid is not named: $(cat "$work/err")"

# viabd's own start-up errors: a message and exit 1 or 2, never a crash.
rc=0; "$viabd" --store "$work/other" --listen 256.1.1.1:5 --allow-unauthenticated 2>"$work/err" || rc=$?
[ "$rc" = 1 ] && grep -q 'level=error event=start_failed msg="--listen' "$work/err" || fail "bad --listen: rc $rc $(cat "$work/err")"
# Beyond loopback without a token every mutation is open to the network: refused (exit 2,
# before the store is touched) unless --allow-unauthenticated says so; a token without TLS
# there is a warning. Loopback (127.0.0.1, localhost, [::1]) starts quietly.
rm -rf "$work/other"
for listen in 0.0.0.0:0 "[::]:0" 192.0.2.1:0 :0; do
  rc=0; timeout 10 "$viabd" --store "$work/other" --listen "$listen" 2>"$work/err" || rc=$?
  [ "$rc" = 2 ] && grep -q 'event=start_failed .*--allow-unauthenticated' "$work/err" \
    || fail "--listen $listen without a token: rc $rc $(cat "$work/err")"
  [ ! -e "$work/other" ] || fail "--listen $listen: the store was touched before the refusal"
done
serve_briefly() {  # serve_briefly LOG ARGS...: start viabd, wait for its port, stop it
  local log=$1; shift
  rm -f "$work/port2"
  "$viabd" --store "$work/other" --port-file "$work/port2" "$@" >"$log" 2>&1 &
  local p=$!
  for _ in $(seq 100); do [ -s "$work/port2" ] && break; sleep 0.1; done
  [ -s "$work/port2" ] || { kill "$p" 2>/dev/null; fail "viabd $* did not start: $(cat "$log")"; }
  kill -TERM "$p"; wait "$p" || fail "viabd $*: exit status $?"
}
serve_briefly "$work/open.log" --listen 0.0.0.0:0 --allow-unauthenticated
grep -q 'level=warn event=unauthenticated_listen' "$work/open.log" || fail "no warning: $(cat "$work/open.log")"
serve_briefly "$work/clear.log" --listen 0.0.0.0:0 --token tok
grep -q 'level=warn event=token_without_tls' "$work/clear.log" || fail "no TLS warning: $(cat "$work/clear.log")"
grep -q 'event=unauthenticated_listen' "$work/clear.log" && fail "a token is not unauthenticated"
serve_briefly "$work/local.log" --listen localhost:0
grep -q 'level=warn' "$work/local.log" && fail "loopback warned: $(cat "$work/local.log")"
grep -q 'event=token_without_tls\|event=unauthenticated_listen' "$work/viabd.log" \
  && fail "the loopback server with a token warned"
rm -rf "$work/other"
rc=0; "$viabd" --store "$work/other" --tls-cert "$work/none.pem" 2>"$work/err" || rc=$?
[ "$rc" = 2 ] && grep -q "tls-key" "$work/err" || fail "--tls-cert alone: rc $rc $(cat "$work/err")"
rc=0; "$viabd" --store "$work/other" --tls-cert "$work/none.pem" --tls-key "$work/none.pem" 2>"$work/err" || rc=$?
[ "$rc" = 2 ] && grep -q "cannot open" "$work/err" || fail "missing certificate: rc $rc $(cat "$work/err")"
echo "viabctl: all checks passed"
