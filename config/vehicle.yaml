# Test vehicle of the paper, Table 2: HOWO T7 (ZZ4257W324HE1B) six-axle tractor-semitrailer,
# 49 t combination, MC13.54-50 engine 397 kW, HW25712XSTCL gearbox.
# Values the paper does not state are marked "chosen" with their source.
/**:
  ros__parameters:
    vehicle:
      name: "HOWO T7 ZZ4257W324HE1B, 49 t (paper Table 2)"
      mass_kg: 49000.0                  # full-load mass limit of the test (paper, Table 2 text)
      rated_power_kw: 397.0             # Table 2
      max_torque_nm: 2500.0             # Table 2
      max_speed_kmh: 101.0              # Table 2
      gear_ratios: [14.941, 11.611, 8.986, 6.987, 5.514, 4.318, 3.460, 2.689, 2.081, 1.618, 1.277, 1.000]  # Table 2
      final_drive_ratio: 4.11           # Table 2
      driveline_efficiency: 0.8         # Table 2
      tyre_rolling_radius_m: 0.5377     # Table 2 (537.7 mm)
      drag_coefficient: 0.6             # chosen: tractor-semitrailer with roof deflector, 0.55-0.70
      frontal_area_m2: 8.5              # chosen: 2.55 m width x ~3.9 m height x 0.85 fill
      engine_idle_rpm: 600.0            # chosen: typical MC13 idle
      engine_max_rpm: 2200.0            # upper end of the paper's fitted range (Table 6)
    drums:
      # Six axles: steer (2 drums), tandem drive (4), tri-axle trailer (6) = 12 drums.
      groups: ["steer", "drive", "trailer"]
      count: [2, 4, 6]
      # chosen: 410 mm steer drum ~38 kg, 420 x 220 mm drive/trailer drums ~48 kg (grey iron HT250)
      mass_kg: [38.0, 48.0, 48.0]
      specific_heat_j_per_kg_k: [460.0, 460.0, 460.0]   # grey cast iron, ~460 J/(kg K)
      outer_area_m2: [0.30, 0.36, 0.36]                 # chosen: pi x 0.46 m x 0.22 m + flange
      # chosen: proportional to static axle loads 7 / 18 / 24 t at 49 t
      brake_force_share: [0.143, 0.367, 0.490]
      fade_temperature_c: 260.0         # 500 deg F, the GSRS T_max (../shared/models/gsrs.md)
