#!/usr/bin/env bash
# Installs every build, test and run dependency of Viab from Debian 12 packages.
# Idempotent: packages already present are left alone. Needs root (or sudo).
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libprotobuf-dev protobuf-compiler libgrpc++-dev protobuf-compiler-grpc
  libabsl-dev libeigen3-dev libhdf5-dev hdf5-tools
  libgtest-dev libgmock-dev libbenchmark-dev libcli11-dev
  libcairo2-dev fonts-dejavu-core libsqlite3-dev zlib1g-dev
  python3 python3-h5py python3-numpy python3-yaml
  libopenmpi-dev openmpi-bin
  clang libclang-rt-14-dev libomp-dev
  podman runc catatonit
  prometheus-cpp-dev qemu-user debootstrap dpkg-dev
  python3-grpcio python3-protobuf python3-matplotlib
  libcpp-httplib-dev openssl
  chromium
)
# libcpp-httplib-dev: viabd's HTTP/JSON API and web page (--http-listen). chromium: the page's
# browser tests (ctest -L web), headless, driven over the DevTools protocol's pipe by
# tests/web/cdp.py with Python's standard library only (no npm package, nothing fetched later).

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if ((${#missing[@]})); then
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  echo "install-deps: installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "install-deps: all ${#packages[@]} packages present"
fi
