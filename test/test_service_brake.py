# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The service-brake force from the pedal with a learned gain (issue 9, service_brake.py).

The brake-law states of the grade filter (gain kappa, push-out offset omega) converge on
force-balance windows and on a simulated drive of the independent truth (fading linings,
sim/lining.py); the pedal force's sigma; the fade law against SAE J866; bad pedal values
counted by the plausibility table, never fatal.
"""

import math

from brake_monitor.estimation.estimator import Estimator
from brake_monitor.estimation.grade import GradeEstimator, GradeFilterParams, I_GAIN, \
    I_OFFSET
from brake_monitor.estimation.service_brake import law_relative_std, pedal_force, \
    PedalChamber, ServiceBrakeParams
from brake_monitor.j1939.ingest import J1939Ingest
from brake_monitor.measurement import Measurement
from brake_monitor.replay.outputs import service_brake_columns
from brake_monitor.settings.model import load_config
from brake_monitor.sim.lining import LiningFriction
from brake_monitor.sim.profiles import builtin_profile
from brake_monitor.sim.truck import simulate, TruckSettings
from brake_monitor.sim.writer import FieldLogger
import numpy as np
import pytest

G = 9.80665


# -- the fade law of the truth (sim/lining.py) ----------------------------------------------
#: SAE J866 (2019) Table 1: friction code letters, [low, high] of mu.
J866_CODES = {'E': (0.25, 0.35), 'F': (0.35, 0.45)}
#: SAE J661: the normal friction is the mean at these temperatures of the second fade curve.
J661_NORMAL_C = (93.0, 121.0, 149.0, 204.0)


def _mu(law, temp_c):
    return law.mu_normal * law.temperature_factor(np.array(temp_c, dtype=float),
                                                  np.full(len(temp_c), law.fade_fraction))


def test_fade_law_is_an_sae_j866_ff_lining_losing_10_to_25_percent():
    """SAE J866: normal mu (J661 points) in code F, hot mu up to 343 degC in code E or F."""
    law = LiningFriction()
    normal = float(np.mean(_mu(law, J661_NORMAL_C)))
    assert J866_CODES['F'][0] < normal <= J866_CODES['F'][1]
    hot = _mu(law, np.linspace(204.0, 343.0, 10))
    assert np.all(hot > J866_CODES['E'][0]) and np.all(hot <= J866_CODES['F'][1])
    drop = 1.0 - float(_mu(law, [350.0])[0] / _mu(law, [150.0])[0])
    assert 0.10 <= drop <= 0.25  # the issue: mu falls 10-25 % from ~150 to ~350 degC
    assert float(_mu(law, [100.0])[0]) == pytest.approx(law.mu_normal)
    assert law.speed_factor(25.0) < law.speed_factor(11.1) == pytest.approx(1.0)


def test_independent_truth_gain_fades_per_drum_and_paper_truth_does_not():
    config = load_config()
    profile = builtin_profile('steep_short')
    ind = simulate(profile, config, seed=5, truck=TruckSettings(truth='independent'))
    factor = ind.arrays['lining_factor']
    assert factor.shape == ind.arrays['drum_temp_c'].shape
    hot = ind.arrays['drum_temp_c'] > 170.0
    assert np.any(hot) and np.all(factor[hot] < 1.0)
    assert np.ptp(factor[-1]) > 0.0  # each drum its own lining and temperature
    paper = simulate(profile, config, duration_s=20.0, seed=5)
    assert 'lining_factor' not in paper.arrays


# -- the pedal chamber and the pedal force's sigma -------------------------------------------
def _params(**changes):
    p = ServiceBrakeParams.defaults()
    return p.__class__(**{**p.__dict__, **changes}) if changes else p


def test_chamber_lag_is_first_order_and_a_lost_pedal_is_none():
    p = _params()
    chamber = PedalChamber(p)
    assert chamber.step(0.0, 0.0) == 0.0
    u = chamber.step(p.lag_s, 0.5)
    assert u == pytest.approx(0.5 * (1.0 - math.exp(-1.0)))
    assert chamber.step(p.lag_s + 0.1, None) is None
    assert chamber.step(p.lag_s + 0.2, math.nan) is None
    assert chamber.step(p.lag_s + 0.3, 0.2) == 0.2  # a new start: no lag history


def test_pedal_force_sigma_from_the_law_covariance_and_the_pedal_resolution():
    p = _params()
    k0 = 300e3
    zero = np.zeros((2, 2))
    f = pedal_force(p, k0, 1.0, 0.04, zero, 0.10, 0.0)
    assert f.force_n == pytest.approx(k0 * 0.06)
    # only the quantisation of SPN 521 (0.4 %/bit, uniform): K0 kappa 0.004 / sqrt(12)
    assert f.std_n == pytest.approx(k0 * 0.004 / math.sqrt(12.0))
    assert f.white_psd_n2s == pytest.approx(2.0 * (p.white_fraction * f.force_n) ** 2
                                            * p.white_time_s)
    cov = np.array([[0.01, 0.0004], [0.0004, 0.0001]])
    f2 = pedal_force(p, k0, 1.0, 0.04, cov, 0.10, 0.0)
    var_law = 0.01 * 0.01 + 0.0001 - 2.0 * 0.1 * 0.0004
    assert f2.std_n == pytest.approx(k0 * math.sqrt(var_law + (0.004 / math.sqrt(12)) ** 2))
    assert law_relative_std(1.0, 0.04, cov, 0.10) == pytest.approx(math.sqrt(var_law) / 0.06)
    # released: no force, the law's error kept at the typical pedal (coupled off)
    off = pedal_force(p, k0, 1.0, 0.04, cov, 0.0, 0.10)
    assert off.force_n == 0.0 and off.std_n == pytest.approx(k0 * math.sqrt(var_law))
    assert law_relative_std(1.0, 0.04, cov, 0.03) == math.inf


def test_learned_threshold_must_be_below_the_prior():
    from brake_monitor.errors import ConfigError
    with pytest.raises(ConfigError, match='service_brake.learned_std_fraction'):
        _params(learned_std_fraction=0.5).validate()


# -- the brake-law states of the grade filter ------------------------------------------------
def test_brake_law_states_converge_on_force_balance_windows():
    """Coasting and braking windows on a known grade: kappa and omega to the truth."""
    rng = np.random.default_rng(3)
    m0, k0 = 40000.0, 300e3
    kappa_true, omega_true = 0.8, 0.03
    filt = GradeEstimator(GradeFilterParams.defaults(), m0, 0.05, 0.3, 0.0, 0.045, 0.01)
    f = 0.006
    grade = -0.05
    sin_t = grade / math.sqrt(1.0 + grade * grade)
    x = 0.0
    for k in range(600):
        x += 10.0
        filt.predict_to(x)
        filt.update_altitude(grade * x + rng.normal(0.0, 0.3), float(k))
        u = rng.uniform(0.05, 0.2) if k % 3 else 0.0
        service = k0 * max(kappa_true * u - omega_true, 0.0)
        accel = rng.normal(0.0, 0.02)
        # F_wheel - F_air = m (a + g sin + g f) + F_service (+ noise)
        wheel = m0 * (accel + G * sin_t + G * f / math.sqrt(1 + grade ** 2)) + service
        wheel += rng.normal(0.0, 500.0)
        pushed = u > 0.0
        filt.update_force_balance(wheel, accel, f, 500.0 ** 2, float(k),
                                  k0 * u if pushed else 0.0, k0 if pushed else 0.0)
    cov = filt.brake_law_covariance
    assert filt.brake_gain_updates > 300
    assert abs(filt.brake_gain - kappa_true) < 3.0 * math.sqrt(cov[0, 0]) + 0.01
    assert abs(filt.pedal_offset - omega_true) < 3.0 * math.sqrt(cov[1, 1]) + 0.002
    assert math.sqrt(cov[0, 0]) < 0.05  # from the 30 % prior
    assert np.all(np.linalg.eigvalsh(filt.full_covariance) > 0.0)
    assert abs(filt.grade - grade) < 0.005


def test_without_pedal_windows_the_law_states_keep_their_prior():
    filt = GradeEstimator(GradeFilterParams.defaults(), 40000.0, 0.05, 0.3, 0.05, 0.045, 0.01)
    for k in range(50):
        filt.predict_to(100.0 * (k + 1))
        filt.update_altitude(-0.03 * 100.0 * (k + 1), float(k))
        filt.update_force_balance(40000.0 * G * -0.025, 0.0, 0.006, 1e6, float(k))
    p = filt.full_covariance
    assert filt.brake_gain == 1.0 and filt.pedal_offset == 0.045
    assert p[I_GAIN, I_GAIN] == pytest.approx(0.09)  # capped at the prior's variance
    assert np.all(p[I_GAIN, :I_GAIN] == 0.0) and np.all(p[I_OFFSET, :I_GAIN] == 0.0)


# -- a simulated drive: the gain learned, the pedal force used --------------------------------
def _pedal_params(use=True):
    from brake_monitor.settings.files import load_parameters
    params = dict(load_parameters().for_node('estimator'))
    params['service_brake.use_pedal'] = use
    return params


@pytest.fixture(scope='module')
def steep_drive():
    config = load_config()
    result = simulate(builtin_profile('steep_short'), config, seed=7,
                      truck=TruckSettings(truth='independent'))
    frames = list(FieldLogger(result).frames())
    ingest = J1939Ingest()
    est = Estimator(config, _pedal_params())
    out = []
    for frame in frames:
        for m in ingest.feed(frame):
            out.extend(est.update(m))
    out.extend(est.flush())
    return result, est, out


def test_brake_law_learned_on_a_simulated_drive(steep_drive):
    """The learned force at the typical pedal is the truth's (fading gains, 30 kPa push-out)."""
    result, est, out = steep_drive
    a = result.arrays
    demand = a['brake_demand_kpa'] / 800.0  # the pedal: demand over full application
    braking = a['service_brake_force_n'] > 1000.0
    assert est.grade.brake_gain_updates > 100
    u = est.pedal_chamber.typical_applied
    near = braking & (np.abs(demand - u) < 0.01)
    assert np.count_nonzero(near) > 100
    true_force = float(np.median(a['service_brake_force_n'][near]))
    g = est.grade
    law = est.brake_gain_prior_n * (g.brake_gain * u - g.pedal_offset)
    rel = law_relative_std(g.brake_gain, g.pedal_offset, g.brake_law_covariance, u)
    assert abs(law / true_force - 1.0) < max(3.0 * rel, 0.1)
    assert rel < 0.3 < ServiceBrakeParams.defaults().gain_prior_std_fraction * 1.01 + 0.3
    sources = {e.service_brake_source for e in out}
    assert sources <= {0.0, 1.0}
    assert all(math.isfinite(e.brake_gain_n) for e in out)
    assert math.isfinite(out[-1].pedal_applied_fraction)
    row = service_brake_columns(out[-1])
    assert row['service_brake_source'] in ('pedal', 'energy_balance')
    assert est.model_diagnostics()['brake_gain_updates'] == est.grade.brake_gain_updates


