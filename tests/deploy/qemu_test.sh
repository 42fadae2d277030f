#!/usr/bin/env bash
# The binaries run where AVX-512 and AVX2 are absent (label deploy): qemu-user emulates older
# CPUs, Nehalem (x86-64-v2: SSE4.2, no AVX) and Haswell (AVX2, no AVX-512).
# - qemu enforces the models: isa_probe's AVX2 instruction dies of SIGILL on Nehalem and its
#   AVX-512 one on Haswell (otherwise nothing below would prove anything);
# - (build tree) no AVX or AVX-512 register outside the dispatched clones of the binaries
#   (objdump), and the x86-64-v4 (AVX-512) clones do use zmm registers;
# - viabsolve solves small problems (fast scheme: steady Gauss-Seidel, LOCAL_SOLVE, a finite
#   horizon's Jacobi steps; OUTER) natively and on each model: the kernels' values are
#   bit-identical, and each run names the clone its CPU selects (baseline on Nehalem,
#   x86-64-v3 on Haswell, the host's level natively);
# - viabd, viabctl, viabsim --help on Nehalem, and a viabd on Nehalem serves on loopback:
#   health SERVING, a value equal to the native one, exit 0 after SIGTERM.
# An illegal instruction anywhere fails the test. Exit 77 without qemu-x86_64 (package
# qemu-user) or for a VIAB_NATIVE=ON build, which is built for the build machine only.
# Usage: qemu_test.sh BUILD_DIR SOURCE_DIR [ROOTFS]
#   ROOTFS: an image's root (deploy/container/build-rootfs.sh): its /usr/local/bin binaries
#   with its own libraries (qemu -L ROOTFS), Nehalem only.
set -euo pipefail
build=$1 src=$2 rootfs=${3:-}
[ "$(uname -m)" = x86_64 ] || { echo "SKIP: not an x86-64 machine"; exit 77; }
command -v qemu-x86_64 >/dev/null ||
  { echo "SKIP: qemu-x86_64 not installed (package qemu-user, scripts/install-deps.sh)"; exit 77; }
if grep -qs '^VIAB_NATIVE:BOOL=ON' "$build/CMakeCache.txt"; then
  echo "SKIP: $build is a VIAB_NATIVE=ON build (-march=native: for this CPU only, by design)"
  exit 77
fi
py=/usr/bin/python3
ulimit -c 0
work=$(mktemp -d)
server_pid=
cleanup() {
  [ -z "$server_pid" ] || kill -KILL "$server_pid" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; exit 1; }

if [ -n "$rootfs" ]; then
  bin=$rootfs/usr/local/bin
  declare -A path=([viabd]=$bin/viabd [viabctl]=$bin/viabctl [viabsolve]=$bin/viabsolve
    [viabsim]=$bin/viabsim)
  qemu_args=(-L "$rootfs")
  models=(Nehalem)
else
  declare -A path=([viabd]=$build/server/viabd [viabctl]=$build/client/viabctl
    [viabsolve]=$build/apps/viabsolve/viabsolve [viabsim]=$build/apps/viabsim/viabsim)
  qemu_args=()
  models=(Nehalem Haswell)
fi
for p in "${path[@]}"; do [ -x "$p" ] || fail "$p not built"; done
# Runs on a CPU model; qemu's notes on CPUID bits that TCG lacks are dropped. OpenMP's idle
# threads sleep instead of spinning (emulated spinning takes the other core).
on() {
  local cpu=$1
  shift
  OMP_WAIT_POLICY=passive qemu-x86_64 -cpu "$cpu" "${qemu_args[@]}" "$@" \
    2> >(grep -v "TCG doesn't support" >&2)
}
# Fails on SIGILL (132) with a message naming the run, and on any other failure.
check_rc() {
  local rc=$1 what=$2
  [ "$rc" != 132 ] || fail "$what: illegal instruction (SIGILL)"
  [ "$rc" = 0 ] || fail "$what: exit status $rc"
}

