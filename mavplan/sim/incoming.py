"""What the built-in vehicle does with each message a ground station sends it: commands
(``commands``), parameters, ping, time sync, ArduPilot's stream requests and the current mission
item (the mission protocol is ``mission_server``'s). Each answer goes back on the link the
message came in on; a parameter set is told on every link, as both firmwares do.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from mavplan.sim import commands
from mavplan.sim.param_tables import AP_STREAM_PREFIX
from mavplan.sim.telemetry import AP_STREAM_IDS, MSG_MISSION_CURRENT

if TYPE_CHECKING:
    from mavplan.sim.vehicle import Port, SimVehicle

COMPONENT_ID = 1
"""The autopilot's MAVLink component id."""


class Incoming:
    """The message handlers of vehicle ``v``."""

    def __init__(self, v: SimVehicle) -> None:
        self.v = v

    def handle(self, msg, now: float, port: Port) -> None:
        """Answer ``msg``, received on ``port`` at wall time ``now``."""
        v = self.v
        kind = msg.get_type()
        if v.mission_server.handle(msg, now, port.link.mav):
            return
        handler = getattr(self, "_on_" + kind.lower(), None)
        if handler is not None:
            target = getattr(msg, "target_system", 0)
            if target in (0, v.system_id):
                with v.lock:
                    handler(msg, port)

    def _on_command_long(self, msg, port: Port) -> None:
        p = [msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7]
        self._command(msg, port, p, None)

    def _on_command_int(self, msg, port: Port) -> None:
        p = [msg.param1, msg.param2, msg.param3, msg.param4, msg.x, msg.y, msg.z]
        self._command(msg, port, p, msg.frame)

    def _command(self, msg, port: Port, p: list[float], int_frame: int | None) -> None:
        if getattr(msg, "target_component", 0) not in (0, COMPONENT_ID):
            return
        result, after = commands.execute(self.v, port, msg.command, p, int_frame)
        port.link.mav.command_ack_send(
            msg.command, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()
        )
        if after is not None:
            after()

    def _on_ping(self, msg, port: Port) -> None:
        if msg.target_system == 0:
            port.link.mav.ping_send(
                msg.time_usec, msg.seq, msg.get_srcSystem(), msg.get_srcComponent()
            )

    def _on_timesync(self, msg, port: Port) -> None:
        if msg.tc1 == 0:
            port.link.mav.timesync_send(int(self.v.fc.t * 1e9), msg.ts1)

    def _on_request_data_stream(self, msg, port: Port) -> None:
        if self.v.flavour.autopilot != "ardupilot":
            return
        rate = msg.req_message_rate if msg.start_stop else 0
        for group in AP_STREAM_IDS.get(msg.req_stream_id, ()):
            self.v.params.set(f"{AP_STREAM_PREFIX}{group}", min(rate, 50))

    # ----------------------------------------------------------------- parameters
    def _param_value(self, name: str, ports: list[Port]) -> None:
        params = self.v.params
        value, ptype = params.encode(name)
        for port in ports:
            port.link.mav.param_value_send(
                name.encode(), value, ptype, len(params), params.index(name)
            )

    def _on_param_request_list(self, msg, port: Port) -> None:
        for name in self.v.params.names():
            self._param_value(name, [port])

    def _on_param_request_read(self, msg, port: Port) -> None:
        names = self.v.params.names()
        if msg.param_index >= 0:
            if msg.param_index < len(names):
                self._param_value(names[msg.param_index], [port])
            return
        name = _param_name(msg.param_id)
        if name in self.v.params:
            self._param_value(name, [port])

    def _on_param_set(self, msg, port: Port) -> None:
        """Both firmwares tell every link of a parameter set on one."""
        params = self.v.params
        name = _param_name(msg.param_id)
        if name not in params:
            return
        value = params.decode(name, msg.param_value, msg.param_type)
        if math.isfinite(value):
            params.set(name, value)
        self._param_value(name, self.v.ports)

    def _on_mission_set_current(self, msg, port: Port) -> None:
        if self.v.fc.mission.set_current(msg.seq):
            self.v.send_all(MSG_MISSION_CURRENT)


def _param_name(param_id) -> str:
    if isinstance(param_id, bytes):
        param_id = param_id.decode("ascii", "ignore")
    return param_id.split("\x00", 1)[0]
