#!/usr/bin/env bash
# The test command (README "Quick start", second command; .ci/run runs exactly this). Three phases:
#
# 1. The default run: installs what is missing, builds the release preset and runs every test but the
#    slow ones (ctest -LE slow). This is the 20-minute budget of a full build plus the default tests.
# 2. Sanitizers: the asan preset (AddressSanitizer + UndefinedBehaviorSanitizer, GCC) builds everything
#    and runs the same tests again under them, tools and pipelines included. The heaviest randomised
#    tests run at a fifth of their size there (MMM_TEST_SCALE, tests/support.hpp): ASan makes them
#    several times slower, and phase 1 has run them whole.
# 3. Fuzzing: the fuzz preset (Clang, libFuzzer, ASan + UBSan) builds the harnesses of fuzz/ and runs
#    each for MMM_FUZZ_SECONDS (60) from its seeds (ctest -L fuzz): 0 crashes, leaks or UB reports.
#
# Phases 2 and 3 add about 25 and 10 minutes (BENCHMARKS.md, "Build and test time"); CI has 90.
# MMM_SKIP_ASAN=1 and MMM_SKIP_FUZZ=1 skip them for a quick local run; CI sets neither.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
jobs=$(nproc)

start=$SECONDS
# Benchmarks are not built here (they are not tests; scripts/quickstart.sh builds them).
cmake --preset release -DMMM_BUILD_BENCH=OFF >/dev/null
cmake --build --preset release -j"$jobs"
echo "test.sh: release build $((SECONDS - start)) s" >&2
ctest --preset release -LE slow
echo "test.sh: phase 1 (release build and the default tests) $((SECONDS - start)) s" >&2

if [ "${MMM_SKIP_ASAN:-0}" != "1" ]; then
  phase=$SECONDS
  cmake --preset asan >/dev/null
  cmake --build --preset asan -j"$jobs"
  echo "test.sh: asan build $((SECONDS - phase)) s" >&2
  # OctoMap (and PCL, in the tests) hold some allocations until exit, so leak checking is off here; phase 3 looks
  # for leaks in every reader. Every other sanitizer report fails the run.
  MMM_TEST_SCALE=0.2 ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --preset asan -LE slow
  echo "test.sh: phase 2 (sanitizers) $((SECONDS - phase)) s" >&2
fi

if [ "${MMM_SKIP_FUZZ:-0}" != "1" ]; then
  phase=$SECONDS
  cmake --preset fuzz >/dev/null
  cmake --build --preset fuzz -j"$jobs"
  echo "test.sh: fuzz build $((SECONDS - phase)) s" >&2
  MMM_FUZZ_SECONDS=${MMM_FUZZ_SECONDS:-60} ctest --preset fuzz
  echo "test.sh: phase 3 (fuzzing) $((SECONDS - phase)) s" >&2
fi
echo "test.sh: everything in $((SECONDS - start)) s" >&2