# 1. The emulator enforces the CPU models.
probe=$build/tests/deploy/isa_probe
[ -x "$probe" ] || fail "$probe not built"
expect_probe() {
  local cpu=$1 isa=$2 want=$3 rc=0
  on "$cpu" "$probe" "$isa" >/dev/null 2>&1 || rc=$?
  [ "$rc" = "$want" ] || fail "isa_probe $isa on $cpu: exit $rc, expected $want (132: SIGILL)" \
    "- qemu does not enforce the CPU model, so this test would prove nothing"
}
expect_probe Nehalem avx2 132
expect_probe Nehalem avx512f 132
expect_probe Haswell avx2 0
expect_probe Haswell avx512f 132

# What the host's CPU selects (the resolver's order, solver/cpu_dispatch.h).
flags=$(grep -m1 '^flags' /proc/cpuinfo)
host=baseline
have() { for f in "$@"; do [[ " $flags " == *" $f "* ]] || return 1; done; }
have avx2 fma bmi1 bmi2 movbe f16c abm && host=x86-64-v3
have avx512f avx512bw avx512cd avx512dq avx512vl && [ $host = x86-64-v3 ] && host=x86-64-v4
declare -A isa_of=([Nehalem]=baseline [Haswell]=x86-64-v3)

# 2. The build's binaries: vector registers only inside the dispatched clones.
if [ -z "$rootfs" ]; then
  for name in viabsolve viabd; do
    objdump -d --no-show-raw-insn -C "${path[$name]}" | awk -v name="$name" '
      /^[0-9a-f]+ <.*>:$/ { fn = $0; clone512 = fn ~ /\[clone \.arch_x86_64_v4\]/;
                           clone2 = fn ~ /\[clone \.arch_x86_64_v3\]/; next }
      /%zmm/ { if (clone512) zmm_in++; else { bad++; if (bad <= 5) print "zmm outside a clone: " fn " " $0 } }
      /%ymm/ { if (!clone512 && !clone2) { bad++; if (bad <= 5) print "ymm outside a clone: " fn " " $0 } }
      END {
        printf "%s: %d zmm instructions in AVX-512 clones, %d vector instructions outside clones\n",
               name, zmm_in, bad
        exit (bad > 0 || zmm_in == 0) }' ||
      fail "$name: AVX/AVX-512 code outside the dispatched clones, or no AVX-512 clone"
  done
fi

# 3. The same solves natively and on each model: bit-identical kernels.
$py - "$src/examples" "$work" <<'EOF'
import json, sys
ex, out = sys.argv[1], sys.argv[2]
def write(name, spec, nodes, **solver):
    for a, n in zip(spec["axes"], nodes):
        a["nodes"] = n
    spec["solver"] = dict(spec.get("solver", {}), **solver)
    json.dump(spec, open("%s/%s.json" % (out, name), "w"))
di = lambda: json.load(open(ex + "/double_integrator.json"))
# Lines of 33 nodes: 48 lanes, one pair of 16-lane chunks and one single chunk.
write("di", di(), (33, 33), tolerance=1e-4)
write("di_local", di(), (33, 33), tolerance=1e-4, time_step="LOCAL_SOLVE")
write("di_outer", di(), (41, 41), algorithm="OUTER")
write("air3d", json.load(open(ex + "/air3d.json")), (21, 17, 16))
aircraft = json.load(open(ex + "/reduced_aircraft_small.json"))
write("aircraft", aircraft, [9 if a["name"] == "alpha_K" else 3 for a in aircraft["axes"]],
      horizon_s=0.2)
EOF
# Steady Gauss-Seidel, LOCAL_SOLVE, finite horizons (Jacobi; the reduced aircraft's 7 states),
# OUTER (the window filter).
specs=(di di_local air3d aircraft di_outer)
for spec in "${specs[@]}"; do
  rc=0
  "${path[viabsolve]}" "$work/$spec.json" -o "$work/${spec}_native.h5" --threads 2 --quiet \
    >/dev/null || rc=$?
  check_rc "$rc" "viabsolve $spec natively"
  for cpu in "${models[@]}"; do
    rc=0
    on "$cpu" "${path[viabsolve]}" "$work/$spec.json" -o "$work/${spec}_$cpu.h5" --threads 2 \
      --quiet >/dev/null || rc=$?
    check_rc "$rc" "viabsolve $spec on $cpu"
    $py - "$work/${spec}_native.h5" "$work/${spec}_$cpu.h5" "$host" "${isa_of[$cpu]}" <<'EOF' ||
