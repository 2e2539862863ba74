# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Issue 9 part 2: grade steps, honest force-balance noise, the two-component GNSS error."""

import dataclasses
import math

from brake_monitor.estimation.grade import GradeEstimator, GradeFilterParams
from brake_monitor.sim.writer import FieldLogger, LoggerSettings
import numpy as np
import pytest

G = 9.80665
M0 = 49000.0


def _window_force(grade, mass_kg=M0, f=0.007):
    """Return the wheel-minus-air force (N) of a steady window on ``grade`` (no bias)."""
    c = 1.0 / math.sqrt(1.0 + grade * grade)
    return mass_kg * G * (grade * c + f * c)


def test_windows_rejected_in_a_row_release_the_grade_at_a_step():
    """A step from +2 % to -4 % is rejected twice, then the third window releases the grade."""
    params = dataclasses.replace(GradeFilterParams.defaults(), change_std_per_sqrt_km=0.001,
                                 force_balance_reset_after_rejections=3)
    filt = GradeEstimator(params, M0, 0.01)
    var = (0.0005 * M0 * G) ** 2
    x = 0.0
    for k in range(40):  # converge on +2 %
        x += 15.0
        filt.predict_to(x)
        assert filt.update_force_balance(_window_force(0.02), 0.0, 0.007, var, float(k))
    assert filt.grade == pytest.approx(0.02, abs=0.001)
    results = []
    for k in range(40, 43):
        x += 15.0
        filt.predict_to(x)
        results.append(filt.update_force_balance(_window_force(-0.04), 0.0, 0.007, var,
                                                 float(k)))
    assert results == [False, False, True]
    assert filt.counters['force_balance_released'] == 1
    assert filt.grade == pytest.approx(-0.04, abs=0.003)
    p = filt.full_covariance
    assert np.allclose(p, p.T) and np.all(np.linalg.eigvalsh(p) > 0.0)


def test_isolated_outlier_window_is_still_rejected():
    """One bad window between good ones neither moves the grade nor releases it."""
    filt = GradeEstimator(None, M0, 0.01)
    var = (0.001 * M0 * G) ** 2
    x = 0.0
    for k in range(30):
        x += 15.0
        filt.predict_to(x)
        force = _window_force(0.5 if k == 20 else -0.01)
        filt.update_force_balance(force, 0.0, 0.007, var, float(k))
    assert filt.counters.get('force_balance_released', 0) == 0
    assert filt.counters['force_balance_rejected'] == 1
    assert filt.grade == pytest.approx(-0.01, abs=0.002)


def _vertical(model, n=200000, dt=1.0, seed=3):
    logger = FieldLogger.__new__(FieldLogger)  # only the settings: no SimResult needed
    logger.s = LoggerSettings(gnss_error_model=model)
    return logger._vertical_error(np.random.default_rng(seed), n, dt)


def test_two_component_gnss_error_has_its_stationary_std_and_smoother_increments():
    """
    Check the std and the 20 s increments against the Gauss-Markov formulas.

    Std sqrt(3.5^2 + 1.5^2 + 0.8^2) = 3.89 m; 20 s increments: 2 (s1^2 (1 - e^-20/1800)
    + s2^2 (1 - e^-20/60)) + 2 w^2 = 2.83 m^2, against the old model's 2 x 16 (1 - e^-1/6)
    + 2 w^2 = 6.19 m^2 (Gauss-Markov variance of a difference: 2 sigma^2 (1 - rho)).
    """
    new, old = _vertical('two_component'), _vertical('gauss_markov')
    assert np.std(new) == pytest.approx(math.sqrt(3.5 ** 2 + 1.5 ** 2 + 0.8 ** 2), rel=0.15)
    d_new = np.var(new[20:] - new[:-20])
    d_old = np.var(old[20:] - old[:-20])
    expect_new = 2 * (3.5 ** 2 * (1 - math.exp(-20 / 1800)) + 1.5 ** 2 * (1 - math.exp(-1 / 3))
                      ) + 2 * 0.8 ** 2
    expect_old = 2 * 16.0 * (1 - math.exp(-20 / 120)) + 2 * 0.8 ** 2
    assert d_new == pytest.approx(expect_new, rel=0.1)
    assert d_old == pytest.approx(expect_old, rel=0.1)


def test_unknown_gnss_error_model_is_refused():
    with pytest.raises(ValueError, match='gnss_error_model'):
        _vertical('brownian', n=10)


def _profile_params(**changes):
    return dataclasses.replace(GradeFilterParams.defaults(), **changes)


def test_profile_grade_updates_the_grade_from_the_matched_chainage():
    """A profile without positions: matched from its start, its grade every period_m."""
    from brake_monitor.estimation.grade_profile import ProfileGrade
    from brake_monitor.physics.road_profile import RoadProfile
    x = np.array([0.0, 1000.0, 2000.0])
    z = np.array([500.0, 470.0, 490.0])  # -3 % then +2 %
    params = _profile_params(use_altitude=False, use_force_balance=False,
                             profile_period_m=25.0)
    filt = GradeEstimator(params, M0, 0.05)
    prof = ProfileGrade(params, RoadProfile('two grades', x, z, source='test'))
    applied = 0
    for k in range(0, 1900, 5):
        filt.predict_to(float(k))
        applied += prof.step(float(k), filt, k / 15.0)
        if k == 900:
            assert filt.grade == pytest.approx(-0.03, abs=0.003)
    assert filt.grade == pytest.approx(0.02, abs=0.003)
    # one update per 25 m while the chainage std (odometry 2 %) is below 30 m
    assert 40 < applied <= 1900 / 25 + 1
    assert prof.counters['profile_updates'] == applied


def test_profile_with_positions_waits_for_a_gnss_match():
    """Positions but no fix (no GNSS): not matched, no update; then a fix on the road."""
    from brake_monitor.estimation.grade_profile import ProfileGrade
    from brake_monitor.physics.road_profile import RoadProfile
    x = np.array([0.0, 1000.0, 2000.0])
    lat = np.array([45.0, 45.0, 45.0])
    lon = 7.0 + np.degrees(x / (6371008.8 * math.cos(math.radians(45.0))))
    road = RoadProfile('east', x, np.array([500.0, 470.0, 450.0]), source='test',
                       lat_deg=lat, lon_deg=lon)
    params = _profile_params(use_altitude=False, use_force_balance=False)
    filt = GradeEstimator(params, M0, 0.05)
    prof = ProfileGrade(params, road)
    for k in range(0, 200, 10):
        filt.predict_to(float(k))
        assert not prof.step(float(k), filt, k / 15.0)
    prof.fix(20.0, 45.0, float(lon[0]) + np.degrees(300.0 / (6371008.8 * 0.7071067811865476)))
    assert prof.chainage_m == pytest.approx(300.0, abs=1.0)
    assert prof.step(210.0, filt, 21.0)


def test_profile_file_parameter_loads_the_file_and_names_a_bad_one(tmp_path):
    from brake_monitor.errors import InputError
    from brake_monitor.estimation.grade_profile import ProfileGrade
    good = tmp_path / 'road.csv'
    good.write_text('chainage_m,elevation_m\n0,100\n500,90\n')
    prof = ProfileGrade(_profile_params(profile_file=str(good)))
    assert prof.matcher is not None and prof.matcher.profile.length_m == pytest.approx(500.0)
    bad = tmp_path / 'bad.csv'
    bad.write_text('x,y\n0,1\n')
    with pytest.raises(InputError, match='bad.csv'):
        ProfileGrade(_profile_params(profile_file=str(bad)))