def test_pedal_disabled_leaves_the_law_at_its_prior(steep_drive):
    result, _, _ = steep_drive
    est = Estimator(load_config(), _pedal_params(False))
    ingest = J1939Ingest()
    out = []
    for frame in list(FieldLogger(result).frames())[:60000]:
        for m in ingest.feed(frame):
            out.extend(est.update(m))
    assert est.grade.brake_gain_updates == 0 and est.grade.brake_gain == 1.0
    assert all(e.service_brake_source == 0.0 for e in out)
    assert all(math.isnan(e.pedal_applied_fraction) for e in out)


def test_bad_pedal_values_are_counted_not_fatal():
    est = Estimator(load_config(), _pedal_params())
    out = []
    t = 0.0
    bad = (math.nan, 5.0, -1.0, math.inf)
    for k in range(200):
        t = 0.1 * k
        ms = [Measurement(t, 'wheel_speed_mps', 15.0, 0x0B),
              Measurement(t, 'brake_switch', 1.0, 0x0B),
              Measurement(t, 'current_gear', 8.0, 0x03),
              Measurement(t, 'brake_pedal_fraction', bad[k % 4] if k % 5 == 0 else 0.15, 0x0B)]
        for m in ms:
            out.extend(est.update(m))
    out.extend(est.flush())
    assert len(out) == 200
    assert est.counters.get('implausible.brake_pedal_fraction', 0) == 40
    assert all(math.isfinite(e.service_brake_force_n) for e in out)
    assert all(math.isfinite(x) for e in out for x in e.drum_temperature_c)
