# Shared by the end-to-end shell tests: `check NAME COMMAND...` counts a pass or prints
# "FAIL: NAME" and counts a failure (the script goes on, so one run reports every failure);
# `contains FILE PATTERN`; `checks_summary LABEL` prints the counts and returns non-zero on
# any failure; `interrupt_when PID FILE PATTERN SIGNAL [DELAY]` (below). Source it:
# . "$src/tests/lib/checks.sh"
failures=0
pass=0
check() {
  local name=$1
  shift
  if "$@"; then
    pass=$((pass + 1))
  else
    echo "FAIL: $name" >&2
    failures=$((failures + 1))
  fi
}
contains() { grep -q -- "$2" "$1"; }
checks_summary() {
  echo "$1: $pass passed, $failures failed"
  [ "$failures" -eq 0 ]
}
# interrupt_when PID FILE PATTERN SIGNAL [DELAY]: waits (at most 60 s) until FILE holds
# PATTERN (grep), then DELAY more seconds (default 0), sends SIGNAL to PID (a background job of
# the calling shell), waits for it and returns its exit status. A run is interrupted on a line it
# prints, not after a fixed time, so that the test does not depend on the machine's speed.
interrupt_when() {
  local pid=$1 file=$2 pattern=$3 signal=$4 delay=${5:-0} i
  for ((i = 0; i < 1200; ++i)); do
    grep -q -- "$pattern" "$file" 2>/dev/null && break
    sleep 0.05
  done
  sleep "$delay"
  kill -"$signal" "$pid"
  wait "$pid"
}
