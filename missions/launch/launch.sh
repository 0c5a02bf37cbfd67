#!/usr/bin/env bash
# launch.sh EXPERIMENT [options]: run one of the experiments as real MOOS communities with
# `mmocic launch`: a shoreside (shoreside.moos) and one community per vehicle (vehicle.moos),
# joined by pMOOSBridge, as alpha_learn's launch.sh does with pAntler.
#
#   EXPERIMENT          paper-8v | paper-4v-adv1 | paper-12v | train-pav90 (EXPERIMENT.vehicles)
#   --policy P          coevolved (BHV_Neural_Network, default, as `mmocic run`) | baseline
#                       (BHV_FollowCOM)
#   --nets DIR          with coevolved: DIR/neural_network_<vname>.csv per rescue vehicle
#                       (default: the scenario's own team, its `nets =` under missions/)
#   --warp W            MOOS time warp (default 10)
#   --port-base N       shoreside port N, vehicle ports N+1.. (default 9000)
#   --until-finished    stop everything once the rescue manager posts UFRM_FINISHED = true
#   --log DIR           run pLogger (mmocic log) in every community: DIR/XLOG_SHORESIDE_<date>/,
#                       DIR/LOG_<VNAME>_<date>/ (alogs for mmocic alog and mmocic view --replay)
#   --dry-run           print every community's command lines and exit
#   --timer-script      run MOOS-IvP's uTimerScript (from PATH) for RESCUE_REQUEST instead of
#                       the poke loop of this script
# The binary is $MMOCIC, else `mmocic` on PATH (cargo install --path crates/mmocic).
# Ctrl-C stops everything; a summary (swimmers rescued, MOOS time, close encounters < 8 m,
# near misses < 4 m, as counted by uFldCollisionDetect) is printed at the end.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
mmocic="${MMOCIC:-mmocic}"
exp=""; policy=coevolved; nets=""; warp=10; base=9000; dry=""; timer=no; until=no; logdir=""
while [ $# -gt 0 ]; do
  case "$1" in
    --policy) policy="$2"; shift 2 ;;
    --nets) nets="$2"; shift 2 ;;
    --warp) warp="$2"; shift 2 ;;
    --port-base) base="$2"; shift 2 ;;
    --log) mkdir -p "$2"; logdir="$(cd "$2" && pwd)"; shift 2 ;;
    --dry-run) dry="--dry-run"; shift ;;
    --timer-script) timer=yes; shift ;;
    --until-finished) until=yes; shift ;;
    -h|--help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0"; exit 0 ;;
    -*) echo "launch.sh: unknown option $1" >&2; exit 2 ;;
    *) exp="$1"; shift ;;
  esac
done
list="$here/$exp.vehicles"
if [ -z "$exp" ] || [ ! -f "$list" ]; then
  echo "launch.sh: usage: launch.sh EXPERIMENT [options] (no $list)" >&2; exit 2
fi
case "$policy" in
  baseline) primary=FollowCOM ;;
  coevolved) primary=NeuralNetwork
    if [ -z "$nets" ]; then
      # The scenario's own team (its `nets =`, relative to missions/), as `mmocic run`.
      rel="$(sed -n 's/^[[:space:]]*nets[[:space:]]*=[[:space:]]*\([^[:space:]]*\).*/\1/p' "$here/../$exp.moos" | head -1)"
      [ -n "$rel" ] || { echo "launch.sh: $exp.moos names no nets; give --nets DIR" >&2; exit 2; }
      nets="$here/../$rel"
    fi
    [ -d "$nets" ] || { echo "launch.sh: --nets $nets: not a directory" >&2; exit 2; }
    nets="$(cd "$nets" && pwd)" ;;
  *) echo "launch.sh: --policy is baseline or coevolved" >&2; exit 2 ;;
esac

region=""; swim=""; vehicles=()
while read -r key a b c d e f g; do
  case "$key" in
    REGION) region="$a" ;;
    SWIM_FILE) swim="$a" ;;
    VEHICLE) vehicles+=("$a $b $c $d $e $f ${g:--}") ;;
  esac
done < "$list"

common=(WARP="$warp" SHORE_PORT="$base" REGION="$region" COLREGS_WEIGHT=350)
shore_macros=(SHORE_PORT="$base" WARP="$warp" SWIM_FILE="$swim")
if [ -n "$logdir" ]; then common+=(LOG_PATH="$logdir"); shore_macros+=(LOG_PATH="$logdir"); fi
vehicle_args=()
for v in "${vehicles[@]}"; do
  read -r name role port x y hdg wpts <<< "$v"
  port=$((base + port - 9000))
  shore_macros+=(PORT_"${name^^}"="$port")
