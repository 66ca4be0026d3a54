"""Cap the vehicle's horizontal speed at V_max through its own parameters, and say when it can't.

PX4 multicopter: ``MPC_XY_VEL_MAX`` (hard limit) and ``MPC_XY_CRUISE`` (mission speed), m/s, both
documented up to 20 m/s. ArduCopter: ``WPNAV_SPEED`` in cm/s, at most 2000. Fixed wing (airspeed,
equal to ground speed in still air): PX4 ``FW_AIRSPD_MAX``/``FW_AIRSPD_TRIM`` up to 40 m/s,
ArduPlane ``AIRSPEED_MAX``/``AIRSPEED_CRUISE`` up to 100 m/s. Each is set in its own MAVLink type,
found by reading it first (ArduPlane 4.7: ``AIRSPEED_MAX`` INT16, ``AIRSPEED_CRUISE`` REAL32); an
integer parameter gets the whole number at or below the cap. The values the vehicle keeps are
read back after setting, so a firmware that clamps is reported truthfully.

ArduCopter does not store a waypoint's acceptance radius (NAV_WAYPOINT param2): it uses
``WPNAV_RADIUS`` (cm, 5..1000) for every waypoint, which ``apply_acceptance_radius`` sets.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from mavplan.errors import UploadError

if TYPE_CHECKING:
    from mavplan.mission import Firmware, VehicleKind
    from mavplan.vehicle.link import Link

PX4_XY_VEL_LIMIT_M_S = 20.0
ARDUPILOT_WPNAV_SPEED_LIMIT_CM_S = 2000.0
PX4_FW_AIRSPEED_LIMIT_M_S = 40.0
ARDUPLANE_AIRSPEED_LIMIT_M_S = 100.0
ARDUCOPTER_WPNAV_RADIUS_CM = (5.0, 1000.0)


@dataclass(frozen=True)
class SpeedParam:
    """One speed parameter: name, value in the parameter's own unit, metres per second per unit."""

    name: str
    value: float
    m_s_per_unit: float = 1.0

    @property
    def m_s(self) -> float:
        return self.value * self.m_s_per_unit


def speed_params(
    firmware: Firmware, v_max_m_s: float, vehicle: VehicleKind = "multirotor"
) -> list[SpeedParam]:
    """The parameters to set for a horizontal cap of ``v_max_m_s``, within each firmware's
    documented range, in the order to set them (the hard limit before the cruise speed)."""
    if vehicle == "fixedwing":
        if firmware == "px4":
            v = min(v_max_m_s, PX4_FW_AIRSPEED_LIMIT_M_S)
            return [SpeedParam("FW_AIRSPD_MAX", v), SpeedParam("FW_AIRSPD_TRIM", v)]
        v = min(v_max_m_s, ARDUPLANE_AIRSPEED_LIMIT_M_S)
        return [SpeedParam("AIRSPEED_MAX", v), SpeedParam("AIRSPEED_CRUISE", v)]
    if firmware == "px4":
        v = min(v_max_m_s, PX4_XY_VEL_LIMIT_M_S)
        return [SpeedParam("MPC_XY_VEL_MAX", v), SpeedParam("MPC_XY_CRUISE", v)]
    cm_s = round(min(v_max_m_s * 100.0, ARDUPILOT_WPNAV_SPEED_LIMIT_CM_S))
    return [SpeedParam("WPNAV_SPEED", float(cm_s), 0.01)]


def top_speed_m_s(firmware: Firmware, vehicle: VehicleKind = "multirotor") -> float:
    """The highest horizontal speed the firmware's documented parameter ranges allow, m/s."""
    return min(p.m_s for p in speed_params(firmware, math.inf, vehicle))


@dataclass(frozen=True)
class SpeedSetting:
    """The outcome: V_max asked for, the speed the vehicle will really fly at most (m/s), and the
    parameters as read back from it."""

    requested_m_s: float
    effective_m_s: float
    params: tuple[SpeedParam, ...]

    @property
    def limited(self) -> bool:
        """True when the vehicle's own limits keep it below V_max (more than 1 cm/s)."""
        return self.effective_m_s < self.requested_m_s - 0.01

    def describe(self) -> str:
        """One line: the parameters as the vehicle now holds them."""
        return ", ".join(f"{p.name} = {p.value:g}" for p in self.params)

    def warning(self, length_m: float, budget_s: float | None = None) -> str | None:
        """When limited: what the vehicle's top speed means for a path of ``length_m`` metres
        (planned to take at most ``budget_s`` seconds, when known); None otherwise."""
        if not self.limited:
            return None
        t = length_m / self.effective_m_s
        planned = budget_s if budget_s is not None else length_m / self.requested_m_s
        return (
            f"the vehicle's speed limit {self.effective_m_s:g} m/s is below V_max = "
            f"{self.requested_m_s:g} m/s: the {length_m:.0f} m path will take at least "
            f"{t:.0f} s instead of "
            + (f"at most T = {budget_s:g} s" if budget_s is not None else f"{planned:.0f} s")
        )


PARAM_ATTEMPTS = 3
"""Set-and-read attempts per parameter when MAVSDK times out (it retries each message too): on a
lossy link, or a sped-up SITL on a busy machine, one attempt can lose every answer."""


async def _set_and_read(link: Link, name: str, value: float) -> float:
    from mavsdk.plugins.param import ParamError

    try:
        await link.param.get_param_float(name)
    except ParamError as exc:
        if exc.result.name != "WRONG_TYPE":
            raise
        await link.param.set_param_int(name, math.floor(value + 1e-9))
        return float(await link.param.get_param_int(name))
    await link.param.set_param_float(name, value)
    return float(await link.param.get_param_float(name))


async def set_param(link: Link, name: str, value: float) -> float:
    """Set the parameter ``name`` in its own type (an integer one to ``floor(value)``) and return
    the value the vehicle reports back, trying again after a timeout; UploadError when it
    refuses."""
    from mavsdk.plugins.param import ParamError

    for attempt in range(1, PARAM_ATTEMPTS + 1):
        try:
            return await _set_and_read(link, name, value)
        except ParamError as exc:
            if exc.result.name != "TIMEOUT" or attempt == PARAM_ATTEMPTS:
                tries = f" after {attempt} attempts" if attempt > 1 else ""
                result = exc.result.name
                raise UploadError(
                    f"{link.name} did not take {name} = {value:g}{tries}: {result}"
                ) from None
    raise AssertionError("unreachable")


async def apply_speed_limit(link: Link, v_max_m_s: float) -> SpeedSetting:
    """Set the speed parameters on the vehicle, read them back, and return what it kept."""
    kept = []
    for p in speed_params(link.firmware, v_max_m_s, link.vehicle):
        value = await set_param(link, p.name, p.value)
        kept.append(SpeedParam(p.name, value, p.m_s_per_unit))
    return SpeedSetting(float(v_max_m_s), min(p.m_s for p in kept), tuple(kept))


async def apply_acceptance_radius(link: Link, radius_m: float) -> SpeedParam:
    """ArduCopter: set ``WPNAV_RADIUS`` to ``radius_m`` (within its 5..1000 cm range) and return
    it as read back (value in cm)."""
    lo, hi = ARDUCOPTER_WPNAV_RADIUS_CM
    cm = float(round(min(max(radius_m * 100.0, lo), hi)))
    return SpeedParam("WPNAV_RADIUS", await set_param(link, "WPNAV_RADIUS", cm), 0.01)
