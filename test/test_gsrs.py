# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""GSRS brake-temperature model against its formula (../shared/models/gsrs.md)."""

import math

from brake_monitor.analysis.energy import compare_thermal_models
from brake_monitor.physics import gsrs
from brake_monitor.physics.road_profile import RoadProfile
import numpy as np
import pytest


@pytest.fixture(scope='module')
def coeffs(config):
    return config.gsrs


def formula_tf(t0, tinf, w, theta, length, v):
    """Return T_f by the Wyoming-updated GSRS formula as written in gsrs.md (US units)."""
    k1 = 1.5 * (1.1852 + 0.0331 * v)
    k2 = 1.0 / (0.1602 + 0.0078 * v)
    f_drag = 459.35 + 0.132 * v ** 2
    hp_b = (w * theta - f_drag) * v / 375.0 - 63.3
    return t0 + (tinf - t0 + k2 * hp_b) * (1.0 - math.exp(-k1 * length / v))


def test_coefficients_are_wyoming(coeffs):
    # gsrs.md: Wyoming DOT update WY-1901F coefficients.
    assert (coeffs.k1_scale, coeffs.k1_a_per_h, coeffs.k1_b_per_h_mph) == (1.5, 1.1852, 0.0331)
    assert (coeffs.k2_a_hp_per_f, coeffs.k2_b_hp_per_f_mph) == (0.1602, 0.0078)
    assert (coeffs.drag_a_lb, coeffs.drag_b_lb_per_mph2, coeffs.engine_brake_hp) == \
        (459.35, 0.132, 63.3)
    assert coeffs.emergency_stop_f_per_lb_mph2 == 3.11e-7 and coeffs.max_temperature_f == 500.0


@pytest.mark.parametrize('w,theta,length,v', [(80000.0, 0.06, 5.0, 30.0),
                                              (60000.0, 0.04, 2.5, 45.0),
                                              (40000.0, 0.08, 1.0, 20.0)])
def test_closed_form_segment(coeffs, w, theta, length, v):
    got = gsrs.final_temperature_f(150.0, 90.0, w, theta, length, v, coeffs)
    assert got == pytest.approx(formula_tf(150.0, 90.0, w, theta, length, v), rel=1e-12)


def test_closed_form_solves_the_ode(coeffs):
    # dT/dt = K1 (T_inf + K2 HP_B - T), t in hours; integrate numerically for L / V hours.
    w, theta, length, v, t0, tinf = 75000.0, 0.05, 4.0, 35.0, 120.0, 80.0
    k1 = float(gsrs.k1_per_h(v, coeffs))
    hp_b = gsrs.brake_horsepower(w, theta, v, coeffs)
    target = tinf + float(gsrs.k2_f_per_hp(v, coeffs) * hp_b)
    hours, n = length / v, 20000
    h = hours / n
    t = t0
    for _ in range(n):
        k_1 = k1 * (target - t)
        k_2 = k1 * (target - (t + 0.5 * h * k_1))
        k_3 = k1 * (target - (t + 0.5 * h * k_2))
        k_4 = k1 * (target - (t + h * k_3))
        t += h / 6.0 * (k_1 + 2 * k_2 + 2 * k_3 + k_4)
    assert gsrs.final_temperature_f(t0, tinf, w, theta, length, v, coeffs) == pytest.approx(
        t, rel=1e-10)


def test_chained_segments(coeffs):
    segs = [(0.06, 2.0), (0.02, 1.5), (0.07, 3.0)]
    res = gsrs.check_descent(segs, 70000.0, 30.0, 150.0, 90.0, coeffs)
    t = 150.0
    for theta, length in segs:
        t = formula_tf(t, 90.0, 70000.0, theta, length, 30.0)
    assert res.final_temperature_f == pytest.approx(t, rel=1e-12)
    assert len(res.segment_temperatures_f) == 3
    # Splitting a grade in two pieces changes nothing (the ODE solution property).
    one = gsrs.check_descent([(0.06, 4.0)], 70000.0, 30.0, 150.0, 90.0, coeffs)
    two = gsrs.check_descent([(0.06, 1.3), (0.06, 2.7)], 70000.0, 30.0, 150.0, 90.0, coeffs)
    assert one.final_temperature_f == pytest.approx(two.final_temperature_f, rel=1e-12)
    assert res.emergency_stop_rise_f == pytest.approx(3.11e-7 * 70000.0 * 900.0)
    assert res.passes == (res.final_temperature_f + res.emergency_stop_rise_f <= 500.0)


