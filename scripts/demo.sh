#!/usr/bin/env bash
# The main job: build; start the kernel service (viabd); solve the paper's game at demo
# resolution through it; show the kernel (V at the trim point, slices); fly the 6-DOF simulator
# (viabsim) against the served kernel in the paper's wind cases; show the flights.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh
out=${VIAB_DEMO_OUT:-out/demo}
mkdir -p "$out/store"
viabsolve=build/apps/viabsolve/viabsolve
viabctl=build/client/viabctl
viabsim=build/apps/viabsim/viabsim

echo "== two quick games in process (viabsolve): the double integrator and air3D"
"$viabsolve" -q examples/double_integrator.json -o "$out/double_integrator.h5"
"$viabsolve" slice "$out/double_integrator.h5" --x x --y y -o "$out/double_integrator.png"
"$viabsolve" -q examples/air3d.json -o "$out/air3d.h5"
"$viabsolve" slice "$out/air3d.h5" --x x --y y --at psi=3.14159 -o "$out/air3d_psi_pi.png"

echo "== starting the kernel service (store $out/store, 127.0.0.1, free ports for gRPC and the web page)"
# The web page and HTTP/JSON API on ${VIAB_DEMO_HTTP:-127.0.0.1:0} (docs/server.md).
build/server/viabd --store "$out/store" --listen 127.0.0.1:0 \
  --http-listen "${VIAB_DEMO_HTTP:-127.0.0.1:0}" >"$out/viabd.log" 2>&1 &
viabd_pid=$!
trap 'kill -TERM "$viabd_pid" 2>/dev/null || true' EXIT
port=
for _ in $(seq 1 100); do
  port=$(sed -n 's/.*listening on port \([0-9]*\).*/\1/p' "$out/viabd.log" | head -1)
  [ -n "$port" ] && break
  sleep 0.1
done
[ -n "$port" ] || { echo "viabd did not start:"; cat "$out/viabd.log"; exit 1; }
server=127.0.0.1:$port
"$viabctl" --server "$server" health
url=$(sed -n 's/.*web page and HTTP API on \([^ "]*\).*/\1/p' "$out/viabd.log" | head -1)
echo "== the web page: open $url in a browser (kernels, slices, jobs; while the demo runs, or to"
echo "   the end with VIAB_DEMO_KEEP=1)"

name=reduced_aircraft_demo
echo "== solving examples/reduced_aircraft_demo.json through the service (OUTER on Table 1's box: under a minute on 2 quiet cores)"
"$viabctl" --server "$server" --timeout 0 solve examples/reduced_aircraft_demo.json --name "$name" --wait
"$viabctl" --server "$server" info "$name"
# The other bracket: INNER_adv, the reduced aircraft as a lateral and a longitudinal sub-game
# on the trim box with node-local windows (a composite kernel; docs/validation.md). Its product
# is an inner kernel of the whole game; the OUTER above contains the whole game's kernel.
inner=reduced_aircraft_inner_trim
echo "== solving examples/decomposed/composite_inner_trim_demo.json through the service (INNER_adv: under a minute)"
"$viabctl" --server "$server" --timeout 0 solve examples/decomposed/composite_inner_trim_demo.json \
  --name "$inner" --wait
"$viabctl" --server "$server" info "$inner" | tee "$out/inner_info.txt"
inner_share=$(sed -n 's/^kernel *\([0-9.]*\)% of the grid.*/\1/p' "$out/inner_info.txt" | head -1)
if awk -v s="${inner_share:-0}" 'BEGIN { exit !(s > 0) }'; then
  flown=$inner
  echo "== INNER_adv holds ${inner_share} % of the grid: the flights use it (its certified kernel)"
else
  flown=$name
  echo "== INNER_adv is empty (${inner_share:-0} % of the grid; its parts above say which one and why):"
  echo "   the flights use the OUTER kernel $name, which bounds the kernel from outside only"
fi
trim=(h=9980 V_K=186 gamma_K=0 chi_K=0 alpha_K=2.357 mu_K=0 delta_T=84.36)
at() {  # at [FREE_AXIS...]: --at AXIS=VALUE for every trim coordinate but the free axes
  for kv in "${trim[@]}"; do
    case " $* " in *" ${kv%%=*} "*) ;; *) printf -- '--at %s ' "$kv" ;; esac
  done
}
echo -n "V at the paper's trim point (9980 m, 186 m/s, alpha 2.357 deg, delta_T 84.36 %): "
"$viabctl" --server "$server" value "$name" $(at)
for pair in "h V_K" "gamma_K alpha_K" "chi_K mu_K" "V_K delta_T"; do
  set -- $pair
  "$viabctl" --server "$server" slice "$name" --x "$1" --y "$2" $(at "$1" "$2") \
    --png "$out/reduced_${1}_${2}.png"
done
"$viabctl" --server "$server" download "$name" -o "$out/reduced_aircraft.h5"

echo "== flying the simulator against the served kernel $flown (100 s each; EKF, NDI, eq. 12 at 50 Hz)"
# At the paper's tau = 0.2 s from section 6.3's trim (9980 m, 186 m/s), in the two controller
# modes (docs/section6.md): "paper" is eq. (12) with its ties broken by a 2 s look-ahead under
# every wind, then by an altitude/speed/course autopilot's command;
# "safety-filter" lets that autopilot fly and hands over to the kernel only when V along its
# look-ahead rises.
for mode in paper safety-filter; do
  echo "-- mode $mode, tau 0.2 s"
  status=0
  "$viabsim" --server "$server" --kernel "$flown" --wind none --wind optimal --wind dryden:3 \
    --wind dryden:12 --duration 100 --tau 0.2 --mode "$mode" -o "$out/flight_$mode" || status=$?
  if [ "$status" -eq 1 ]; then
    echo "(some flights left the kernel: docs/section6.md says why, case by case)"
  elif [ "$status" -ne 0 ]; then
    exit "$status"
  fi
done

if [ "${VIAB_DEMO_KEEP:-0}" = 1 ]; then
  echo "== viabd keeps serving: the web page is $url (Ctrl-C stops it)"
  wait "$viabd_pid" || true
fi
kill -TERM "$viabd_pid" 2>/dev/null || true
wait "$viabd_pid" || true
trap - EXIT
echo
echo "Results in $out/: kernels (*.h5 and store/, open with h5py or MATLAB h5read), slices"
echo "(*.png), flights in $out/flight_paper/ and $out/flight_safety-filter/ (trajectory_*.csv,"
echo "flight_*.png = the paper's Figs. 8-14)."
