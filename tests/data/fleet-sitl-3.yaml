# Three copters flown at once by real ArduCopter SITL (tests/test_real_fleet.py,
# benchmarks/fleet_flights.py): 36 sensors in 600 m x 600 m, r = 30 m, three launch points at
# corners of the field, each copter back to its own; T = 100 s at 10 m/s keeps a sped-up flight
# short. The sensors (fleet-sitl.csv: uniform, numpy seed 15 of 80 tried) were picked so that
# the planned separation (at equal times from a common departure) is within 0.3 m of the closest
# approach of the routes themselves, for both fleets: the separation flown then hardly depends
# on when each copter departs or how much longer than planned it takes.
# Each copter is timed with its corners (mavplan.cornering): accel and jerk as the SITL flies
# (sitl/ardupilot/copter.parm WPNAV_ACCEL 500 cm/s², WPNAV_JERK 1 m/s³ by default), and the
# corner radius fitted to its flights of this plan (8 m: 0-5 % above their time; WPNAV_RADIUS 5 m).
name: fleet-sitl-3
origin: {lat_deg: 47.397742, lon_deg: 8.545594, alt_m: 488.0}
area_m: [-300.0, -300.0, 300.0, 300.0]
fleet:
- {id: a, start_m: [-300.0, -300.0], end_m: [-300.0, -300.0], v_max_m_s: 10.0, flight_time_s: 100.0, altitude_m: 20.0,
   accel_m_s2: 5.0, jerk_m_s3: 1.0, corner_radius_m: 8.0}
- {id: b, start_m: [300.0, -300.0], end_m: [300.0, -300.0], v_max_m_s: 10.0, flight_time_s: 100.0, altitude_m: 20.0,
   accel_m_s2: 5.0, jerk_m_s3: 1.0, corner_radius_m: 8.0}
- {id: c, start_m: [0.0, 300.0], end_m: [0.0, 300.0], v_max_m_s: 10.0, flight_time_s: 100.0, altitude_m: 20.0,
   accel_m_s2: 5.0, jerk_m_s3: 1.0, corner_radius_m: 8.0}
defaults: {radius_m: 30}
sensors: fleet-sitl.csv
