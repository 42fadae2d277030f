#!/usr/bin/env bash
# Prepares the build context of deploy/container/Containerfile with no registry and no base
# image: the installed binaries and exactly the shared libraries `ldd` lists for them, plus the
# dynamic loader, a passwd/group naming the unprivileged user, and the empty directories viabd
# needs. The binaries come from `cmake --install` into a staging tree (DESTDIR, prefix
# /usr/local, stripped): the layout the install rules define (cmake/ViabInstall.cmake).
# Usage: build-rootfs.sh BUILD_DIR CONTEXT_DIR
#   BUILD_DIR: a complete Release build (every binary: cmake --install needs them) made without
#   VIAB_NATIVE, so that the image runs on any x86-64-v2 node (tests/deploy/qemu_test.sh).
set -euo pipefail
build=$1 ctx=$2
here=$(cd "$(dirname "$0")" && pwd)
if grep -qs '^VIAB_NATIVE:BOOL=ON' "$build/CMakeCache.txt"; then
  echo "build-rootfs: $build is a VIAB_NATIVE=ON build: its binaries run only on CPUs like the" \
    "build machine's (SIGILL elsewhere); build the image from a portable build" >&2
  [ "${VIAB_ALLOW_NATIVE_IMAGE:-0}" = 1 ] || exit 1
fi
rm -rf "$ctx"
mkdir -p "$ctx/rootfs/usr/local/bin" "$ctx/rootfs/etc" "$ctx/rootfs/data" "$ctx/rootfs/tmp"
chmod 1777 "$ctx/rootfs/tmp"
cp "$here/Containerfile" "$ctx/Containerfile"
stage=$(mktemp -d)
trap 'rm -rf "$stage"' EXIT
DESTDIR="$stage" cmake --install "$build" --prefix /usr/local --strip >/dev/null

declare -A libs=()
for b in "$stage"/usr/local/bin/*; do
  cp "$b" "$ctx/rootfs/usr/local/bin/"
  # "libfoo.so.1 => /lib/x86_64-linux-gnu/libfoo.so.1 (0x...)" and "/lib64/ld-linux-x86-64.so.2 (0x...)"
  while read -r path; do libs["$path"]=1; done < <(ldd "$b" | awk '
    $2 == "=>" && $3 ~ /^\// { print $3 }
    $1 ~ /^\// { print $1 }')
done
for lib in "${!libs[@]}"; do
  # Keep the path the binaries were linked against, and the real file behind a symlink.
  mkdir -p "$ctx/rootfs$(dirname "$lib")"
  cp -L "$lib" "$ctx/rootfs$lib"
done
# The loader's path as the kernel looks it up (/lib64 is a symlink on Debian's host).
if [ -e /lib64/ld-linux-x86-64.so.2 ] && [ ! -e "$ctx/rootfs/lib64/ld-linux-x86-64.so.2" ]; then
  mkdir -p "$ctx/rootfs/lib64"
  cp -L /lib64/ld-linux-x86-64.so.2 "$ctx/rootfs/lib64/"
fi
printf 'root:x:0:0:root:/:/nonexistent\nviab:x:65534:65534:viab:/data:/nonexistent\n' >"$ctx/rootfs/etc/passwd"
printf 'root:x:0:\nviab:x:65534:\n' >"$ctx/rootfs/etc/group"
echo "build-rootfs: $(ls "$ctx/rootfs/usr/local/bin" | tr '\n' ' ')+ ${#libs[@]} libraries," \
  "$(du -sh "$ctx/rootfs" | cut -f1) in $ctx"
