# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""thermal_model two_node: drum + hub/wheel per drum, in the model, the filter and calibrate."""

import dataclasses
from dataclasses import replace

from brake_monitor.analysis import calibration as cal
from brake_monitor.errors import ConfigError
from brake_monitor.estimation.drums import DrumEstimator, DrumFilterParams, DrumInputs
from brake_monitor.physics.drum_model import drum_power_split_w, PaperDrumModel
from brake_monitor.physics.radiation import RadiationDrumModel
from brake_monitor.physics.thermal_model import make_thermal_model
from brake_monitor.physics.two_node import expm2, TwoNodeDrumModel
from brake_monitor.settings.files import load_parameters
from brake_monitor.settings.model import load_config
import numpy as np
import pytest
from scipy.linalg import expm

POWER_W = np.array([9000.0, 11000.0, 8000.0])
SPEED = 11.0
AMBIENT = 15.0


@pytest.fixture(scope='module')
def config():
    return load_config()


def _with(config, **params):
    return replace(config, params={**config.params, **params})


def _model(config, **params):
    return TwoNodeDrumModel(_with(config, **{f'two_node.{k}': v for k, v in params.items()}))


def test_expm2_is_the_matrix_exponential():
    """The closed form equals scipy's expm, also for equal eigenvalues and zero coupling."""
    rng = np.random.default_rng(3)
    cases = [(-0.3, 0.1, 0.2, -0.5), (-0.2, 0.0, 0.0, -0.2), (-1e-4, 1e-6, 2e-6, -3e-4),
             (-0.4, 0.0, 0.3, -0.1)]
    cases += [tuple(v) for v in -rng.uniform(0.0, 2.0, (20, 4)) * [1, -1, -1, 1]]
    for m in cases:
        got = np.array(expm2(*m), dtype=float).reshape(2, 2)
        assert got == pytest.approx(expm(np.array(m).reshape(2, 2)), rel=1e-10, abs=1e-13)


def test_no_conductance_is_the_radiation_model_and_without_radiation_the_papers(config):
    """G = 0 and k = 0: the drum node steps as paper_radiation; with eps = 0 as Eq. 7-11."""
    model = _model(config, conductance_w_per_k=[0.0] * 3, heat_capacity_slope_per_k=0.0)
    radiation = RadiationDrumModel(config)
    t0 = np.array([180.0, 120.0, 90.0])
    for dt in (0.1, 10.0, 300.0):
        drum, hub = model.step_nodes(t0, [40.0] * 3, POWER_W, SPEED, AMBIENT, dt)
        assert drum == pytest.approx(radiation.step(t0, POWER_W, SPEED, AMBIENT, dt), rel=1e-12)
    assert model.rate_coefficients(POWER_W, SPEED, AMBIENT, temp_c=t0)[0] == pytest.approx(
        radiation.rate_coefficients(POWER_W, SPEED, AMBIENT, temp_c=t0)[0], rel=1e-12)
    cold = TwoNodeDrumModel(_with(config, **{'two_node.conductance_w_per_k': [0.0] * 3,
                                             'two_node.heat_capacity_slope_per_k': 0.0,
                                             'radiation.emissivity': 0.0}))
    drum, _ = cold.step_nodes(t0, [40.0] * 3, POWER_W, SPEED, AMBIENT, 60.0)
    assert drum == pytest.approx(PaperDrumModel(config).step(t0, POWER_W, SPEED, AMBIENT, 60.0),
                                 rel=1e-12)


def test_energy_is_conserved_over_a_descent(config):
    """Heat in = stored in drum and hub + convected by both (linear case: eps = 0, k = 0)."""
    model = TwoNodeDrumModel(_with(config, **{'radiation.emissivity': 0.0,
                                              'two_node.heat_capacity_slope_per_k': 0.0}))
    c_d = np.asarray(model.heat_capacity_j_per_k())
    c_h = np.asarray(model.hub_heat_capacity_j_per_k())
    ha = np.asarray(model.conductance_w_per_k(SPEED))
    hub_loss = np.asarray(model.hub_loss_w_per_k(SPEED))
    td, th = np.full(3, 60.0), np.full(3, 35.0)
    start = c_d * td + c_h * th
    lost = np.zeros(3)
    dt, sub = 5.0, 200
    for k in range(120):  # 10 min: 6 min braking, 4 min cooling
        power = POWER_W if k < 72 else np.zeros(3)
        # the losses integrated over exact sub-steps (Simpson on the exact trajectory)
        pts = [model.step_nodes(td, th, power, SPEED, AMBIENT, dt * i / sub)
               for i in range(sub + 1)]
        d = np.array([p[0] for p in pts]) - AMBIENT
        h = np.array([p[1] for p in pts]) - AMBIENT
        w = np.ones(sub + 1)
        w[1:-1:2], w[2:-1:2] = 4.0, 2.0
        lost += (ha * (w @ d) + hub_loss * (w @ h)) * dt / sub / 3.0
        td, th = pts[-1]
    heat_in = model.heat_fraction * POWER_W * 72 * dt
    balance = c_d * td + c_h * th - start + lost
    assert balance == pytest.approx(heat_in, rel=1e-6)


