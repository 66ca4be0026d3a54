"""Return to launch in the built-in vehicle: climb to the firmware's RTL altitude, fly home,
then land (a multirotor) or loiter over home (a fixed wing)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from mavplan.sim.autopilots import Mode
from mavplan.sim.tasks import Task, goto_task, hold_task, land_task

if TYPE_CHECKING:
    from mavplan.sim.flight import FlightController


class ReturnToLaunch:
    """The RTL of flight controller ``fc``; ``stage`` is None unless it is returning."""

    def __init__(self, fc: FlightController) -> None:
        self.fc = fc
        self.stage: str | None = None
        """climb | return | land | loiter while returning to launch, else None."""

    def start(self) -> None:
        fc, s = self.fc, self.fc.s
        if s.on_ground:
            fc.task = None
            return
        self.stage = "climb"
        z = max(s.z, fc.home[2] + fc.f.rtl_altitude_m(fc.p))
        fc.task = Task("climb", (s.x, s.y, z))

    def task_done(self, t: Task) -> None:
        """The task of the current stage is done: start the next one."""
        fc = self.fc
        hx, hy, _ = fc.home
        if self.stage == "climb":
            self.stage = "return"
            fc.task = goto_task(fc.s, (hx, hy, t.target[2]), 0.0, 1.0)
        elif self.stage == "return" and fc.f.rtl_lands():
            self.stage = "land"
            fc.task = land_task(fc.s, hx, hy, fc.home[2])
        elif self.stage == "return":
            self.stage = "loiter"
            fc.task = hold_task((hx, hy, fc.s.z), fc.limits.loiter_radius_m)
        elif self.stage == "land":
            self.stage = None
            fc.task = None
            if fc.mode is Mode.MISSION:
                fc.mission.reached()
