"""Cap the vehicle's horizontal speed at V_max through its own parameters, and say when it can't.

PX4 multicopter: ``MPC_XY_VEL_MAX`` (hard limit) and ``MPC_XY_CRUISE`` (mission speed), m/s, both
documented up to 20 m/s. ArduCopter: ``WPNAV_SPEED`` in cm/s, at most 2000.

Fixed wing: PX4 ``FW_AIRSPD_MAX``/``FW_AIRSPD_TRIM`` (up to 40 m/s), ArduPlane
``AIRSPEED_MAX``/``AIRSPEED_CRUISE`` (up to 100 m/s). These are equivalent airspeeds (EAS): the
true airspeed, equal to the ground speed in still air, is EAS·sqrt(ρ0/ρ), 3 % more at 600 m in
the standard atmosphere and 5-6 % more in ArduPlane SITL's 25 °C air (measured: plane-jet at
AIRSPEED_CRUISE 50 flew 52.8 m/s over the ground at 588 m). So they are set to V_max·sqrt(ρ/ρ0)
for the air density ρ at the mission altitude, from the vehicle's own barometer (SCALED_PRESSURE
at home) or, without one, the standard atmosphere at the home altitude. On ArduPlane both get
the whole number at or above that (at most 1 m/s more): ``AIRSPEED_MAX`` is an integer, and the
mission's DO_CHANGE_SPEED (a ground speed) sets ``MIN_GROUNDSPEED``, a floor that drives the
airspeed up to ``AIRSPEED_MAX`` whatever ``AIRSPEED_CRUISE`` says (plane-jet at cruise 47.2,
max 48: 48.0); rounding down made the flight 0.7 % slower than planned. ArduPlane also
climbs out with TECS-controlled throttle (``TKOFF_OPTIONS`` bit 0) instead of full throttle,
which took plane-jet to 77 m/s in its take-off climb.

In wind a fixed wing's mission flies each leg at its own airspeed (mission.build: DO_CHANGE_SPEED
of speed type AIRSPEED), up to the airframe's ``uav.max_airspeed_m_s`` on the legs into the wind:
the airspeed maximum is set to the highest of those (and V_max), the cruise airspeed stays at V_max,
and each item must lie inside the vehicle's window, its own minimum (``AIRSPEED_MIN``,
``FW_AIRSPD_MIN``, read, never changed) to that maximum, or the upload is refused before anything
changes: ArduPlane ignores an airspeed item outside AIRSPEED_MIN..AIRSPEED_MAX (it keeps the
previous leg's) and PX4 clamps it, so either would fly the leg off the plan's ground speed.

Each parameter is set in its own MAVLink type, found by reading it first (ArduPlane 4.7:
``AIRSPEED_MAX`` INT16, ``AIRSPEED_CRUISE`` REAL32); an integer parameter gets the whole number
at or below the cap; one that holds its value already is left alone. The values the vehicle
keeps are read back after setting, so a firmware that clamps is reported truthfully. PX4 is
given time to store each change before the next (``PX4_PARAM_SAVE_S``): a change that meets its
storing froze PX4 SITL.

ArduCopter does not store a waypoint's acceptance radius (NAV_WAYPOINT param2): it uses
``WPNAV_RADIUS`` (cm, 5..1000) for every waypoint, which ``apply_acceptance_radius`` sets.
"""

from __future__ import annotations

import asyncio
import contextlib
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from mavplan.atmosphere import eas2tas, isa
from mavplan.errors import LinkError, UploadError

if TYPE_CHECKING:
    from mavplan.items import Firmware, VehicleKind
    from mavplan.scenario import Scenario
    from mavplan.vehicle.link import Link

PX4_XY_VEL_LIMIT_M_S = 20.0
ARDUPILOT_WPNAV_SPEED_LIMIT_CM_S = 2000.0
PX4_FW_AIRSPEED_LIMIT_M_S = 40.0
ARDUPLANE_AIRSPEED_LIMIT_M_S = 100.0
ARDUCOPTER_WPNAV_RADIUS_CM = (5.0, 1000.0)
ARDUPLANE_TKOFF_OPTIONS = ("TKOFF_OPTIONS", 1.0)
"""Bit 0: TECS controls the take-off climb's throttle (between TKOFF_THR_MIN and the maximum)."""

