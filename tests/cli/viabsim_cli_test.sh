#!/usr/bin/env bash
# viabsim end to end: a kernel file in process, the same kernel through viabd (gRPC) giving the
# same flight, several simulators at once against one server, plots and CSV, bad input.
# Usage: viabsim_cli_test.sh VIABSIM VIABSOLVE VIABD SOURCE_DIR
set -uo pipefail
sim=$1
solve=$2
viabd=$3
src=$4
tmp=$(mktemp -d)
server_pid=
trap '[ -n "$server_pid" ] && kill "$server_pid" 2>/dev/null; rm -rf "$tmp"' EXIT
. "$src/tests/lib/checks.sh"

mkdir -p "$tmp/store"
"$solve" -q "$src/examples/reduced_aircraft_small.json" -o "$tmp/store/small.h5" >/dev/null
check "test kernel solved" test -s "$tmp/store/small.h5"

# In process: two wind cases, trajectories, the paper's figures, a summary line per flight.
"$sim" --kernel "$tmp/store/small.h5" --wind none --wind dryden:3 --duration 3 \
  --initial-h 9980 --initial-v 186 -o "$tmp/local" >"$tmp/local.out" 2>"$tmp/local.err"
rc=$?
check "exit status says inside (0) or left (1)" test $rc -eq 0 -o $rc -eq 1
check "one summary line per wind" test "$(grep -c -E '^(none|dryden:3) ' "$tmp/local.out")" -eq 2
check "trajectory CSV per wind" test -s "$tmp/local/trajectory_none.csv" -a -s "$tmp/local/trajectory_dryden_3.csv"
check "151 samples in 3 s" test "$(grep -c -v '^[#t]' "$tmp/local/trajectory_none.csv")" -eq 151
for fig in wind value h_V gamma_chi alpha_beta mu_deltaT commands; do
  check "figure $fig is a PNG" test "$(head -c 4 "$tmp/local/flight_$fig.png" | tail -c 3)" = "PNG"
done
if [ $rc -eq 1 ]; then check "exit 1 only when a flight left" contains "$tmp/local.out" "LEFT the kernel"; fi

# Bad input: named, exit 2, nothing flown.
"$sim" --kernel "$tmp/store/small.h5" --wind storm -o "$tmp/bad" 2>"$tmp/bad.err"
check "bad wind exits 2" test $? -eq 2
check "bad wind named" contains "$tmp/bad.err" "wind 'storm'"
"$sim" --kernel "$tmp/nope.h5" -o "$tmp/bad" 2>"$tmp/bad2.err"
check "missing kernel exits 2" test $? -eq 2
check "missing kernel named" contains "$tmp/bad2.err" "nope.h5"

# The kernel service: same flight over gRPC.
"$viabd" --store "$tmp/store" --listen 127.0.0.1:0 >"$tmp/viabd.log" 2>&1 &
server_pid=$!
port=
for _ in $(seq 1 100); do
  port=$(sed -n 's/.*listening on port \([0-9]*\).*/\1/p' "$tmp/viabd.log" | head -1)
  [ -n "$port" ] && break
  sleep 0.1
done
check "viabd started" test -n "$port"
"$sim" --server "127.0.0.1:$port" --kernel small --wind none --duration 3 \
  --initial-h 9980 --initial-v 186 -o "$tmp/remote" -q >"$tmp/remote.out" 2>"$tmp/remote.err"
check "remote flight ran" test -s "$tmp/remote/trajectory_none.csv"
check "remote flight equals the in-process one" \
  cmp <(tail -n +2 "$tmp/local/trajectory_none.csv") <(tail -n +2 "$tmp/remote/trajectory_none.csv")
# Both controller modes go through the service's Feedback call (its policy): the same flight.
"$sim" --kernel "$tmp/store/small.h5" --mode safety-filter --wind dryden:3 --duration 3 \
  --initial-h 9980 --initial-v 186 -o "$tmp/local_filter" -q >/dev/null 2>&1
"$sim" --server "127.0.0.1:$port" --kernel small --mode safety-filter --wind dryden:3 --duration 3 \
  --initial-h 9980 --initial-v 186 -o "$tmp/remote_filter" -q >/dev/null 2>&1
check "remote safety-filter flight ran" test -s "$tmp/remote_filter/trajectory_dryden_3.csv"
check "remote safety-filter flight equals the in-process one" \
  cmp <(tail -n +2 "$tmp/local_filter/trajectory_dryden_3.csv") \
  <(tail -n +2 "$tmp/remote_filter/trajectory_dryden_3.csv")
"$sim" --server "127.0.0.1:$port" --kernel missing -o "$tmp/bad" 2>"$tmp/bad3.err"
check "unknown kernel on the server exits 2" test $? -eq 2
check "unknown kernel named" contains "$tmp/bad3.err" "missing"

# Several simulators at once against one server.
pids=()
for i in 1 2 3 4; do
  "$sim" --server "127.0.0.1:$port" --kernel small --wind dryden:3 --seed $i --duration 3 \
    --initial-h 9980 --initial-v 186 -o "$tmp/multi$i" -q >"$tmp/multi$i.out" 2>&1 &
  pids+=($!)
done
for i in 1 2 3 4; do
  wait "${pids[$((i - 1))]}"
  rc=$?
  check "simulator $i of 4 finished" test $rc -eq 0 -o $rc -eq 1
  check "simulator $i wrote its trajectory" test -s "$tmp/multi$i/trajectory_dryden_3.csv"
done

checks_summary viabsim_cli_test
