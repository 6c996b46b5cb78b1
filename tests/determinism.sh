#!/usr/bin/env bash
# Every stage gives the same bytes twice (ctest Pipelines.EveryStageGivesTheSameBytesTwice): the README
# round (pipelines/world-round.sh: world, star, info, frontier, cluster, viewpoint, merge and packets,
# plan meeting and lonely, export to PLY and OBJ) made again in another folder and compared file by file
# with the fixture's, pictures of its library drawn twice, and a simulated run with packet loss,
# duplicates and overtaken packets recorded twice. The second runs have glibc fill fresh allocations
# with a pattern (MALLOC_PERTURB_), so that output depending on uninitialised memory differs.
# JSON summaries hold wall-clock timings and are left out; everything else must be identical.
# Usage: determinism.sh TOOLS_DIR ROUND_DIR WORK_DIR
set -euo pipefail
bin=$1 first=$2 work=$3
src=$(cd "$(dirname "$0")/.." && pwd)
rm -rf "$work" && mkdir -p "$work"
MALLOC_PERTURB_=165 MMM_BIN=$bin bash "$src/pipelines/world-round.sh" "$work/round" > /dev/null 2>&1
compared=0
for f in "$first"/*; do
  name=$(basename "$f")
  case $name in *.json) continue ;; esac
  cmp "$f" "$work/round/$name" || { echo "determinism.sh: $name differs between two rounds" >&2; exit 1; }
  compared=$((compared + 1))
done
[ "$compared" -ge 15 ] || { echo "determinism.sh: only $compared files to compare" >&2; exit 1; }
for run in 1 2; do
  MALLOC_PERTURB_=$((run * 77)) "$bin/mmm-render" "$first/host.mmm" --mission "$first/mission.mmm" -o "$work/host-$run.png"
  MALLOC_PERTURB_=$((run * 77)) "$bin/mmm-render" "$first/host.mmm" --view side -o "$work/host-$run.svg"
done
cmp "$work/host-1.png" "$work/host-2.png" && cmp "$work/host-1.svg" "$work/host-2.svg"
"$bin/mmm-world" --size 24x24x3 --obstacles 10 --seed 12 -o "$work/world.bt"
for run in 1 2; do
  MALLOC_PERTURB_=$((run * 77)) "$bin/mmm-sim" --world "$work/world.bt" --robots 3 --seed 4 --sense-every 3 \
    --packet-loss 0.3 --duplicate 0.3 --reorder 0.3 --target 1.5 --stop-after-meetings 3 --record "$work/sim-$run" \
    --json "$work/sim-$run/run.json" > /dev/null
done
diff -r "$work/sim-1" "$work/sim-2" > /dev/null || { echo "determinism.sh: two simulated runs differ" >&2; diff -rq "$work/sim-1" "$work/sim-2" >&2; exit 1; }
echo "determinism.sh: $compared files of the round, two pictures and $(find "$work/sim-1" -type f | wc -l) files of a simulated run: the same bytes twice"
