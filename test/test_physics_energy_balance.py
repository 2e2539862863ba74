# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""The energy balance (paper Eq. 2, 6, 13, 16) by hand, for scalars and arrays."""

import math

from brake_monitor.errors import ConfigError
from brake_monitor.physics import drum_model as dm
from brake_monitor.physics.energy_balance import energy_balance
from brake_monitor.physics.engine_brake import engine_brake_force_n
import numpy as np
import pytest

G = 9.80665
M = 49000.0
RHO = 1.2


def test_level_road_at_rest_only_rolling_resistance(config):
    # V = 0, theta = 0: F_f = c0 m g (Eq. 3-4), no drag, no grade force.
    b = energy_balance(config.vehicle, config.road, M, 0.0, 0.0, air_density=RHO)
    assert b.grade_force_n == 0.0
    assert b.resistance_n == pytest.approx(0.0076 * M * G, rel=1e-12)
    assert b.net_force_n == pytest.approx(-0.0076 * M * G, rel=1e-12)
    assert all(type(x) is float for x in b)


def test_constant_speed_descent_is_grade_force_minus_resistances(config):
    veh = config.vehicle
    v, grade = 60.0 / 3.6, -0.05
    theta = math.atan(0.05)  # descent angle
    rolling = (0.0076 + 0.000056 * 60.0) * M * G * math.cos(theta)
    drag = 0.5 * veh.drag_coefficient * veh.frontal_area_m2 * RHO * v * v
    b = energy_balance(veh, config.road, M, v, grade, air_density=RHO)
    assert b.grade_force_n == pytest.approx(-M * G * math.sin(theta), rel=1e-12)
    assert b.resistance_n == pytest.approx(rolling + drag, rel=1e-12)
    assert b.net_force_n == pytest.approx(M * G * math.sin(theta) - rolling - drag, rel=1e-12)
    assert b.net_force_n > 0  # 5 % is steep enough to need braking


def test_engine_brake_retarder_and_inertia_take_their_share(config):
    veh, road = config.vehicle, config.road
    v, grade = 15.0, -0.06
    free = energy_balance(veh, road, M, v, grade, air_density=RHO).net_force_n
    b = energy_balance(veh, road, M, v, grade, accel_mps2=0.2, engine_brake_force_n=8000.0,
                       retarder_force_n=3000.0, air_density=RHO)
    assert b.net_force_n == pytest.approx(free - 8000.0 - 3000.0 - M * 0.2, rel=1e-12)
    # Decelerating (a < 0) asks more of the brakes.
    slowing = energy_balance(veh, road, M, v, grade, accel_mps2=-0.3, air_density=RHO)
    assert slowing.net_force_n == pytest.approx(free + M * 0.3, rel=1e-12)


def test_uphill_net_force_is_negative(config):
    b = energy_balance(config.vehicle, config.road, M, 10.0, 0.04, air_density=RHO)
    assert b.grade_force_n > 0
    assert b.net_force_n == pytest.approx(-b.grade_force_n - b.resistance_n, rel=1e-15)
    assert b.net_force_n < 0


def test_arrays_broadcast_and_match_scalar_calls(config):
    veh, road = config.vehicle, config.road
    speeds = np.array([0.0, 10.0, 20.0, 25.0])
    grades = np.array([0.0, -0.03, -0.08, 0.02])
    f_eb = [0.0, 5000.0, 12000.0, 0.0]  # a list is accepted too
    accel = np.array([0.0, 0.1, -0.2, 0.05])
    b = energy_balance(veh, road, M, speeds, grades, accel, f_eb, 1000.0, RHO)
    for part in b:
        assert isinstance(part, np.ndarray) and part.shape == (4,)
    for i in range(4):
        one = energy_balance(veh, road, M, float(speeds[i]), float(grades[i]), float(accel[i]),
                             f_eb[i], 1000.0, RHO)
        np.testing.assert_allclose([b.grade_force_n[i], b.resistance_n[i], b.net_force_n[i]],
                                   list(one), rtol=1e-15, atol=1e-9)
    # One grade for a range of speeds (critical length): drag grows with V^2.
    over_speed = energy_balance(veh, road, M, speeds, -0.05, air_density=RHO)
    assert np.all(np.diff(over_speed.resistance_n) > 0)
    assert np.all(np.diff(over_speed.net_force_n) < 0)


def test_default_air_density_is_the_roads(config):
    from brake_monitor.physics.resistances import air_density
    road = config.road
    default = energy_balance(config.vehicle, road, M, 20.0, -0.04)
    given = energy_balance(config.vehicle, road, M, 20.0, -0.04,
                           air_density=air_density(road=road))
    assert default == given


def test_grade_outside_road_limit_is_a_config_error(config):
    with pytest.raises(ConfigError, match='grade'):
        energy_balance(config.vehicle, config.road, M, 10.0, -0.5, air_density=RHO)


def test_net_force_vanishes_at_the_critical_grade(config):
    # drum_model.critical_grade solves the same balance in closed form (a = 0, engine only).
    veh, road = config.vehicle, config.road
    speeds = np.array([40.0, 60.0, 80.0]) / 3.6
    gear = 12
    f_eb = engine_brake_force_n(speeds, gear, veh).force_n
    i0 = dm.critical_grade(veh, road, speeds, gear, RHO)
    b = energy_balance(veh, road, veh.mass_kg, speeds, i0, engine_brake_force_n=f_eb,
                       air_density=RHO)
    np.testing.assert_allclose(b.net_force_n, 0.0, atol=1e-6 * veh.mass_kg)


def test_service_brake_force_is_the_net_force_clipped(config):
    veh, road = config.vehicle, config.road
    grades = np.array([0.0, -0.02, -0.06, -0.1])
    net = energy_balance(veh, road, veh.mass_kg, 18.0, grades, engine_brake_force_n=6000.0,
                         air_density=RHO).net_force_n
    assert np.any(net < 0) and np.any(net > 0)
    force = dm.service_brake_force_n(veh, road, 18.0, 0.0, grades, 6000.0, air_density=RHO)
    np.testing.assert_array_equal(force, np.maximum(net, 0.0))
    power = dm.service_brake_power_w(veh, road, 18.0, 0.0, grades, 6000.0, air_density=RHO)
    np.testing.assert_array_equal(power, np.maximum(net, 0.0) * 18.0)
