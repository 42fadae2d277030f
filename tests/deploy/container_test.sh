#!/usr/bin/env bash
# viabd in a container (label deploy): builds the FROM-scratch image of deploy/container with
# podman (private storage under a scratch directory), runs it with a memory limit and the store
# on a volume, queries it from the host through a published 127.0.0.1 port, stops it with
# SIGTERM (podman stop) and checks the store's kernels on the volume (CRC) and after a restart.
# Before that, the image's own binaries and libraries run under qemu-user's Nehalem model (no
# AVX, no AVX-512: qemu_test.sh ROOTFS), so the image runs on any x86-64-v2 node.
# Exit 77 when podman is not installed, or for a VIAB_NATIVE=ON build (build-rootfs.sh refuses
# it: such an image stops with SIGILL on older nodes). Usage: container_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1 src=$2
command -v podman >/dev/null || { echo "SKIP: podman not installed (scripts/install-deps.sh)"; exit 77; }
if grep -qs '^VIAB_NATIVE:BOOL=ON' "$build/CMakeCache.txt"; then
  echo "SKIP: $build is a VIAB_NATIVE=ON build; the image is built from a portable one"
  exit 77
fi
work=$(mktemp -d)
pm() { podman --root "$work/storage" --runroot "$work/run" --storage-driver vfs "$@"; }
cleanup() { pm rm -f -t 0 viabd-test >/dev/null 2>&1 || true; pm system reset -f >/dev/null 2>&1 || true; rm -rf "$work"; }
trap cleanup EXIT
fail() { echo "FAIL: $*"; pm logs viabd-test 2>/dev/null | tail -20 || true; exit 1; }

"$src/deploy/container/build-rootfs.sh" "$build" "$work/ctx"
rc=0
"$src/tests/deploy/qemu_test.sh" "$build" "$src" "$work/ctx/rootfs" || rc=$?
[ "$rc" = 0 ] || [ "$rc" = 77 ] || fail "the image's binaries on a CPU without AVX (qemu_test.sh)"
pm build -q -t localhost/viab:test "$work/ctx" >/dev/null || fail "podman build"
mkdir -p "$work/store"
cp "$src/tests/fuzz/corpus/kernel/tiny_di.h5" "$work/store/tiny.h5"
chown -R 65534:65534 "$work/store"
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
run() {
  pm run -d --name viabd-test --runtime runc --init --memory 512m \
    --ulimit nofile=1024:4096 --ulimit nproc=1024:1024 \
    -v "$work/store:/data" -p "127.0.0.1:$port:50051" localhost/viab:test >/dev/null || fail "podman run"
  for _ in $(seq 100); do
    [ "$("$build/client/viabctl" --server "127.0.0.1:$port" --timeout 1 health 2>/dev/null)" = SERVING ] && return 0
    sleep 0.2
  done
  fail "not SERVING through 127.0.0.1:$port"
}
ctl() { "$build/client/viabctl" --server "127.0.0.1:$port" "$@"; }
run
ctl kernels | grep -q "^tiny " || fail "kernels: $(ctl kernels)"
ctl value tiny --at x=0 --at y=0 >/dev/null || fail value
python3 -c '
import json, sys
s = json.load(open(sys.argv[1]))
for a in s["axes"]: a["nodes"] = 41
json.dump(s, open(sys.argv[2], "w"))' "$src/examples/double_integrator.json" "$work/di.json"
ctl solve "$work/di.json" --name di --wait >/dev/null || fail "solve in the container"
ctl value di --at x=0 --at y=0 | grep -q "inside the kernel" || fail "value di"
pm stop -t 30 viabd-test >/dev/null || fail "podman stop"
[ "$(pm inspect -f '{{.State.ExitCode}}' viabd-test)" = 0 ] || fail "exit code after SIGTERM"
pm logs viabd-test 2>&1 | grep -q '"event":"stopped"' || fail "no stopped event in the log"
for k in tiny di; do
  "$build/apps/viabsolve/viabsolve" info "$work/store/$k.h5" >/dev/null || fail "$k.h5 on the volume does not read"
done
pm rm viabd-test >/dev/null
run
[ "$(ctl kernels | grep -c '^\(tiny\|di\) ')" = 2 ] || fail "after restart: $(ctl kernels)"
pm stop -t 30 viabd-test >/dev/null
echo "container: all checks passed"
