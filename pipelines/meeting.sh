#!/usr/bin/env bash
# What the host of a meeting runs, with the binaries alone: every other robot sends it a packet of
# what it lacks (mmm-merge --packet, by the host's version vector); it merges them (mmm-merge),
# plans the next mission (mmm-plan meeting) and sends each robot a packet of what that robot lacks,
# which the robot applies. Afterwards every library holds the same content (each keeps its owner).
#
# Usage: pipelines/meeting.sh [--robots ROBOTS_JSON --now T -o MISSION] [--extra-time T_e]
#          [--strategy S] [--passes N] [--min-area A] [--map MAP] HOST_LIB OTHER_LIB...
# Without --robots only the libraries are exchanged (robots that met by chance). The first library
# is the host's (mmm-sim's rule: the lowest id). Libraries are updated in place; packets are left
# beside them as LIB.to-host.mmm and LIB.from-host.mmm. --map: the map the polytopes were cast in,
# whose voxel grid makes the packets smaller (mmm-merge --packet --map).
# Tools are taken from $MMM_BIN (default: build/release/tools), else from PATH.
set -euo pipefail
bin=${MMM_BIN:-$(dirname "$0")/../build/release/tools}
[ -x "$bin/mmm-merge" ] && PATH="$bin:$PATH"
robots= now=0 mission= extra=() strategy=() passes=() min_area=() map=() libs=()
while [ $# -gt 0 ]; do
  case $1 in
    --robots) robots=$2; shift 2 ;;
    --now) now=$2; shift 2 ;;
    -o) mission=$2; shift 2 ;;
    --extra-time) extra=(--extra-time "$2"); shift 2 ;;
    --strategy) strategy=(--strategy "$2"); shift 2 ;;
    --passes) passes=(--passes "$2"); shift 2 ;;
    --min-area) min_area=(--min-area "$2"); shift 2 ;;
    --map) map=(--map "$2"); shift 2 ;;
    -h|--help) sed -n '2,13p' "$0"; exit 0 ;;
    -*) echo "meeting.sh: unknown option $1 (see --help)" >&2; exit 64 ;;
    *) libs+=("$1"); shift ;;
  esac
done
[ ${#libs[@]} -ge 1 ] || { echo "meeting.sh: name the host's library and the others'" >&2; exit 64; }
host=${libs[0]}
others=("${libs[@]:1}")
if [ ${#others[@]} -gt 0 ]; then
  # Hello: each side's version vector, in the form --for takes.
  host_versions=$(mmm-info --versions "$host")
  declare -A versions
  packets=()
  for lib in "${others[@]}"; do
    versions[$lib]=$(mmm-info --versions "$lib")
    mmm-merge --packet --for "$host_versions" "${map[@]}" "$lib" -o "$lib.to-host.mmm"
    packets+=("$lib.to-host.mmm")
  done
  mmm-merge "$host" "${packets[@]}" -o "$host"
  for lib in "${others[@]}"; do
    mmm-merge --packet --for "${versions[$lib]}" "${map[@]}" "$host" -o "$lib.from-host.mmm"
    mmm-merge "$lib" "$lib.from-host.mmm" -o "$lib"
  done
fi
if [ -n "$robots" ]; then
  [ -n "$mission" ] || { echo "meeting.sh: --robots needs -o MISSION" >&2; exit 64; }
  mmm-plan meeting "$host" --robots "$robots" --now "$now" "${extra[@]}" "${strategy[@]}" "${passes[@]}" "${min_area[@]}" -o "$mission"
fi
