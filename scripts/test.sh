#!/usr/bin/env bash
# The test command (README "Quick start", second command; .ci/run runs exactly this).
# Installs what is missing, builds the release preset and runs every test but the slow ones, then
# builds the asan preset (AddressSanitizer + UndefinedBehaviorSanitizer) and runs the library's own
# tests again under it (labels unit and format: every reader, every algorithm, the simulator, in
# process). The tool and pipeline tests, which run the binaries as subprocesses over that same
# library, run in the release pass only: building and running every binary under ASan too would not
# fit the 20-minute budget. MMM_SKIP_ASAN=1 skips the sanitizer pass (for a quick local run); CI never
# sets it. The sanitizer pass runs the heaviest randomised tests at a fifth of their size
# (MMM_TEST_SCALE, tests/support.hpp): ASan makes them several times slower, and the release pass
# has run them whole.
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
echo "test.sh: release build and tests $((SECONDS - start)) s" >&2

if [ "${MMM_SKIP_ASAN:-0}" != "1" ]; then
  cmake --preset asan >/dev/null
  # The test programs of the library's own tests (and what they need), not every binary: one target,
  # so that make keeps both cores busy.
  cmake --build --preset asan -j"$jobs" --target mmm_library_tests
  # PCL and OctoMap hold some allocations until exit; leaks in our code are looked for in issue 11's
  # fuzz runs. Every other sanitizer report fails the run.
  echo "test.sh: asan build done at $((SECONDS - start)) s" >&2
  MMM_TEST_SCALE=0.2 ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --preset asan -L 'unit|format' 
  echo "test.sh: everything in $((SECONDS - start)) s" >&2
fi
