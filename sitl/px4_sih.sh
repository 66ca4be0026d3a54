#!/usr/bin/env bash
# Start the user's own PX4 SITL build with SIH (no Gazebo), headless, at a mission's home.
#
#   PX4_AUTOPILOT_DIR=~/PX4-Autopilot sitl/px4_sih.sh --mission out/mission.plan [--speedup 10]
#   PX4_AUTOPILOT_DIR=~/px4-sitl sitl/px4_sih.sh --home 47.3977,8.5456,488 --vehicle fixedwing
#
# PX4_AUTOPILOT_DIR is a built PX4-Autopilot tree (make px4_sitl_default, or set
# PX4_BUILD=px4_sitl_sih) or a folder of binaries laid out like its build folder (bin/px4,
# etc/). --vehicle multirotor (default) is the SIH quadrotor, fixedwing the SIH airplane.
# It stands in the heading of --mission (from home to its first waypoint) or the optional fourth
# value of --home (compass degrees), as SIH_LOC_YAW0 through PX4_HOME_YAW where the build takes
# one (its px4-rc.sihsim reads PX4_HOME_YAW: newer than 1.17-dev 752ecd3d); an older build
# stands north, and refuses an explicit heading.
# --instance N runs PX4 instance N: MAVLink for the API goes to udp 127.0.0.1:14540+N
# (mavplan --connect udpin://0.0.0.0:14540+N), for QGroundControl to 14550. --workdir DIR keeps
# PX4's files (parameters, dataman, log/*/*.ulg) there; the default is a new temporary folder.
# Ctrl-C stops it.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
. "$here/_home.sh"

usage() {
    echo "usage: $0 (--mission FILE|--home LAT,LON,ALT[,HDG]) [--speedup N] [--instance N]" \
        "[--vehicle multirotor|fixedwing] [--workdir DIR]" >&2
    exit 2
}
home="" mission="" speedup=1 instance=0 vehicle=multirotor work=""
while [ $# -gt 0 ]; do
    case "$1" in
    --mission) [ $# -ge 2 ] || usage; mission="$2"; shift 2 ;;
    --home) [ $# -ge 2 ] || usage; home="${2//,/ }"; shift 2 ;;
    --speedup) [ $# -ge 2 ] || usage; speedup="$2"; shift 2 ;;
    --instance) [ $# -ge 2 ] || usage; instance="$2"; shift 2 ;;
    --vehicle) [ $# -ge 2 ] || usage; vehicle="$2"; shift 2 ;;
    --workdir) [ $# -ge 2 ] || usage; work="$2"; shift 2 ;;
    *) usage ;;
    esac
done
if [ -n "$mission" ]; then
    [ -z "$home" ] || { echo "error: give --mission or --home, not both" >&2; exit 2; }
    home="$(mission_home "$mission")" || exit 2
fi
[ -n "$home" ] || usage
case "$vehicle" in
multirotor) autostart=10040 model=sihsim_quadx ;;
fixedwing) autostart=10041 model=sihsim_airplane ;;
*) echo "error: --vehicle must be multirotor or fixedwing, got '$vehicle'" >&2; exit 2 ;;
esac
[[ "$instance" =~ ^[0-9]+$ ]] || { echo "error: --instance must be a number >= 0" >&2; exit 2; }
read -r lat lon alt heading <<<"$home"

if [ -z "${PX4_AUTOPILOT_DIR:-}" ]; then
    echo "error: set PX4_AUTOPILOT_DIR to your PX4-Autopilot checkout (with a SITL build)" \
        "or to a folder of PX4 SITL binaries (bin/px4, etc/)" >&2
    exit 2
fi
if [ -x "$PX4_AUTOPILOT_DIR/bin/px4" ]; then
    build="$PX4_AUTOPILOT_DIR"
else
    build="$PX4_AUTOPILOT_DIR/build/${PX4_BUILD:-px4_sitl_default}"
fi
if [ ! -x "$build/bin/px4" ] || [ ! -d "$build/etc" ]; then
    echo "error: no PX4 SITL binary at $build/bin/px4 (with $build/etc): build it with" \
        "'make ${PX4_BUILD:-px4_sitl_default}' in $PX4_AUTOPILOT_DIR (or set PX4_BUILD)" >&2
    exit 2
