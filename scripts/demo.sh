#!/usr/bin/env bash
# The main job: build, solve the shipped demo problem, show the result.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh
out=${VIAB_DEMO_OUT:-out/demo}
mkdir -p "$out"
bin=build/apps/viabsolve/viabsolve
echo "== solving examples/double_integrator.json"
"$bin" examples/double_integrator.json -o "$out/double_integrator.h5"
"$bin" slice "$out/double_integrator.h5" --x x --y y -o "$out/double_integrator.png"
echo "== solving examples/air3d.json (finite horizon)"
"$bin" examples/air3d.json -o "$out/air3d.h5"
"$bin" slice "$out/air3d.h5" --x x --y y --at psi=3.14159 -o "$out/air3d_psi_pi.png"
echo "== solving examples/reduced_aircraft_demo.json (the paper's game, demo resolution, 30 s horizon)"
"$bin" examples/reduced_aircraft_demo.json -o "$out/reduced_aircraft.h5"
trim=(h=9980 V_K=186 gamma_K=0 chi_K=0 alpha_K=2.357 mu_K=0 delta_T=84.36)
at() {  # at [FREE_AXIS...]: --at AXIS=VALUE for every trim coordinate but the free axes
  for kv in "${trim[@]}"; do
    case " $* " in *" ${kv%%=*} "*) ;; *) printf -- '--at %s ' "$kv" ;; esac
  done
}
echo -n "V at the paper's trim point (9980 m, 186 m/s, alpha 2.357 deg, delta_T 84.36 %): "
"$bin" value "$out/reduced_aircraft.h5" $(at)
for pair in "h V_K" "gamma_K alpha_K" "chi_K mu_K" "V_K delta_T"; do
  set -- $pair
  "$bin" slice "$out/reduced_aircraft.h5" --x "$1" --y "$2" $(at "$1" "$2") -o "$out/reduced_${1}_${2}.png"
done
echo
echo "Results in $out/: kernel files (*.h5, open with h5py or MATLAB h5read) and slices (*.png)."
