# estimator: physical plausibility of every measurement before it is used (issue 8).
# [minimum, maximum, max_rate] in the measurement's SI unit, max_rate per second (0 = none);
# a value outside, NaN/inf, or changing faster than max_rate since the last accepted value is
# dropped and counted per signal (diagnostics, replay summary).
estimator:
  ros__parameters:
    plausibility:
      wheel_speed_mps: [0.0, 45.0, 5.0]           # 162 km/h; +-5 m/s^2 (speed jumps)
      nav_speed_mps: [0.0, 45.0, 5.0]
      tacho_speed_mps: [0.0, 45.0, 5.0]
      engine_speed_rad_s: [0.0, 420.0, 0.0]       # 0..4,000 rpm
      driver_demand_torque_fraction: [-1.25, 1.25, 0.0]
      actual_engine_torque_fraction: [-1.25, 1.25, 0.0]
      nominal_friction_torque_fraction: [0.0, 1.25, 0.0]   # EEC3 SPN 514: friction >= 0
      engine_parasitic_loss_fraction: [0.0, 1.25, 0.0]     # EEC3 SPN 2978
      engine_reference_torque_nm: [100.0, 10000.0, 0.0]
      retarder_torque_fraction: [-1.25, 1.25, 0.0]
      retarder_reference_torque_nm: [0.0, 20000.0, 0.0]
      selected_gear: [-125.0, 125.0, 0.0]         # gear_at keeps only the gearbox's 1..N
      current_gear: [-125.0, 125.0, 0.0]
      gear_ratio: [0.0, 65.0, 0.0]
      brake_switch: [0.0, 1.0, 0.0]
      ebs_brake_switch: [0.0, 1.0, 0.0]
      brake_pedal_fraction: [0.0, 1.0, 0.0]
      foundation_brake_in_use: [0.0, 1.0, 0.0]
      brake_temperature_warning: [0.0, 1.0, 0.0]
      parking_brake: [0.0, 1.0, 0.0]
      clutch_switch: [0.0, 1.0, 0.0]
      latitude_deg: [-90.0, 90.0, 0.0]
      longitude_deg: [-180.0, 180.0, 0.0]
      altitude_m: [-500.0, 6000.0, 0.0]
      pitch_rad: [-0.3, 0.3, 0.0]                 # |grade| = |tan(pitch)| <= 31 %
      compass_bearing_rad: [0.0, 6.2832, 0.0]
      ambient_temperature_c: [-50.0, 60.0, 0.0]
      barometric_pressure_pa: [50000.0, 110000.0, 0.0]
      gross_combination_weight_kg: [3000.0, 1000000.0, 0.0]  # and <= mass_max_factor x vehicle
      powered_vehicle_weight_kg: [3000.0, 1000000.0, 0.0]
      total_distance_m: [0.0, 100000000000.0, 0.0]
      tire_temperature_c: [-50.0, 200.0, 0.0]
      drum_temperature_c: [-50.0, 900.0, 50.0]    # thermocouples; 50 K/s
      mass_max_factor: 1.5                        # x vehicle.mass_kg
      # brake switches off while the energy balance requires braking: CUSUM of the required
      # force above 0.75 sigma of its error; distrusted at 8 sigma s (until a switch says on)
      brake_switch_sigma: 0.75
      brake_switch_sigma_s: 8.0
