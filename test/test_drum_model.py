# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Paper drum temperature model (Eq. 7-11), service-brake power and the critical grade i0."""

import math

from brake_monitor.physics import drum_model as dm
from brake_monitor.physics.engine_brake import engine_brake_force_n
from brake_monitor.physics.resistances import air_density, air_drag_force, grade_force, \
    rolling_force
from helpers.numerics import rk4
import numpy as np
import pytest


@pytest.fixture(scope='module')
def model(config):
    return dm.PaperDrumModel(config)


def test_eq10_reading(model, config):
    # Eq. 10 read as h = 5.224 + 1.55 V exp(-2.778e-3 V), V in km/h (config/calibration.yaml).
    assert model.convection_coefficient(0.0) == pytest.approx(5.224)
    v = 60.0
    assert model.convection_coefficient(v / 3.6) == pytest.approx(
        5.224 + 1.55 * v * math.exp(-2.778e-3 * v), rel=1e-12)
    assert config.thermal.heat_fraction == 0.95  # Eq. 11


def test_rate_is_the_heat_balance(model, config):
    g = config.drums.groups[1]
    temp, power, speed, amb = 150.0, 8000.0, 15.0, 10.0
    h = model.convection_coefficient(speed)
    expected = (0.95 * power - h * g.outer_area_m2 * (temp - amb)) / (
        g.mass_kg * g.specific_heat_j_per_kg_k)
    assert model.temperature_rate(temp, power, speed, amb, g) == pytest.approx(expected)


def test_step_is_exact_solution(model, config):
    g = config.drums.groups[2]
    temp0, power, speed, amb, dt = 60.0, 12000.0, 16.0, 15.0, 300.0
    exact = model.step(temp0, power, speed, amb, dt, g)
    numeric = rk4(lambda t: model.temperature_rate(t, power, speed, amb, g), temp0, dt, 3000)
    assert exact == pytest.approx(numeric, rel=1e-9)
    # Semigroup: two half steps equal one step.
    half = model.step(model.step(temp0, power, speed, amb, dt / 2, g), power, speed, amb,
                      dt / 2, g)
    assert half == pytest.approx(exact, rel=1e-12)
    # Eq. 11 form: T = (T0 - T_ss) exp(-h A L / (m c V)) + T_ss with L = V dt.
    h = model.convection_coefficient(speed)
    t_ss = amb + 0.95 * power / (h * g.outer_area_m2)
    length = speed * dt
    eq11 = (temp0 - t_ss) * math.exp(-h * g.outer_area_m2 * length / (
        g.mass_kg * g.specific_heat_j_per_kg_k * speed)) + t_ss
    assert exact == pytest.approx(eq11, rel=1e-12)


def test_rate_coefficients_and_transition(model, config):
    g = config.drums.groups[0]
    a, t_ss = model.rate_coefficients(5000.0, 20.0, 5.0, g)
    assert model.temperature_rate(t_ss, 5000.0, 20.0, 5.0, g) == pytest.approx(0.0, abs=1e-12)
    f, u = model.transition(5000.0, 20.0, 5.0, 2.0, g)
    assert f == pytest.approx(math.exp(-2.0 * a))
    assert f * 80.0 + u == pytest.approx(model.step(80.0, 5000.0, 20.0, 5.0, 2.0, g))
    gain = model.power_gain_k_per_w(20.0, g)
    assert model.rate_coefficients(6000.0, 20.0, 5.0, g)[1] - t_ss == pytest.approx(
        1000.0 * gain)


def test_cooling_decays_to_ambient(model, config):
    g = config.drums.groups[1]
    temps = [model.step(300.0, 0.0, 20.0, 10.0, dt, g) for dt in (0.0, 600.0, 3600.0, 1e6)]
    assert temps[0] == 300.0 and temps[1] > temps[2] > temps[3]
    assert temps[3] == pytest.approx(10.0, abs=1e-6)
    # Standing still: natural convection only (h0), slower than at speed.
    assert model.step(300.0, 0.0, 0.0, 10.0, 600.0, g) > temps[1]


