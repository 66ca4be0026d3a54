#!/usr/bin/env bash
# Start mavplan's built-in vehicle (mavplan sim) at a mission's home, as the SITL launchers do.
#
#   sitl/builtin.sh --mission out/paper/mission.plan [--autopilot px4|ardupilot] [--speedup 20]
#   sitl/builtin.sh --home 47.38,8.52,488,45 --vehicle fixedwing --instance 1
#   sitl/builtin.sh --mission out/mission.plan --wind-speed-m-s 5 --wind-from-deg 45 [--wind-gust-m-s 1]
#
# Like PX4 SITL it sends MAVLink to two ports at once and serves both: the API port udp
# 127.0.0.1:14540+N (mavplan --connect udpin://0.0.0.0:14540+N) and a ground station's, udp
# 14550 (QGroundControl, or mavplan log --connect udpin://0.0.0.0:14550). --instance N (default
# 0) is PX4's -i N. --vehicle multirotor (default) or fixedwing. --mission stands the vehicle in
# the mission's heading, from home to its first waypoint (as sitl/ardupilot.sh does); --home
# takes the heading as an optional fourth value, in compass degrees (default 0).
# --wind-speed-m-s, --wind-from-deg and --wind-gust-m-s go to mavplan sim: wind as ArduPilot
# SITL's SIM_WIND_SPD, SIM_WIND_DIR and SIM_WIND_TURB blow it. Ctrl-C stops it.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"

usage() {
    echo "usage: $0 (--mission FILE|--home LAT,LON,ALT[,HDG]) [--autopilot px4|ardupilot]" \
        "[--vehicle multirotor|fixedwing] [--speedup N] [--instance N] [--wind-speed-m-s S" \
        "--wind-from-deg D] [--wind-gust-m-s G]" >&2
    exit 2
}
where=() autopilot=px4 vehicle=multirotor speedup=1 instance=0 air=()
while [ $# -gt 0 ]; do
    case "$1" in
    --mission | --home) [ $# -ge 2 ] || usage; where+=("$1" "$2"); shift 2 ;;
    --autopilot) [ $# -ge 2 ] || usage; autopilot="$2"; shift 2 ;;
    --vehicle) [ $# -ge 2 ] || usage; vehicle="$2"; shift 2 ;;
    --speedup) [ $# -ge 2 ] || usage; speedup="$2"; shift 2 ;;
    --instance) [ $# -ge 2 ] || usage; instance="$2"; shift 2 ;;
    --wind-speed-m-s | --wind-from-deg | --wind-gust-m-s) [ $# -ge 2 ] || usage
        air+=("$1" "$2"); shift 2 ;;
    *) usage ;;
    esac
done
[ ${#where[@]} -ge 2 ] || usage  # both: mavplan sim refuses them
case "$vehicle" in
multirotor | fixedwing) ;;
*) echo "error: --vehicle must be multirotor or fixedwing, got '$vehicle'" >&2; exit 2 ;;
esac
[[ "$instance" =~ ^[0-9]+$ ]] || { echo "error: --instance must be a number >= 0" >&2; exit 2; }

mavplan="$here/../.venv/bin/mavplan"
[ -x "$mavplan" ] || mavplan=mavplan
exec "$mavplan" sim "${where[@]}" --autopilot "$autopilot" --vehicle "$vehicle" \
    --speedup "$speedup" --url "udpout://127.0.0.1:$((14540 + instance))" \
    --gcs-url udpout://127.0.0.1:14550 ${air[@]+"${air[@]}"}
