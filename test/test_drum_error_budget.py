# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The drum filter's error budget when the grade is known well (issue 9).

A surveyed road profile (grade.profile.*) makes the grade filter's std small, and with it the
grade part of the service-brake force error. What the uncalibrated model does not know of the
truck (drum.model_force_std_fraction of the service-brake force) must stay in the budget. The
truth is the scripted descent of test/helpers/descent_truth.py (not the estimator's model).
"""

import math

from brake_monitor.estimation.estimator import Estimator
from brake_monitor.settings.files import load_parameters
from helpers.descent_truth import default_config, road, simulate
import pytest


@pytest.fixture(scope='module')
def descent():
    """Return the default config, a 1.5 km descent at 7 % and its scripted drive at 40 km/h."""
    config = default_config()
    profile = road((1500.0, -0.07), start_elevation_m=1200.0)
    return config, profile, simulate(config, profile, speed_kmh=40.0, gear=8, duration_s=120.0)


def _estimates(config, truth, fraction, profile=None):
    params = dict(load_parameters().for_node('estimator'),
                  **{'drum.use_thermocouples': False, 'drum.model_force_std_fraction': fraction})
    est = Estimator(config, params)
    if profile is not None:
        est.set_road_profile(profile)
    return est, est.update_all(truth.measurements)


def test_model_term_adds_its_fraction_of_the_service_force_in_quadrature(descent):
    config, _, truth = descent
    _, without = _estimates(config, truth, 0.0)
    _, with_term = _estimates(config, truth, 0.1)
    braking = [(a, b) for a, b in zip(without, with_term) if b.service_brake_force_n > 1000.0]
    assert len(braking) > 500
    for a, b in braking:
        assert a.service_brake_force_n == b.service_brake_force_n  # the mean is not touched
        extra = math.sqrt(b.force_std_n ** 2 - a.force_std_n ** 2)
        assert extra == pytest.approx(0.1 * b.service_brake_force_n, rel=1e-6)
    for a, b in zip(without, with_term):
        assert b.force_std_n >= a.force_std_n


def test_a_known_grade_does_not_take_the_model_term_away(descent):
    """With the road profile the grade std is ~0.1 %; the force std keeps the model term."""
    config, profile, truth = descent
    est, estimates = _estimates(config, truth, 0.1, profile)
    assert est.profile_grade.counters['profile_updates'] > 20
    late = [e for e in estimates if e.timestamp - estimates[0].timestamp > 60.0
            and e.service_brake_force_n > 1000.0]
    _, blind = _estimates(config, truth, 0.1)
    blind_late = {e.timestamp: e for e in blind}
    assert late
    for e in late:
        assert e.grade_std < blind_late[e.timestamp].grade_std  # the profile is used
        assert e.force_std_n >= 0.1 * e.service_brake_force_n
    # the profile's grade is better, the drums' std is no smaller for it than the budget says
    assert estimates[-1].drum_temperature_std_c[0] > 0.9 * blind[-1].drum_temperature_std_c[0]