done

pids=()
watch_log=""
summary() { # from the shoreside scope's log: rescues, MOOS time, encounter totals
  if [ -z "$watch_log" ] || [ ! -f "$watch_log" ]; then return 0; fi
  awk '
    $1 == "-" { next }
    { gsub(/"/, "", $4) }   # scope quotes string values
    $2 == "RESCUED_SWIMMER" { rescued++ }
    $2 == "NEAR_MISS_TOTAL" { close_enc = $4 }
    $2 == "COLLISION_TOTAL" { near = $4 }
    $2 == "UFRM_FINISHED" && $4 == "true" { finished = "yes" }
    $1 ~ /^-?[0-9.]+$/ { t = $1 }
    END {
      printf "launch.sh summary: rescued %d, MOOS time %.0f s, close encounters (< 8 m) %d, near misses (< 4 m) %d, finished %s\n",
        rescued, t, close_enc, near, (finished == "" ? "no" : finished)
    }' "$watch_log" >&2
}
stop() {
  trap - INT TERM EXIT
  summary
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  wait "${pids[@]}" 2>/dev/null || true
  if [ -n "$watch_log" ]; then rm -f "$watch_log"; fi
}
trap 'stop; exit 0' INT TERM
trap stop EXIT

run() { # run MISSION MACROS...: one `mmocic launch` (in the background unless --dry-run)
  if [ -n "$dry" ]; then "$mmocic" launch "$@" --dry-run; else "$mmocic" launch "$@" & pids+=($!); fi
}

run "$here/shoreside.moos" "${shore_macros[@]}"
for v in "${vehicles[@]}"; do
  read -r name role port x y hdg wpts <<< "$v"
  port=$((base + port - 9000))
  m=("${common[@]}" VNAME="$name" VROLE="$role" MOOS_PORT="$port" START_X="$x" START_Y="$y"
     START_HEADING="$hdg" TIMER_SCRIPT="$timer")
  if [ "$role" = rescue ]; then
    m+=(PRIMARY_BEHAVIOR="$primary" PRIMARY_BEHAVIOR_WEIGHT=100 SWIMMER_SECTORS=8
        VEHICLE_SECTORS=8 R_SENSE_VEHICLES=yes OBSERVATION_RADIUS=100)
    [ "$primary" = NeuralNetwork ] && m+=(NET_FILE="$nets/neural_network_$name.csv")
  else
    m+=(WAYPOINTS="$wpts")
  fi
  run "$here/vehicle.moos" "${m[@]}"
done
[ -n "$dry" ] && exit 0

# pAutoPoke's part: deploy everybody once the communities are up.
sleep 3
"$mmocic" poke --port "$base" DEPLOY_ALL=true MOOS_MANUAL_OVERRIDE_ALL=false > /dev/null
# uTimerScript's part: RESCUE_REQUEST = vname=<v> every 2 MOOS seconds (uFldRescueMgr drops a
# rescue vehicle that has not asked for 5 s).
if [ "$timer" = no ]; then
  period=$(awk -v w="$warp" 'BEGIN { p = 2 / w; if (p < 0.1) p = 0.1; print p }')
  for v in "${vehicles[@]}"; do
    read -r name role port _ <<< "$v"
    [ "$role" = rescue ] || continue
    vport=$((base + port - 9000))
    # Its own client name (uTimerScript's part), never a user's poke.
    ( while true; do
        "$mmocic" poke --port "$vport" --moos_name "launch_sh_rescue_request_$name" \
          RESCUE_REQUEST:="vname=$name" > /dev/null 2>&1 || true
        sleep "$period"
      done ) &
    pids+=($!)
  done
fi
# Watch the shoreside for the summary (and UFRM_FINISHED).
watch_log="$(mktemp "${TMPDIR:-/tmp}/launch_sh_watch.XXXXXX")"
"$mmocic" scope --port "$base" --warp "$warp" --moos_name launch_sh_watch \
  RESCUED_SWIMMER UFRM_FINISHED NEAR_MISS_TOTAL COLLISION_TOTAL > "$watch_log" 2>/dev/null &
pids+=($!)
if [ "$until" = yes ]; then
  until grep -Eq 'UFRM_FINISHED .* "?true"?$' "$watch_log" 2>/dev/null; do sleep 1; done
  exit 0
fi
wait