import sys
import h5py
import numpy as np
a, b = h5py.File(sys.argv[1], "r"), h5py.File(sys.argv[2], "r")
va, vb = a["value"][()], b["value"][()]
da, db = (str(f["stats"].attrs["description"]) for f in (a, b))
ia, ib = (int(f["stats"].attrs["iterations"]) for f in (a, b))
ok = va.shape == vb.shape and np.array_equal(va, vb) and ia == ib
print("%s: %d nodes, %d sweeps, kernel %.4f, max |dV| %.3g, identical: %s" % (
    sys.argv[2].rsplit("/", 1)[1], va.size, ib, np.mean(vb <= 0),
    float(np.max(np.abs(va.astype(float) - vb))) if va.shape == vb.shape else -1, ok))
if da.startswith("fast scheme"):
    for d, isa in ((da, sys.argv[3]), (db, sys.argv[4])):
        if "(vector code %s)" % isa not in d:
            print("expected vector code %s: %s" % (isa, d))
            ok = False
sys.exit(0 if ok else 1)
EOF
      fail "$spec: the kernel on $cpu differs from the native one (or ran the wrong clone)"
  done
done

# 4. The server and the other programs on Nehalem.
for name in viabd viabctl viabsim viabsolve; do
  rc=0
  on Nehalem "${path[$name]}" --help >"$work/help.txt" 2>&1 || rc=$?
  check_rc "$rc" "$name --help on Nehalem"
  grep -qi "usage" "$work/help.txt" || fail "$name --help on Nehalem printed no usage"
done
mkdir "$work/store"
cp "$work/di_Nehalem.h5" "$work/store/di.h5"
# qemu itself in the background (not the function "on"), so that the SIGTERM below reaches it.
qemu-x86_64 -cpu Nehalem "${qemu_args[@]}" "${path[viabd]}" --store "$work/store" \
  --listen 127.0.0.1:0 --port-file "$work/port" >"$work/viabd.log" 2>&1 &
server_pid=$!
ok=
for _ in $(seq 150); do
  if [ -s "$work/port" ] && [ "$("${path[viabctl]}" --server "127.0.0.1:$(cat "$work/port")" \
    --timeout 1 health 2>/dev/null)" = SERVING ]; then
    ok=1
    break
  fi
  kill -0 "$server_pid" 2>/dev/null || break
  sleep 0.2
done
[ -n "$ok" ] || { tail -20 "$work/viabd.log"; fail "viabd on Nehalem: not SERVING"; }
addr=127.0.0.1:$(cat "$work/port")
rc=0
health=$(on Nehalem "${path[viabctl]}" --server "$addr" --timeout 5 health) || rc=$?
check_rc "$rc" "viabctl health on Nehalem"
[ "$health" = SERVING ] || fail "viabctl health on Nehalem: $health"
served=$("${path[viabctl]}" --server "$addr" value di --at x=0.25 --at y=-0.1) ||
  fail "value from viabd on Nehalem"
local_value=$("${path[viabsolve]}" value "$work/di_native.h5" --at x=0.25 --at y=-0.1)
num() { grep -oE -- '-?[0-9]+\.[0-9]+(e[-+]?[0-9]+)?' <<<"$1" | head -1; }
[ -n "$(num "$served")" ] && [ "$(num "$served")" = "$(num "$local_value")" ] ||
  fail "served value '$served' differs from the native '$local_value'"
kill -TERM "$server_pid"
rc=0
wait "$server_pid" || rc=$?
server_pid=
[ "$rc" = 0 ] || { tail -20 "$work/viabd.log"; fail "viabd on Nehalem exited $rc after SIGTERM"; }
echo "qemu: all checks passed (host selects $host; models: ${models[*]})"
