# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
thermal_model paper_radiation: Eq. 7-11 plus a Stefan-Boltzmann loss (issue 9).

The radiation term against a hand computation, energy conservation of the model, its exact
reduction to the paper model at zero emissivity, the filter that runs it (finite, positive
definite covariance), and calibrate fitting its emissivity.
"""

import dataclasses
import math

from brake_monitor.analysis import calibration as cal
from brake_monitor.estimation.drums import DrumEstimator, DrumFilterParams, DrumInputs
from brake_monitor.physics.drum_model import drum_power_split_w, PaperDrumModel
from brake_monitor.physics.radiation import RadiationDrumModel, STEFAN_BOLTZMANN
from brake_monitor.physics.thermal_model import make_thermal_model
from brake_monitor.settings.files import load_parameters
from helpers.numerics import rk4
import numpy as np
import pytest
import yaml


def test_stefan_boltzmann_constant_is_codata():
    """The constant sigma = 5.670374419e-8 W/(m^2 K^4): CODATA 2018 (exact in the 2019 SI)."""
    assert STEFAN_BOLTZMANN == 5.670374419e-8


def test_radiation_loss_of_a_hot_drum_by_hand(config):
    """
    A 300 degC drive drum in 20 degC air, eps 0.7, A_r = 0.6 x 0.36 m^2.

    By hand: 573.15^4 = 1.07912e11 K^4, 293.15^4 = 7.3852e9 K^4;
    0.7 x 5.670374e-8 x 0.216 x (1.07912e11 - 7.3852e9) = 861.9 W.
    """
    model = RadiationDrumModel(config, emissivity=0.7, area_fraction=0.6)
    drive = config.drums.groups[1]
    assert drive.outer_area_m2 == 0.36
    assert model.radiated_power_w(300.0, 20.0, drive) == pytest.approx(861.9, abs=0.1)
    # the same loss as a conductance on T - T_inf (the first-order form the filter needs)
    assert model.radiative_conductance_w_per_k(300.0, 20.0, drive) * 280.0 == \
        pytest.approx(861.9, abs=0.1)
    # small signal: 4 eps sigma T_inf^3 A_r at the ambient
    assert model.radiative_conductance_w_per_k(None, 20.0, drive) == \
        pytest.approx(4 * 0.7 * 5.670374419e-8 * 293.15 ** 3 * 0.216, rel=1e-12)
    assert model.radiated_power_w(20.0, 20.0, drive) == 0.0


def test_zero_emissivity_is_the_paper_model(config):
    """Zero emissivity: every coefficient and step is the paper's (Eq. 11) to rounding."""
    rad = RadiationDrumModel(config, emissivity=0.0, area_fraction=0.6)
    paper = PaperDrumModel(config)
    power = np.array([3000.0, 8000.0, 5000.0])
    for temp in (20.0, 250.0):
        a, t_ss = rad.rate_coefficients(power, 12.0, 15.0, temp_c=np.full(3, temp))
        a0, t0 = paper.rate_coefficients(power, 12.0, 15.0)
        assert a == pytest.approx(a0, rel=1e-12) and t_ss == pytest.approx(t0, rel=1e-12)


def test_radiation_model_conserves_energy(config):
    """Stored m c dT = eta P dt - convection - radiation over heating and cooling (< 0.2 %)."""
    model = make_thermal_model('paper_radiation', config)
    drive = config.drums.groups[1]
    cap = drive.heat_capacity_j_per_k
    temp, dt, amb = 60.0, 0.05, 15.0
    heat_in = convected = radiated = 0.0
    start = temp
    for k in range(int(1200 / dt)):
        power = 9000.0 if k * dt < 600.0 else 0.0
        speed = 11.0
        t_next = model.step(temp, power, speed, amb, dt, drive)
        mid = 0.5 * (temp + t_next)  # trapezoid of the losses over the step
        heat_in += model.heat_fraction * power * dt
        convected += model.conductance_w_per_k(speed, drive) * (mid - amb) * dt
        radiated += 0.5 * (model.radiated_power_w(temp, amb, drive)
                           + model.radiated_power_w(t_next, amb, drive)) * dt
        temp = t_next
    stored = cap * (temp - start)
    assert radiated > 0.05 * heat_in  # radiation matters at these temperatures
    assert stored == pytest.approx(heat_in - convected - radiated, rel=2e-3,
                                   abs=2e-3 * heat_in)


def test_step_matches_the_nonlinear_ode(config):
    """h_r held over a 1 s step: within 0.05 K of an RK4 solution of the T^4 law over 10 min."""
    model = make_thermal_model('paper_radiation', config)
    drive = config.drums.groups[1]
    temp_step = temp_rk = 80.0
    for _ in range(600):
        temp_step = model.step(temp_step, 12000.0, 10.0, 15.0, 1.0, drive)
        temp_rk = rk4(lambda t: model.temperature_rate(t, 12000.0, 10.0, 15.0, drive), temp_rk,
                      1.0, 20)  # 20 steps of 0.05 s
    assert temp_rk > 250.0
    assert temp_step == pytest.approx(temp_rk, abs=0.05)


def test_radiation_cools_a_hot_drum_faster_than_the_paper_model(config):
    """Same input: the radiation model ends cooler, by more the hotter the drum."""
    rad = make_thermal_model('paper_radiation', config)
    paper = make_thermal_model('paper', config)
    drive = config.drums.groups[1]
    drop = []
    for start in (100.0, 350.0):
        t_rad = t_paper = start
        for _ in range(120):
            t_rad = rad.step(t_rad, 0.0, 14.0, 15.0, 1.0, drive)
            t_paper = paper.step(t_paper, 0.0, 14.0, 15.0, 1.0, drive)
        drop.append(t_paper - t_rad)
    assert 0.0 < drop[0] < drop[1]


