#!/usr/bin/env bash
# Short libFuzzer run for CI: configures a clang + ASan build of only the API messages, the
# solver and the fuzz targets (build-fuzz/, about 25 objects), then runs each target for
# VIAB_FUZZ_SECONDS (default 30) from the seed corpus in tests/fuzz/corpus/ (copied to a
# scratch directory, so the repository's corpus only grows by hand). A crash leaves its input
# in build-fuzz/artifacts/ and fails the run; see docs/fuzzing.md for what to do with it.
# Exit 77 (skipped) when clang or its libFuzzer runtime is not installed.
set -euo pipefail
cd "$(dirname "$0")/../.."
seconds=${VIAB_FUZZ_SECONDS:-30}
build=${VIAB_FUZZ_BUILD:-build-fuzz}
jobs=${VIAB_JOBS:-$(nproc)}

if ! command -v clang++ >/dev/null; then
  echo "fuzz: SKIP: clang++ not installed (scripts/install-deps.sh installs clang)"; exit 77
fi
probe=$(mktemp -d)
trap 'rm -rf "$probe"' EXIT
echo 'extern "C" int LLVMFuzzerTestOneInput(const char*, unsigned long) { return 0; }' >"$probe/p.cc"
if ! clang++ -fsanitize=fuzzer,address "$probe/p.cc" -o "$probe/p" 2>"$probe/err"; then
  echo "fuzz: SKIP: clang cannot link -fsanitize=fuzzer ($(head -1 "$probe/err")); install libclang-rt-14-dev"
  exit 77
fi

CC=clang CXX=clang++ cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DVIAB_FUZZ=ON -DVIAB_MPI=OFF -DVIAB_NATIVE=OFF -DVIAB_BUILD_TESTS=OFF \
  -DVIAB_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$build" -j "$jobs" --target spec_fuzzer kernel_fuzzer

mkdir -p "$build/artifacts"
status=0
for target in spec kernel; do
  corpus="$probe/$target"
  mkdir -p "$corpus"
  cp tests/fuzz/corpus/"$target"/* "$corpus"/
  echo "fuzz: $target for ${seconds}s"
  # Every seed must pass first (the regression inputs of earlier crashes are among them).
  TMPDIR="$probe" "$build/tests/fuzz/${target}_fuzzer" -runs=0 tests/fuzz/corpus/"$target" \
    >"$probe/$target.regress.log" 2>&1 || { cat "$probe/$target.regress.log"; status=1; continue; }
  # libhdf5 leaks on some of its error paths; leaks are checked in the spec target only.
  leaks=1
  [ "$target" = kernel ] && leaks=0
  if ! TMPDIR="$probe" ASAN_OPTIONS=detect_leaks=$leaks "$build/tests/fuzz/${target}_fuzzer" \
      -max_total_time="$seconds" -max_len=65536 -timeout=10 -rss_limit_mb=2048 \
      -print_final_stats=1 -artifact_prefix="$build/artifacts/${target}-" "$corpus" \
      >"$probe/$target.log" 2>&1; then
    # The first frame past the sanitizer's and libc's own: a crash inside libhdf5 (HDF5 1.10
    # does not survive every malformed file, docs/fuzzing.md) is reported, not failed on;
    # anything in our code fails the run.
    first=$(grep -E '^ +#[0-9]+ ' "$probe/$target.log" |
      grep -vE 'interceptor|__asan|libc\.so|/string/|sysdeps|libclang_rt|__sanitizer| in (malloc|calloc|realloc|free) ' | head -1)
    if [[ "$first" == *libhdf5* ]]; then
      echo "fuzz: $target: known: a crash inside libhdf5 ($first); input in $build/artifacts/"
    else
      tail -60 "$probe/$target.log"
      echo "fuzz: $target: FAILED; the input is in $build/artifacts/"
      status=1
    fi
  else
    grep -E "stat::number_of_executed_units|stat::new_units_added" "$probe/$target.log" |
      tr '\n' ' ' | sed "s/^/fuzz: $target: /"
    echo
  fi
done
exit $status
