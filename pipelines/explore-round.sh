#!/usr/bin/env bash
# One whole exploration round for two robots (or more) with the binaries alone: it replays what
# mmm-sim recorded (the scans each robot made, where and when, the meetings, the plans) through
# robot-step.sh and meeting.sh, and checks that every library, mission and lonely route it makes has
# the same bytes as the simulator's in-process round (routes: records with routes/, since 2026-12-25).
#
# Usage: pipelines/explore-round.sh WORLD RECORD_DIR OUT_DIR
# RECORD_DIR comes from
#   mmm-sim --world WORLD --robots 2 --stop-after-meetings 2 --record RECORD_DIR
# (the first meeting at the start, lonely exploration, the second meeting). Exit status 1 when a
# file differs, 64 for a bad command line. Tools are taken from $MMM_BIN (default:
# build/release/tools), else from PATH.
set -euo pipefail
case ${1:-} in -h|--help) sed -n '2,12p' "$0"; exit 0 ;; esac
[ $# -eq 3 ] || { echo "usage: explore-round.sh WORLD RECORD_DIR OUT_DIR (see --help)" >&2; exit 64; }
world=$1 rec=$2 out=$3
here=$(dirname "$0")
export MMM_BIN=${MMM_BIN:-$here/../build/release/tools}
[ -x "$MMM_BIN/mmm-star" ] && PATH="$MMM_BIN:$PATH"
rm -rf "$out"
mkdir -p "$out/missions" "$out/meetings"
mapfile -t events < <(grep -v '^#' "$rec/events.txt")
region= range=10 passes=20 extra=10 strategy=furthest min_area=0.5 discount=100 urgency=100
lib() { echo "$out/library-$1.mmm"; }
libs_of() { local ids=$1 l=(); IFS=, read -ra l <<< "$ids"; for k in "${l[@]}"; do lib "$k"; done; }
checked=0 differ=0 plans=0
check() {  # ours theirs
  checked=$((checked + 1))
  if ! cmp -s "$1" "$2"; then echo "explore-round.sh: $1 differs from $2" >&2; differ=$((differ + 1)); fi
}
check_route() {  # ROBOT: the route its plan just made, against the record's (the plans numbered from 0)
  local n
  n=$(printf %05d "$plans")
  plans=$((plans + 1))
  if [ -d "$rec/routes" ]; then check "$out/route-$1.mmm" "$rec/routes/$n-robot-$1.mmm"; fi
}
for ((i = 0; i < ${#events[@]}; i++)); do
  read -r kind a b c d _ <<< "${events[$i]}"
  case $kind in
    region) region=$a; IFS=, read -r _ _ band_lo _ _ band_hi <<< "$a" ;;  # mmm-sim scans the region's band
    options)
      read -r _ _ range _ passes _ extra _ strategy _ min_area _ discount _ urgency <<< "${events[$i]}"
      min_area=${min_area:-0} discount=${discount:-0} urgency=${urgency:-0} ;;  # (a record from before --min-area, --discount, --urgency: none)
    scan)  # scan ROBOT SEQUENCE STAMP POSE, then usually its plan: plan ROBOT NOW POSE MISSION
      step=(--library "$(lib "$a")" --map "$world" --robot "$a" --pose "$d" --sequence "$b" --stamp "$c" --region "$region" --range "$range"
        --band "$band_lo,$band_hi")
      read -r nk na nb nc nd ne _ <<< "${events[$((i + 1))]:-none}"
      planned=0
      if [ "$nk" = plan ] && [ "$na" = "$a" ] && [ "$nc" = "$d" ]; then
        step+=(--mission "$out/missions/$nd.mmm" --now "$nb" --route "$out/route-$a.mmm" --passes "$passes" --min-area "$min_area"
          --discount "$discount" --urgency "$urgency" --blocked "$out/blocked-$a.txt")
        [ "$ne" = blocked ] && step+=(--no-hold)
        i=$((i + 1)) planned=1
      fi
      "$here/robot-step.sh" "${step[@]}"
      [ "$planned" = 0 ] || check_route "$a" ;;
    plan)  # a plan after a meeting or an exchange: plan ROBOT NOW POSE MISSION [blocked]
      read -r _ _ _ _ _ e _ <<< "${events[$i]}"
      hold=()
      [ "$e" = blocked ] && hold=(--no-hold)
      "$here/robot-step.sh" --no-scan --library "$(lib "$a")" --robot "$a" --mission "$out/missions/$d.mmm" --now "$b" \
        --plan-pose "$c" --route "$out/route-$a.mmm" --passes "$passes" --min-area "$min_area" --discount "$discount" --urgency "$urgency" \
        --blocked "$out/blocked-$a.txt" "${hold[@]}"
      check_route "$a" ;;
    blocked)  # blocked ROBOT AT TOWARD: the ground truth stopped the robot on that leg; its plans take it no more
      echo "$b $c" >> "$out/blocked-$a.txt" ;;
    exchange)  # exchange TIME ROBOTS, and when it opens a meeting: meeting N TIME PARTICIPANTS
      mapfile -t group < <(libs_of "$b")
      read -r nk na nb nc _ <<< "${events[$((i + 1))]:-none}"
      if [ "$nk" = meeting ] && [ "$nb" = "$a" ]; then
        n=$(printf %03d "$na")
        "$here/meeting.sh" --robots "$rec/meetings/$n-robots.json" --now "$a" --extra-time "$extra" --strategy "$strategy" \
          --passes "$passes" --min-area "$min_area" --map "$world" -o "$out/missions/$na.mmm" "${group[@]}"
        i=$((i + 1))
        kind=meeting a=$na c=$nc
      else
        "$here/meeting.sh" --map "$world" "${group[@]}"
      fi ;;
    meeting)  # a robot alone at its rendezvous: meeting N TIME ROBOT
      n=$(printf %03d "$a")
      mapfile -t group < <(libs_of "$c")
      "$here/meeting.sh" --robots "$rec/meetings/$n-robots.json" --now "$b" --extra-time "$extra" --strategy "$strategy" \
        --passes "$passes" --min-area "$min_area" --map "$world" -o "$out/missions/$a.mmm" "${group[@]}" ;;
    *) echo "explore-round.sh: $rec/events.txt: unknown event '$kind'" >&2; exit 65 ;;
  esac
  if [ "$kind" = meeting ]; then
    n=$(printf %03d "$a")
    cp "$out/missions/$a.mmm" "$out/meetings/$n-mission.mmm"
    check "$out/meetings/$n-mission.mmm" "$rec/meetings/$n-mission.mmm"
    IFS=, read -ra parts <<< "$c"
    for k in "${parts[@]}"; do
      cp "$(lib "$k")" "$out/meetings/$n-robot-$k.mmm"
      check "$out/meetings/$n-robot-$k.mmm" "$rec/meetings/$n-robot-$k.mmm"
    done
  fi
done
echo "explore-round.sh: ${#events[@]} events replayed; $((checked - differ)) of $checked libraries, missions and routes have the simulator's bytes" >&2
[ "$differ" = 0 ]