def _filter(config):
    base = DrumFilterParams.from_params(load_parameters().for_node('estimator'), config.drums)
    filt = DrumEstimator(config, dataclasses.replace(base, thermal_model='paper_radiation'))
    filt.initialise(0.0, 15.0, force_std_n=1500.0)
    return filt


def test_filter_mean_step_is_the_radiation_models_step(config):
    """Zero error states: the filter's step is RadiationDrumModel.step from the state."""
    filt = _filter(config)
    assert isinstance(filt.model, RadiationDrumModel)
    filt.kf.x[:3, 0] = [60.0, 320.0, 190.0]
    inputs = DrumInputs(speed_mps=16.0, ambient_c=15.0, service_force_n=6000.0, coupled=True,
                        force_std_n=1500.0, white_force_psd_n2s=2.0e6)
    filt.set_inputs(inputs)
    power = drum_power_split_w(6000.0 * 16.0, config.drums)
    _, x_new, _ = filt.transition(0.5)
    expected = filt.model.step(np.array([60.0, 320.0, 190.0]), power, 16.0, 15.0, 0.5)
    assert x_new[:3] == pytest.approx(expected, rel=1e-12)


def test_filter_with_radiation_stays_finite_and_positive_definite(config):
    """Random inputs, steps, thermocouples with outliers and NaN: finite mean, PD covariance."""
    rng = np.random.default_rng(9)
    for trial in range(20):
        filt = _filter(config)
        t = 0.0
        for _ in range(300):
            t += float(rng.choice([0.01, 0.1, 1.0, 30.0]))
            filt.predict_to(t)
            filt.set_inputs(DrumInputs(
                speed_mps=float(rng.uniform(0.0, 30.0)), ambient_c=float(rng.uniform(-20, 40)),
                service_force_n=float(rng.choice([0.0, rng.uniform(0, 60000.0)])),
                coupled=bool(rng.integers(2)), force_std_n=float(rng.uniform(0, 8000.0)),
                white_force_psd_n2s=float(rng.uniform(0, 1e7))))
            if rng.random() < 0.2:
                reading = float(rng.choice([rng.uniform(0, 600.0), 5000.0, -300.0, math.nan]))
                filt.update_thermocouple(str(rng.choice(filt.names)), reading, t)
            assert np.all(np.isfinite(filt.kf.x)), trial
            p = filt.covariance
            assert np.all(np.isfinite(p))
            assert np.min(np.linalg.eigvalsh(0.5 * (p + p.T))) > 0.0, trial


def _synthetic_bag(config, emissivity):
    """Return a 20 min bag whose thermocouples follow paper_radiation at ``emissivity``."""
    n = 1201
    time = np.arange(n, dtype=float)
    speed = np.where(time < 900.0, 11.0, 20.0)
    rest = np.where(time < 900.0, 9000.0, 0.0) + 1500.0
    inputs = cal.FitInputs('synthetic', time, speed, np.full(n, 15.0), np.full(n, 1500.0),
                           rest, np.zeros(n, dtype=bool))
    truth = dataclasses.replace(config, params={**config.params,
                                                'radiation.emissivity': emissivity})
    temps = cal.open_loop_temperatures(truth, inputs, 1.0, [40.0, 40.0, 40.0],
                                       'paper_radiation')
    inputs.observations = {g.name: (time, temps[:, j])
                           for j, g in enumerate(config.drums.groups)}
    return inputs, temps


def test_open_loop_passes_match_a_step_by_step_solution(config):
    """The vectorised passes of calibrate (h_r at the previous trajectory) = the filter's steps."""
    bag, temps = _synthetic_bag(config, 0.7)
    model = make_thermal_model('paper_radiation', config)
    power = drum_power_split_w(bag.service_force_n(1.0) * bag.speed_mps, config.drums)
    temp = np.array([40.0, 40.0, 40.0])
    for k in range(len(bag.time_s) - 1):
        temp = model.step(temp, power[k], bag.speed_mps[k], 15.0, 1.0)
        assert temp == pytest.approx(temps[k + 1], abs=0.05)
    assert temps.max() > 250.0


def test_calibrate_fits_the_emissivity(config):
    """paper_radiation: calibrate fits radiation.emissivity and writes it with the model."""
    bag, _ = _synthetic_bag(config, 0.85)
    result = cal.fit(config, [bag], model_name='paper_radiation')
    i = result.names.index('radiation.emissivity')
    # one bag cannot part radiation from convection and heat capacity fully: the prior
    # (0.7 +- 0.15) holds part of it; the fit moves the emissivity toward the truth
    assert 0.74 < result.values[i] < 0.9
    assert result.std_errors[i] > 0.0
    err = result.errors[('synthetic', 'drive')]
    assert err.mae < 0.3
    doc = yaml.safe_load(cal.parameters_yaml(config, result))
    assert doc['/**']['ros__parameters']['radiation']['emissivity'] == \
        pytest.approx(result.values[i], rel=1e-5)
    assert doc['estimator']['ros__parameters']['drum']['thermal_model'] == 'paper_radiation'
    # the paper model fits no emissivity and writes none
    paper = cal.fit(config, [bag])
    assert 'radiation.emissivity' not in paper.names
    assert 'radiation' not in yaml.safe_load(cal.parameters_yaml(config, paper))['/**'][
        'ros__parameters']
