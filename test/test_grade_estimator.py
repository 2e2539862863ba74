# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Road grade filter: convergence, outages, datum jumps, exact process model, bad parameters."""

import dataclasses
import math

from brake_monitor.errors import ConfigError
from brake_monitor.estimation.grade import (GradeEstimator, GradeFilterParams,
                                            random_walk_process)
from brake_monitor.settings.files import load_parameters
import numpy as np
import pytest


def drive(filt, grade_of, seconds, speed=20.0, rng=None, altitude_std=2.0, pitch_std=None,
          start=0.0, outage=None, z0=1000.0):
    """Drive ``seconds`` at ``speed`` with 1 Hz fixes; return [(t, x, grade, est, std)]."""
    rng = rng or np.random.default_rng(0)
    out = []
    for k in range(int(seconds)):
        t = start + k
        x = speed * t
        filt.predict_to(x)
        if outage is None or not outage[0] <= t < outage[1]:
            z = z0 + integrate(grade_of, x)
            filt.update_altitude(round((z + rng.normal(0.0, altitude_std)) * 8) / 8, t)
            if pitch_std is not None:
                filt.update_pitch(math.atan(grade_of(x)) + rng.normal(0.0, pitch_std), t)
        out.append((t, x, grade_of(x), filt.grade, filt.grade_std))
    return out


def integrate(grade_of, x, step=5.0):
    """Return the altitude change over [0, x] of a grade profile (midpoint rule)."""
    n = max(int(x / step), 1)
    h = x / n
    return sum(grade_of((i + 0.5) * h) for i in range(n)) * h


def test_converges_on_a_constant_grade():
    """Altitude fixes alone: the estimate settles on -4 % within its 2 sigma band."""
    filt = GradeEstimator()
    rows = drive(filt, lambda x: -0.04, 400)
    settled = rows[100:]
    errors = np.array([r[3] - r[2] for r in settled])
    stds = np.array([r[4] for r in settled])
    assert abs(np.mean(errors)) < 0.003
    # 2 m fixes every 20 m, grade random walk 3 %/sqrt(km); since issue 9 the GNSS altitude
    # bias state (4 m over 2 km) explains part of slow altitude changes: 0.0127, was 0.012
    assert stds.max() < 0.013
    assert np.mean(np.abs(errors) <= 2 * stds) > 0.9
    assert filt.altitude_m == pytest.approx(1000.0 - 0.04 * 20.0 * 399,
                                            abs=3 * filt.altitude_std_m)


def test_pitch_alone_gives_the_grade():
    """No altitude: pitch (grade = tan(pitch)) alone converges too."""
    params = dataclasses.replace(GradeFilterParams.defaults(), use_altitude=False)
    filt = GradeEstimator(params)
    rows = drive(filt, lambda x: 0.03, 200, pitch_std=0.01)
    assert math.isnan(filt.altitude_m)
    assert rows[-1][3] == pytest.approx(0.03, abs=3 * rows[-1][4])
    assert rows[-1][4] < 0.01


def test_outage_grows_grade_std_and_keeps_the_estimate():
    """Through a GNSS outage grade_std grows with distance; fixes afterwards shrink it again."""
    filt = GradeEstimator()
    rows = drive(filt, lambda x: -0.05, 600, outage=(200, 320))
    before = rows[199]
    during = rows[200:320]
    stds = [r[4] for r in during]
    assert all(b > a for a, b in zip(stds, stds[1:]))
    assert stds[-1] > 2.5 * before[4]
    assert all(r[3] == pytest.approx(before[3]) for r in during)  # the grade is held
    assert filt.counters['outages'] == 1 and filt.counters['reacquired'] == 1
    assert rows[-1][4] < 0.6 * stds[-1]
    assert rows[-1][3] == pytest.approx(-0.05, abs=3 * rows[-1][4])
    assert filt.outage(599.0 + 4.0) and not filt.outage(599.5)  # grade.outage_s = 3 s


def test_grade_std_is_capped_at_max_std_in_a_long_outage():
    """A long outage: the std stops at grade.max_std (the prior spread of road grades)."""
    filt = GradeEstimator(dataclasses.replace(GradeFilterParams.defaults(), max_std=0.04,
                                              initial_covariance=(100.0, 0.0, 0.0, 0.0009)))
    drive(filt, lambda x: -0.02, 50)
    filt.predict_to(filt.distance_m + 200000.0)
    assert filt.grade_std == pytest.approx(0.04)
    assert np.all(np.linalg.eigvalsh(filt.covariance) > 0.0)