BARO_TIMEOUT_S = 3.0
MSG_SCALED_PRESSURE = 29
MAV_CMD_REQUEST_MESSAGE = 512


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
    firmware: Firmware,
    v_max_m_s: float,
    vehicle: VehicleKind = "multirotor",
    tas_per_eas: float = 1.0,
    airspeed_max_m_s: float = 0.0,
) -> list[SpeedParam]:
    """The parameters to set for a horizontal cap of ``v_max_m_s``, within each firmware's
    documented range, in the order to set them (the hard limit before the cruise speed). A fixed
    wing's are equivalent airspeeds: ``tas_per_eas`` converts them to true airspeed; its maximum
    is ``airspeed_max_m_s`` (true airspeed) when that is above V_max: the most its mission's
    airspeed items ask for in wind."""
    if vehicle == "fixedwing":
        top = PX4_FW_AIRSPEED_LIMIT_M_S if firmware == "px4" else ARDUPLANE_AIRSPEED_LIMIT_M_S
        v = min(v_max_m_s / tas_per_eas, top)
        vmax = min(max(v_max_m_s, airspeed_max_m_s) / tas_per_eas, top)
        if firmware == "px4":
            return [
                SpeedParam("FW_AIRSPD_MAX", vmax, tas_per_eas),
                SpeedParam("FW_AIRSPD_TRIM", v, tas_per_eas),
            ]
        # AIRSPEED_MAX is a whole number (INT16) and the still-air mission's DO_CHANGE_SPEED (a
        # ground speed: ArduPlane's MIN_GROUNDSPEED) drives the airspeed up to it: both get the
        # one at or above V_max, so that the plan's time holds
        return [
            SpeedParam("AIRSPEED_MAX", float(math.ceil(vmax - 1e-6)), tas_per_eas),
            SpeedParam("AIRSPEED_CRUISE", float(math.ceil(v - 1e-6)), tas_per_eas),
        ]
    if firmware == "px4":
        v = min(v_max_m_s, PX4_XY_VEL_LIMIT_M_S)
        return [SpeedParam("MPC_XY_VEL_MAX", v), SpeedParam("MPC_XY_CRUISE", v)]
    cm_s = round(min(v_max_m_s * 100.0, ARDUPILOT_WPNAV_SPEED_LIMIT_CM_S))
    return [SpeedParam("WPNAV_SPEED", float(cm_s), 0.01)]


def top_speed_m_s(firmware: Firmware, vehicle: VehicleKind = "multirotor") -> float:
    """The highest horizontal speed the firmware's documented parameter ranges allow, m/s."""
    return min(p.m_s for p in speed_params(firmware, math.inf, vehicle))


def fit_to_vehicle(
    sc: Scenario, firmware: Firmware, vehicle: VehicleKind = "multirotor"
) -> tuple[Scenario, str | None]:
    """``sc`` for a vehicle whose top speed (``top_speed_m_s``) is below V_max: the same path
    budget V_max·T flown at that top speed, T longer (a turn radius the scenario gives kept), so
    the plan, K and MSE stay those of ``sc``; and a sentence saying so. ``(sc, None)`` when it is
    fast enough."""
    from dataclasses import replace

    u = sc.uav
    top = top_speed_m_s(firmware, vehicle)
    if top >= u.v_max_m_s:
        return sc, None
    fitted = replace(u, v_max_m_s=top, flight_time_s=u.budget_m / top)
    sc = replace(sc, uav=fitted)
    sc.validate()
    return sc, (
        f"V_max = {u.v_max_m_s:g} m/s is beyond a {firmware} {vehicle} (at most {top:g} m/s): "
        f"flying the same {u.budget_m:g} m budget at {top:g} m/s, T = {fitted.flight_time_s:g} s"
    )


