#!/usr/bin/env bash
# A round on a generated world with the binaries alone: make a seeded world, describe it, and
# write it as a PLY point cloud (MeshLab, CloudCompare, Blender open it) and an OctoMap .bt.
# Usage: pipelines/world-round.sh OUT_DIR [SEED]
# Tools are taken from $MMM_BIN (default: build/release/tools), else from PATH.
set -euo pipefail
out=${1:?usage: world-round.sh OUT_DIR [SEED]}
seed=${2:-1}
bin=${MMM_BIN:-$(dirname "$0")/../build/release/tools}
[ -x "$bin/mmm-world" ] && PATH="$bin:$PATH"
mkdir -p "$out"

mmm-world --preset small --seed "$seed" -o "$out/world.bt" --json "$out/world.json"
mmm-info "$out/world.bt"
mmm-world --preset small --seed "$seed" -o "$out/world.ply"
echo "wrote $out/world.bt and $out/world.ply (open the PLY in MeshLab or CloudCompare)" >&2
