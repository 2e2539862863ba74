# The field truck of benchmarks/field_set.py (FIELD_SET.md): a truck that is NOT the package's
# default (config/vehicle.yaml, paper Table 2). Simulated with `--truth independent`: its
# engine friction, compression brake, road loads and two-node drums are its own
# (brake_monitor/sim/engine.py, roadload.py, thermal.py; values in field_set.py), and its drums,
# brake distribution, engine and mass differ from the defaults below. The estimator is NOT
# given this file in the benchmark (package defaults, or what `calibrate` fits).
# Gearbox, axle and tyres are the paper truck's (same driveline, other engine and trailer).
/**:
  ros__parameters:
    vehicle:
      name: "Field truck FT-44 (simulated): 6x4 tractor, tri-axle trailer, 44 t, 353 kW"
      mass_kg: 44000.0                  # defaults: 49,000
      rated_power_kw: 353.0             # defaults: 397 (a 10.8 l engine)
      max_torque_nm: 2300.0             # defaults: 2,500; EC1 SPN 544 reference torque
      max_speed_kmh: 90.0
      gear_ratios: [14.941, 11.611, 8.986, 6.987, 5.514, 4.318, 3.460, 2.689, 2.081, 1.618, 1.277, 1.000]
      final_drive_ratio: 4.11
      driveline_efficiency: 0.8
      tyre_rolling_radius_m: 0.5377
      drag_coefficient: 0.56            # defaults: 0.6 (cab side extenders, trailer skirts)
      frontal_area_m2: 9.4              # defaults: 8.5 (4.0 m high box trailer)
      engine_idle_rpm: 600.0
      engine_max_rpm: 2300.0            # defaults: 2,200
    drums:
      groups: ["steer", "drive", "trailer"]
      count: [2, 4, 6]
      mass_kg: [34.0, 52.0, 43.0]       # defaults: 38, 48, 48 (lighter 410 x 200 trailer drums)
      specific_heat_j_per_kg_k: [460.0, 460.0, 460.0]
      outer_area_m2: [0.27, 0.40, 0.32] # defaults: 0.30, 0.36, 0.36 (finned drive drums)
      # defaults: 0.143, 0.367, 0.490; this EBS gives the steer axle more, the trailer less
      brake_force_share: [0.190, 0.420, 0.390]
      fade_temperature_c: 260.0
