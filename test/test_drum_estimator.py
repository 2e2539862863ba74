# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Drum temperature filter: exact model step, Jacobian, thermocouples, bad parameters."""

import dataclasses
import math

from brake_monitor.errors import ConfigError
from brake_monitor.estimation.drums import DrumEstimator, DrumFilterParams, DrumInputs
from brake_monitor.physics.drum_model import drum_power_split_w, PaperDrumModel
from brake_monitor.settings.files import load_parameters
import numpy as np
import pytest


def _params(config, **changes):
    # these tests set drum temperatures directly: sensors without lag (no lag states)
    changes.setdefault('thermocouple_lag_s', 0.0)
    base = DrumFilterParams.from_params(load_parameters().for_node('estimator'), config.drums)
    return dataclasses.replace(base, **changes)


def _filter(config, **changes):
    filt = DrumEstimator(config, _params(config, **changes))
    filt.initialise(0.0, 15.0, force_std_n=1500.0)
    return filt


BRAKING = DrumInputs(speed_mps=16.0, ambient_c=15.0, service_force_n=6000.0, coupled=True,
                     force_std_n=1500.0, white_force_psd_n2s=2.0e6)


def test_mean_step_is_the_models_exact_solution(config):
    """With zero error states the filter's step is PaperDrumModel.step (Eq. 11), any dt."""
    filt = _filter(config)
    filt.kf.x[:3, 0] = [60.0, 120.0, 90.0]
    filt.set_inputs(BRAKING)
    power = drum_power_split_w(BRAKING.service_force_n * BRAKING.speed_mps, config.drums)
    model = PaperDrumModel(config)
    for dt in (0.1, 10.0, 600.0):
        _, x_new, _ = filt.transition(dt)
        expected = model.step(np.array([60.0, 120.0, 90.0]), power, 16.0, 15.0, dt)
        assert x_new[:3] == pytest.approx(expected, rel=1e-12)
    # Two half steps = one step with constant inputs (exact discretisation, no drift).
    a = _filter(config)
    b = _filter(config)
    for f in (a, b):
        f.set_inputs(BRAKING)
    a.predict_to(120.0)
    b.predict_to(60.0)
    b.predict_to(120.0)
    assert a.temperatures_c == pytest.approx(b.temperatures_c, rel=1e-12)


def test_jacobian_matches_finite_differences(config):
    """F of the linearised step is the derivative of the exact mean step."""
    filt = _filter(config)
    filt.kf.x[:, 0] = [80.0, 140.0, 110.0, 0.05, -0.08, 0.02, 400.0, 0.1]
    filt.set_inputs(BRAKING)
    f, x0, _ = filt.transition(5.0)
    for j in range(filt.kf.dim_x):
        h = 1e-6 * max(1.0, abs(filt.kf.x[j, 0]))
        filt.kf.x[j, 0] += h
        _, x1, _ = filt.transition(5.0)
        filt.kf.x[j, 0] -= h
        assert (x1 - x0) / h == pytest.approx(f[:, j], rel=1e-4, abs=1e-8)


def test_uncertainty_grows_while_braking_and_input_errors_persist(config):
    """Braking adds the force error's effect coherently: std grows, the groups correlate."""
    filt = _filter(config)
    filt.set_inputs(BRAKING)
    std0 = filt.stds_c.copy()
    filt.predict_to(300.0)
    assert np.all(filt.stds_c > std0)
    p = filt.covariance[:3, :3]
    corr = p[0, 1] / math.sqrt(p[0, 0] * p[1, 1])
    assert corr > 0.5  # one service-brake force error heats all groups alike
    cooling = _filter(config)
    cooling.set_inputs(dataclasses.replace(BRAKING, service_force_n=0.0, coupled=False))
    cooling.predict_to(300.0)
    assert np.all(cooling.stds_c < filt.stds_c)


def test_thermocouple_updates_shrink_the_std(config):
    """Readings of a drive drum make the drive group certain, and the others somewhat too."""
    filt = _filter(config)
    filt.set_inputs(BRAKING)
    filt.predict_to(200.0)
    before = filt.stds_c.copy()
    true_drive = filt.temperatures_c[1] + 8.0
    for k in range(60):
        assert filt.update_thermocouple('drive_2', true_drive, 200.0 + k)
    after = filt.stds_c
    assert after[1] < 0.5 * before[1]
    assert after[0] < before[0] and after[2] < before[2]  # through the shared force error
    assert filt.temperatures_c[1] == pytest.approx(true_drive, abs=3 * after[1])
    assert filt.counters['thermocouple_updates'] == 60