def test_weight_specific_speed(coeffs):
    segs = [(0.06, 6.0)]
    w = 80000.0
    wss = gsrs.weight_specific_speed_mph(segs, w, 150.0, 90.0, coeffs)
    assert wss is not None and 5.0 <= wss < 80.0
    assert gsrs.check_descent(segs, w, wss, 150.0, 90.0, coeffs).passes
    assert not gsrs.check_descent(segs, w, wss + 1.0, 150.0, 90.0, coeffs).passes
    heavier = gsrs.weight_specific_speed_mph(segs, 100000.0, 150.0, 90.0, coeffs)
    assert heavier is None or heavier <= wss
    gentle = gsrs.weight_specific_speed_mph([(0.03, 6.0)], w, 150.0, 90.0, coeffs)
    assert gentle >= wss


def test_brake_hp_clamped_at_zero(coeffs):
    raw = gsrs.brake_horsepower(30000.0, 0.01, 30.0, coeffs, clamp=False)
    assert raw < 0
    assert gsrs.brake_horsepower(30000.0, 0.01, 30.0, coeffs) == 0.0


def test_drum_model_interface_matches_formula(config, coeffs):
    model = gsrs.GsrsDrumModel(config)
    assert model.drum_count == 12
    # Equal friction power at every drum = HP_B of the whole truck.
    w_lb, theta, v_mph, length_mi = 90000.0, 0.06, 30.0, 3.0
    hp_b = float(gsrs.brake_horsepower(w_lb, theta, v_mph, coeffs))
    per_drum_w = hp_b * gsrs.W_PER_HP / 12
    speed = v_mph / gsrs.MPH_PER_MPS
    dt = length_mi * gsrs.M_PER_MILE / speed
    t0_c, amb_c = 60.0, 25.0
    got = model.step(t0_c, per_drum_w, speed, amb_c, dt, config.drums.groups[0])
    expected_f = formula_tf(float(gsrs.c_to_f(t0_c)), float(gsrs.c_to_f(amb_c)), w_lb, theta,
                            length_mi, v_mph)
    assert got == pytest.approx(float(gsrs.f_to_c(expected_f)), rel=1e-10)
    rate = model.temperature_rate(np.array([60.0, 70.0, 80.0]), np.full(3, per_drum_w), speed,
                                  amb_c)
    assert rate.shape == (3,) and rate[0] > rate[1] > rate[2]


def test_both_models_on_one_descent(config):
    profile = RoadProfile.from_grades(((3000.0, -0.05), (2000.0, -0.02), (3000.0, -0.06)))
    res = compare_thermal_models(config, profile, 60.0 / 3.6, 12, initial_temp_c=40.0,
                                 ambient_c=20.0)
    paper, other = res['paper_c'], res['gsrs_c']
    assert paper.shape == other.shape == (len(res['distance_m']), 3)
    assert res['distance_m'][-1] == pytest.approx(8000.0)
    # Same inputs: both heat on the steep segments, start at the same temperature.
    np.testing.assert_array_equal(paper[0], other[0])
    assert paper.max() > 100.0 and other.max() > 60.0
    assert np.isfinite(res['gsrs_native_final_c'])


def test_weight_specific_speed_of_a_road_profile(config):
    profile = RoadProfile.from_grades(((3000.0, -0.06), (2000.0, -0.02)))
    segs = gsrs.segments_to_us(profile)
    np.testing.assert_allclose(segs, [(0.06, 3000.0 / gsrs.M_PER_MILE),
                                      (0.02, 2000.0 / gsrs.M_PER_MILE)], rtol=1e-12)
    mass = config.vehicle.mass_kg
    kmh = gsrs.weight_specific_speed_si(profile, mass, 60.0, 25.0, config)
    mph = gsrs.weight_specific_speed_mph(segs, mass * gsrs.LB_PER_KG, float(gsrs.c_to_f(60.0)),
                                         float(gsrs.c_to_f(25.0)), config.gsrs, max_mph=130.0
                                         / 1.609344, step_mph=1.0 / 1.609344)
    assert kmh is not None and kmh == pytest.approx(mph * 1.609344)
