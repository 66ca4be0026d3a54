"""Each firmware's parameters in the built-in vehicle: name, default, MAVLink type, range.

The names and MAVLink types are those PX4 1.17 SIH and ArduCopter/ArduPlane 4.7 SITL report;
the defaults are their documented ones (the ArduPlane airframe values are SITL's
``models/plane.parm`` for its ``plane`` model), the ranges the ones their controllers clamp to.
"""

from __future__ import annotations

from mavplan.sim.params import MAV_PARAM_TYPE_INT32, ParamSpec

MAV_PARAM_TYPE_INT8 = 2
MAV_PARAM_TYPE_INT16 = 4


def _int(name: str, default: int, lo: float, hi: float, t: int = MAV_PARAM_TYPE_INT32):
    return ParamSpec(name, default, t, lo, hi)


# ArduPilot's per-link stream-rate parameters (Hz) of its first MAVLink port (4.7: MAV1_*,
# formerly SR0_*). 0 on a link MAVProxy does not manage: then only HEARTBEAT, STATUSTEXT, event
# messages and what is asked for arrive.
AP_STREAM_PREFIX = "MAV1_"
_AP_STREAMS = tuple(
    _int(f"{AP_STREAM_PREFIX}{g}", 0, 0, 50, MAV_PARAM_TYPE_INT16)
    for g in ("EXT_STAT", "POSITION", "EXTRA1", "EXTRA2", "EXTRA3")
)

