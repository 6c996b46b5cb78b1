#!/usr/bin/env bash
# The main job (README "Quick start", first command): install what is missing, build, and run the
# example round on an embedded default: a seeded world, described, and written as a PLY to open.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake --preset release -DMMM_BUILD_BENCH=ON >/dev/null  # (test.sh turns them off in the same build folder)
cmake --build --preset release -j"$(nproc)"
make -f Makefile.examples round
