# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Thermocouples on several drums of a group: offsets are deviations from the group mean."""

import dataclasses

from brake_monitor.estimation.drums import DrumEstimator, DrumFilterParams, DrumInputs
from brake_monitor.settings.files import load_parameters
import numpy as np
import pytest

AMBIENT_C = 15.0
BRAKING = DrumInputs(speed_mps=16.0, ambient_c=AMBIENT_C, service_force_n=6000.0, coupled=True,
                     force_std_n=1500.0, white_force_psd_n2s=2.0e6)
# Drive group (4 drums): each drum's rise above ambient is (1 + spread) times the group mean's.
DRIVE_SPREAD = np.array([0.09, -0.04, 0.03, -0.08])
DRIVE_SPREAD = DRIVE_SPREAD - DRIVE_SPREAD.mean()


def _filter(config, **changes):
    # the readings below are the filter's own temperature: a sensor without lag
    changes.setdefault('thermocouple_lag_s', 0.0)
    base = DrumFilterParams.from_params(load_parameters().for_node('estimator'), config.drums)
    filt = DrumEstimator(config, dataclasses.replace(base, **changes))
    filt.initialise(0.0, AMBIENT_C, force_std_n=1500.0)
    return filt


def _offsets(filt, group):
    return filt._offset_members.get(group, [])


def _run_drive_group(filt, seconds=900, initial_error_c=8.0, seed=3):
    """
    Heat the drums with the filter's own model as truth; read all four drive drums at 1 Hz.

    The filter starts ``initial_error_c`` off the true group mean (the unobservable direction
    of independent offsets); readings have 1 degC white noise.
    """
    rng = np.random.default_rng(seed)
    truth = filt.kf.x.copy()
    truth[:3, 0] = [60.0, 80.0, 70.0]
    filt.kf.x[:3, 0] = truth[:3, 0] + initial_error_c
    filt.set_inputs(BRAKING)
    zero_errors = np.zeros_like(truth)
    for t in range(1, seconds + 1):
        zero_errors[:3] = truth[:3]
        truth = filt.transition(1.0, zero_errors, BRAKING)[1][:, None]
        mean_c = truth[1, 0]
        drums_c = AMBIENT_C + (1.0 + DRIVE_SPREAD) * (mean_c - AMBIENT_C)
        for k, temp_c in enumerate(drums_c):
            filt.update_thermocouple(f'drive_{k + 1}', temp_c + rng.normal(0.0, 1.0), float(t))
    return truth[:3, 0]


def test_group_estimate_converges_to_the_mean_of_its_drums(config):
    """Four drums of known spread all measured: the group estimate is their mean, not a drum."""
    filt = _filter(config, thermocouple_std_c=1.0)
    truth = _run_drive_group(filt)
    assert filt.counters['thermocouple_updates'] == 4 * 900
    # Hottest drum is 9 % above the mean rise (~20 K here): the estimate is at the mean.
    rise = truth[1] - AMBIENT_C
    assert 0.08 * rise > 10.0
    assert filt.temperatures_c[1] == pytest.approx(truth[1], abs=0.5)
    assert abs(filt.temperatures_c[1] - truth[1]) < 3 * filt.stds_c[1]
    members = _offsets(filt, 1)
    assert len(members) == 4
    offsets = filt.kf.x[members, 0]
    # The offsets sum to ~0 (common mode drum.offset_common_std_fraction = 0.002) ...
    assert abs(offsets.sum()) < 0.004
    # ... and each finds its drum's spread.
    assert offsets == pytest.approx(DRIVE_SPREAD, abs=0.01)


def test_independent_offsets_would_leave_the_initial_error(config):
    """The same run with uncorrelated offsets (issue 9's flaw) stays biased: the test bites."""
    # offset_common_std_fraction >= spread / sqrt(n) gives correlation 0: independent offsets.
    filt = _filter(config, thermocouple_std_c=1.0, offset_common_std_fraction=0.06)
    assert filt.offset_correlation(1) == 0.0
    truth = _run_drive_group(filt)
    assert abs(filt.temperatures_c[1] - truth[1]) > 1.0


