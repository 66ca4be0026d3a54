#!/usr/bin/env bash
# Start the user's own ArduPilot SITL (ArduCopter quad, ArduPlane plane or plane-jet) at a
# mission's home.
#
#   ARDUPILOT_DIR=~/ardupilot sitl/ardupilot.sh copter --mission out/mission.waypoints [--speedup 10]
#   ARDUPILOT_DIR=~/ardupilot sitl/ardupilot.sh copter --mission out/mission.plan --sim-vehicle
#   ARDUPILOT_DIR=~/ardupilot-sitl sitl/ardupilot.sh plane-jet --home -35.36,149.16,584,90
#
# ARDUPILOT_DIR is an ardupilot checkout with SITL builds (./waf configure --board sitl &&
# ./waf copter plane: build/sitl/bin/, Tools/autotest/default_params/, Tools/autotest/models/)
# or a folder of binaries laid out as bin/, default_params/, models/. The SITL defaults of the
# vehicle are loaded, then sitl/ardupilot/VEHICLE.parm where there is one; --sim-vehicle goes
# through Tools/autotest/sim_vehicle.py --no-mavproxy (checkouts only). --instance N is SITL's
# -I N: MAVLink on tcp 127.0.0.1:5760+10N (mavplan --connect tcpout://127.0.0.1:5760). The
# vehicle stands in a heading (a plane takes off along it): --mission's own, from home to its
# first waypoint; --home takes it as an optional fourth value, in compass degrees (default 0).
# --workdir DIR keeps eeprom.bin and logs/*.BIN there; the default is a new temporary folder.
# --defaults FILE loads one more parameter file after those (repeatable), e.g. SITL's own wind:
# SIM_WIND_SPD 5, SIM_WIND_DIR 45 (the direction it blows from), SIM_WIND_TURB 0.
# Ctrl-C stops it.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
. "$here/_home.sh"

usage() {
    echo "usage: $0 copter|plane|plane-jet (--mission FILE|--home LAT,LON,ALT[,HDG])" \
        "[--speedup N] [--instance N] [--workdir DIR] [--defaults FILE]... [--sim-vehicle]" >&2
    exit 2
}
[ $# -ge 1 ] || usage
vehicle="$1"
shift
case "$vehicle" in
copter) program=arducopter model=+ frame=+ defaults="default_params/copter.parm" ;;
plane) program=arduplane model=plane frame=plane defaults="models/plane.parm" ;;
plane-jet) program=arduplane model=plane-jet frame=plane-jet
    defaults="models/plane.parm default_params/plane-jet.parm" ;;
*) usage ;;
esac
home="" mission="" speedup=1 instance=0 work="" via_sim_vehicle=0 extra_defaults=()
while [ $# -gt 0 ]; do
    case "$1" in
    --mission) [ $# -ge 2 ] || usage; mission="$2"; shift 2 ;;
    --home) [ $# -ge 2 ] || usage; home="${2//,/ }"; shift 2 ;;
    --speedup) [ $# -ge 2 ] || usage; speedup="$2"; shift 2 ;;
    --instance) [ $# -ge 2 ] || usage; instance="$2"; shift 2 ;;
    --workdir) [ $# -ge 2 ] || usage; work="$2"; shift 2 ;;
    --defaults)
        [ $# -ge 2 ] || usage
        # SITL hangs on a missing defaults file (PANIC), and runs from the working directory
        [ -f "$2" ] || { echo "error: no parameter file $2 (--defaults)" >&2; exit 2; }
        extra_defaults+=("$(cd "$(dirname "$2")" && pwd)/$(basename "$2")")
        shift 2 ;;
    --sim-vehicle) via_sim_vehicle=1; shift ;;
    *) usage ;;
    esac
done
if [ -n "$mission" ]; then
    [ -z "$home" ] || { echo "error: give --mission or --home, not both" >&2; exit 2; }
    home="$(mission_home "$mission")" || exit 2
fi
[ -n "$home" ] || usage
[[ "$instance" =~ ^[0-9]+$ ]] || { echo "error: --instance must be a number >= 0" >&2; exit 2; }

if [ -z "${ARDUPILOT_DIR:-}" ]; then
    echo "error: set ARDUPILOT_DIR to your ardupilot checkout (with SITL builds) or to a" \
        "folder of ArduPilot SITL binaries (bin/, default_params/, models/)" >&2
    exit 2
fi
if [ -d "$ARDUPILOT_DIR/Tools/autotest" ]; then
    binary="$ARDUPILOT_DIR/build/sitl/bin/$program" params="$ARDUPILOT_DIR/Tools/autotest"
else
    binary="$ARDUPILOT_DIR/bin/$program" params="$ARDUPILOT_DIR"
fi
if [ ! -x "$binary" ]; then
    echo "error: no $program SITL binary at $binary: build it with" \
        "'./waf configure --board sitl && ./waf ${program#ardu}' in your ardupilot checkout" >&2
    exit 2
fi
files=()
for f in $defaults; do
    # A missing defaults file makes SITL print PANIC and hang: refuse it here instead.
    [ -f "$params/$f" ] || { echo "error: no SITL defaults at $params/$f" >&2; exit 2; }
    files+=("$params/$f")
done
[ -f "$here/ardupilot/$vehicle.parm" ] && files+=("$here/ardupilot/$vehicle.parm")
files+=("${extra_defaults[@]}")

read -r lat lon alt heading <<<"$home"
location="$lat,$lon,$alt,${heading:-0}"
work="${work:-$(mktemp -d -t mavplan-ardupilot-XXXXXX)}"
mkdir -p "$work"
cd "$work"
echo "$program SITL ($model, instance $instance) at $location, speedup $speedup" \
    "(working dir $work)"

if [ "$via_sim_vehicle" = 1 ]; then
    sim_vehicle="$ARDUPILOT_DIR/Tools/autotest/sim_vehicle.py"
    [ -f "$sim_vehicle" ] || { echo "error: no $sim_vehicle (needs a checkout)" >&2; exit 2; }
    extra=()
    [ -f "$here/ardupilot/$vehicle.parm" ] && extra+=(--add-param-file="$here/ardupilot/$vehicle.parm")
    for f in "${extra_defaults[@]}"; do extra+=(--add-param-file="$f"); done
    exec python3 "$sim_vehicle" -v "${program#ardu}" -f "$frame" --no-rebuild --no-mavproxy -w \
        -I "$instance" --custom-location="$location" --speedup "$speedup" "${extra[@]}"
fi

echo "ready (when EKF3 uses GPS): mavplan fly MISSION --connect" \
    "tcpout://127.0.0.1:$((5760 + 10 * instance)) ..."
exec "$binary" --model "$model" --home "$location" --speedup "$speedup" -I "$instance" -w \
    --defaults "$(IFS=,; echo "${files[*]}")"
