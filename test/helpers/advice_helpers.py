# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Steady-state Estimates and their energy balance, shared by the advice tests."""

import math

from brake_monitor.estimation.estimator import Estimate
from brake_monitor.physics.engine_brake import engine_brake_force_n
from brake_monitor.physics.resistances import air_density, air_drag_force, grade_force, \
    rolling_force


def estimate(config, grade=-0.06, speed=60.0 / 3.6, temps=(80.0, 90.0, 85.0), gear=10, **kw):
    """Return an Estimate at steady speed on ``grade`` with drum ``temps``."""
    values = {
        'timestamp': 100.0, 'distance_m': 2000.0, 'speed_mps': speed, 'acceleration_mps2': 0.0,
        'grade': grade, 'grade_std': 0.0, 'altitude_m': 1500.0, 'altitude_std_m': 1.0,
        'grade_outage': False, 'group_names': config.drums.names,
        'drum_temperature_c': tuple(temps), 'drum_temperature_std_c': (5.0, 5.0, 5.0),
        'drum_initialised': True, 'ambient_c': 15.0, 'ambient_known': True,
        'air_density_kg_m3': air_density(15.0, 101.325), 'mass_kg': config.vehicle.mass_kg,
        'gear': gear, 'engine_speed_rpm': math.nan, 'engine_braking': True,
        'engine_brake_measured': False,
        'engine_brake_force_n': 0.0, 'engine_brake_in_range': True, 'retarder_force_n': 0.0,
        'braking': True, 'service_brake_force_n': 0.0, 'service_brake_power_w': 0.0,
        'drum_power_w': (0.0, 0.0, 0.0), 'force_std_n': 0.0}
    values.update(kw)
    return Estimate(**values)


def service_power_w(config, e, gear):
    """Energy balance at a = 0 (Eq. 2, 6, 13): service-brake power in ``gear`` (W)."""
    m, v = e.mass_kg, e.speed_mps
    need = (-grade_force(m, e.grade) - rolling_force(m, v, e.grade, config.road)
            - air_drag_force(v, config.vehicle, e.air_density_kg_m3))
    f_eb = engine_brake_force_n(v, gear, config.vehicle).force_n
    return max(need - f_eb, 0.0) * v
