"""Built-in MAVLink vehicle (PX4 or ArduPilot flavour) for dry runs and tests.

``SimVehicle`` runs it in a background thread; ``free_udp_port`` picks a port for a test. It
is the other side of the link from ``mavplan.vehicle`` and never imports it.

The vehicle (one thread, its links and clock)
    vehicle.py        SimVehicle: life cycle, links (a second one as PX4 SITL's GCS port), loop
    link.py           a pymavlink connection with injected packet loss
    telemetry.py      what streams on each link, how often, each message's fields
    incoming.py       answers to what the ground sends; commands.py the COMMAND_LONG/INT ones
    mission_server.py the mission protocol (upload, download, clear) and what each firmware stores
The flight controller (simulated time, local ENU metres)
    flight.py         FlightController: arming, modes, commands, stepping
    mission_runner.py running the mission items; rtl.py return to launch
    land_detector.py  landed state and the disarms after it
    tasks.py          the primitive tasks; airframes.py how a multirotor and a fixed wing fly them
    dynamics.py       point-mass models and guidance laws
    air.py            the wind and gusts it flies in, as ArduPilot SITL blows them
    wind_estimate.py  the autopilot's own wind estimate (WIND, WIND_COV)
The firmware's face
    autopilots.py     Flavour: modes, speeds, navigation and text quirks of each firmware
    param_tables.py   each firmware's parameters; params.py the store and its wire encoding
"""

from mavplan.sim.link import free_udp_port, parse_url
from mavplan.sim.vehicle import DEFAULT_URL, SimStatus, SimVehicle, parse_home

__all__ = [
    "DEFAULT_URL",
    "SimStatus",
    "SimVehicle",
    "free_udp_port",
    "parse_home",
    "parse_url",
]
