#!/usr/bin/env bash
# Prepares the build context of deploy/container/Containerfile with no registry and no base
# image: the binaries and exactly the shared libraries `ldd` lists for them, plus the dynamic
# loader, a passwd/group naming the unprivileged user, and the empty directories viabd needs.
# Usage: build-rootfs.sh BUILD_DIR CONTEXT_DIR   (BUILD_DIR: a Release build, e.g. build/)
# Binaries missing from BUILD_DIR (viabsim, viabsolve) are left out with a note.
set -euo pipefail
build=$1 ctx=$2
here=$(cd "$(dirname "$0")" && pwd)
rm -rf "$ctx"
mkdir -p "$ctx/rootfs/usr/local/bin" "$ctx/rootfs/etc" "$ctx/rootfs/data" "$ctx/rootfs/tmp"
chmod 1777 "$ctx/rootfs/tmp"
cp "$here/Containerfile" "$ctx/Containerfile"

declare -A libs=()
for b in server/viabd client/viabctl apps/viabsim/viabsim apps/viabsolve/viabsolve; do
  if [ ! -x "$build/$b" ]; then
    echo "build-rootfs: $build/$b not built; left out"
    continue
  fi
  cp "$build/$b" "$ctx/rootfs/usr/local/bin/"
  strip --strip-unneeded "$ctx/rootfs/usr/local/bin/$(basename "$b")" 2>/dev/null || true
  # "libfoo.so.1 => /lib/x86_64-linux-gnu/libfoo.so.1 (0x...)" and "/lib64/ld-linux-x86-64.so.2 (0x...)"
  while read -r path; do libs["$path"]=1; done < <(ldd "$build/$b" | awk '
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