def test_covariance_stays_symmetric_positive_definite(config):
    """All 12 drums of the three groups measured: P symmetric, PD, and the sums' variance small."""
    filt = _filter(config)
    rng = np.random.default_rng(11)
    filt.set_inputs(BRAKING)
    counts = [grp.count for grp in config.drums.groups]
    for t in range(1, 601):
        for j, (name, count) in enumerate(zip(filt.names, counts)):
            for k in range(count):
                filt.update_thermocouple(f'{name}_{k + 1}', filt.temperatures_c[j]
                                         + rng.normal(0.0, 3.0), float(t))
    p = filt.covariance
    assert p.shape == (2 * 3 + 2 + sum(counts),) * 2
    assert np.allclose(p, p.T, rtol=0.0, atol=1e-9 * np.abs(p).max())
    assert np.linalg.eigvalsh(p).min() > 0.0
    np.linalg.cholesky(p)
    for j, count in enumerate(counts):
        members = _offsets(filt, j)
        assert len(members) == count
        ones = np.ones(count)
        sum_var = ones @ p[np.ix_(members, members)] @ ones
        # Fully measured: var(sum) = n (n - 1) c^2 at the prior, drift adds as little.
        assert sum_var < 2.0 * count * (count - 1) * 0.002 ** 2
        assert abs(filt.kf.x[members, 0].sum()) < 4.0 * np.sqrt(sum_var) + 1e-9


def test_exact_zero_sum_and_the_prior_of_deviations_from_a_mean(config):
    """No common mode: correlation -1/(n-1), four of four drive offsets sum to exactly zero."""
    filt = _filter(config, offset_common_std_fraction=0.0, drum_spread_std_fraction=0.06)
    assert filt.offset_correlation(0) == pytest.approx(-1.0)      # steer: 2 drums
    assert filt.offset_correlation(1) == pytest.approx(-1.0 / 3)  # drive: 4
    assert filt.offset_correlation(2) == pytest.approx(-1.0 / 5)  # trailer: 6
    # Two of six trailer drums, added before any reading: the prior of deviations from the
    # mean of n = 6 drums, s^2 (I - J/n); their mean is not the group mean (var s^2 / 3 / 2).
    members = [filt._sensor_state(f'trailer_{k + 1}') for k in range(2)]
    pair = filt.covariance[np.ix_(members, members)]
    expected = 0.06 ** 2 * (np.eye(2) - np.ones((2, 2)) / 6)
    assert pair == pytest.approx(expected, rel=1e-12)
    filt.kf.x[:3, 0] = [80.0, 120.0, 100.0]
    for k in range(4):
        filt.update_thermocouple(f'drive_{k + 1}', 120.0 + k, 1.0)
    drive = _offsets(filt, 1)
    ones = np.ones(4)
    assert ones @ filt.covariance[np.ix_(drive, drive)] @ ones == pytest.approx(0.0, abs=1e-12)
    assert filt.kf.x[drive, 0].sum() == pytest.approx(0.0, abs=1e-12)
    # The group is then the mean of the four readings (121.5), up to the readings' noise.
    assert filt.temperatures_c[1] == pytest.approx(121.5, abs=1.0)


def test_one_sensor_per_group_is_unchanged(config):
    """A single sensor in a group: the correlation parameter changes nothing at all."""
    runs = []
    for common in (0.0, 0.002, 0.06):
        filt = _filter(config, offset_common_std_fraction=common)
        filt.set_inputs(BRAKING)
        for t in range(1, 121):
            filt.update_thermocouple('drive_2', 20.0 + 0.5 * t, float(t))
            filt.update_thermocouple('trailer_1', 18.0 + 0.3 * t, float(t))
        runs.append((filt.kf.x.copy(), filt.covariance))
    for x, p in runs[1:]:
        assert np.array_equal(x, runs[0][0])
        assert np.array_equal(p, runs[0][1])


def test_more_sensors_than_drums_stay_independent_and_pd(config):
    """Three steer sensors on two drums (a misnamed topic): the third is independent, P PD."""
    filt = _filter(config, offset_common_std_fraction=0.0)
    filt.kf.x[:3, 0] = [90.0, 90.0, 90.0]
    for t in range(1, 31):
        for k in range(3):
            filt.update_thermocouple(f'steer_{k + 1}', 90.0 + (k - 1) * 2.0, float(t))
    assert len(_offsets(filt, 0)) == 2
    assert filt.kf.dim_x == 2 * 3 + 2 + 3
    assert np.all(np.isfinite(filt.kf.x))
    assert np.linalg.eigvalsh(filt.covariance).min() > -1e-9
