# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Grade from the force balance and the vehicle mass (issue 9 part 2), unit and simulated."""

import dataclasses
import math

from brake_monitor.estimation.grade import GradeEstimator, GradeFilterParams
from brake_monitor.estimation.grade_force_balance import BalanceStep, ForceBalanceWindow
from brake_monitor.estimation.mass import CvwMass, mass_source
from helpers.bench_loader import load_benchmark
import numpy as np
import pytest

G = 9.80665
M0 = 49000.0


def _step(t, v, force=-20000.0, free=True, gear=9):
    return BalanceStep(t, v, force, 1.0e6, 800.0, 0.007, 1.0e4, free, gear)


def test_window_takes_the_speed_difference_and_averages_the_forces():
    window = ForceBalanceWindow(GradeFilterParams.defaults())  # period 1 s, settle 1.5 s
    samples = [window.push(_step(0.1 * k, 15.0 + 0.02 * k, force=-20000.0 + k), M0)
               for k in range(40)]
    done = [s for s in samples if s is not None]
    assert len(done) == 2  # blocked 1.5 s at the start (gear first seen), then 1 s windows
    assert done[0].accel_mps2 == pytest.approx(0.2)
    assert done[0].wheel_minus_air_n == pytest.approx(-20000.0 + np.mean(range(16, 26)) - 800.0)
    assert done[0].rolling_coefficient == pytest.approx(0.007)
    # torque variance persists (not divided by the steps), plus the acceleration noise
    accel_var = (1.04 * M0 * math.sqrt(2.0) * 0.02 / 1.0) ** 2
    assert done[0].variance_n2 == pytest.approx(1.0e6 + 1.0e4 + accel_var, rel=1e-6)


def test_window_waits_after_braking_a_shift_and_slow_speed():
    window = ForceBalanceWindow(GradeFilterParams.defaults())
    t = [0.1 * k for k in range(200)]
    out = []
    for k, tk in enumerate(t):
        braking = 50 <= k < 60
        gear = 9 if k < 120 else 10
        out.append(window.push(_step(tk, 2.0 if 150 <= k < 160 else 15.0, free=not braking,
                                     gear=gear), M0))
    times = [s.time_s for s in out if s is not None]
    assert times and not any(5.0 <= x < 7.5 for x in times)  # braking 5-6 s, settle 1.5 s
    assert not any(12.0 <= x < 13.5 for x in times)  # shift at 12 s
    assert not any(15.0 <= x < 17.5 for x in times)  # below min_speed_mps 15-16 s


def _consistent(filt, grade, mass_kg, accel, f=0.007):
    """Return y = F_wheel - F_air of a truck of ``mass_kg`` on ``grade`` (no errors)."""
    c = 1.0 / math.sqrt(1.0 + grade * grade)
    return mass_kg * (filt.params.rotating_mass_factor * accel + G * (grade * c + f * c))


def test_force_balance_alone_finds_the_grade_without_gnss():
    filt = GradeEstimator(None, M0, 0.05)
    sigma_n = 800.0
    rng = np.random.default_rng(3)
    for k in range(120):
        filt.predict_to(15.0 * (k + 1))
        y = _consistent(filt, -0.04, M0, 0.0) + sigma_n * rng.standard_normal()
        assert filt.update_force_balance(y, 0.0, 0.007, sigma_n ** 2, float(k))
    assert filt.grade == pytest.approx(-0.04, abs=0.003)
    # the bias state keeps the grade std honest: not below the unobservable bias
    assert filt.grade_std >= 0.5 * filt.params.force_balance_bias_std
    assert filt.counters['force_balance_updates'] == 120
    assert not filt.outage(119.0)


def test_mass_from_excited_driving_with_known_grade():
    """Vahidi et al. 2005: grade known (GNSS), accelerations vary: the mass is observable."""
    truth_mass = 44000.0
    filt = GradeEstimator(None, M0, 0.1)
    rng = np.random.default_rng(4)
    for k in range(300):
        x = 15.0 * (k + 1)
        filt.predict_to(x)
        filt.update_altitude(500.0 + 0.01 * x + 0.5 * rng.standard_normal(), float(k))
        accel = 0.4 * math.sin(k / 7.0)
        y = _consistent(filt, 0.01, truth_mass, accel) + 500.0 * rng.standard_normal()
        filt.update_force_balance(y, accel, 0.007, 500.0 ** 2, float(k))
    assert filt.mass_kg == pytest.approx(truth_mass, rel=0.02)
    assert filt.mass_std_kg < 0.05 * truth_mass
    assert mass_source(filt) == 'estimated'


