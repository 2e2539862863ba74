# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Issue 9: a standing truck's drums cool by natural convection and radiation (every model).

The correlation and the air properties are checked against the book they come from
(Incropera, DeWitt, Bergman & Lavine, Fundamentals of Heat and Mass Transfer, 6th ed.): its
Table A.4 and its worked Example 9.3; the filter's parked steps on the real DrumEstimator.
"""

from dataclasses import replace
import math

from brake_monitor.estimation.drums import DrumEstimator, DrumFilterParams, DrumInputs
from brake_monitor.physics.parked_cooling import air_properties, natural_convection_w_per_m2k, \
    parked_cooling_scale, ParkedCooling, rayleigh_number
from brake_monitor.physics.radiation import radiated_power_w
from brake_monitor.physics.thermal_model import make_thermal_model
from brake_monitor.settings.files import load_parameters
from brake_monitor.settings.model import load_config
import numpy as np
import pytest

MODELS = ('paper', 'paper_radiation', 'two_node', 'gsrs')


@pytest.fixture(scope='module')
def config():
    return load_config()


def _estimator(config, model, parked=True):
    params = replace(DrumFilterParams.defaults(config.drums), thermal_model=model)
    est = DrumEstimator(config, params)
    est.parked = replace(est.parked, enabled=parked)
    return est


def _restored(config, model, start_c, gap_s, ambient_c=20.0, parked=True, max_step_s=60.0):
    """Return a DrumEstimator restored from drums (and hubs) at ``start_c``, after ``gap_s``."""
    saved = _estimator(config, model, parked)
    saved.initialise_prior(0.0, ambient_c, start_c - ambient_c)
    names, mean, cov = saved.export_state()
    est = _estimator(config, model, parked)
    est.restore(names, mean, cov, 0.0, gap_s, ambient_c, max_step_s=max_step_s)
    return est


def test_air_properties_are_incropera_table_a4():
    """Incropera 6th ed. Table A.4 rows (air, 1 atm): 300 K and 400 K, and between them."""
    nu, k, pr = air_properties(300.0)
    assert (nu, k, pr) == pytest.approx((15.89e-6, 26.3e-3, 0.707))
    nu, k, pr = air_properties(400.0)
    assert (nu, k, pr) == pytest.approx((26.41e-6, 33.8e-3, 0.690))
    nu, _, _ = air_properties(367.0)  # Example 9.3's film temperature: nu = 22.8e-6
    assert nu == pytest.approx(22.8e-6, rel=0.005)


def test_churchill_chu_reproduces_incropera_example_9_3():
    """
    Incropera 6th ed. Example 9.3: a 0.1 m horizontal pipe at 165 degC in air at 23 degC.

    The book: Ra_D = 5.073e6, Nu_D = 23.3, h = 7.29 W/(m^2 K) (Eq. 9.34), q'_conv = 325 W/m;
    with eps = 0.85 the radiation q'_rad = 441 W/m.
    """
    assert rayleigh_number(165.0, 23.0, 0.1) == pytest.approx(5.073e6, rel=0.01)
    h = natural_convection_w_per_m2k(165.0, 23.0, 0.1)
    assert h == pytest.approx(7.29, rel=0.01)
    assert h * math.pi * 0.1 * (165.0 - 23.0) == pytest.approx(325.0, rel=0.01)
    assert radiated_power_w(165.0, 23.0, 0.85, math.pi * 0.1) == pytest.approx(441.0, rel=0.01)


def test_the_parameters_are_declared_and_configured():
    """parked_cooling.* in the schema and config/calibration.yaml; eps of oxidised cast iron."""
    params = load_parameters().shared()
    parked = ParkedCooling.from_params(params)
    assert parked.enabled and parked.max_speed_mps == 0.3 and parked.drum_diameter_m == 0.45
    assert parked.std_fraction == 0.25
    # Hottel's table (McAdams, Heat Transmission): cast iron oxidised at 200-600 degC 0.64-0.78
    assert 0.64 <= parked.emissivity <= 0.78
    assert not ParkedCooling.from_params({}).enabled


def test_a_hot_parked_drum_loses_about_three_times_eq10_h0(config):
    """A 200 degC drum: h_nc ~ 6.6 W/(m^2 K) + radiation ~ 9.6 x 0.6 against h0 = 5.2."""
    h = natural_convection_w_per_m2k(200.0, 20.0, 0.45)
    assert 6.0 < h < 7.5  # Ra_D 4.8e8: laminar, h ~ (dT / D)^(1/4)
    model = make_thermal_model('paper', config)
    parked = ParkedCooling.from_params(config.params)
    scale = parked_cooling_scale(model, parked, np.full(3, 200.0), 20.0)
    assert np.all((scale > 2.0) & (scale < 3.5))
    # a cool drum: natural convection falls as dT^(1/4) -> the scale tends towards h_nc / h0
    cool = parked_cooling_scale(model, parked, np.full(3, 25.0), 20.0)
    assert np.all(cool < scale)


def test_no_model_counts_radiation_twice(config):
    """The paper and paper_radiation models cool alike when parked; two_node with G = 0 too."""
    paper = _restored(config, 'paper', 217.0, 2400.0)
    radiation = _restored(config, 'paper_radiation', 217.0, 2400.0)
    np.testing.assert_allclose(paper.temperatures_c, radiation.temperatures_c, atol=1e-9)
    cfg = replace(config, params={**config.params, 'two_node.conductance_w_per_k': [0.0] * 3,
                                  'two_node.heat_capacity_slope_per_k': 0.0})
    two = _restored(cfg, 'two_node', 217.0, 2400.0)
    np.testing.assert_allclose(two.temperatures_c, radiation.temperatures_c, atol=0.05)


@pytest.mark.parametrize('model', MODELS)
def test_forty_minutes_parked_cool_as_a_physicist_expects(config, model):
    """
    h9cal's stop before g4218_s1_60: 217 degC, 40 min at 20 degC.

    Eq. 10's h0 alone leaves the paper drum at 178 degC (the field truth: 114, with its hub);
    natural convection + radiation bring a package-default drum (38-48 kg, 0.30-0.36 m^2) to
    135-150 degC in every model that has no hub heat to take back.
    """
    est = _restored(config, model, 217.0, 2400.0)
    temps = est.temperatures_c
    if model == 'two_node':  # the hubs start as hot as the drums: they give heat back
        assert np.all((temps > 150.0) & (temps < 170.0))
    else:
        assert np.all((temps > 135.0) & (temps < 150.0))
    if model == 'paper':
        off = _restored(config, model, 217.0, 2400.0, parked=False)
        assert np.all(off.temperatures_c > 175.0)
    # stepping: h_r and h_nc held over a step of 60 s vs 5 s
    fine = _restored(config, model, 217.0, 2400.0, max_step_s=5.0)
    np.testing.assert_allclose(temps, fine.temperatures_c, atol=0.5)


def test_its_own_sigma_is_added_over_the_time_off(config):
    """The std grows by s ln(theta0/theta1) theta1 (parked_cooling.std_fraction 0.25)."""
    with_std = _restored(config, 'paper', 217.0, 2400.0)
    est = _estimator(config, 'paper')
    est.parked = replace(est.parked, std_fraction=0.0)
    saved = _estimator(config, 'paper')
    saved.initialise_prior(0.0, 20.0, 197.0)
    est.restore(*saved.export_state(), 0.0, 2400.0, 20.0)
    np.testing.assert_allclose(with_std.temperatures_c, est.temperatures_c)
    theta1 = est.temperatures_c - 20.0
    own = 0.25 * np.log(197.0 / theta1) * theta1
    np.testing.assert_allclose(with_std.stds_c ** 2 - est.stds_c ** 2, own ** 2, rtol=1e-6)


def test_eq10_unchanged_while_driving(config):
    """Above parked_cooling.max_speed_mps the step is the paper's, parked cooling on or off."""
    for model in MODELS:
        on, off = _estimator(config, model), _estimator(config, model, parked=False)
        for est in (on, off):
            est.initialise_prior(0.0, 20.0, 150.0)
            est.set_inputs(DrumInputs(speed_mps=12.0, service_force_n=8000.0, ambient_c=20.0,
                                      force_std_n=500.0))
            est.predict_to(60.0)
        np.testing.assert_array_equal(on.temperatures_c, off.temperatures_c)
        np.testing.assert_array_equal(on.covariance, off.covariance)


def test_a_stop_in_a_bag_cools_faster_and_stays_positive_definite(config):
    """Standstill inside a run (speed 0, no power): faster than h0, P stays positive definite."""
    for model in MODELS:
        on, off = _estimator(config, model), _estimator(config, model, parked=False)
        for est in (on, off):
            est.initialise_prior(0.0, 15.0, 250.0)
            est.set_inputs(DrumInputs(speed_mps=0.0, ambient_c=15.0, force_std_n=500.0))
            for k in range(1, 601):
                est.predict_to(float(k))
            assert np.all(np.isfinite(est.covariance))
            assert np.linalg.eigvalsh(est.covariance).min() > 0.0
        # 10 min at 250 degC: paper gains radiation and h_nc; the radiating models h_nc - h0
        if model != 'gsrs':  # gsrs: its own standstill law is replaced, not a lower bound
            drop = 15.0 if model == 'paper' else 2.0
            assert np.all(on.temperatures_c < off.temperatures_c - drop)
        assert np.all(on.temperatures_c > 15.0)