fi

yaw=()
if grep -qs PX4_HOME_YAW "$build/etc/init.d-posix/px4-rc.sihsim"; then
    # SIH_LOC_YAW0: radians in [-pi, pi]
    yaw=(PX4_HOME_YAW="$(awk -v h="${heading:-0}" 'BEGIN { pi = atan2(0, -1)
        r = h * pi / 180; while (r > pi) r -= 2 * pi; while (r < -pi) r += 2 * pi; print r }')")
elif [ -n "$mission" ] && [ "$vehicle" = fixedwing ] && [ -n "${heading:-}" ]; then
    echo "warning: this PX4 SIH takes no start heading (no PX4_HOME_YAW in its px4-rc.sihsim):" \
        "the plane stands north, not in the mission's heading $heading" >&2
elif [ -z "$mission" ] && [ -n "${heading:-}" ]; then
    echo "error: --home $lat,$lon,$alt,$heading: this PX4 SIH takes no start heading (no" \
        "PX4_HOME_YAW in its px4-rc.sihsim): give LAT,LON,ALT" >&2
    exit 2
fi

work="${work:-$(mktemp -d -t mavplan-px4-XXXXXX)}"
mkdir -p "$work/bin"
cd "$work"
# PX4's start-up script calls its module clients (px4-param, px4-commander, ...), each a link to
# the px4 binary. A copied folder of binaries can hold them as plain files naming "px4"; link
# them afresh beside a link to the binary, so that either layout runs.
ln -sf "$build/bin/px4" bin/px4
for client in "$build"/bin/px4-*; do
    name="$(basename "$client")"
    if [ -L "$client" ] || [ "$(head -c 4 "$client")" = px4 ]; then
        ln -sf px4 "bin/$name"
    else
        ln -sf "$client" "bin/$name"
    fi
done
port=$((14540 + instance))
echo "PX4 SIH $vehicle (instance $instance) at $lat, $lon, $alt m${yaw:+, heading $heading}," \
    "speed factor $speedup" \
    "(working dir $work)"
# Our parameters go in as PX4_PARAM_NAME=VALUE, which PX4's start-up script sets before it starts
# the simulator: changed once PX4 runs, one of them can meet PX4's storing of the one before, and
# PX4 SITL then freezes for good (mavplan/vehicle/speed.py, PX4_PARAM_SAVE_S).
ours=()
while read -r name value; do
    ours+=("PX4_PARAM_$name=$value")
done < <(grep -v '^\s*\(#\|$\)' "$here/px4/speed.params")
env "${ours[@]}" PX4_SYS_AUTOSTART=$autostart PX4_SIMULATOR=sihsim PX4_SIM_MODEL=$model \
    PX4_SIM_SPEED_FACTOR="$speedup" PX4_HOME_LAT="$lat" PX4_HOME_LON="$lon" PX4_HOME_ALT="$alt" \
    "${yaw[@]}" bin/px4 -i "$instance" -d "$build/etc" >px4.log 2>&1 &
px4_pid=$!
trap 'kill "$px4_pid" 2>/dev/null; wait "$px4_pid" 2>/dev/null' INT TERM EXIT

param() { bin/px4-param --instance "$instance" "$@"; }
# The client talks to the running instance; wait until it answers.
for _ in $(seq 100); do
    param show SYS_AUTOSTART >/dev/null 2>&1 && break
    kill -0 "$px4_pid" 2>/dev/null || { echo "error: px4 exited, see $work/px4.log" >&2; exit 1; }
    sleep 0.1
done
# A PX4 whose start-up script does not read PX4_PARAM_* (before 1.14) gets them set now.
for kv in "${ours[@]}"; do
    name="${kv#PX4_PARAM_}" value="${name#*=}" name="${name%%=*}"
    param compare "$name" "$value" >/dev/null 2>&1 && continue
    param set "$name" "$value" >/dev/null || echo "warning: this PX4 has no parameter $name" >&2
done
echo "ready: mavplan fly MISSION --connect udpin://0.0.0.0:$port --plan PLAN.json -o flight.jsonl"
wait "$px4_pid"
