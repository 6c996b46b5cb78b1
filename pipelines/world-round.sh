#!/usr/bin/env bash
# A round on a generated world with the binaries alone: make a seeded world, sample star-convex
# free-space polytopes along a short path, describe them, add them to the robot's Environment
# Library (its live frontiers), cluster the frontiers and find their viewpoints (the Super Frontier
# Information), meet a second robot (packets both ways, mmm-merge), plan the next meeting and a
# robot's way there (mmm-plan), and export the lot as meshes to
# open in MeshLab, CloudCompare or Blender (frontier facets orange or a colour per cluster, surfaces
# grey, obstacle vertices red, viewpoints as arrows).
# Usage: pipelines/world-round.sh OUT_DIR [SEED]
# Tools are taken from $MMM_BIN (default: build/release/tools), else from PATH.
set -euo pipefail
out=${1:?usage: world-round.sh OUT_DIR [SEED]}
seed=${2:-1}
bin=${MMM_BIN:-$(dirname "$0")/../build/release/tools}
[ -x "$bin/mmm-world" ] && PATH="$bin:$PATH"
mkdir -p "$out"

# A 50 x 50 x 3 m building; the start (the centre) is kept clear of obstacles.
mmm-world --preset small --seed "$seed" -o "$out/world.bt" --json "$out/world.json"
mmm-world --preset small --seed "$seed" -o "$out/world.ply"
mmm-info "$out/world.bt"

# One robot's first polytopes along a little loop around the start, one map load for all.
cp "$(dirname "$0")/../examples/poses-start-loop.txt" "$out/poses.txt"
mmm-star --map "$out/world.bt" --poses "$out/poses.txt" --robot 1 -o "$out/polytopes.mmm" --json "$out/star.json"
mmm-info "$out/polytopes.mmm" | head -4
mmm-export "$out/polytopes.mmm" -o "$out/polytopes.ply"
mmm-export "$out/polytopes.mmm" -o "$out/polytopes.obj"

# The robot's Environment Library: a new one (bounded by the building), the polytopes added, the
# frontiers they cover deleted. One call per polytope or all at once give the same bytes.
rm -f "$out/library.mmm"
mmm-frontier --library "$out/library.mmm" --robot 1 --region 0,0,0,50,50,3 "$out/polytopes.mmm" \
  -o "$out/library.mmm" --json "$out/frontier.json"
mmm-info "$out/library.mmm" | grep -E "polytopes|frontiers"

# The Super Frontier Information: clusters of frontier facets, a viewpoint each, super viewpoints.
mmm-cluster "$out/library.mmm" -o "$out/library.mmm" --json "$out/cluster.json"
mmm-viewpoint "$out/library.mmm" -o "$out/library.mmm" --json "$out/viewpoint.json"
mmm-info "$out/library.mmm" | grep -E "clusters|viewpoints"
mmm-export "$out/library.mmm" -o "$out/library.ply"
mmm-export "$out/library.mmm" -o "$out/library.obj"

# A second robot leaves the start the other way, then they meet: each sends the other a packet of what
# it lacks (by the other's version vector; --map: the ranges predicted from the map's voxel faces), and
# each applies the one it got. Both end with the same
# library, the one a host would make by merging the two whole libraries.
printf '%s\n' 25,25,1 23.5,25,1 23.5,23.5,1 > "$out/poses2.txt"
rm -f "$out/library2.mmm"
mmm-star --map "$out/world.bt" --poses "$out/poses2.txt" --robot 2 -o - |
  mmm-frontier --library "$out/library2.mmm" --robot 2 --region 0,0,0,50,50,3 - -o "$out/library2.mmm"
mmm-cluster "$out/library2.mmm" -o "$out/library2.mmm"
mmm-viewpoint "$out/library2.mmm" -o "$out/library2.mmm"
mmm-merge --packet --for "$(mmm-info --versions "$out/library2.mmm")" --map "$out/world.bt" "$out/library.mmm" -o "$out/to2.mmm"
mmm-merge --packet --for "$(mmm-info --versions "$out/library.mmm")" --map "$out/world.bt" "$out/library2.mmm" -o "$out/to1.mmm"
mmm-merge "$out/library.mmm" "$out/library2.mmm" -o "$out/host.mmm"
mmm-merge "$out/library.mmm" "$out/to1.mmm" -o "$out/library.mmm"
mmm-merge "$out/library2.mmm" "$out/to2.mmm" --robot 1 -o "$out/library2-as-1.mmm"
cmp "$out/library.mmm" "$out/host.mmm" && cmp "$out/library.mmm" "$out/library2-as-1.mmm"
echo "meeting: packets of $(wc -c < "$out/to2.mmm") and $(wc -c < "$out/to1.mmm") bytes; both robots now hold" \
  "$(mmm-info --versions "$out/library.mmm") ($(wc -c < "$out/library.mmm") bytes as a library)" >&2
mmm-export "$out/host.mmm" -o "$out/host.ply"

# The host plans the next meeting (rendezvous, its time, a route each); each robot then plans its own
# way there by that time.
echo '{"robots": [{"id": 1, "position": [25, 26.5, 1]}, {"id": 2, "position": [23.5, 23.5, 1]}]}' > "$out/robots.json"
mmm-plan meeting "$out/host.mmm" --robots "$out/robots.json" --now 10 -o "$out/mission.mmm"
mmm-info "$out/mission.mmm" | grep rendezvous
mmm-plan lonely "$out/library.mmm" --robot 1 --mission "$out/mission.mmm" --now 12 -o "$out/route1.mmm"
mmm-info "$out/route1.mmm" | grep "route of"

echo "wrote $out/polytopes.ply (and .obj) and $out/library.ply (and .obj: frontiers in a colour per cluster," \
  "viewpoints as arrows) beside $out/world.ply: open them together in MeshLab or CloudCompare" >&2
