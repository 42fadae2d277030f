#!/usr/bin/env bash
# The Debian package installs and runs in a fresh Debian 12 (label deploy):
# - cpack builds viab_<version>_amd64.deb from this build; its Depends (dpkg-shlibdeps) name the
#   libraries the binaries link, and it holds the files of the install rules
#   (cmake/ViabInstall.cmake);
# - a minimal bookworm (debootstrap --variant=minbase, from Debian's mirror; cached as a tarball
#   in BUILD_DIR/deploy-cache, with apt's lists and downloaded packages, so reruns download
#   little) runs in a podman container (private storage, vfs, as container_test.sh) and installs
#   it with `apt-get install -y ./viab_*.deb`, the dependencies from the mirror;
# - there: the unit's ExecStart is the installed /usr/bin/viabd, viabd serves on loopback
#   (viabctl health SERVING), a small solve through viabd succeeds, a value query answers, the
#   kernel file reads, viabd exits 0 after SIGTERM, and `apt-get remove` removes the binaries.
# Exit 77 (with the reason) when podman, debootstrap or dpkg-shlibdeps is missing, when not run
# as root, or when the mirror cannot be reached. Usage: deb_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$(cd "$1" && pwd) src=$2
mirror=${VIAB_DEBIAN_MIRROR:-http://deb.debian.org/debian}
skip() { echo "SKIP: $*"; exit 77; }
for tool in podman debootstrap dpkg-shlibdeps cpack; do
  command -v "$tool" >/dev/null || skip "$tool not installed (scripts/install-deps.sh)"
done
[ "$(id -u)" = 0 ] || skip "debootstrap and podman's private storage need root"
/usr/bin/python3 - "$mirror" <<'EOF' || skip "Debian's mirror $mirror cannot be reached"
import sys, urllib.request
urllib.request.urlopen(sys.argv[1] + "/dists/bookworm/InRelease", timeout=10).read(64)
EOF
if grep -qs '^VIAB_NATIVE:BOOL=ON' "$build/CMakeCache.txt"; then
  echo "note: $build is a VIAB_NATIVE=ON build; its package runs only on CPUs like this one"
fi
start=$(date +%s)
work=$(mktemp -d)
pm() { podman --root "$work/storage" --runroot "$work/run" --storage-driver vfs "$@"; }
cleanup() { pm system reset -f >/dev/null 2>&1 || true; rm -rf "$work"; }
trap cleanup EXIT
fail() { echo "FAIL: $*"; exit 1; }
step() { echo "deb_test: $(($(date +%s) - start)) s: $*"; }

# The package.
(cd "$work" && cpack -G DEB --config "$build/CPackConfig.cmake" -B "$work/pkg" >cpack.log 2>&1) ||
  { tail -20 "$work/cpack.log"; fail "cpack"; }
deb=$(ls "$work"/pkg/viab_*.deb)
step "built $(basename "$deb") ($(du -h "$deb" | cut -f1))"
depends=$(dpkg-deb -f "$deb" Depends)
echo "Depends: $depends"
for lib in libc6 libstdc++6 libgrpc++ libprotobuf libhdf5 libcairo2 libsqlite3; do
  grep -q "$lib" <<<"$depends" || fail "Depends lacks $lib (dpkg-shlibdeps)"
done
# The Python module's imports come with it (Recommends: apt installs them by default).
recommends=$(dpkg-deb -f "$deb" Recommends)
echo "Recommends: $recommends"
for pkg in python3-grpcio python3-protobuf; do
  grep -q "$pkg" <<<"$recommends$depends" || fail "neither Depends nor Recommends names $pkg"
done
contents=$(dpkg-deb -c "$deb")
for f in usr/bin/viabd usr/bin/viabctl usr/bin/viabsim usr/bin/viabsolve \
  usr/lib/systemd/system/viabd.service usr/share/viab/proto/viab/v1/kernel_service.proto \
  usr/share/viab/proto/viab/v1/problem.proto usr/share/doc/viab/README.md \
  usr/share/doc/viab/docs/deployment.md usr/share/viab/examples/double_integrator.json \
  usr/share/doc/viab/copyright; do
  grep -q " \./$f\$" <<<"$contents" || fail "the package lacks /$f"
done

# The fresh Debian 12, once per build directory.
cache=$build/deploy-cache
base=$cache/bookworm-minbase.tar
mkdir -p "$cache/archives/partial" "$cache/lists/partial"
if [ ! -s "$base" ]; then
  step "debootstrap --variant=minbase bookworm (cached in $base)"
  debootstrap --variant=minbase bookworm "$work/rootfs" "$mirror" >"$work/debootstrap.log" 2>&1 ||
    { tail -20 "$work/debootstrap.log"; fail "debootstrap"; }
  # As a Debian 12 machine has them: point releases and security updates.
  cat >"$work/rootfs/etc/apt/sources.list" <<EOF
deb $mirror bookworm main
deb $mirror bookworm-updates main
deb http://security.debian.org/debian-security bookworm-security main
EOF
  rm -rf "$work/rootfs/var/cache/apt/archives"/*.deb "$work/rootfs/var/lib/apt/lists"/*
  tar -C "$work/rootfs" -cf "$base.tmp" . && mv "$base.tmp" "$base"
  rm -rf "$work/rootfs"
fi
pm import -q "$base" localhost/viab-bookworm:test >/dev/null || fail "podman import"
step "bookworm image ready"

cat >"$work/inside.sh" <<'EOF'
#!/bin/bash
set -euo pipefail
fail() { echo "FAIL (in the container): $*"; exit 1; }
export DEBIAN_FRONTEND=noninteractive
apt-get update -q >/tmp/apt-update.log 2>&1 || { tail /tmp/apt-update.log; fail "apt-get update"; }
cd /pkg
apt-get install -y -q ./viab_*.deb >/tmp/apt-install.log 2>&1 ||
  { tail -30 /tmp/apt-install.log; fail "apt-get install ./viab_*.deb"; }
echo "installed: $(dpkg-query -W -f '${Package} ${Version}' viab), $(grep -c '^Unpacking' /tmp/apt-install.log) packages unpacked"
for b in viabd viabctl viabsim viabsolve; do
  [ "$(command -v $b)" = /usr/bin/$b ] || fail "$b is not /usr/bin/$b"
done
grep -q '^ExecStart=/usr/bin/viabd ' /usr/lib/systemd/system/viabd.service ||
  fail "the unit does not start /usr/bin/viabd: $(grep ExecStart /usr/lib/systemd/system/viabd.service)"
viabsolve models | grep -q double_integrator || fail "viabsolve models"
# The Python client imports with what apt brought along (Recommends).
python3 -c 'import viab.client' || fail "python3 -c 'import viab.client'"
mkdir -p /tmp/store
viabd --store /tmp/store --listen 127.0.0.1:0 --port-file /tmp/port >/tmp/viabd.log 2>&1 &
pid=$!
for _ in $(seq 100); do
  [ -s /tmp/port ] && [ "$(viabctl --server 127.0.0.1:$(cat /tmp/port) --timeout 1 health 2>/dev/null)" = SERVING ] && break
  kill -0 $pid 2>/dev/null || { cat /tmp/viabd.log; fail "viabd exited"; }
  sleep 0.2
done
ctl() { viabctl --server 127.0.0.1:$(cat /tmp/port) "$@"; }
[ "$(ctl health)" = SERVING ] || { tail /tmp/viabd.log; fail "viabd not SERVING"; }
sed 's/"nodes": 101/"nodes": 41/' /usr/share/viab/examples/double_integrator.json >/tmp/di.json
ctl solve /tmp/di.json --name di --wait >/tmp/solve.log || { cat /tmp/solve.log; fail "solve through viabd"; }
ctl value di --at x=0 --at y=0 | grep -q "inside the kernel" || fail "value di at the origin"
ctl value di --at x=0.95 --at y=0.95 | grep -q "outside" || fail "value di at (0.95, 0.95)"
viabsolve info /tmp/store/di.h5 >/dev/null || fail "the served kernel file does not read"
kill -TERM $pid
rc=0; wait $pid || rc=$?
[ $rc = 0 ] || { tail /tmp/viabd.log; fail "viabd exited $rc after SIGTERM"; }
apt-get remove -y -q viab >/dev/null 2>&1 || fail "apt-get remove viab"
[ ! -e /usr/bin/viabd ] || fail "/usr/bin/viabd left after apt-get remove"
echo "in the container: all checks passed"
EOF
chmod +x "$work/inside.sh"
mkdir -p "$work/pkgdir" && cp "$deb" "$work/inside.sh" "$work/pkgdir/"
pm run --rm --runtime runc --network host --ulimit nofile=1024:4096 --ulimit nproc=4096:4096 \
  -v "$work/pkgdir:/pkg:ro" -v "$cache/archives:/var/cache/apt/archives" \
  -v "$cache/lists:/var/lib/apt/lists" \
  localhost/viab-bookworm:test /pkg/inside.sh || fail "in the container"
step "done"
echo "deb: all checks passed"
