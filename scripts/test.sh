#!/usr/bin/env bash
# The test command (README "Quick start", second command; .ci/run runs exactly this).
# Installs what is missing, builds the release preset and runs its tests, then builds the asan
# preset (AddressSanitizer + UndefinedBehaviorSanitizer) and runs the tests again under it.
# MMM_SKIP_ASAN=1 skips the sanitizer pass (for a quick local run); CI never sets it.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
jobs=$(nproc)

cmake --preset release >/dev/null
cmake --build --preset release -j"$jobs"
ctest --preset release -LE slow

if [ "${MMM_SKIP_ASAN:-0}" != "1" ]; then
  cmake --preset asan >/dev/null
  cmake --build --preset asan -j"$jobs"
  # PCL and OctoMap hold some allocations until exit; leaks in our code are looked for in issue 11's
  # fuzz runs. Every other sanitizer report fails the run.
  ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --preset asan -LE slow
fi
