# Road and ambient defaults, used when the vehicle bus does not report them.
/**:
  ros__parameters:
    road:
      ambient_temperature_c: 20.0
      ambient_pressure_kpa: 101.325
      rolling_resistance_c0: 0.0076              # Eq. 4: f = 0.0076 + 0.000056 V (V in km/h)
      rolling_resistance_c1_per_kmh: 0.000056    # Eq. 4
      max_abs_grade: 0.30                        # a grade beyond +-30 % is refused
