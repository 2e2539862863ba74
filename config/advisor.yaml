# advisor: drum temperature ahead, safe distance before fade, recommended gear.
advisor:
  ros__parameters:
    thermal_model: "paper"          # as the estimator's drum.thermal_model
    horizon_s: 300.0                # predicted drum temperature 5 min ahead
    max_distance_m: 100000.0        # a safe distance beyond 100 km is reported as unlimited
    min_speed_mps: 2.0
    confidence_sigma: 2.0           # conservative safe distance from T + 2 sigma
    frame_id: "base_link"
    hardware_id: "truck"
    gear:
      rpm_margin: 50.0
      hysteresis_fraction: 0.05
    diagnostics:
      period_s: 1.0
      stale_s: 2.0
    lookahead:                      # the road ahead (advice/lookahead.py)
      road_profile_file: ""         # e.g. "g4218.csv" (config/roads/); "" = current grade held
      warning_temperature_c: 200.0  # chosen: 60 K below drums.fade_temperature_c (260 = GSRS T_max)
      step_m: 25.0
      period_s: 2.0
      bottom_rise_m: 10.0
      min_speed_kmh: 10.0
      speed_step_kmh: 5.0
      gnss_sigma_m: 5.0             # the simulated logger: 2 m Gauss-Markov + latency 0.15 s
      odometry_error_fraction: 0.02 # wheel speed within +-2 % (the simulated one reads 1.2 % high)
      max_offset_m: 50.0
      search_m: 200.0
