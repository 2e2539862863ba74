# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""The look-ahead along a known road (advice/lookahead.py) and its hook in the Advisor."""

from dataclasses import replace
import math

from brake_monitor.advice.advisor import Advisor
from brake_monitor.advice.lookahead import bottom_index, exact_steps, ISA_LAPSE_K_PER_M, \
    LookAhead, LookAheadSettings
from brake_monitor.physics.road_profile import RoadProfile
from brake_monitor.settings.files import load_parameters
from helpers.advice_helpers import estimate
import numpy as np
import pytest


@pytest.fixture(scope='module')
def settings():
    return LookAheadSettings.defaults()


def _lookahead(config, profile, settings, **changes):
    advisor = Advisor(config)
    la = LookAhead(advisor, profile, replace(settings, **changes))
    return advisor, la


def test_exact_steps_is_the_recurrence():
    rng = np.random.default_rng(1)
    steady = rng.uniform(20.0, 400.0, (3000, 3))
    phi = np.array([0.999, 0.97, 0.5])  # the last: exp(-0.69) per step, chunked
    t = exact_steps(np.array([80.0, 90.0, 85.0]), steady, phi)
    ref = [np.array([80.0, 90.0, 85.0])]
    for s in steady:
        ref.append(phi * ref[-1] + (1 - phi) * s)
    np.testing.assert_allclose(t, np.array(ref), rtol=1e-9)


def test_bottom_of_the_descent():
    z = np.array([100.0, 90.0, 80.0, 85.0, 70.0, 95.0, 60.0])
    assert bottom_index(z, 10.0) == 4    # climbs 5 m (kept going), then 25 m: bottom at 70
    assert bottom_index(z, 50.0) == 6    # never climbs 50 m: the lowest point
    assert bottom_index(np.full(5, 3.0), 10.0) == 0  # level: here


def test_constant_grade_is_the_advisors_exponential(config, settings):
    """
    On a long constant grade the look-ahead is the advisor's exponential.

    At constant speed in a held gear the look-ahead at the distance v * horizon_s is the
    advisor's Eq. 11 exponential, but for the ISA ambient rise ahead.
    """
    profile = RoadProfile.constant(20000.0, -0.06)
    advisor, la = _lookahead(config, profile, settings, step_m=5.0)
    e = estimate(config, grade=-0.06, gear=10)
    advice = advisor.advise(e)
    pred = la.predict(e, 0.0, e.speed_mps, 10)
    d = e.speed_mps * advice.horizon_s
    drop = 0.06 / math.hypot(1.0, 0.06) * d
    for g in range(3):
        ours = float(np.interp(d, pred.distance_m, pred.temperature_c[:, g]))
        assert ours == pytest.approx(advice.predicted_temperature_c[g],
                                     abs=ISA_LAPSE_K_PER_M * drop + 0.1)
        assert ours > advice.predicted_temperature_c[g]  # warmer air further down
    # and the distance to fade is the advisor's safe distance in that gear
    assert pred.distance_to_reach_m(config.drums.fade_temperature_c) == pytest.approx(
        advice.safe_distance_m, rel=0.03)


def test_level_road_no_heating_no_limits(config, settings):
    profile = RoadProfile.constant(10000.0, 0.0)
    advisor, la = _lookahead(config, profile, settings)
    e = estimate(config, grade=0.0, temps=(80.0, 90.0, 85.0))
    la.matcher.odometry(e.distance_m)
    ahead = la.assess(e)
    assert math.isinf(ahead.distance_to_warning_m) and math.isinf(ahead.distance_to_fade_m)
    assert ahead.distance_to_bottom_m == 0.0
    assert np.all(np.diff(ahead.prediction.temperature_c, axis=0) < 0)  # cooling all the way


