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
      hold_s: 10.0                  # at most one change of gear advice per 10 s (issue 10)
      speak_force_fraction: 0.005   # speak on a descent when service brakes carry > 0.5 % of m g
      quiet_force_fraction: 0.002   # ... and fall silent below 0.2 % of m g
    diagnostics:
      period_s: 1.0
      stale_s: 0.5                  # STALE within 1 s of the last estimate (checked every 0.1 s)
    warning_temperature_c: 200.0    # warn 60 K below the 260 degC fade limit (chosen)
    status:
      hold_s: 10.0                  # a lower level only after 10 s lower
      hysteresis_c: 5.0
      check_period_s: 0.1
      no_speed_s: 10.0
    gearbox:
      tolerance_fraction: 0.05      # learned ratio 5 % off the configured one: WARN
      min_samples: 30               # 3 s of 10 Hz estimates in the gear
      min_speed_mps: 3.0
    max_speed:
      ceiling_mps: 25.0             # 90 km/h, the EU truck speed limiter
      step_mps: 0.25
    grade_sigma: 1.0                # status and gear advice on the grade 1 sigma towards level
    lookahead:                      # the road ahead (advice/lookahead.py)
      road_profile_file: ""         # e.g. "g4218.csv" (config/roads/); "" = current grade held
      step_m: 25.0
      period_s: 2.0
      bottom_rise_m: 10.0
      min_speed_kmh: 10.0
      speed_step_kmh: 5.0
      gnss_sigma_m: 5.0             # the simulated logger: 2 m Gauss-Markov + latency 0.15 s
      odometry_error_fraction: 0.02 # wheel speed within +-2 % (the simulated one reads 1.2 % high)
      max_offset_m: 50.0
      search_m: 200.0
