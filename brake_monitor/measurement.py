# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Measurement: one named SI value, the interface between decoding and estimation.

Every frame source and decoder produces these; the estimator consumes them. Names carry the
unit where it is not obvious (SI: m/s, rad/s, fractions, Pa, rad; latitude and longitude stay
in degrees, temperatures in deg C; states 0.0 / 1.0, gears whole numbers). The J1939 SPN each
name comes from is given beside it (:mod:`brake_monitor.j1939.ingest` maps them).
"""

from typing import NamedTuple, Optional

#: Standard measurement names, in SPN table order.
MEASUREMENT_NAMES = (
    'wheel_speed_mps',  # SPN 84
    'nav_speed_mps',  # SPN 517
    'tacho_speed_mps',  # SPN 1624
    'engine_speed_rad_s',  # SPN 190
    'driver_demand_torque_fraction',  # SPN 512
    'actual_engine_torque_fraction',  # SPN 513
    'nominal_friction_torque_fraction',  # SPN 514 (EEC3)
    'engine_parasitic_loss_fraction',  # SPN 2978 (EEC3)
    'engine_reference_torque_nm',  # SPN 544
    'retarder_torque_fraction',  # SPN 520
    'retarder_reference_torque_nm',  # SPN 556
    'selected_gear',  # SPN 524
    'current_gear',  # SPN 523
    'gear_ratio',  # SPN 526
    'brake_switch',  # SPN 597
    'ebs_brake_switch',  # SPN 1121
    'brake_pedal_fraction',  # SPN 521
    'foundation_brake_in_use',  # SPN 2919
    'brake_temperature_warning',  # SPN 3839
    'parking_brake',  # SPN 70
    'clutch_switch',  # SPN 598
    'latitude_deg',  # SPN 584
    'longitude_deg',  # SPN 585
    'altitude_m',  # SPN 580
    'pitch_rad',  # SPN 583
    'compass_bearing_rad',  # SPN 165
    'ambient_temperature_c',  # SPN 171
    'barometric_pressure_pa',  # SPN 108
    'gross_combination_weight_kg',  # SPN 1760
    'powered_vehicle_weight_kg',  # SPN 1585
    'total_distance_m',  # SPN 917
    'tire_temperature_c',  # SPN 242
)
#: Prefix of the drum thermocouple measurements: ``drum_temperature_c.<group_or_drum>``
#: (proprietary PGNs from configuration).
DRUM_TEMPERATURE_PREFIX = 'drum_temperature_c.'


def measurement_names() -> list[str]:
    """Return the standard measurement names (proprietary ones come from configuration)."""
    return list(MEASUREMENT_NAMES)


class Measurement(NamedTuple):
    """One SI measurement from one source address, stamped with its frame's receive time."""

    timestamp: float
    name: str
    value: float
    source_address: Optional[int]
