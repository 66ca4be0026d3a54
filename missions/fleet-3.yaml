# A fleet example: three copters flying at once from launch points 30 m apart, each
# returning to its own; 36 sensors in 1.2 km x 1.2 km, r = 50 m. Planned together, each sensor
# is collected by one copter; the copters fly in altitude layers (--layer-m, default 10 m).
name: fleet-3
origin: {lat_deg: 47.397742, lon_deg: 8.545594, alt_m: 488.0}
area_m: [-600.0, -600.0, 600.0, 600.0]
fleet:
- {id: a, start_m: [-600.0, -600.0], end_m: [-600.0, -600.0], v_max_m_s: 10.0, flight_time_s: 300.0, altitude_m: 40.0}
- {id: b, start_m: [-570.0, -600.0], end_m: [-570.0, -600.0], v_max_m_s: 10.0, flight_time_s: 300.0, altitude_m: 40.0}
- {id: c, start_m: [-540.0, -600.0], end_m: [-540.0, -600.0], v_max_m_s: 10.0, flight_time_s: 300.0, altitude_m: 40.0}
defaults: {radius_m: 50}
sensors:
- {id: 's1', x_m: -95.5, y_m: 511.0}
- {id: 's2', x_m: -271.4, y_m: -527.9}
- {id: 's3', x_m: -227.3, y_m: 261.8}
- {id: 's4', x_m: 337.2, y_m: 46.4}
- {id: 's5', x_m: -226.0, y_m: 499.6}
- {id: 's6', x_m: 513.7, y_m: -76.2}
- {id: 's7', x_m: -108.4, y_m: 135.9}
- {id: 's8', x_m: 256.3, y_m: 144.1}
- {id: 's9', x_m: -80.4, y_m: -69.7}
- {id: 's10', x_m: 175.2, y_m: 501.4}
- {id: 's11', x_m: -542.5, y_m: -492.4}
- {id: 's12', x_m: 313.9, y_m: -48.4}
- {id: 's13', x_m: 332.6, y_m: 47.3}
- {id: 's14', x_m: -45.8, y_m: 545.0}
- {id: 's15', x_m: -157.9, y_m: 176.4}
- {id: 's16', x_m: 52.2, y_m: -466.8}
- {id: 's17', x_m: -398.9, y_m: 380.6}
- {id: 's18', x_m: 27.2, y_m: 214.7}
- {id: 's19', x_m: -55.3, y_m: 419.8}
- {id: 's20', x_m: 422.4, y_m: -83.4}
- {id: 's21', x_m: -445.0, y_m: 397.1}
- {id: 's22', x_m: -1.2, y_m: 68.0}
- {id: 's23', x_m: 9.9, y_m: -555.8}
- {id: 's24', x_m: 15.4, y_m: -484.9}
- {id: 's25', x_m: -524.7, y_m: 392.9}
- {id: 's26', x_m: -429.1, y_m: 265.8}
- {id: 's27', x_m: -72.8, y_m: 3.3}
- {id: 's28', x_m: 9.8, y_m: -399.3}
- {id: 's29', x_m: -523.4, y_m: 165.5}
- {id: 's30', x_m: -476.7, y_m: -522.0}
- {id: 's31', x_m: -545.5, y_m: 124.1}
- {id: 's32', x_m: 534.7, y_m: 48.8}
- {id: 's33', x_m: -581.5, y_m: 96.6}
- {id: 's34', x_m: -26.3, y_m: 225.1}
- {id: 's35', x_m: -458.4, y_m: 208.8}
- {id: 's36', x_m: 518.3, y_m: -338.3}
