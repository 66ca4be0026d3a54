"""What each autopilot makes of the wind it flies in: the estimate its WIND (ArduPilot) or
WIND_COV (PX4) message carries, and when it has one.

- ArduCopter 4.7 SITL estimates none: its EKF3 has no wind states without drag fusion
  (EK3_DRAG_BCOEF_* 0 in its defaults) and no airspeed sensor. Measured in 5 m/s of SITL wind:
  WIND says 0 m/s from −180° (atan2 of −0, −0) all flight, and VFR_HUD's airspeed is the ground
  speed.
- ArduPlane 4.7 SITL (airspeed sensor, ARSPD_USE 1) estimates it once flying. Measured in
  8 m/s from 45° at 100 m: 1.4 m/s 3 s after the launch, 4.4 at 13 s, 6.7 at 23 s, 8.1 at 33 s,
  then within 7.3..8.7 m/s and 39..46° for the rest of the flight: a first-order approach with
  ``ARDUPLANE_SETTLE_S`` from the launch, without the wander.
- PX4 1.17 EKF2 estimates wind on a fixed wing only (airspeed fusion above EKF2_ARSP_THR 8 m/s
  and sideslip fusion, rc.fw_defaults; a multirotor needs EKF2_DRAG_CTRL, off by default) and
  publishes it (topic ``wind``, so WIND_COV) only while it does. Its wind states start from a
  reset to velocity minus airspeed along the heading (resetWindUsingAirspeed), so close to the
  true wind at once (SIH has no wind: the value follows the source). Measured on SIH's
  airplane in still air: the first WIND_COV as its launch passes 8.6 m/s of airspeed, still
  on the ground, then |wind| within 1.1 m/s; on the API link its spacing 0.08..0.55 s (the
  10 Hz of the onboard mode, thinned by a loaded machine).
"""

from __future__ import annotations

import math

from mavplan.sim.autopilots import Flavour

ARDUPLANE_SETTLE_S = 12.0
"""Time constant (s) of ArduPlane's estimate closing on the wind once it flies."""
PX4_ARSP_THR_M_S = 8.0
"""EKF2_ARSP_THR of PX4's fixed-wing defaults: airspeed fusion, and so wind, above it."""


class WindEstimator:
    """The autopilot's wind estimate (east, north m/s) from the air the vehicle is carried by."""

    def __init__(self, flavour: Flavour) -> None:
        self.f = flavour
        ardupilot = flavour.autopilot == "ardupilot"
        self.estimate: tuple[float, float] | None = (0.0, 0.0) if ardupilot else None
        """None while the autopilot has none to publish (PX4 before its airspeed fusion)."""

    def update(
        self, dt: float, wind: tuple[float, float], airspeed: float, armed: bool, airborne: bool
    ) -> None:
        """One step of ``dt`` s in ``wind`` (the air the vehicle moves with), at ``airspeed``."""
        if self.f.vehicle != "fixedwing" or not armed:
            return
        if self.f.autopilot == "px4":
            if self.estimate is not None or airspeed > PX4_ARSP_THR_M_S:
                self.estimate = wind
            return
        if not airborne:
            return
        k = 1.0 - math.exp(-dt / ARDUPLANE_SETTLE_S)
        e = self.estimate
        self.estimate = (e[0] + k * (wind[0] - e[0]), e[1] + k * (wind[1] - e[1]))
