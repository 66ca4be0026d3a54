# Shared by the launchers: print "LAT LON ALT HDG" (degrees, degrees, metres AMSL, compass
# degrees) of a mission's home and heading: the direction from home to its first waypoint, which
# every mission file holds (a turn-aware fixed wing's home is behind q0 along its start heading),
# empty when it has none. Read with mavplan's own reader (.plan, .waypoints, .geojson, .kml), run
# by the Python of the project's .venv, else by python3 from the PATH. Sourced, not run.
mission_home() {
    local python="$here/../.venv/bin/python"
    [ -x "$python" ] || python=python3
    "$python" -c 'import sys
try:
    from mavplan import formats
    from mavplan.errors import MavplanError
except ImportError:
    sys.exit(f"error: reading a mission needs mavplan (make creates .venv with it); {sys.executable} has none")
try:
    m = formats.read(sys.argv[1])
except MavplanError as exc:
    sys.exit(f"error: {exc}")
h = m.start_heading_deg
print(repr(m.home_lat_deg), repr(m.home_lon_deg), repr(m.home_alt_m), "" if h is None else f"{round(h, 2) % 360:g}")' "$1"
}
