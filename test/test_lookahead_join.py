# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The look-ahead joined to the maximum safe speed and the status (issue 10).

Synthetic profiles without positions: the matcher places the truck at the profile's start and
follows it by odometry (the Estimate's ``distance_m``), so no GNSS is needed.
"""

from dataclasses import replace
import math

from brake_monitor.advice.advisor import Advisor
from brake_monitor.advice.status import AdviceLevel, Level, road_ahead_level
from brake_monitor.physics.road_profile import RoadProfile
from brake_monitor.settings.files import load_parameters
from helpers.advice_helpers import estimate
import pytest


@pytest.fixture(scope='module')
def params():
    return load_parameters().for_node('advisor')


def _pair(config, params, profile):
    """Return (advisor without a profile, advisor on ``profile``)."""
    plain = Advisor(config, params)
    loaded = Advisor(config, params)
    loaded.set_road_profile(profile)
    return plain, loaded


def _drive(advisor, config, profile, temps, speed_mps, dt_s=2.0, length_m=None):
    """Yield (chainage m, Advice) driving ``profile`` at constant speed, grade as the road's."""
    x, t = 0.0, 100.0
    end = profile.length_m if length_m is None else length_m
    while x < end:
        grade = float(profile.grade_at(x + 1.0))
        e = estimate(config, grade=grade, speed=speed_mps, temps=temps, timestamp=t,
                     distance_m=x, gear=10)
        yield x, advisor.advise(e)
        x += speed_mps * dt_s
        t += dt_s


def test_steep_descent_ahead_warns_before_the_horizon_prediction(config, params):
    """
    A level road 3 km long, then 8 % down for 6 km, drums at 150 degC, 60 km/h.

    The horizon (300 s = 5 km at 60 km/h) holding the current grade sees a level road and stays
    OK until the truck is on the descent; the look-ahead sees the descent 3 km ahead and warns
    on the level road, with the distance in the reason.
    """
    profile = RoadProfile.from_grades(((3000.0, 0.0), (6000.0, -0.08)), 1500.0)
    plain, loaded = _pair(config, params, profile)
    v = 60.0 / 3.6
    temps = (150.0, 150.0, 150.0)

    def first_warn(advisor):
        for x, advice in _drive(advisor, config, profile, temps, v, length_m=5000.0):
            if advice.status_level >= Level.WARN:
                return x, advice
        return math.inf, None

    x_plain, _ = first_warn(plain)
    x_loaded, advice = first_warn(loaded)
    assert x_plain >= 3000.0          # only once on the descent
    assert x_loaded < 3000.0 - 1.0    # still on the level road
    assert 'on the road ahead' in advice.status_message
    ahead = advice.road_ahead
    assert ahead.distance_to_warning_m <= v * advice.horizon_s
    assert f'in {ahead.distance_to_warning_m / 1000.0:.1f} km' in advice.status_message


def test_profile_ending_in_a_climb_allows_a_higher_safe_speed(config, params):
    """
    On a 7 % descent with 500 m of it left, then a 4 % climb: faster than the grade held.

    The horizon figure holds 7 % for 300 s; the known road only asks the drums to stay below
    the warning limit to the bottom 500 m ahead. The horizon figure stays beside it.
    """
    profile = RoadProfile.from_grades(((500.0, -0.07), (3000.0, 0.04)), 1500.0)
    plain, loaded = _pair(config, params, profile)
    e = estimate(config, grade=-0.07, speed=50.0 / 3.6, temps=(170.0, 180.0, 175.0),
                 distance_m=0.0, gear=10)
    horizon = plain.advise(e)
    known = loaded.advise(e)
    assert 0.0 < horizon.max_safe_speed_mps < plain.settings.max_speed_ceiling_mps
    assert known.max_safe_speed_horizon_mps == horizon.max_safe_speed_mps
    assert known.max_safe_speed_mps > horizon.max_safe_speed_mps
    assert known.max_safe_speed_nominal_mps == min(known.road_ahead.warning_safe_speed_mps,
                                                   loaded.settings.max_speed_ceiling_mps)
    assert known.max_safe_speed_mps <= known.max_safe_speed_nominal_mps  # T0 + k sigma
    assert known.max_safe_speed_gear is not None
    # the published speed keeps the drums below the warning limit to the bottom (+k sigma)
    k = loaded.settings.confidence_sigma
    hot = replace(e, drum_temperature_c=tuple(t + k * 5.0 for t in e.drum_temperature_c))
    la = loaded.lookahead
    pred = la.predict(hot, 0.0, known.max_safe_speed_mps, known.max_safe_speed_gear)
    assert pred.peak_to_bottom_c().max() < loaded.settings.warning_temperature_c
    row = known.row()
    assert row['max_safe_speed_mps'] == known.max_safe_speed_mps
    assert row['max_safe_speed_horizon_mps'] == horizon.max_safe_speed_mps
    # without a profile the columns are the current-grade ones only
    assert 'max_safe_speed_horizon_mps' not in horizon.row()


def test_known_road_speed_is_capped_at_the_ceiling(config, params):
    """300 m of descent left: the road allows 100 km/h, the published figure stops at 90."""
    profile = RoadProfile.from_grades(((300.0, -0.07), (3000.0, 0.04)), 1500.0)
    _, loaded = _pair(config, params, profile)
    e = estimate(config, grade=-0.07, speed=50.0 / 3.6, temps=(170.0, 180.0, 175.0),
                 distance_m=0.0, gear=10)
    known = loaded.advise(e)
    ceiling = loaded.settings.max_speed_ceiling_mps
    assert known.road_ahead.warning_safe_speed_mps > ceiling
    assert known.max_safe_speed_nominal_mps == ceiling


def test_unmatched_profile_keeps_the_horizon_figure(config, params):
    """Before a GNSS fix on a profile with positions the horizon figure is published."""
    plain = Advisor(config, params)
    loaded = Advisor(config, {**params, 'lookahead.road_profile_file': 'g4218.csv'})
    e = estimate(config, temps=(170.0, 180.0, 175.0))
    a, b = plain.advise(e), loaded.advise(e)
    assert math.isnan(b.road_ahead.chainage_m)
    assert b.max_safe_speed_mps == a.max_safe_speed_mps == b.max_safe_speed_horizon_mps
    assert b.status_level == a.status_level and b.status_message == a.status_message


def test_road_ahead_hysteresis(config, params):
    """
    Once WARN on the road ahead, it holds while the limit less status_hysteresis_c is in reach.

    The same hysteresis as the horizon's: the limit lowered by it while the level is held.
    The horizon is set so that its reach lies between the two distances.
    """
    profile = RoadProfile.from_grades(((3000.0, 0.0), (6000.0, -0.08)), 1500.0)
    _, loaded = _pair(config, params, profile)
    e = estimate(config, grade=0.0, speed=60.0 / 3.6, temps=(150.0, 150.0, 150.0),
                 distance_m=0.0)
    ahead = loaded.advise(e).road_ahead
    s = loaded.settings
    d_warn = ahead.prediction.distance_to_reach_m(s.warning_temperature_c)
    d_held = ahead.prediction.distance_to_reach_m(s.warning_temperature_c
                                                  - s.status_hysteresis_c)
    assert d_held < d_warn < math.inf
    horizon_s = 0.5 * (d_held + d_warn) / e.speed_mps
    _, short = _pair(config, {**params, 'horizon_s': horizon_s}, profile)
    ahead = short.advise(e).road_ahead
    base = AdviceLevel(Level.OK, ())
    assert short._road_ahead_level(e, ahead, base, Level.OK).level == Level.OK
    held = short._road_ahead_level(e, ahead, base, Level.WARN)
    assert held.level == Level.WARN and 'on the road ahead' in held.message


def test_road_ahead_level_policy():
    base = AdviceLevel(Level.WARN, ('ambient temperature not received',))
    out = road_ahead_level(base, 'rear', 1200.0, 2500.0, 3000.0, 200.0, 260.0)
    assert out.level == Level.ERROR
    assert out.reasons[0] == 'rear drums reach fade 260 degC in 2.5 km on the road ahead'
    out = road_ahead_level(base, 'rear', 1200.0, math.inf, 3000.0, 200.0, 260.0)
    assert out.level == Level.WARN
    assert out.reasons[-1] == 'rear drums reach warning 200 degC in 1.2 km on the road ahead'
    assert road_ahead_level(base, 'rear', math.nan, math.nan, 3000.0, 200.0, 260.0) is base
    assert road_ahead_level(base, 'rear', 3500.0, math.inf, 3000.0, 200.0, 260.0) is base