def test_standstill_learns_and_forgets_nothing():
    """The state lives over distance: a stopped truck's grade_std does not grow."""
    filt = GradeEstimator()
    drive(filt, lambda x: -0.03, 100)
    std = filt.grade_std
    for k in range(100, 400):
        filt.predict_to(filt.distance_m)  # no distance travelled
    assert filt.grade_std == std


@pytest.mark.parametrize('outage_s', [3.0, 60.0])
def test_altitude_datum_jump_is_reacquired_without_corrupting_the_grade(outage_s):
    """A 60 m altitude jump: rejected by the gate, then re-acquired; the grade stays right."""
    filt = GradeEstimator(dataclasses.replace(GradeFilterParams.defaults(), outage_s=outage_s))
    rng = np.random.default_rng(2)
    drive(filt, lambda x: -0.04, 200, rng=rng)
    drive(filt, lambda x: -0.04, 200, rng=rng, start=200, z0=1060.0)
    if outage_s < 5.0:  # no accepted fix for grade.outage_s: re-acquired before the 5th
        assert 1 <= filt.counters['rejected'] < filt.params.reset_after_rejections
    else:  # grade.reset_after_rejections rejections in a row
        assert filt.counters['rejected'] == filt.params.reset_after_rejections
    assert filt.counters['reacquired'] == 1
    assert filt.altitude_m == pytest.approx(1060.0 - 0.04 * 20.0 * 399, abs=10.0)
    assert filt.grade == pytest.approx(-0.04, abs=3 * filt.grade_std)


def test_process_model_is_the_exact_discretisation():
    """F, Q of z' = g, g' = w: Q equals the integral of Phi G q G' Phi' and composes exactly."""
    q, d = 9e-7, 37.0
    f, qm = random_walk_process(d, q)
    taus = np.linspace(0.0, d, 20001)
    integrand = np.array([[[(d - t) ** 2, d - t], [d - t, 1.0]] for t in taus]) * q
    numeric = np.trapezoid(integrand, taus, axis=0)
    assert qm == pytest.approx(numeric, rel=1e-6)
    f1, q1 = random_walk_process(15.0, q)
    f2, q2 = random_walk_process(22.0, q)
    assert f2 @ f1 == pytest.approx(f)
    assert f2 @ q1 @ f2.T + q2 == pytest.approx(qm, rel=1e-12)


def test_outlier_fix_is_gated():
    """An altitude 40 sigma off is rejected and counted; the next good fix is used."""
    filt = GradeEstimator()
    drive(filt, lambda x: 0.0, 100)
    grade = filt.grade
    filt.predict_to(filt.distance_m + 20.0)
    assert not filt.update_altitude(filt.altitude_m + 80.0, 100.0)
    assert filt.counters['rejected'] == 1
    assert filt.grade == pytest.approx(grade)
    assert filt.update_altitude(filt.altitude_m, 101.0)


@pytest.mark.parametrize('cov, problem', [
    ((100.0, 0.0, 0.0), 'expected 4 items'),
    ((100.0, 1.0, 0.0, 0.0025), 'not a symmetric matrix'),
    ((100.0, 1.0, 1.0, 0.0025), 'not positive definite'),
    ((-1.0, 0.0, 0.0, 0.0025), 'not positive definite'),
    ((100.0, 0.0, 0.0, 0.01), 'exceeds grade.max_std^2'),
])
def test_bad_initial_covariance_is_refused(cov, problem):
    """A covariance of the wrong length or shape: one-line ConfigError naming it."""
    with pytest.raises(ConfigError) as err:
        GradeFilterParams.from_params(dict(load_parameters().for_node('estimator'), **{
            'grade.initial_covariance': list(cov)}), 'my.yaml')
    text = str(err.value)
    assert "parameter 'grade.initial_covariance'" in text and problem in text
    assert text.startswith('my.yaml: ') and '\n' not in text


def test_covariance_length_is_checked_when_loading_a_parameter_file(tmp_path):
    """The schema fixes the length at 4: a YAML file with 3 items is refused, file named."""
    path = tmp_path / 'grade.yaml'
    path.write_text('estimator:\n  ros__parameters:\n    grade:\n'
                    '      initial_covariance: [100.0, 0.0, 0.0025]\n')
    with pytest.raises(ConfigError) as err:
        load_parameters([path])
    assert str(err.value) == (f"{path}: parameter 'grade.initial_covariance': expected 4 "
                              'items, got 3')


def test_defaults_from_config_build_a_filter():
    """The package's config/estimator.yaml gives a valid filter."""
    params = GradeFilterParams.from_params(load_parameters().for_node('estimator'))
    assert params.initial_covariance[3] <= params.max_std ** 2
    assert GradeEstimator(params).grade_std == pytest.approx(
        math.sqrt(params.initial_covariance[3]))
