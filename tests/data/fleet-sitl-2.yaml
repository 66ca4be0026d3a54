# Two copters flown at once by real PX4 SIH (tests/test_real_fleet.py,
# benchmarks/fleet_flights.py): 36 sensors in 600 m x 600 m, r = 30 m, two launch points at
# corners of the field, each copter back to its own; T = 100 s at 10 m/s keeps a sped-up flight
# short. The sensors (fleet-sitl.csv: uniform, numpy seed 15 of 80 tried) were picked so that
# the planned separation (at equal times from a common departure) is within 0.3 m of the closest
# approach of the routes themselves, for both fleets: the separation flown then hardly depends
# on when each copter departs or how much longer than planned it takes.
# Each copter is timed with its corners (mavplan.cornering): accel as the SIH flies (MPC_ACC_HOR
# 3 m/s²), jerk and corner radius fitted to its flights of this plan (1.5 m/s³, 0.2 m: 1-4 %
# above their time; MPC_JERK_AUTO 4 m/s³ and MPC_XY_TRAJ_P 0.5 of a 5 m acceptance radius
# alone gave 7-10 % too little: SIH's position control lags its setpoints).
name: fleet-sitl-2
origin: {lat_deg: 47.397742, lon_deg: 8.545594, alt_m: 488.0}
area_m: [-300.0, -300.0, 300.0, 300.0]
fleet:
- {id: a, start_m: [-300.0, -300.0], end_m: [-300.0, -300.0], v_max_m_s: 10.0, flight_time_s: 100.0, altitude_m: 20.0,
   accel_m_s2: 3.0, jerk_m_s3: 1.5, corner_radius_m: 0.2}
- {id: b, start_m: [300.0, -300.0], end_m: [300.0, -300.0], v_max_m_s: 10.0, flight_time_s: 100.0, altitude_m: 20.0,
   accel_m_s2: 3.0, jerk_m_s3: 1.5, corner_radius_m: 0.2}
defaults: {radius_m: 30}
sensors: fleet-sitl.csv
