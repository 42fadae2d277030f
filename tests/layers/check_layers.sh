#!/bin/sh
# The layers the build enforces (cmake/ViabIncludes.cmake; tests/layers/CMakeLists.txt registers
# one run per probe target).
#
#   check_layers.sh CXX RSP DIRS [sees HEADER | blind HEADER]...
#
# Compiles #include lines (-fsyntax-only) with the include directories and definitions of a probe
# target (RSP, a response file generated from the target). `sees`: the headers, included together
# in one file, must compile. `blind`: `#include "HEADER"` alone must fail because HEADER is not
# found, and HEADER must exist in one of DIRS (colon-separated: the source tree, the generated
# protobuf headers), so that a check cannot pass on a misspelt or removed header. Builds nothing
# and writes only to a temporary directory.
set -u
cxx=$1 rsp=$2 dirs=$3
shift 3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
compile() {
  "$cxx" -std=c++17 -fsyntax-only "@$rsp" "$1" >"$tmp/out" 2>&1
}
failed=0
sees="" blind=""
while [ $# -ge 2 ]; do
  case $1 in
    sees) sees="$sees $2" ;;
    blind) blind="$blind $2" ;;
    *)
      echo "check_layers.sh: '$1' is neither sees nor blind" >&2
      exit 2
      ;;
  esac
  shift 2
done
if [ $# -ne 0 ]; then
  echo "check_layers.sh: odd argument '$1'" >&2
  exit 2
fi

: >"$tmp/sees.cc"
for header in $sees; do
  printf '#include "%s"\n' "$header" >>"$tmp/sees.cc"
done
if compile "$tmp/sees.cc"; then
  for header in $sees; do echo "ok: sees $header"; done
else
  echo "FAIL: does not compile what it links:"
  cat "$tmp/sees.cc"
  head -n 20 "$tmp/out"
  failed=1
fi

for header in $blind; do
  found=no
  old_ifs=$IFS
  IFS=:
  for dir in $dirs; do
    [ -f "$dir/$header" ] && found=yes
  done
  IFS=$old_ifs
  printf '#include "%s"\n' "$header" >"$tmp/blind.cc"
  if [ "$found" = no ]; then
    echo "FAIL: $header exists nowhere in $dirs (a stale check?)"
    failed=1
  elif compile "$tmp/blind.cc"; then
    echo "FAIL: compiles #include \"$header\", from a layer it does not link"
    failed=1
  elif grep -qF -e "$header: No such file or directory" -e "'$header' file not found" \
    "$tmp/out"; then
    echo "ok: blind to $header"
  else
    echo "FAIL: #include \"$header\" fails, but not as a header it cannot see:"
    head -n 20 "$tmp/out"
    failed=1
  fi
done
exit $failed
