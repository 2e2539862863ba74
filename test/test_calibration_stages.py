# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Issue 9 calibration in two stages: the engine-brake scale from the force balance, then the drums.

Stage 1 (``analysis/calibration_vehicle.py``) is tested on real simulated bags
(``brake-monitor simulate``, rosbags MCAP, replayed through the whole pipeline) and on
synthetic windows whose answer is known exactly; the correlation report of stage 2 on a drum
model fed constant inputs, where a first-order model shows only a gain and a time constant per
group (share, heat capacity and convection trade, the module docstring of
``analysis/calibration.py``).
"""

import math

from brake_monitor.analysis import calibration as cal
from brake_monitor.analysis import calibration_vehicle as cv
from brake_monitor.commands.calibrate import trade_lines, vehicle_stage
from brake_monitor.replay.recording import record_bag
from helpers.bag_replay_helpers import simulate_bag
import numpy as np
import pytest

#: A 2 % descent after 500 m at 1 %: at 45 km/h the paper truck's engine brake holds the
#: speed with brake taps, so the bag has service-brake-free engine-braking windows.
GENTLE = [(0.0, 1000.0), (500.0, 995.0), (8000.0, 845.0)]


def _profile(tmp_path):
    path = tmp_path / 'gentle.csv'
    x = np.arange(0.0, 8001.0, 50.0)
    elev = np.interp(x, [p[0] for p in GENTLE], [p[1] for p in GENTLE])
    path.write_text('chainage_m,elevation_m\n'
                    + ''.join(f'{a:g},{b:.3f}\n' for a, b in zip(x, elev)))
    return path


@pytest.fixture(scope='module')
def gentle_bags(tmp_path_factory):
    """Two simulated 400 s bags of the gentle descent: ideal sensors, noisy ones (no tunnel)."""
    tmp = tmp_path_factory.mktemp('gentle')
    profile = _profile(tmp)
    common = ('--profile', str(profile), '--speed', '45', '--seed', '3', '--duration', '400',
              '--no-thermocouple-pgn')
    ideal = simulate_bag(tmp / 'ideal', *common, '--ideal-sensors')
    noisy = simulate_bag(tmp / 'noisy', *common, '--no-gnss-outages')
    return tmp, ideal, noisy


def _scale_file(tmp, scale):
    path = tmp / f'scale_{scale:g}.yaml'
    path.write_text('/**:\n  ros__parameters:\n    calibration:\n'
                    f'      engine_brake_scale: {scale}\n')
    return path


def test_stage1_recovers_the_engine_brake_scale_of_a_simulated_bag(gentle_bags):
    """
    The simulator's paper truth brakes with the estimator's own engine model (scale 1).

    Replayed with ``calibration.engine_brake_scale: 0.7`` (a wrong calibration: the formed
    engine braking is 0.7 of the truth's), stage 1 says the engine braking is 1 / 0.7 of what
    that replay formed: scale 1.0 within 5 % and two standard errors; the estimate hardly
    depends on the scale the bag was replayed with.
    """
    tmp, ideal, _ = gentle_bags
    wrong = record_bag(ideal, [_scale_file(tmp, 0.7)]).inputs.vehicle
    right = record_bag(ideal).inputs.vehicle
    assert wrong.engine_brake_scale == pytest.approx(0.7)
    fit = cv.fit_vehicle([wrong])
    assert fit.determined, fit.problems
    braking = [w for w in fit.windows if not w.driving]
    assert len(braking) >= 4
    assert fit.engine_brake_scale == pytest.approx(1.0, abs=0.05)
    assert fit.engine_brake_std < 0.15
    assert abs(fit.engine_brake_scale - 1.0) <= 2.0 * fit.engine_brake_std
    # the same within 2 %: the replay's scale also moves its speed filter's and grade
    # filter's force balance a little (not the GNSS altitude stage 1 uses)
    assert cv.fit_vehicle([right]).engine_brake_scale == pytest.approx(
        fit.engine_brake_scale, abs=0.02)
    # the bus reported it (EEC3 + ERC1 of the simulated ECU): the prior is the bus's
    assert wrong.measured_fraction() > 0.9


def test_stage1_with_noisy_gnss_within_its_standard_error(gentle_bags):
    """GNSS altitude with its Gauss-Markov errors (no outage): s = 1 within 2 sigma."""
    _, _, noisy = gentle_bags
    rec = record_bag(noisy)
    fit = cv.fit_vehicle([rec.inputs.vehicle])
    assert fit.determined, fit.problems
    assert abs(fit.engine_brake_scale - 1.0) <= 2.0 * fit.engine_brake_std
    hold, lines = vehicle_stage([rec.inputs])
    assert any('held in stage 2' in line for line in lines)
    # combined with the bus's prior (about 1 +- 0.05): close to 1, a smaller sigma than either
    assert hold[0] == pytest.approx(1.0, abs=0.05)
    prior = cv.combine_scale(fit, rec.inputs.vehicle.measured_fraction()).prior_std
    assert cv.BUS_PRIOR_STD <= prior < 0.06  # a few table6 steps at the start
    assert hold[1] < min(fit.engine_brake_std, prior)


def _synthetic(name, s_true, r_true, rng, n_windows=12, driving=False):
    """Return VehicleInputs of constant-speed windows that follow s_true and r_true."""
    dt, v, mass = 0.1, 12.0, 40000.0
    steps = int(n_windows * 25.0 / dt)
    t = np.arange(steps) * dt
    eb = np.where(driving, 0.0, 6000.0 + 3000.0 * np.sin(t / 37.0))
    drive = np.where(driving, 9000.0 + 2000.0 * np.sin(t / 23.0), 0.0)
    roll = np.full(steps, 3500.0)
    air = np.full(steps, 500.0)
    # altitude from the energy balance at constant speed: m g dh = (F_drive - s F_eb -
    # r F_roll - F_air) v dt
    dh = (drive - s_true * eb - r_true * roll - air) * v * dt / (mass * cv.G)
    h = 500.0 + np.concatenate([[0.0], np.cumsum(dh[:-1])])
    fixes = np.arange(0.0, t[-1], 1.0)
    alt = np.interp(fixes, t, h) + 0.05 * rng.standard_normal(len(fixes))
    return cv.VehicleInputs(name, t, np.full(steps, v), np.full(steps, mass), eb, drive,
                            np.zeros(steps), roll, air, np.ones(steps, dtype=bool), 1.0, 1.0,
                            (fixes, alt), np.ones(steps, dtype=bool))


def test_stage1_separates_engine_brake_and_rolling_with_fuelled_windows():
    """Engine-braking and fuelled windows: s and r recovered; their correlation reported."""
    rng = np.random.default_rng(4)
    bags = [_synthetic('coast', 1.3, 0.8, rng),
            _synthetic('climb', 1.3, 0.8, rng, driving=True)]
    fit = cv.fit_vehicle(bags, fit_rolling=True)
    assert fit.determined
    assert fit.engine_brake_scale == pytest.approx(1.3, abs=0.03)
    assert fit.rolling_scale == pytest.approx(0.8, abs=0.03)
    assert -1.0 < fit.correlation < 0.0  # more engine braking, less rolling
    assert any('rolling resistance factor' in line for line in fit.lines())
    # without the climb s and r are nearly one column: they trade, or are not separable
    alone = cv.fit_vehicle(bags[:1], fit_rolling=True)
    assert abs(alone.correlation) > abs(fit.correlation)
    if abs(alone.correlation) > cv.MAX_SCALE_ROLLING_CORRELATION:
        assert 'not separable' in alone.problems[0]


def test_stage1_says_when_it_cannot_determine_the_scale():
    """Fuelled windows only: no engine braking; said, and stage 2 holds the source's prior."""
    rng = np.random.default_rng(5)
    fit = cv.fit_vehicle([_synthetic('climb', 1.0, 1.0, rng, driving=True)])
    assert not fit.determined
    assert 'too little engine braking' in fit.problems[0]
    est = cv.combine_scale(fit, measured_fraction=1.0)
    assert (est.value, est.std) == (1.0, cv.BUS_PRIOR_STD)
    assert 'does not determine' in est.lines()[0]
    model = cv.combine_scale(None, measured_fraction=0.0)
    assert model.std == cv.MODEL_PRIOR_STD


def test_stage1_skips_steps_without_gnss_altitude():
    """A GNSS outage: no window ends in it (each end needs altitude fixes)."""
    rng = np.random.default_rng(6)
    inp = _synthetic('coast', 1.0, 1.0, rng)
    times, alt = inp.altitude
    keep = (times < 60.0) | (times > 200.0)
    inp.altitude = (times[keep], alt[keep])
    windows = cv.balance_windows(inp)
    assert windows
    for w in windows:
        assert not 60.0 + cv.ALTITUDE_AVERAGE_S < w.start_s < 200.0 - cv.ALTITUDE_AVERAGE_S
        assert not 60.0 + cv.ALTITUDE_AVERAGE_S < w.end_s < 200.0 - cv.ALTITUDE_AVERAGE_S
    assert cv.fit_vehicle([inp]).engine_brake_scale == pytest.approx(1.0, abs=0.05)


# -- stage 2: the held scale and the correlation report ---------------------------------------

def _constant_bag(config, name='constant'):
    """Return FitInputs of 20 min at 40 km/h, constant service power, the model's readings."""
    n = 1200
    t = np.arange(n, dtype=float)
    inputs = cal.FitInputs(name, t, np.full(n, 11.0), np.full(n, 15.0), np.full(n, 8000.0),
                           np.full(n, 18000.0), np.zeros(n, dtype=bool), 1.0)
    temps = cal.open_loop_temperatures(config, inputs, 1.0, (40.0, 40.0, 40.0))
    rng = np.random.default_rng(7)
    for j, g in enumerate(config.drums.groups):
        inputs.observations[g.name] = (t, temps[:, j] + 0.2 * rng.standard_normal(n))
    return inputs


def test_correlation_names_parameters_that_trade(config):
    """
    Constant inputs: per group only the gain and the time constant are seen.

    The fit's correlation matrix is symmetric with a unit diagonal, and share, heat capacity
    and convection of a group trade (|rho| > 0.9): FitResult.trades and calibrate's stderr
    line say so.
    """
    bag = _constant_bag(config)
    result = cal.fit(config, [bag], hold_engine_brake=(1.0, 0.05))
    corr = result.correlation
    assert corr.shape == (len(result.free_names),) * 2
    assert np.allclose(corr, corr.T) and np.allclose(np.diag(corr), 1.0)
    assert 'engine_brake_scale' not in result.free_names  # held
    assert result.trades
    pair = {result.trades[0][0].split('[')[0], result.trades[0][1].split('[')[0]}
    assert pair <= {'share', 'heat_capacity', 'convection', 'T0'}
    lines = trade_lines(result)
    assert len(lines) == len(result.trades)
    assert 'parameters trade' in lines[0] and f'{result.trades[0][2]:+.3f}' in lines[0]
    assert all(abs(rho) > cal.TRADE_CORRELATION for _, _, rho in result.trades)


def test_held_scale_is_not_fitted(config):
    """hold_engine_brake: the scale stays at its value, its std is the one given."""
    bag = _constant_bag(config)
    result = cal.fit(config, [bag], hold_engine_brake=(0.93, 0.04))
    assert result.engine_brake_held
    assert result.parameters.engine_brake_scale == pytest.approx(0.93)
    i = result.names.index('calibration.engine_brake_scale')
    assert result.std_errors[i] == pytest.approx(0.04)
    assert math.isfinite(result.condition_number)
    free = cal.fit(config, [bag])
    assert 'engine_brake_scale' in free.free_names
