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