def test_steady_state_is_the_series_path(config):
    """Under constant power both nodes settle where the flows balance (K + G H / (G + H))."""
    model = _model(config, heat_capacity_slope_per_k=0.0)
    start = np.full(3, 20.0)
    td, th = model.step_nodes(start, start, POWER_W, SPEED, AMBIENT, 1.0e6)
    # h_r is held at the step's start temperature
    k_loss = np.asarray(model.total_conductance_w_per_k(SPEED, AMBIENT, temp_c=start))
    g = np.asarray(model.flange_conductance_w_per_k())
    h = np.asarray(model.hub_loss_w_per_k(SPEED))
    d, b = np.asarray(td) - AMBIENT, np.asarray(th) - AMBIENT
    assert g * (d - b) == pytest.approx(h * b, rel=1e-9)  # the hub passes on what it gets
    assert model.heat_fraction * POWER_W == pytest.approx(k_loss * d + h * b, rel=1e-9)


def test_first_order_interface_is_the_series_path_on_the_drums_own_capacity(config):
    """rate_coefficients, power_gain (the advisor's): T_ss of the two-node steady state, C_d(T)."""
    model = _model(config, heat_capacity_slope_per_k=0.0)
    start = np.full(3, 20.0)
    td, _ = model.step_nodes(start, start, POWER_W, SPEED, AMBIENT, 1.0e6)
    a, t_ss = model.rate_coefficients(POWER_W, SPEED, AMBIENT, temp_c=start)
    assert t_ss == pytest.approx(td, rel=1e-9)
    gain = model.power_gain_k_per_w(SPEED, ambient_c=AMBIENT, temp_c=start)
    assert np.asarray(gain) * POWER_W == pytest.approx(np.asarray(t_ss) - AMBIENT, rel=1e-12)
    hot = np.full(3, 300.0)
    sloped = _model(config, heat_capacity_slope_per_k=5e-4)
    a_hot, _ = sloped.rate_coefficients(POWER_W, SPEED, AMBIENT, temp_c=hot)
    loss = np.asarray(sloped.reduced_conductance_w_per_k(SPEED, AMBIENT, temp_c=hot))
    c_20 = np.asarray(sloped.heat_capacity_j_per_k())
    assert a_hot == pytest.approx(loss / (c_20 * (1.0 + 5e-4 * 280.0)), rel=1e-12)


def test_held_step_follows_the_nonlinear_equations(config):
    """1 s steps (h_r and c(T) held) within 0.1 K of RK4 of the T^4 / c(T) equations."""
    model = _model(config, heat_capacity_slope_per_k=0.0009)
    td, th = np.full(3, 80.0), np.full(3, 50.0)
    yd, yh = td.copy(), th.copy()
    h = 0.05
    peak = 0.0
    for k in range(600):
        power = 2.0 * POWER_W if k < 420 else np.zeros(3)
        td, th = model.step_nodes(td, th, power, SPEED, AMBIENT, 1.0)
        for _ in range(20):
            def rate(a, b):
                return [np.asarray(v) for v in model.node_rates(a, b, power, SPEED, AMBIENT)]
            k1 = rate(yd, yh)
            k2 = rate(yd + h / 2 * k1[0], yh + h / 2 * k1[1])
            k3 = rate(yd + h / 2 * k2[0], yh + h / 2 * k2[1])
            k4 = rate(yd + h * k3[0], yh + h * k3[1])
            yd = yd + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
            yh = yh + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        assert np.max(np.abs(np.asarray(td) - yd)) < 0.1
        assert np.max(np.abs(np.asarray(th) - yh)) < 0.1
        peak = max(peak, float(np.max(yd)))
    assert peak > 250.0  # a real descent, radiation and c(T) matter


def test_heat_capacity_slope_default_is_incroperas_table(config):
    """c_p of plain carbon steel 434 J/(kg K) at 300 K, 559 at 600 K (Incropera Table A.1)."""
    model = TwoNodeDrumModel(config)
    ratio = np.asarray(model.drum_heat_capacity_at(326.85)) / np.asarray(
        model.drum_heat_capacity_at(26.85))
    assert ratio == pytest.approx(559.0 / 434.0, rel=0.03)


