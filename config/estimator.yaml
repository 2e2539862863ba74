# estimator: road grade and drum temperatures from the vehicle's measurements (Kalman filters).
# One estimate per speed sample (CCVS, 10 Hz), stamped with that sample's time.
estimator:
  ros__parameters:
    speed_measurement: "wheel_speed_mps"   # CCVS SPN 84; nav_speed_mps | tacho_speed_mps
    acceleration_window_s: 1.0             # a = speed difference over 1 s (10 samples)
    input_timeout_s: 2.5                   # 10 Hz .. 1 Hz PGNs
    fuel_cut_demand_fraction: 0.02         # SPN 512 <= 2 %: fuel cut, engine braking
    retarder_location: "engine"            # ERC1 of SA 0x0F = engine braking; "driveline": 0x10
    reorder_window_s: 0.5                  # node: time-order measurements from many topics
    input_batch: true                      # node: vehicle/measurements (one stream) not vehicle/*
    frame_id: "base_link"
    profile_frame_id: "road_profile"
    hardware_id: "truck"
    diagnostics:
      period_s: 1.0
      stale_s: 2.0
    grade:
      use_altitude: true
      use_pitch: true
      altitude_std_m: 2.0                  # GNSS altitude through VDS (0.125 m/bit)
      pitch_std_rad: 0.01                  # body pitch and sensor bias, ~1 % grade
      change_std_per_sqrt_km: 0.03         # expressway grades change a few % per km
      max_std: 0.06                        # spread of road grades (+-6 %, 1 sigma)
      initial_covariance: [100.0, 0.0, 0.0, 0.0025]   # 10 m, 5 % grade
      gate_sigma: 5.0
      reset_after_rejections: 5
      outage_s: 3.0
      use_force_balance: true              # issue 9: grade and mass from the force balance
      force_balance:
        period_s: 1.0                      # one window: acceleration over 1 s
        bias_std: 0.003                    # torque 3 %, resistance 20 %, mass 5 %: ~0.3 %
        bias_distance_m: 50000.0           # persists over a trip (rolling law, torque scale)
        min_speed_mps: 5.0
        max_accel_mps2: 1.5
        speed_std_mps: 0.02                # CCVS 1/256 km/h, jitter
        settle_s: 1.5                      # after a shift, clutch or brake release
      rotating_mass_factor: 1.04           # 3-5 % of m in top gears
      mass_change_std_per_sqrt_km: 0.001
      use_cvw: true                        # CVW SPN 1760 when plausible
      mass_cvw_std_fraction: 0.03          # an EBS estimate: a few %
      mass_cvw_range: [0.3, 1.5]           # x vehicle.mass_kg
      altitude_bias_std_m: 4.0             # GNSS vertical error, Gauss-Markov
      altitude_bias_distance_m: 2000.0     # ~2 min at 60 km/h
      force_balance.white_fraction: 0.3    # torque/resistance errors mostly persist (bias)
      force_balance.torque_resolution_fraction: 0.01   # SPN 513/514: 1 %/bit of SPN 544
      force_balance.reset_after_rejections: 3   # 3 windows (3 s) against the state: a step
      force_balance.max_evidence_fraction: 0.5  # evidence below half the alarm: grade error
      profile.use: true                    # a loaded road profile's grade as a measurement
      profile.file: ""                     # .csv/.gpx road file; "" none (or set_road_profile)
      profile.grade_std: 0.001             # surveyed profile: ~0.1 % grade
      profile.period_m: 25.0               # profile errors correlate along the road
      profile.max_chainage_std_m: 30.0
    service_brake:                         # issue 9: service-brake force from the pedal
      use_pedal: false                     # opt-in (issue 9): see service_brake.py, the report
      pedal_threshold_fraction: 0.045      # push-out 36 kPa of 800 kPa (20-50 kPa typical)
      lag_s: 0.3                           # chamber fill (FMVSS 121: 60 psi within 0.45 s)
      gain_prior_n: 0.0                    # 0: mass x full_pedal_decel / (1 - threshold)
      full_pedal_decel_mps2: 6.0           # UNECE R13 N3 >= 5.0 m/s^2, with margin
      gain_prior_std_fraction: 0.3
      gain_change_std_per_sqrt_km: 0.05    # fade: -15 % over a hot 7 km descent
      learned_std_fraction: 0.05           # the pedal force replaces the balance below 5 %
      pedal_resolution_fraction: 0.004     # SPN 521: 0.4 %/bit
      white_fraction: 0.05                 # chamber dynamics, drum spread
      white_time_s: 2.0
      threshold_std_fraction: 0.01         # +-10 kPa of 800 (the 20-50 kPa range at 2 sigma)
    drum:
      thermal_model: "paper"
      initial_temperature_std_c: [10.0, 10.0, 10.0]   # one per drums.groups
      initial_offset_c: 0.0                # cold drums: ambient at start
      mass_std_fraction: 0.05
      engine_brake_std_fraction: 0.1       # paper: 5.84 % vs TruckSim, 7-9 % vs literature
      retarder_std_fraction: 0.1
      resistance_std_fraction: 0.2
      acceleration_std_mps2: 0.05
      force_error_time_constant_s: 300.0
      share_std_fraction: [0.2, 0.2, 0.2]  # force share, heat capacity, heat fraction per group
      bias_drift_per_sqrt_h: 0.02          # share and cooling errors drift slowly
      convection_std_fraction: 0.35        # radiation (5-10 %) is not in Eq. 9; an uncalibrated
                                           # truck's cooling (hubs, airflow): calibrate fits 1.5-1.8 x
      temperature_noise_c_per_sqrt_s: 0.05
      use_thermocouples: true
      thermocouple_std_c: 3.0
      drum_spread_std_fraction: 0.06       # +-10 % uniform brake factor spread: 5.8 %
      gate_sigma: 8.0
      require_brake_switch: true
      offset_common_std_fraction: 0.002    # offsets of a group's sensors average zero
      thermocouple_lag_s: 4.0              # sheathed thermocouple on a drum: a few s (0 = off)
      model_force_std_fraction: 0.1        # issue 9: an uncalibrated truck's heat input, 10 %
    engine_torque:                         # issue 9: engine torque as the bus reports it
      use_eec3: true                       # EEC3 SPN 514 friction where received
      friction_nm: [40.0, 40.0, 15.0]      # T_f = c0 + c1 u + c2 u^2, u = rpm/1000: 110 N m
                                           # at 1,200 rpm, 180 at 2,000 (13 l, FMEP 1-1.6 bar)
      friction_std_fraction: 0.3           # uncalibrated; calibrate fits friction_nm
      reported_std_fraction: 0.03          # ECU torque estimate: a few % of SPN 544
      without_retarder: "table6"           # no engine-retarder ERC1: Table 6 as the paper
      add_parasitic_losses: true           # SPN 2978 reported apart from 514 (sim/engine.py)
    thermocouples:
      # test-rig drum thermocouples (sensor_msgs/msg/Temperature), with or without leading /
      topic_pattern: "test_rig/drum_temperature/<group>_<k>"
      subscribe: false                     # node: also subscribe to these topics
    drum_state:                            # issue 9: drums that survive restarts
      file: ""                             # JSON state file; empty: off
      period_s: 60.0                       # node: written every minute and at shutdown
      max_age_s: 172800.0                  # 48 h: older states are refused (prior used)
      warm_prior_offset_c: 15.0            # moving at the start: ambient + 15 K (most drives
      warm_prior_std_c: 48.0               # start after a stop) +- 48 K: 2 sigma up to +111 K
      cold_max_speed_mps: 0.5              # first speed <= 1.8 km/h: parked, cold prior
