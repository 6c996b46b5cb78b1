#!/usr/bin/env bash
# The main job (README "Quick start", first command): install what is missing, build, and run the
# demo on an embedded default: three robots explore a generated 2,500 m^2 building by the mission
# protocol; the summary goes to the terminal and the picture to out/demo/run.png.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake --preset release -DMMM_BUILD_BENCH=ON >/dev/null  # (test.sh turns them off in the same build folder)
cmake --build --preset release -j"$(nproc)"
make -f Makefile.examples demo
