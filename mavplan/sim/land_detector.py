"""The built-in vehicle's land detector: MAV_LANDED_STATE, and the disarms that follow from it
(after a landing, and when armed on the ground without taking off), as PX4's land_detector and
ArduPilot's landing and idle disarm checks do."""

from __future__ import annotations

from typing import TYPE_CHECKING

from mavplan.sim.airframes import STOPPED_M_S

if TYPE_CHECKING:
    from mavplan.sim.flight import FlightController

LANDED_ON_GROUND = 1
LANDED_IN_AIR = 2
LANDED_TAKEOFF = 3
LANDED_LANDING = 4


class LandDetector:
    """Landed state of flight controller ``fc``; :meth:`update` after each step."""

    def __init__(self, fc: FlightController) -> None:
        self.fc = fc
        self.state = LANDED_ON_GROUND
        """MAV_LANDED_STATE: 1 on ground, 2 in air, 3 taking off, 4 landing."""
        self.took_off = False
        """The vehicle has started a take-off since it was armed."""
        self._armed_at = 0.0
        self._touchdown_at: float | None = None

    def armed(self) -> None:
        """The vehicle was just armed."""
        self._armed_at = self.fc.t
        self.took_off = False
        self._touchdown_at = None

    def idle(self) -> None:
        """Armed on the ground with nothing to fly: disarms after the firmware's idle time."""
        fc = self.fc
        idle = fc.f.disarm_idle_s(fc.p)
        if not self.took_off and idle > 0 and fc.t - self._armed_at > idle:
            fc.disarm(reason="auto preflight disarming")

    def update(self) -> None:
        fc, s = self.fc, self.fc.s
        task = fc.task.kind if fc.task is not None else None
        if not s.on_ground:
            self.state = {"takeoff": LANDED_TAKEOFF, "land": LANDED_LANDING}.get(
                task, LANDED_IN_AIR
            )
            return
        if s.ground_speed >= STOPPED_M_S:
            return  # still rolling out: not landed yet
        if self.state != LANDED_ON_GROUND:
            self.state = LANDED_ON_GROUND
            if self.took_off:
                self._touchdown_at = fc.t
                if fc.f.autopilot == "px4":
                    fc.text("Landing detected")
        if (
            fc.armed
            and self._touchdown_at is not None
            and task != "takeoff"
            and fc.t - self._touchdown_at >= fc.f.disarm_after_landing_s(fc.p)
        ):
            self._touchdown_at = None
            fc.disarm(reason="landing")