@dataclass(frozen=True)
class SpeedSetting:
    """The outcome: V_max asked for, the speed the vehicle will really fly at most (m/s), and the
    parameters as read back from it."""

    requested_m_s: float
    effective_m_s: float
    params: tuple[SpeedParam, ...]
    others: tuple[SpeedParam, ...] = ()
    """Parameters set beside the speeds (ArduPlane's take-off throttle option)."""
    tas_per_eas: float = 1.0
    """A fixed wing's true over equivalent airspeed at the mission altitude (1 otherwise)."""

    @property
    def limited(self) -> bool:
        """True when the vehicle's own limits keep it below V_max (more than 1 cm/s)."""
        return self.effective_m_s < self.requested_m_s - 0.01

    def describe(self) -> str:
        """One line: the parameters as the vehicle now holds them."""
        text = ", ".join(f"{p.name} = {p.value:g}" for p in (*self.params, *self.others))
        if self.tas_per_eas != 1.0:
            text += (
                f" (equivalent airspeed; true airspeed {self.effective_m_s:.1f} m/s at "
                f"{self.tas_per_eas:.3f} x)"
            )
        return text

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
PX4_PARAM_SAVE_S = 3.0
"""Seconds of PX4's own clock let pass after changing one of its parameters, before anything
else is changed. PX4 writes its parameters to storage 0.3 s after a change (2 s after its
previous write, if that is later: ``src/lib/parameters/autosave.cpp``) and then checks the file
against memory; a change arriving while it writes fails the check, and PX4 sleeps 10 ms before
writing again (``param_save_default``). In SITL that sleep is in lockstep time, which the
simulator advances only once the writing work queue is done: PX4 froze for good (PX4 SIH,
``verify: 'MPC_XY_CRUISE' invalid BSON value`` its last words, no MAVLink sent after)."""


async def _read_param(link: Link, name: str) -> tuple[float, bool]:
    """The parameter's value and whether it is an integer one (read in its own type)."""
    from mavsdk.plugins.param import ParamError

    try:
        return await link.param.get_param_float(name), False
    except ParamError as exc:
        if exc.result.name != "WRONG_TYPE":
            raise
    return float(await link.param.get_param_int(name)), True


async def set_param(link: Link, name: str, value: float) -> float:
    """Set the parameter ``name`` in its own type (an integer one to ``floor(value)``) unless it
    holds that already, and return the value the vehicle reports back, trying again after a
    timeout; UploadError when it refuses. A PX4 is then given PX4_PARAM_SAVE_S to store it."""
    from mavsdk.plugins.param import ParamError

    changed = False
    for attempt in range(1, PARAM_ATTEMPTS + 1):
        try:
            kept, is_int = await _read_param(link, name)
            target = float(math.floor(value + 1e-9)) if is_int else value
            if kept == target or (not is_int and math.isclose(kept, target, rel_tol=1e-6)):
                break
            changed = True
            if is_int:
                await link.param.set_param_int(name, int(target))
            else:
                await link.param.set_param_float(name, target)
            kept = (await _read_param(link, name))[0]
            break
        except ParamError as exc:
            if exc.result.name != "TIMEOUT" or attempt == PARAM_ATTEMPTS:
                tries = f" after {attempt} attempts" if attempt > 1 else ""
                result = exc.result.name
                raise UploadError(
                    f"{link.name} did not take {name} = {value:g}{tries}: {result}"
                ) from None
    if changed and link.firmware == "px4":
        await link.wait_vehicle_seconds(PX4_PARAM_SAVE_S)
    return kept


async def air_density_ratio(link: Link, home_alt_m: float, climb_m: float) -> float:
    """True over equivalent airspeed ``climb_m`` metres above home: from the vehicle's
    barometer (SCALED_PRESSURE), or the standard atmosphere at ``home_alt_m`` (m AMSL) when it
    does not send one within BARO_TIMEOUT_S."""
    import json

    from mavplan.vehicle.flight import command_long

    stream = link.mavlink_direct.subscribe_message("SCALED_PRESSURE")
    nxt = asyncio.ensure_future(anext(stream))
    try:
        async with asyncio.timeout(BARO_TIMEOUT_S):
            while await command_long(link, MAV_CMD_REQUEST_MESSAGE, MSG_SCALED_PRESSURE) == 0:
                done, _ = await asyncio.wait({nxt}, timeout=0.5)
                if done:
                    m = json.loads(nxt.result().fields_json)
                    kelvin = m["temperature"] / 100.0 + 273.15
                    return eas2tas(m["press_abs"] * 100.0, kelvin, climb_m)
    except (TimeoutError, LinkError):
        pass
    finally:
        nxt.cancel()
        with contextlib.suppress(asyncio.CancelledError, StopAsyncIteration):
            await nxt
        await stream.aclose()
    return eas2tas(*isa(home_alt_m), climb_m)