def test_vectorised_over_groups_and_drums(model, config):
    drums = config.drums
    temps = np.array([100.0, 120.0, 90.0])
    power = np.array([3000.0, 4000.0, 3500.0])
    vec = model.step(temps, power, 18.0, 20.0, 10.0)
    each = [model.step(temps[i], power[i], 18.0, 20.0, 10.0, g)
            for i, g in enumerate(drums.groups)]
    np.testing.assert_allclose(vec, each, rtol=1e-14)
    per_drum = dm.per_drum_groups(drums)
    assert len(per_drum) == sum(g.count for g in drums.groups) == 12
    rate = model.temperature_rate(np.full(12, 50.0), np.full(12, 1000.0), 18.0, 20.0,
                                  per_drum)
    assert rate.shape == (12,)


def test_convected_heat_matches_quadrature(model, config):
    g = config.drums.groups[1]
    temp0, power, speed, amb, dt = 200.0, 2000.0, 12.0, 20.0, 900.0
    n = 20000
    times = np.linspace(0.0, dt, n + 1)
    temps = model.step(temp0, power, speed, amb, times, g)
    h_a = model.convection_coefficient(speed) * g.outer_area_m2
    quad = np.trapezoid(h_a * (temps - amb), times)
    assert model.convected_heat_j(temp0, power, speed, amb, dt, g) == pytest.approx(
        quad, rel=1e-7)


def test_service_brake_power_heating_and_cooling(config):
    v, road = config.vehicle, config.road
    rho = air_density(road=road)
    speed, gear = 60.0 / 3.6, 12
    f_eb = engine_brake_force_n(speed, gear, v).force_n
    i0 = dm.critical_grade(v, road, speed, gear, rho)
    assert -0.05 < i0 < 0.0
    # At the critical grade the engine brake and resistances hold the truck.
    balance = (-grade_force(v.mass_kg, i0, road) - rolling_force(v.mass_kg, speed, i0, road)
               - air_drag_force(speed, v, rho) - f_eb)
    assert abs(balance) < 1e-6 * v.mass_kg
    # Above i0 (steeper): heating; below: no service braking (cooling).
    steep = i0 - 0.02
    p = dm.service_brake_power_w(v, road, speed, 0.0, steep, f_eb, air_density=rho)
    expected = (-grade_force(v.mass_kg, steep, road) - rolling_force(v.mass_kg, speed, steep, road)
                - air_drag_force(speed, v, rho) - f_eb) * speed
    assert p == pytest.approx(expected, rel=1e-12) and p > 0
    assert dm.service_brake_power_w(v, road, speed, 0.0, i0 + 0.005, f_eb, air_density=rho) \
        == 0.0
    # A retarder or deceleration takes load off the brakes.
    assert dm.service_brake_power_w(v, road, speed, 0.0, steep, f_eb, 2000.0, rho) == \
        pytest.approx(p - 2000.0 * speed)
    assert dm.service_brake_power_w(v, road, speed, -0.1, steep, f_eb, air_density=rho) > p


def test_critical_grade_steeper_in_lower_gear(config):
    v, road = config.vehicle, config.road
    speed = 50.0 / 3.6
    assert dm.critical_grade(v, road, speed, 10) < dm.critical_grade(v, road, speed, 12)


def test_power_split(config):
    drums = config.drums
    per = dm.drum_power_split_w(100000.0, drums)
    counts = np.array([g.count for g in drums.groups])
    assert np.sum(per * counts) == pytest.approx(100000.0)
    for g, p in zip(drums.groups, per):
        assert p == pytest.approx(100000.0 * g.brake_force_share / g.count)
    assert dm.drum_power_split_w(np.array([1.0, 2.0]), drums).shape == (2, 3)