def test_one_drum_cannot_make_its_group_more_certain_than_the_spread(config):
    """A sensor on one drum has its own offset: many readings do not average it away."""
    filt = _filter(config, drum_spread_std_fraction=0.1, thermocouple_std_c=1.0)
    filt.kf.x[:3, 0] = 215.0
    filt.set_inputs(dataclasses.replace(BRAKING, service_force_n=0.0, coupled=False))
    prior = filt.stds_c[2]
    stds = []
    for k in range(500):
        filt.update_thermocouple('trailer_1', 215.0, float(k))
        stds.append(filt.stds_c[2])
    spread = 0.1 * (filt.temperatures_c[2] - 15.0)
    # One drum of six: the group is known to the prior combined with the drum spread, no
    # better, however many readings (white noise would give 1 K / sqrt(500)).
    floor = prior * spread / math.hypot(prior, spread)
    assert stds[-1] > 0.8 * floor
    assert stds[-1] > 0.9 * stds[49]
    assert stds[-1] > 10 * 1.0 / math.sqrt(500)


def test_sensor_names_map_to_groups(config):
    """``<group>``, ``<group>_<k>``, ``<group>-<k>`` match; other names are counted unmatched."""
    filt = _filter(config)
    assert filt.group_of('drive') == (1, True)
    assert filt.group_of('drive_3') == (1, True)
    assert filt.group_of('trailer-6') == (2, True)
    assert filt.group_of('drivetrain') is None
    assert not filt.update_thermocouple('front_left', 50.0, 1.0)
    assert filt.counters['thermocouple_unmatched'] == 1


def test_outlier_reading_is_rejected(config):
    """A reading 300 K off (a broken thermocouple) fails the gate and changes nothing."""
    filt = _filter(config)
    filt.set_inputs(BRAKING)
    filt.predict_to(30.0)
    temps = filt.temperatures_c
    assert not filt.update_thermocouple('steer_1', temps[0] + 300.0, 30.0)
    assert filt.counters['thermocouple_rejected'] == 1
    assert filt.temperatures_c == pytest.approx(temps)


def test_gsrs_model_runs_behind_the_same_interface(config):
    """drum.thermal_model gsrs: the filter heats with the GSRS model instead."""
    filt = _filter(config, thermal_model='gsrs')
    filt.set_inputs(BRAKING)
    filt.predict_to(300.0)
    paper = _filter(config)
    paper.set_inputs(BRAKING)
    paper.predict_to(300.0)
    assert np.all(filt.temperatures_c > 15.0)
    assert not np.allclose(filt.temperatures_c, paper.temperatures_c, rtol=0.01)


@pytest.mark.parametrize('change, parameter, problem', [
    ({'drum.initial_temperature_std_c': [10.0, 10.0]}, 'drum.initial_temperature_std_c',
     'has 2 items but drums.groups has 3'),
    ({'drum.share_std_fraction': [0.1, 0.1, 0.1, 0.1]}, 'drum.share_std_fraction',
     'has 4 items but drums.groups has 3'),
    ({'drum.initial_temperature_std_c': [10.0, 0.0, 10.0]}, 'drum.initial_temperature_std_c[1]',
     'is below the minimum 0.1'),
    ({'drum.thermal_model': 'newton'}, 'drum.thermal_model', 'is not one of paper, gsrs'),
    ({'drum.brake_fraction': 0.5}, 'drum.brake_fraction', 'unknown parameter'),
])
def test_bad_parameters_are_refused(config, change, parameter, problem):
    """Per-group lists of the wrong length and impossible values: one-line ConfigError."""
    params = dict(load_parameters().for_node('estimator'))
    params.update(change)
    with pytest.raises(ConfigError) as err:
        DrumFilterParams.from_params(params, config.drums, 'site.yaml')
    text = str(err.value)
    assert text.startswith('site.yaml: ') and f"'{parameter}'" in text and problem in text
    assert '\n' not in text