async def get_param(link: Link, name: str) -> float:
    """The value of the parameter ``name``, read in its own type; UploadError when it has none."""
    from mavsdk.plugins.param import ParamError

    try:
        return float(await link.param.get_param_float(name))
    except ParamError as exc:
        if exc.result.name != "WRONG_TYPE":
            raise UploadError(f"{link.name} has no parameter {name}: {exc.result.name}") from None
    return float(await link.param.get_param_int(name))


MIN_AIRSPEED_PARAM = {"px4": "FW_AIRSPD_MIN", "ardupilot": "AIRSPEED_MIN"}


async def check_airspeed_window(
    link: Link, airspeeds_m_s: Sequence[float], tas_per_eas: float, params: list[SpeedParam]
) -> None:
    """UploadError naming the first airspeed (true, m/s; equivalent: / ``tas_per_eas``) outside
    the vehicle's own minimum and the maximum of ``params`` (the first, as they will be set)."""
    name = MIN_AIRSPEED_PARAM[link.firmware]
    lo, hi = await get_param(link, name), params[0]
    for tas in airspeeds_m_s:
        eas = tas / tas_per_eas
        if lo - 1e-3 <= eas <= hi.value + 1e-3:
            continue
        limit = f"{name} = {lo:g}" if eas < lo else f"{hi.name} = {hi.value:g} (its top)"
        raise UploadError(
            f"the mission flies a leg at {tas:.1f} m/s true airspeed ({eas:.1f} m/s equivalent "
            f"here), outside the vehicle's window at {limit}: "
            + (
                "ArduPlane would ignore that speed item"
                if link.firmware == "ardupilot"
                else "PX4 would clamp it"
            )
            + "; plan with uav.min_airspeed_m_s and uav.max_airspeed_m_s inside "
            f"{lo * tas_per_eas:.1f}..{hi.value * tas_per_eas:.1f} m/s"
        )


async def apply_speed_limit(
    link: Link,
    v_max_m_s: float,
    home_alt_m: float = 0.0,
    climb_m: float = 0.0,
    airspeeds_m_s: Sequence[float] = (),
) -> SpeedSetting:
    """Set the speed parameters on the vehicle, read them back, and return what it kept. A
    fixed wing's airspeeds are for the air ``climb_m`` metres above its home (``home_alt_m``
    m AMSL); ``airspeeds_m_s`` are the true airspeeds its mission's airspeed items ask for (in
    wind), checked against its window before anything is set."""
    ratio, others = 1.0, []
    if link.vehicle == "fixedwing":
        ratio = await air_density_ratio(link, home_alt_m, climb_m)
    params = speed_params(
        link.firmware, v_max_m_s, link.vehicle, ratio, max(airspeeds_m_s, default=0.0)
    )
    if link.vehicle == "fixedwing":
        if airspeeds_m_s:
            await check_airspeed_window(link, airspeeds_m_s, ratio, params)
        if link.firmware == "ardupilot":
            name, value = ARDUPLANE_TKOFF_OPTIONS
            others.append(SpeedParam(name, await set_param(link, name, value), 0.0))
    kept = []
    for p in params:
        value = await set_param(link, p.name, p.value)
        kept.append(SpeedParam(p.name, value, p.m_s_per_unit))
    effective = min(p.m_s for p in kept)
    return SpeedSetting(float(v_max_m_s), effective, tuple(kept), tuple(others), ratio)


async def apply_acceptance_radius(link: Link, radius_m: float) -> SpeedParam:
    """ArduCopter: set ``WPNAV_RADIUS`` to ``radius_m`` (within its 5..1000 cm range) and return
    it as read back (value in cm)."""
    lo, hi = ARDUCOPTER_WPNAV_RADIUS_CM
    cm = float(round(min(max(radius_m * 100.0, lo), hi)))
    return SpeedParam("WPNAV_RADIUS", await set_param(link, "WPNAV_RADIUS", cm), 0.01)
