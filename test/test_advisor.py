# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Advisor: safe distance against the model's exact solution, predicted temperature, gear."""

import dataclasses
import math

from brake_monitor.advice.advisor import Advisor, AdvisorSettings, time_to_reach_s
from brake_monitor.errors import ConfigError
from brake_monitor.physics.drum_model import drum_power_split_w, PaperDrumModel
from brake_monitor.physics.engine_brake import engine_brake_force_n, engine_speed_rpm
from brake_monitor.settings.files import load_parameters
from helpers.advice_helpers import estimate, service_power_w
import numpy as np
import pytest


def test_required_force_is_the_balance_at_constant_speed(config):
    """Required force: m g sin(phi) - f m g cos(phi) - F_w (Eq. 2, 13); grade clipped."""
    advisor = Advisor(config)
    e = estimate(config, grade=-0.07)
    m, v, phi = e.mass_kg, e.speed_mps, math.atan(0.07)
    f = 0.0076 + 0.000056 * v * 3.6
    drag = 0.5 * config.vehicle.drag_coefficient * config.vehicle.frontal_area_m2 * \
        e.air_density_kg_m3 * v * v
    expected = m * 9.80665 * (math.sin(phi) - f * math.cos(phi)) - drag
    assert advisor.required_force_n(e) == pytest.approx(expected, rel=1e-12)
    limit = config.road.max_abs_grade
    beyond = advisor.required_force_n(estimate(config, grade=-(limit + 0.05)))
    assert beyond == advisor.required_force_n(estimate(config, grade=-limit))


def test_safe_distance_falls_as_the_grade_steepens(config):
    """Steeper descents heat faster: the safe distance decreases strictly with the grade."""
    advisor = Advisor(config)
    distances = [advisor.advise(estimate(config, grade=g)).safe_distance_m
                 for g in (-0.06, -0.07, -0.08, -0.09, -0.10)]
    assert all(math.isfinite(d) for d in distances)
    assert all(b < a for a, b in zip(distances, distances[1:]))


def test_safe_distance_is_where_the_exact_solution_reaches_fade(config):
    """Driving the safe distance with the model's step (Eq. 11) lands the hottest on fade."""
    advisor = Advisor(config)
    e = estimate(config, grade=-0.07)
    advice = advisor.advise(e)
    power = drum_power_split_w(service_power_w(config, e, e.gear), config.drums)
    model = PaperDrumModel(config)
    t = advice.safe_distance_m / e.speed_mps
    at_fade = model.step(np.array(e.drum_temperature_c), power, e.speed_mps, 15.0, t)
    hottest = config.drums.names.index(advice.hottest_group)
    assert at_fade[hottest] == pytest.approx(config.drums.fade_temperature_c, abs=1e-6)
    assert np.all(at_fade <= config.drums.fade_temperature_c + 1e-6)
    before = model.step(np.array(e.drum_temperature_c), power, e.speed_mps, 15.0, 0.99 * t)
    assert np.all(before < config.drums.fade_temperature_c)
    assert advice.time_to_fade_s == pytest.approx(t)
    assert advice.service_brake_power_w == pytest.approx(sum(
        p * g.count for p, g in zip(power, config.drums.groups)))


def test_conservative_distance_is_shorter(config):
    """Starting from T + 2 sigma with the force + 2 sigma gives a shorter distance."""
    e = estimate(config, grade=-0.07, force_std_n=2000.0, grade_std=0.005)
    advice = Advisor(config).advise(e)
    assert advice.safe_distance_conservative_m < advice.safe_distance_m


def test_gentle_grade_never_reaches_fade(config):
    """Below the critical grade (engine braking holds the truck) the distance is infinite."""
    advice = Advisor(config).advise(estimate(config, grade=-0.02))
    assert advice.safe_distance_m == math.inf
    assert advice.service_brake_power_w == 0.0
    assert advice.engine_brake_carries_load
    assert all(p < t for p, t in zip(advice.predicted_temperature_c, (80.0, 90.0, 85.0)))


def test_hot_drums_have_no_distance_left(config):
    """A group already above the fade temperature: safe distance 0."""
    advice = Advisor(config).advise(estimate(config, temps=(80.0, 270.0, 85.0)))
    assert advice.safe_distance_m == 0.0 and advice.hottest_group == 'drive'


def test_predicted_temperature_is_the_model_step(config):
    """advice.predicted_temperature_c = PaperDrumModel.step over horizon_s (exact)."""
    e = estimate(config, grade=-0.065)
    advice = Advisor(config).advise(e)
    power = drum_power_split_w(service_power_w(config, e, e.gear), config.drums)
    expected = PaperDrumModel(config).step(np.array(e.drum_temperature_c), power, e.speed_mps,
                                           15.0, advice.horizon_s)
    assert advice.predicted_temperature_c == pytest.approx(tuple(expected), rel=1e-9)
    assert advice.horizon_s == load_parameters().for_node('advisor')['horizon_s']