def test_temperatures_fall_where_the_road_climbs(config, settings):
    """A 7 % descent of 4 km ending in a 3 % climb of 2 km: the bottom is at 4 km."""
    profile = RoadProfile.from_grades(((4000.0, -0.07), (2000.0, 0.03)), 1200.0)
    advisor, la = _lookahead(config, profile, settings)
    e = estimate(config, grade=-0.07, temps=(60.0, 60.0, 60.0), gear=12)
    la.matcher.odometry(e.distance_m)
    ahead = la.assess(e)
    pred = ahead.prediction
    x_bottom = profile.distances_m[1]
    assert ahead.distance_to_bottom_m == pytest.approx(x_bottom, abs=la.settings.step_m)
    hot = pred.hottest_c
    k = int(np.searchsorted(pred.distance_m, x_bottom))
    assert np.all(np.diff(hot[:k - 1]) > 0)      # heating down the descent
    assert np.all(np.diff(hot[k + 1:]) < 0)      # cooling on the climb
    assert max(ahead.peak_temperature_c) == pytest.approx(hot[:k + 1].max())


def test_safe_speed_keeps_below_the_limit_to_the_bottom(config, settings):
    profile = RoadProfile.constant(6000.0, -0.08)
    advisor, la = _lookahead(config, profile, settings)
    e = estimate(config, grade=-0.08, temps=(120.0, 130.0, 125.0), speed=70 / 3.6, gear=12)
    la.matcher.odometry(e.distance_m)
    ahead = la.assess(e)
    limit = advisor.settings.warning_temperature_c
    assert ahead.distance_to_warning_m < ahead.distance_to_fade_m < 6000.0
    v, gear = ahead.warning_safe_speed_mps, ahead.warning_safe_gear
    assert gear is not None and v < e.speed_mps
    peak = la.predict(e, 0.0, v, gear).peak_to_bottom_c().max()
    assert peak < limit
    faster = v + la.settings.speed_step_kmh / 3.6
    peaks = [la.predict(e, 0.0, faster, g).peak_to_bottom_c().max()
             for g in la.gears_in_range(faster)]
    assert min(peaks) >= limit  # the next speed of the grid is not safe in any gear
    assert ahead.fade_safe_speed_mps >= v


def test_gear_as_driven_uses_the_engine_brake_where_it_is_needed(config, settings):
    """
    Gear as driven uses the engine brake where it is needed.

    On each grade the gear whose engine brake carries most without exceeding
    the force needed (the speed-holding driver, docs/simulator.md); the service brakes the rest.
    """
    profile = RoadProfile.from_grades(((2000.0, -0.02), (2000.0, -0.06), (2000.0, -0.035)))
    advisor, _ = _lookahead(config, profile, settings)
    e = estimate(config)
    driven = advisor.service_force_ahead_n(e, profile.grades, e.speed_mps, None)
    forces = [advisor.engine_brake_force(e.speed_mps, g)[0]
              for g in advisor.gears_in_range(e.speed_mps)]
    for grade, service in zip(profile.grades, driven):
        need = advisor.required_force_n(estimate(config, grade=float(grade)))
        usable = [f for f in forces if f <= need]
        assert service == pytest.approx(need - max(usable, default=0.0), rel=1e-9)
        assert 0.0 <= service <= need
    assert driven[1] > 0.0  # 6 %: more than any gear's engine brake


def test_advisor_hook_with_and_without_a_profile(config):
    params = load_parameters().for_node('advisor')
    plain = Advisor(config, params)
    e = estimate(config)
    assert plain.lookahead is None and plain.advise(e).road_ahead is None
    assert 'distance_to_bottom_m' not in plain.advise(e).row()
    loaded = Advisor(config, {**params, 'lookahead.road_profile_file': 'g4218.csv'})
    assert loaded.lookahead is not None and loaded.lookahead.profile.name == 'g4218'
    advice = loaded.advise(e)   # no GNSS fix yet: on a profile with positions, not matched
    assert advice.road_ahead is not None and math.isnan(advice.road_ahead.chainage_m)
    assert math.isnan(advice.row()['distance_to_bottom_m'])
    # the current-grade advice is untouched by the profile
    assert advice.predicted_temperature_c == plain.advise(e).predicted_temperature_c


def test_bad_profile_parameter_is_one_line(config, tmp_path):
    params = load_parameters().for_node('advisor')
    from brake_monitor.errors import InputError
    with pytest.raises(InputError, match='cannot read road profile'):
        Advisor(config, {**params, 'lookahead.road_profile_file': str(tmp_path / 'x.csv')})
