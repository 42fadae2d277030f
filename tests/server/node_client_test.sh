#!/usr/bin/env bash
# The independent Node.js client (node/test.js) against a real viabd on a free loopback
# port: reflection, Health, Value, Feedback and the error codes. Dependencies come from the
# npm registry through `npm ci` (node/package-lock.json), installed into a scratch copy so
# the source tree stays clean. Skips (exit 77) only when npm is absent.
# Usage: node_client_test.sh VIABD VIABCTL SOURCE_DIR
set -euo pipefail
viabd=$1 viabctl=$2 src=$3
if ! command -v npm >/dev/null || ! command -v node >/dev/null; then
  echo "SKIP: npm/node not installed; the Node.js client test needs them (apt-get install nodejs npm)"
  exit 77
fi
work=$(mktemp -d)
pid=
cleanup() { [ -n "$pid" ] && kill "$pid" 2>/dev/null && wait "$pid" 2>/dev/null; rm -rf "$work"; }
trap cleanup EXIT

cp "$src/tests/server/node/package.json" "$src/tests/server/node/package-lock.json" \
   "$src/tests/server/node/test.js" "$work/"
(cd "$work" && npm ci --no-audit --no-fund --loglevel=error)

mkdir "$work/store"
"$viabd" --store "$work/store" --listen 127.0.0.1:0 --port-file "$work/port" --threads 1 \
  >"$work/viabd.log" 2>&1 &
pid=$!
for _ in $(seq 100); do [ -s "$work/port" ] && break; sleep 0.1; done
[ -s "$work/port" ] || { cat "$work/viabd.log"; echo "viabd did not start"; exit 1; }
server=127.0.0.1:$(cat "$work/port")
"$viabctl" --server "$server" solve "$src/examples/double_integrator.json" --name di --wait
node "$work/test.js" "$server" di
