# can_ingest: J1939 decoding (brake_monitor/j1939). Source addresses per J1939 (SAE J1939
# Digital Annex, ../shared/j1939/signals.md): 0 engine #1, 3 transmission #1, 11 brakes,
# 15 engine retarder, 238 tachograph.
can_ingest:
  ros__parameters:
    j1939:
      preferred_source:
        # Per measurement: use this sender while it delivers; the others only when it is silent.
        measurements: ["engine_speed_rad_s", "driver_demand_torque_fraction",
                       "actual_engine_torque_fraction", "engine_reference_torque_nm",
                       "wheel_speed_mps", "brake_switch", "clutch_switch", "parking_brake",
                       "selected_gear", "current_gear", "gear_ratio",
                       "retarder_torque_fraction", "retarder_reference_torque_nm",
                       "ebs_brake_switch", "brake_pedal_fraction", "foundation_brake_in_use",
                       "brake_temperature_warning", "ambient_temperature_c",
                       "barometric_pressure_pa", "tacho_speed_mps"]
        addresses: [0, 0, 0, 0,
                    0, 0, 0, 0,
                    3, 3, 3,
                    15, 15,
                    11, 11, 11,
                    11, 0,
                    0, 238]
      fallback_after_s: 1.0        # silence (frame time) before another sender is used ...
      fallback_periods: 3.0        # ... or this many PGN periods, whichever is longer
      bam_timeout_s: 0.75          # J1939-21 T1
      proprietary:
        # A thermocouple-to-CAN module on the test vehicle (chosen layout, not a standard):
        # Proprietary B PGN 0xFF10 (65296) from SA 0x80, one 16-bit drum temperature per
        # drum group (steer, drive, trailer as in vehicle.yaml), 0.03125 degC/bit, -273 degC
        # offset (the J1939 temperature scaling of SPN 171), J1939 error/not-available codes.
        enabled: true
        measurements: ["drum_temperature_c.steer", "drum_temperature_c.drive",
                       "drum_temperature_c.trailer"]
        units: ["degC", "degC", "degC"]
        pgn: [65296, 65296, 65296]
        source_address: [128, 128, 128]
        start_bit: [0, 16, 32]
        length_bits: [16, 16, 16]
        scale: [0.03125, 0.03125, 0.03125]
        offset: [-273.0, -273.0, -273.0]
        minimum: [-273.0, -273.0, -273.0]
        maximum: [1734.96875, 1734.96875, 1734.96875]
        encoding: ["j1939", "j1939", "j1939"]