def test_two_node_parameters_must_match_the_groups(config, tmp_path):
    """A two_node list with the wrong length is one ConfigError naming the parameter."""
    bad = tmp_path / 'bad.yaml'
    bad.write_text('/**:\n  ros__parameters:\n    two_node:\n'
                   '      conductance_w_per_k: [10.0, 12.0]\n', encoding='utf-8')
    with pytest.raises(ConfigError, match='two_node.conductance_w_per_k'):
        load_config([bad])
    with pytest.raises(ConfigError, match='two_node.hub_heat_capacity_j_per_k'):
        TwoNodeDrumModel(_with(config, **{'two_node.hub_heat_capacity_j_per_k': [1.0e4]}))


# -- the filter ---------------------------------------------------------------------------

BRAKING = DrumInputs(speed_mps=SPEED, ambient_c=AMBIENT, service_force_n=5000.0, coupled=True,
                     force_std_n=1500.0, white_force_psd_n2s=2.0e6)


def _filter(config, model='two_node', **changes):
    base = DrumFilterParams.from_params(load_parameters().for_node('estimator'), config.drums)
    filt = DrumEstimator(config, dataclasses.replace(base, thermal_model=model, **changes))
    filt.initialise(0.0, AMBIENT, force_std_n=1500.0)
    return filt


def test_filter_carries_the_hubs_and_steps_as_the_model(config):
    """Hub states after eps; with zero error states the mean step is the model's."""
    filt = _filter(config, thermocouple_lag_s=0.0)
    assert filt.kf.dim_x == 3 * 3 + 2 and filt.hub_node
    filt.kf.x[:3, 0] = [150.0, 120.0, 100.0]
    filt.kf.x[8:11, 0] = [60.0, 50.0, 45.0]
    filt.set_inputs(BRAKING)
    power = drum_power_split_w(BRAKING.service_force_n * SPEED, config.drums)
    model = make_thermal_model('two_node', config)
    for dt in (0.1, 10.0, 600.0):
        _, x_new, _ = filt.transition(dt)
        drum, hub = model.step_nodes([150.0, 120.0, 100.0], [60.0, 50.0, 45.0], power, SPEED,
                                     AMBIENT, dt)
        assert x_new[:3] == pytest.approx(drum, rel=1e-12)
        assert x_new[8:11] == pytest.approx(hub, rel=1e-12)
    assert filt.hub_temperatures_c == pytest.approx([60.0, 50.0, 45.0])


def test_filter_jacobian_matches_finite_differences(config):
    """F of the two-node step is the derivative of its mean (h_r, c(T) held: at 5 %)."""
    filt = _filter(config, thermocouple_lag_s=4.0)
    n = filt.kf.dim_x
    filt.kf.x[:, 0] = [150.0, 120.0, 100.0, 0.05, -0.08, 0.02, 400.0, 0.1, 60.0, 50.0, 45.0,
                       140.0, 115.0, 98.0][:n]
    filt.set_inputs(BRAKING)
    f, x0, _ = filt.transition(5.0)
    for j in range(n):
        if j < 3:
            continue  # h_r(T) and c(T) are held over the step, not differentiated
        h = 1e-6 * max(1.0, abs(filt.kf.x[j, 0]))
        state = filt.kf.x.copy()
        state[j, 0] += h
        _, x1, _ = filt.transition(5.0, state)
        assert (x1 - x0) / h == pytest.approx(f[:, j], rel=1e-4, abs=1e-6)


def test_filter_stays_finite_and_positive_definite(config):
    """Random inputs, outliers and gaps: the covariance stays symmetric positive definite."""
    rng = np.random.default_rng(5)
    filt = _filter(config)
    t = 0.0
    for k in range(3000):
        t += float(rng.choice([0.1, 0.1, 0.5, 30.0]))
        filt.predict_to(t)
        brake = bool(rng.random() < 0.5)
        filt.set_inputs(DrumInputs(speed_mps=float(rng.uniform(0, 25)), ambient_c=AMBIENT,
                                   service_force_n=float(rng.uniform(0, 3e4)) * brake,
                                   coupled=brake, force_std_n=2000.0,
                                   white_force_psd_n2s=1e6))
        if k % 7 == 0:
            reading = float(rng.choice([filt.temperatures_c[0], 900.0, np.nan]))
            filt.update_thermocouple(f'steer_{k % 2 + 1}', reading, t)
        p = filt.covariance
        assert np.all(np.isfinite(filt.kf.x)) and np.all(np.isfinite(p))
    np.linalg.cholesky(0.5 * (p + p.T))