def test_constant_speed_on_unknown_grade_leaves_the_mass_at_its_prior():
    filt = GradeEstimator(None, M0, 0.05)
    for k in range(200):
        filt.predict_to(15.0 * (k + 1))
        filt.update_force_balance(_consistent(filt, -0.03, M0, 0.0), 0.0, 0.007, 800.0 ** 2,
                                  float(k))
    assert mass_source(filt) == 'prior'  # not jointly observable without excitation


def test_cvw_is_a_mass_measurement_once_per_value_and_only_when_plausible():
    params = GradeFilterParams.defaults()
    filt = GradeEstimator(params, M0, 0.05)
    cvw = CvwMass(params, M0)
    assert not cvw.apply(M0 * 2.0, filt) and cvw.counters['cvw_implausible'] == 1
    assert cvw.apply(46000.0, filt) and mass_source(filt) == 'cvw'
    first = (filt.mass_kg, filt.mass_std_kg)
    assert not cvw.apply(46100.0, filt)  # within its std: the same EBS estimate again
    assert (filt.mass_kg, filt.mass_std_kg) == first and cvw.counters['cvw_repeated'] == 1
    # prior 5 %, CVW 3 %: the weighted mean and the combined std
    w = 0.05 ** 2 / (0.05 ** 2 + (0.03 * 46000.0 / M0) ** 2)
    assert filt.mass_kg == pytest.approx(M0 + w * (46000.0 - M0), rel=1e-6)
    off = CvwMass(dataclasses.replace(params, use_cvw=False), M0)
    assert not off.apply(46000.0, GradeEstimator(params, M0, 0.05))


def test_covariance_stays_positive_definite_through_every_update():
    filt = GradeEstimator(None, M0, 0.05)
    rng = np.random.default_rng(5)
    for k in range(300):
        filt.predict_to(12.0 * (k + 1))
        if k % 3 == 0:
            filt.update_altitude(300.0 - 0.02 * 12.0 * k + 3.0 * rng.standard_normal(),
                                 float(k))
        filt.update_force_balance(_consistent(filt, -0.02, 47000.0, 0.1 * rng.standard_normal())
                                  + 2000.0 * rng.standard_normal(), 0.0, 0.007, 2000.0 ** 2,
                                  float(k))
    p = filt.full_covariance
    assert np.allclose(p, p.T) and np.all(np.linalg.eigvalsh(p) > 0.0)


def test_simulated_drive_grade_with_and_without_gnss_and_mass_without_cvw():
    """
    Looser versions of the issue's targets on the simulator's independent truth (bench_grade_mass).

    Rolling route, 46 t truck against a 49 t prior, 5 minutes. The benchmark measures (seed 1,
    420 s): grade RMS 0.34 % with GNSS, 0.43 % without, mass without CVW +0.2 % at 5 min
    (before the issue 9 part 2 tuning: 0.56 %, 0.47 %, +3.0 %).
    """
    bench = load_benchmark('bench_grade_mass')
    from brake_monitor.settings.model import load_config
    from brake_monitor.sim.truck import simulate, TruckSettings
    from brake_monitor.sim.writer import FieldLogger, LoggerSettings
    config = load_config()
    result = simulate(bench.rolling_profile(1), config, speed_kmh=60.0, duration_s=310.0,
                      seed=1, truck=TruckSettings(mass_kg=46000.0, truth='independent'))
    settings = LoggerSettings()
    frames = list(FieldLogger(result, settings).frames())
    rms = {}
    for case in ('gnss', 'no_gnss', 'no_cvw'):
        estimates, est = bench.replay(frames, bench.CASES[case], config)
        rms[case], _, mass, _ = bench.figures(result, estimates, settings.start_time_s, 30.0)
        assert est.grade.force_balance_updates > 150, case
        if case == 'no_cvw':
            assert mass == pytest.approx(46000.0, rel=0.05)
            assert estimates[-1].mass_std_kg < 0.05 * config.vehicle.mass_kg  # below prior
    assert rms['gnss'] < 0.008 and rms['no_gnss'] < 0.008
