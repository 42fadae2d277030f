#!/usr/bin/env bash
# Builds Viab and runs the whole test suite (ctest). Exit status: ctest's.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/build.sh
cd build
ctest --output-on-failure -j "${VIAB_JOBS:-$(nproc)}" --timeout 900
# A short libFuzzer run (docs/fuzzing.md): a clang build of the solver only; 77 means clang is
# missing. VIAB_FUZZ_SECONDS=0 skips it.
if [ "${VIAB_FUZZ_SECONDS:-30}" != 0 ]; then
  rc=0
  ../tests/fuzz/run_short.sh || rc=$?
  [ "$rc" = 0 ] || [ "$rc" = 77 ] || exit "$rc"
fi