@pytest.mark.parametrize('model', ['paper', 'two_node'])
def test_lagged_thermocouples_are_followed_without_bias(config, model):
    """Readings of a 4 s first-order sensor: lag states track the drums, no lag 2-4 K low."""
    errors = {}
    for lag in (0.0, 4.0):
        filt = _filter(config, model, thermocouple_lag_s=lag)
        truth = _filter(config, model, use_thermocouples=False)
        dt, times, temps, est = 0.1, [], [], []
        for k in range(1, 4001):
            t = k * dt
            braking = (t % 200.0) < 120.0
            u = DrumInputs(speed_mps=SPEED, ambient_c=AMBIENT,
                           service_force_n=15000.0 if braking else 0.0, coupled=braking,
                           force_std_n=1500.0)
            for f in (truth, filt):
                f.predict_to(t)
                f.set_inputs(u)
            times.append(t)
            temps.append(truth.temperatures_c)
            est.append(filt.temperatures_c)
            if k % 10 == 0:  # 1 Hz readings of the lagged sensor on one drum of each group
                read = cal.lagged_readings(np.array(times), np.array(temps), 4.0)[-1]
                for j, name in enumerate(filt.names):
                    filt.update_thermocouple(f'{name}_1', float(read[j]), t)
        err = (np.array(est) - np.array(temps))[1000:, 0]
        errors[lag] = (float(np.mean(err)), float(np.sqrt(np.mean(err ** 2))))
    assert abs(errors[4.0][0]) < 0.05 and errors[4.0][1] < 0.1
    assert errors[0.0][0] < -1.0  # the lag unmodelled: the estimate trails


# -- calibrate ----------------------------------------------------------------------------

def _bag(name, speed, force, brake=(50.0, 450.0), n=3000, dt=0.2):
    t = np.arange(n) * dt
    rest = np.where((t > brake[0]) & (t < brake[1]), force, 0.0)
    return cal.FitInputs(name, t, np.full(n, speed), np.full(n, AMBIENT), np.zeros(n), rest,
                         np.zeros(n, dtype=bool))


def test_calibrate_recovers_a_two_node_truck(config):
    """Lagged readings of a two-node truck: two_node fits them, the paper model cannot."""
    true = _with(config, **{'two_node.hub_heat_capacity_j_per_k': [25000.0, 45000.0, 40000.0],
                            'two_node.conductance_w_per_k': [20.0, 25.0, 22.0],
                            'two_node.hub_convection_factor': [0.3, 0.4, 0.35]})
    bags = [_bag('fit', 11.0, 9000.0), _bag('held', 14.0, 7000.0, brake=(30.0, 300.0))]
    for bag in bags:
        temps = cal.open_loop_temperatures(true, bag, 1.0, [60.0] * 3, 'two_node', [40.0] * 3)
        temps = cal.lagged_readings(bag.time_s, temps, 4.0)
        every = slice(0, None, 5)  # 1 Hz
        for j, name in enumerate(config.drums.names):
            bag.observations[name] = (bag.time_s[every], temps[every, j])
    paper = cal.fit(config, bags[:1], bags[1:], model_name='paper', lag_s=4.0)
    two = cal.fit(config, bags[:1], bags[1:], model_name='two_node', lag_s=4.0)
    held = {m: max(r.errors[('held', g)].mae for g in config.drums.names)
            for m, r in (('paper', paper), ('two_node', two))}
    assert held['two_node'] < 2.0 and held['two_node'] < 0.5 * held['paper']
    assert max(two.errors[('fit', g)].mae for g in config.drums.names) < 0.2
    assert not two.problems
    names = dict(zip(two.names, two.values))
    assert 'two_node.conductance_w_per_k[drive]' in names
    text = cal.parameters_yaml(config, two)
    assert 'thermal_model: two_node' in text and 'hub_heat_capacity_j_per_k' in text


def test_written_two_node_file_loads_and_selects_the_model(config, tmp_path):
    """The YAML calibrate writes for two_node loads as every command loads it, model selected."""
    bag = _bag('fit', 11.0, 9000.0)
    temps = cal.open_loop_temperatures(config, bag, 1.0, [60.0] * 3, 'two_node')
    for j, name in enumerate(config.drums.names):
        bag.observations[name] = (bag.time_s[::5], temps[::5, j])
    result = cal.fit(config, [bag], model_name='two_node')
    out = tmp_path / 'fit.yaml'
    out.write_text(cal.parameters_yaml(config, result), encoding='utf-8')
    params = load_parameters([out])
    assert params.for_node('estimator')['drum.thermal_model'] == 'two_node'
    assert params.for_node('advisor')['thermal_model'] == 'two_node'
    loaded = load_config([out])
    assert len(loaded.params['two_node.conductance_w_per_k']) == 3