@pytest.mark.parametrize('speed_kmh', [20.0, 35.0, 50.0, 60.0, 75.0, 90.0])
def test_recommended_gear_keeps_rpm_in_range_and_brakes_hardest(config, speed_kmh):
    """The gear is the one with the largest Eq. 14 force among gears within idle..max rpm."""
    veh = config.vehicle
    v = speed_kmh / 3.6
    advice = Advisor(config).advise(estimate(config, speed=v))
    in_range = [g for g in range(1, veh.gear_count + 1)
                if veh.engine_idle_rpm + 50.0 <= engine_speed_rpm(v, g, veh)
                <= veh.engine_max_rpm - 50.0]
    best = max(in_range, key=lambda g: engine_brake_force_n(v, g, veh).force_n)
    assert advice.recommended_gear == best
    assert veh.engine_idle_rpm <= advice.recommended_engine_speed_rpm <= veh.engine_max_rpm
    assert advice.recommended_engine_speed_rpm == pytest.approx(
        engine_speed_rpm(v, best, veh))
    assert advice.recommended_engine_brake_force_n == pytest.approx(
        engine_brake_force_n(v, best, veh).force_n)


def test_lower_gear_carries_the_load_and_extends_the_distance(config):
    """Top gear cannot hold 6 % at 50 km/h; the recommended gear does, or at least helps."""
    e = estimate(config, grade=-0.06, speed=50.0 / 3.6, gear=12)
    advice = Advisor(config).advise(e)
    assert advice.recommended_gear < 12
    assert advice.safe_distance_recommended_m > advice.safe_distance_m


def test_gear_hysteresis(config):
    """The recommendation holds while in range unless another gear brakes clearly harder."""
    veh = config.vehicle
    advisor = Advisor(config, dict(load_parameters().for_node('advisor'),
                                   **{'gear.hysteresis_fraction': 1.0}))
    first = advisor.advise(estimate(config, speed=60.0 / 3.6)).recommended_gear
    # Slower: a lower gear becomes admissible and stronger, but by less than 100 %.
    v = 60.0 / 3.6
    while engine_speed_rpm(v, first - 1, veh) > veh.engine_max_rpm - 50.0:
        v -= 0.5
    v -= 0.5
    assert engine_speed_rpm(v, first, veh) >= veh.engine_idle_rpm
    held = advisor.advise(estimate(config, speed=v)).recommended_gear
    assert held == first
    fresh = Advisor(config).advise(estimate(config, speed=v)).recommended_gear
    assert fresh == first - 1
    # Fast enough that the held gear over-revs: the recommendation must change.
    v_fast = (veh.engine_max_rpm + 100.0) / engine_speed_rpm(1.0, first, veh)
    changed = advisor.advise(estimate(config, speed=v_fast)).recommended_gear
    assert changed > first


def test_no_advice_when_stopped(config):
    """Below min_speed_mps: no gear, safe distance NaN (not computed)."""
    advice = Advisor(config).advise(estimate(config, speed=0.5))
    assert advice.recommended_gear is None and math.isnan(advice.safe_distance_m)


def test_time_to_reach_closed_form():
    """Closed form t = ln((T_ss - T0) / (T_ss - T_f)) / a; 0 when there, inf when never."""
    t = time_to_reach_s([100.0, 300.0, 100.0], 260.0, [0.002, 0.002, 0.002],
                        [400.0, 400.0, 250.0])
    assert t[0] == pytest.approx(math.log(300.0 / 140.0) / 0.002)
    assert t[1] == 0.0 and t[2] == math.inf


def test_advice_row_columns(config):
    """The CSV columns of the advice: predicted temperatures, safe distance, gear."""
    row = Advisor(config).advise(estimate(config)).row()
    for g in config.drums.names:
        assert f'drum_{g}_predicted_c' in row
    assert {'safe_distance_m', 'recommended_gear'} <= set(row)


@pytest.mark.parametrize('name, value, problem', [
    ('horizon_s', 0.0, 'is below the minimum 1.0'),
    ('gear.hysteresis_fraction', -0.1, 'is below the minimum 0.0'),
    ('thermal_model', 'lumped', 'is not one of paper, gsrs'),
])
def test_bad_settings_are_refused(config, name, value, problem):
    """Impossible settings: one-line ConfigError naming the parameter."""
    params = dict(load_parameters().for_node('advisor'), **{name: value})
    with pytest.raises(ConfigError) as err:
        Advisor(config, params, 'advice.yaml')
    assert f"parameter '{name}'" in str(err.value) and problem in str(err.value)
    assert '\n' not in str(err.value)


def test_settings_defaults_are_config_advisor_yaml():
    """AdvisorSettings.defaults() holds config/advisor.yaml's values (gear.* as gear_*)."""
    params = load_parameters().for_node('advisor')
    settings = dataclasses.asdict(AdvisorSettings.defaults())
    assert settings['gear_rpm_margin'] == params['gear.rpm_margin'] == 50.0
    assert settings == {field: params[name]
                        for field, name in AdvisorSettings.parameter_names().items()}
