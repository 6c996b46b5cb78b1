#!/usr/bin/env bash
# What a robot runs on board after each new scan, with the binaries alone: sample the star-convex
# polytope at its pose (mmm-star), add it to its Environment Library (mmm-frontier), bring the
# clusters and viewpoints up to date (mmm-cluster, mmm-viewpoint) and, when it holds a mission,
# replan its lonely route to the rendezvous (mmm-plan lonely, warm-started from its last route).
#
# Usage: pipelines/robot-step.sh --library LIB --map MAP --robot K --pose X,Y,Z
#          [--sequence N] [--stamp T] [--region X0,Y0,Z0,X1,Y1,Z1] [--range R] [--band ZMIN,ZMAX]
#          [--mission MISSION --now T --route ROUTE [--plan-pose X,Y,Z] [--no-hold] [--blocked LEGS]] [--passes N] [--min-area A] [--discount S] [--urgency S] [--no-scan]
# --region: the exploration region of a library made by this first scan. --band: mmm-star's height
# band (mmm-sim scans the region's). --route names the route
# file: read as the warm start (and the route held, when the plan comes back late) when it exists,
# then replaced; --no-hold: the robot was blocked on it; --blocked: the legs it found blocked so far
# (mmm-plan lonely --blocked; used when the file exists). --passes makes the plan deterministic
# (mmm-sim plans that way); without it the planner runs for its time budget. --min-area, --discount, --urgency: mmm-plan's
# (mmm-sim's, the same defaults). --no-scan: plan only.
# Tools are taken from $MMM_BIN (default: build/release/tools), else from PATH.
set -euo pipefail
bin=${MMM_BIN:-$(dirname "$0")/../build/release/tools}
[ -x "$bin/mmm-star" ] && PATH="$bin:$PATH"
lib= map= robot= pose= seq=0 stamp=0 region= range=10 band= mission= now= route= passes= min_area= discount= urgency= scan=1 plan_pose= hold=1 blocked=
while [ $# -gt 0 ]; do
  case $1 in
    --library) lib=$2; shift 2 ;;
    --map) map=$2; shift 2 ;;
    --robot) robot=$2; shift 2 ;;
    --pose) pose=$2; shift 2 ;;
    --sequence) seq=$2; shift 2 ;;
    --stamp) stamp=$2; shift 2 ;;
    --region) region=$2; shift 2 ;;
    --range) range=$2; shift 2 ;;
    --band) band=$2; shift 2 ;;
    --mission) mission=$2; shift 2 ;;
    --now) now=$2; shift 2 ;;
    --route) route=$2; shift 2 ;;
    --plan-pose) plan_pose=$2; shift 2 ;;
    --passes) passes=$2; shift 2 ;;
    --min-area) min_area=$2; shift 2 ;;
    --discount) discount=$2; shift 2 ;;
    --urgency) urgency=$2; shift 2 ;;
    --no-scan) scan=0; shift ;;
    --no-hold) hold=0; shift ;;
    --blocked) blocked=$2; shift 2 ;;
    -h|--help) sed -n '2,17p' "$0"; exit 0 ;;
    *) echo "robot-step.sh: unknown argument $1 (see --help)" >&2; exit 64 ;;
  esac
done
[ -n "$lib" ] && [ -n "$robot" ] || { echo "robot-step.sh: --library and --robot are required" >&2; exit 64; }
if [ "$scan" = 1 ]; then
  [ -n "$map" ] && [ -n "$pose" ] || { echo "robot-step.sh: --map and --pose are required to scan" >&2; exit 64; }
  new=()
  [ -e "$lib" ] || { new=(--robot "$robot"); [ -n "$region" ] && new+=(--region "$region"); }
  star=(--map "$map" --pose "$pose" --robot "$robot" --sequence "$seq" --stamp "$stamp" --range "$range")
  [ -n "$band" ] && star+=(--band "$band")
  mmm-star "${star[@]}" -o - |
    mmm-frontier --library "$lib" "${new[@]}" - -o "$lib"
  mmm-cluster "$lib" -o "$lib"
  mmm-viewpoint "$lib" -o "$lib"
fi
if [ -n "$mission" ]; then
  [ -n "$now" ] && [ -n "$route" ] || { echo "robot-step.sh: --mission needs --now and --route" >&2; exit 64; }
  args=(--robot "$robot" --mission "$mission" --now "$now" --position "${plan_pose:-$pose}")
  [ -e "$route" ] && args+=(--previous "$route")
  [ -n "$passes" ] && args+=(--passes "$passes")
  [ -n "$min_area" ] && args+=(--min-area "$min_area")
  [ -n "$discount" ] && args+=(--discount "$discount")
  [ -n "$urgency" ] && args+=(--urgency "$urgency")
  [ "$hold" = 1 ] || args+=(--no-hold)
  [ -n "$blocked" ] && [ -e "$blocked" ] && args+=(--blocked "$blocked")
  mmm-plan lonely "$lib" "${args[@]}" -o "$route.new"
  mv "$route.new" "$route"
fi
