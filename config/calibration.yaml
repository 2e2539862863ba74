# Model calibration: paper drum model (Eq. 10-11), GSRS coefficients, engine braking (Table 6)
# and the critical slope length analysis (Eq. 16-19, Table 8). Sources named per value;
# "chosen" marks values the paper does not state (reasons: docs/paper_comparison.md).
/**:
  ros__parameters:
    thermal:
      heat_fraction: 0.95                 # Eq. 11: 95 % of the friction heat enters the drum
      convection_h0_w_per_m2k: 5.224      # Eq. 10, read as h = h0 + h1 V exp(-decay V)
      convection_h1_per_kmh: 1.55         # Eq. 10, V in km/h (docs/paper_comparison.md)
      convection_decay_per_kmh: 0.002778  # Eq. 10: 2.778e-3 = 0.01 / 3.6, V in km/h
    radiation:                            # thermal_model paper_radiation only (issue 9)
      emissivity: 0.7                     # chosen: oxidised cast iron 0.6-0.8 (Incropera Table A.11)
      area_fraction: 0.6                  # chosen: outer surface that sees the open air
    two_node:                             # thermal_model two_node only (issue 9): drum + hub/wheel
      # hub (iron, ~20-35 kg) + the wheel disc it touches (22.5 in steel wheel ~33 kg) at
      # ~470 J/(kg K); dual wheels on drive and trailer axles. Chosen, per drums.groups
      hub_heat_capacity_j_per_k: [18000.0, 30000.0, 28000.0]
      # flange: cast iron k ~ 50 W/(m K) (Incropera Table A.1), pi x 0.33 m x 12 mm section over
      # ~50 mm (12 W/K) in series with the bolted contact: ~10 W/K. Chosen
      conductance_w_per_k: [10.0, 12.0, 12.0]
      hub_convection_factor: [0.5, 0.5, 0.5]    # chosen: hub + wheel shielded, ~half the drum's h A
      # iron/steel c_p 434 -> 559 J/(kg K) from 300 to 600 K (Incropera Table A.1, plain carbon
      # steel): +29 % over 300 K
      heat_capacity_slope_per_k: 0.0009
    parked_cooling:                       # issue 9: standstill, every thermal model (physics/parked_cooling.py)
      enabled: true                       # natural convection (Incropera Eq. 9.34) + radiation (radiation.*)
      max_speed_mps: 0.3                  # chosen: below the wheel-speed sensor's first pulses
      drum_diameter_m: 0.45               # chosen: outer diameter of a 16.5 x 7 in (419 mm bore) drum
      std_fraction: 0.25                  # chosen: Churchill & Chu scatter + wheel/hub shielding + wind
    gsrs:
      # Wyoming DOT update (WY-1901F, 2018) as in ../shared/models/gsrs.md; US units.
      k1_scale: 1.5
      k1_a_per_h: 1.1852
      k1_b_per_h_mph: 0.0331
      k2_a_hp_per_f: 0.1602
      k2_b_hp_per_f_mph: 0.0078
      drag_a_lb: 459.35
      drag_b_lb_per_mph2: 0.132
      engine_brake_hp: 63.3
      emergency_stop_f_per_lb_mph2: 0.000000311
      max_temperature_f: 500.0
    engine_brake:
      table6_2200_row: "extrapolated"     # the printed 2,200 rpm row is out of line (docs/paper_comparison.md)
    critical_length:
      mass_kg: 49000.0                    # paper: 49 t
      powers_kw: [245.0, 294.0, 343.0, 392.0]   # paper: 5, 6, 7, 8 kW/t at 49 t
      grades_percent: [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0]
      gear: 11                            # chosen: keeps the engine in Table 6 rows at 42-80 km/h
      initial_speed_kmh: 40.0             # chosen: lowest minimum allowable speed of Table 8
      final_speed_kmh: 80.0               # chosen: highest slope-bottom speed of Table 8
      speed_step_kmh: 1.0
      max_distance_m: 5000.0              # chosen: the paper's simulated road is 5 km long
      design_speed_kmh: 80                # Table 8 row: 50 -> 70 km/h (change 20 km/h)
      # Drag area C S = 0.6 x 8.5 = 5.1 m^2 comes from vehicle.yaml (chosen there).
    calibration:
      # x the engine braking force the estimator forms (Table 6 / ERC1); fitted to a truck by
      # brake-monitor calibrate (issue 9), 1.0 = the model as it is
      engine_brake_scale: 1.0
