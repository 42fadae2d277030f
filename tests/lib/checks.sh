# Shared by the end-to-end shell tests: `check NAME COMMAND...` counts a pass or prints
# "FAIL: NAME" and counts a failure (the script goes on, so one run reports every failure);
# `contains FILE PATTERN`; `checks_summary LABEL` prints the counts and returns non-zero on
# any failure. Source it: . "$src/tests/lib/checks.sh"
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