_PX4_COMMON = (
    ParamSpec("MIS_TAKEOFF_ALT", 2.5, min=0.0, max=80.0),
    ParamSpec("RTL_RETURN_ALT", 60.0, min=0.0, max=150.0),
    ParamSpec("COM_DISARM_LAND", 2.0, min=-1.0, max=20.0),
    ParamSpec("COM_DISARM_PRFLT", 10.0, min=-1.0, max=20.0),
    _int("MAV_SYS_ID", 1, 1, 250),
    _int("NAV_DLL_ACT", 0, 0, 6),
)
PX4_MULTIROTOR_PARAMS = (
    ParamSpec("MPC_XY_CRUISE", 5.0, min=3.0, max=20.0),
    ParamSpec("MPC_XY_VEL_MAX", 12.0, min=0.0, max=20.0),
    ParamSpec("MPC_ACC_HOR", 3.0, min=2.0, max=15.0),
    ParamSpec("MPC_JERK_AUTO", 4.0, min=1.0, max=80.0),
    ParamSpec("MPC_XY_TRAJ_P", 0.5, min=0.1, max=1.0),
    ParamSpec("MPC_Z_V_AUTO_UP", 3.0, min=0.5, max=8.0),
    ParamSpec("MPC_Z_V_AUTO_DN", 1.5, min=0.5, max=4.0),
    ParamSpec("MPC_TKO_SPEED", 1.5, min=1.0, max=5.0),
    ParamSpec("MPC_LAND_SPEED", 0.7, min=0.6, max=4.0),
    ParamSpec("MPC_LAND_ALT1", 10.0, min=0.0, max=122.0),
    ParamSpec("NAV_ACC_RAD", 2.0, min=0.05, max=200.0),
    ParamSpec("NAV_MC_ALT_RAD", 0.8, min=0.05, max=10.0),
    *_PX4_COMMON,
    _int("SYS_AUTOSTART", 10040, 0, 9999999),
)
PX4_FIXEDWING_PARAMS = (
    ParamSpec("FW_AIRSPD_TRIM", 15.0, min=0.5, max=40.0),
    ParamSpec("FW_AIRSPD_MIN", 10.0, min=0.5, max=40.0),
    ParamSpec("FW_AIRSPD_MAX", 20.0, min=0.5, max=40.0),
    ParamSpec("FW_R_LIM", 50.0, min=35.0, max=65.0),
    ParamSpec("FW_T_CLMB_MAX", 5.0, min=1.0, max=15.0),
    ParamSpec("FW_T_SINK_MAX", 5.0, min=2.0, max=15.0),
    ParamSpec("NAV_ACC_RAD", 10.0, min=0.05, max=200.0),
    ParamSpec("NAV_LOITER_RAD", 80.0, min=25.0, max=1000.0),
    ParamSpec("NPFG_PERIOD", 10.0, min=1.0, max=100.0),
    ParamSpec("NPFG_DAMPING", 0.7, min=0.1, max=1.0),
    _int("MIS_TKO_LAND_REQ", 2, 0, 5),
    ParamSpec("FW_LND_ANG", 5.0, min=1.0, max=15.0),
    *_PX4_COMMON,
    _int("SYS_AUTOSTART", 1100, 0, 9999999),
)
# Names and MAVLink types as ArduCopter/ArduPlane 4.7 SITL reports them (INT16 = 4, INT32 = 6).
ARDUCOPTER_PARAMS = (
    ParamSpec("WPNAV_SPEED", 1000.0, min=10.0, max=2000.0),
    ParamSpec("WPNAV_SPEED_UP", 250.0, min=10.0, max=1000.0),
    ParamSpec("WPNAV_SPEED_DN", 150.0, min=10.0, max=500.0),
    ParamSpec("WPNAV_ACCEL", 250.0, min=50.0, max=500.0),
    ParamSpec("WPNAV_RADIUS", 200.0, min=5.0, max=1000.0),
    ParamSpec("WPNAV_JERK", 1.0, min=1.0, max=20.0),
    _int("LAND_SPEED", 50, 30, 200, MAV_PARAM_TYPE_INT16),
    _int("LAND_ALT_LOW", 1000, 100, 10000, MAV_PARAM_TYPE_INT16),
    _int("RTL_ALT", 1500, 200, 300000),
    _int("RTL_SPEED", 0, 0, 2000, MAV_PARAM_TYPE_INT16),
    _int("DISARM_DELAY", 10, 0, 127, MAV_PARAM_TYPE_INT8),
    _int("MAV_SYSID", 1, 1, 255, MAV_PARAM_TYPE_INT16),
    _int("FRAME_CLASS", 1, 0, 15, MAV_PARAM_TYPE_INT8),
    *_AP_STREAMS,
)
# The airframe values are those SITL's models/plane.parm sets for the `plane` model.
ARDUPLANE_PARAMS = (
    ParamSpec("AIRSPEED_CRUISE", 22.0, min=5.0, max=100.0),
    _int("AIRSPEED_MIN", 10, 5, 100, MAV_PARAM_TYPE_INT16),
    _int("AIRSPEED_MAX", 30, 5, 100, MAV_PARAM_TYPE_INT16),
    ParamSpec("ROLL_LIMIT_DEG", 65.0, min=0.0, max=90.0),
    ParamSpec("TECS_CLMB_MAX", 5.0, min=0.1, max=20.0),
    ParamSpec("TECS_SINK_MAX", 5.0, min=0.0, max=20.0),
    ParamSpec("TECS_SINK_MIN", 2.0, min=0.1, max=10.0),
    # ArduPlane's own L1 tuning (AP_L1_Control's defaults; plane.parm sets 15 s, plane-jet 17 s)
    ParamSpec("NAVL1_PERIOD", 17.0, min=1.0, max=60.0),
    ParamSpec("NAVL1_DAMPING", 0.75, min=0.6, max=1.0),
    _int("WP_RADIUS", 50, 1, 32767, MAV_PARAM_TYPE_INT16),
    _int("WP_LOITER_RAD", 80, -32767, 32767, MAV_PARAM_TYPE_INT16),
    ParamSpec("RTL_ALTITUDE", 100.0, min=-1.0, max=1000.0),
    _int("TKOFF_ALT", 50, 0, 200, MAV_PARAM_TYPE_INT16),
    _int("TKOFF_OPTIONS", 0, 0, 3),
    _int("LAND_DISARMDELAY", 20, 0, 127, MAV_PARAM_TYPE_INT8),
    _int("MAV_SYSID", 1, 1, 255, MAV_PARAM_TYPE_INT16),
    *_AP_STREAMS,
)
ARDUPLANE_JET_TECS = {"TECS_CLMB_MAX": 15.0, "TECS_SINK_MAX": 8.5, "TECS_SINK_MIN": 10.0}
"""The TECS limits SITL's ``plane-jet`` model flies with (its default_params/plane-jet.parm), for
a built-in ArduPlane flown faster than the ``plane`` airframe's AIRSPEED_MAX: with the plane's
TECS_SINK_MIN 2 a 50 m/s one would slow down at 0.9·g·2/50 = 0.35 m/s² below cruise and speed
up at 0.5·g·5/50 = 0.49 (the real jet's demand comes down at 1.5)."""
