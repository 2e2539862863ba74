# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The estimator core against a ground truth that is not its own model.

The truth is test/helpers/descent_truth.py.

Truth: each drum simulated separately (mass, area, +-10 % brake factor spread), convection
with other coefficients than Eq. 10, radiation, and truck mass, rolling resistance and engine
braking that differ from the configuration by amounts drawn from the estimator's own priors,
so that the consistency check (normalised estimation error squared, NEES) is fair.
"""

import dataclasses
import math
import random

from brake_monitor.errors import ConfigError
from brake_monitor.estimation.estimator import Estimator, EstimatorSettings
from brake_monitor.measurement import Measurement
from brake_monitor.settings.files import load_parameters
from helpers.descent_truth import road, simulate
import numpy as np
import pytest

PROFILE = road((1500.0, -0.01), (6000.0, -0.055), (1500.0, -0.02))
KNOWN_COLD_START = {**load_parameters().for_node('estimator'),
                    'drum_state.warm_prior_offset_c': 0.0, 'drum_state.warm_prior_std_c': 10.0}


def _run(config, truth, params=None):
    est = Estimator(config, params)
    estimates = est.update_all(truth.measurements)
    temps = np.array([e.drum_temperature_c for e in estimates])
    stds = np.array([e.drum_temperature_std_c for e in estimates])
    return est, estimates, temps, stds, truth.group_temps[:len(estimates)]


def test_two_sigma_band_covers_the_truth(config):
    """Monte Carlo NEES: truths drawn from the priors; the 2 sigma band covers ~95 %."""
    rng = np.random.default_rng(11)
    nees, cover, width, rise = [], [], [], []
    for run in range(4):
        truth = simulate(config, PROFILE, speed_kmh=60.0, gear=10, seed=run,
                         engine_factor=1 + 0.1 * rng.standard_normal(),
                         mass_factor=1 + 0.05 * rng.standard_normal(),
                         rolling_factor=1 + 0.2 * rng.standard_normal(),
                         convection_factor=1 + 0.15 * rng.standard_normal(),
                         emissivity=rng.uniform(0.3, 0.8))
        # the truth starts at ambient: the prior of a known cold start (issue 9's warm prior,
        # ambient + 15 +- 48 K, is for a recording that starts on an unknown drive)
        _, estimates, temps, stds, true = _run(config, truth, KNOWN_COLD_START)
        z = (temps - true) / stds
        nees.append(np.mean(z ** 2))
        cover.append(np.mean(np.abs(z) <= 2.0))
        width.append(np.mean(2 * stds[-600:]))
        rise.append(np.mean(true[-600:] - 15.0))
    # Consistent: NEES of a scalar state averages 1; a little conservative is fine.
    assert 0.2 < np.mean(nees) < 2.0, nees
    assert np.mean(cover) > 0.85, cover
    # And informative: the band is narrower than the rise it brackets (issue 9: the error
    # budget of an uncalibrated truck, drum.model_force_std_fraction and the wider
    # convection_std_fraction, widens it from 0.78 to 0.81 of the rise here)
    assert np.mean(width) < 0.85 * np.mean(rise), (width, rise)


def test_thermocouples_pull_the_estimate_onto_the_truth(config):
    """A thermocouple on one drum of each group: error and std shrink, band still covers."""
    kw = {'speed_kmh': 60.0, 'gear': 10, 'seed': 5, 'engine_factor': 0.9, 'mass_factor': 1.05,
          'rolling_factor': 0.8}
    truth = simulate(config, PROFILE, **kw)
    _, _, temps, stds, true = _run(config, truth)
    blind_rmse = np.sqrt(np.mean((temps - true) ** 2))
    truth_tc = simulate(config, PROFILE, thermocouples=('steer_1', 'drive_2', 'trailer_3'), **kw)
    _, _, temps_tc, stds_tc, true_tc = _run(config, truth_tc)
    rmse = np.sqrt(np.mean((temps_tc - true_tc) ** 2))
    assert rmse < 0.3 * blind_rmse
    assert np.mean(stds_tc[-600:]) < 0.5 * np.mean(stds[-600:])
    assert np.mean(np.abs(temps_tc - true_tc) <= 2 * stds_tc) > 0.85


def test_grade_follows_the_profile_and_outage_widens_it(config):
    """The grade converges on each section; a GNSS/pitch outage makes grade_std grow."""
    truth = simulate(config, PROFILE, speed_kmh=60.0, gear=10, duration_s=400.0,
                     outages=((250.0, 330.0),))
    _, estimates, _, _, _ = _run(config, truth)
    t = np.array([e.timestamp for e in estimates])
    grade = np.array([e.grade for e in estimates])
    std = np.array([e.grade_std for e in estimates])
    steady = (t > 150.0) & (t < 250.0)  # inside the -5.5 % section
    assert np.mean(np.abs(grade[steady] - truth.grade[:len(t)][steady])
                   <= 2 * std[steady]) > 0.9
    during = (t >= 252.0) & (t < 330.0)
    assert np.all(np.diff(std[during]) >= 0.0) and std[during][-1] > 2 * std[steady].mean()
    assert all(e.grade_outage for e in estimates if 254.0 <= e.timestamp < 330.0)
    assert std[-1] < 0.6 * std[during][-1]


def test_one_estimate_per_speed_sample_stamped_with_its_time(config):
    """The output step is the wheel-speed sample; stamps are measurement times."""
    truth = simulate(config, PROFILE, duration_s=20.0)
    est, estimates, _, _, _ = _run(config, truth)
    speed_times = [m.timestamp for m in truth.measurements if m.name == 'wheel_speed_mps']
    assert [e.timestamp for e in estimates] == speed_times
    assert est.counters['estimates'] == len(speed_times)
    d = np.array([e.distance_m for e in estimates])
    assert np.all(np.diff(d) > 0.0)
    assert d[-1] == pytest.approx(truth.distance[len(d) - 1], rel=0.01)


def test_order_of_equal_timestamps_does_not_matter(config):
    """Measurements sharing a stamp may come in any order: identical estimates."""
    truth = simulate(config, PROFILE, duration_s=30.0, thermocouples=('drive_1',))
    reference = Estimator(config).update_all(truth.measurements)
    shuffled = list(truth.measurements)
    random.Random(4).shuffle(shuffled)
    shuffled.sort(key=lambda m: m.timestamp)  # stable: same stamps stay shuffled
    assert [m.name for m in shuffled] != [m.name for m in truth.measurements]
    assert Estimator(config).update_all(shuffled) == reference


def test_late_measurements_are_counted_and_ignored(config):
    """A measurement older than the last one processed does not change the past."""
    est = Estimator(config)
    est.update(Measurement(1.0, 'wheel_speed_mps', 10.0, 0))
    est.update(Measurement(1.1, 'wheel_speed_mps', 10.0, 0))
    assert est.update(Measurement(1.05, 'brake_switch', 1.0, 0)) == []
    assert est.counters['late'] == 1


def test_no_service_brake_heat_while_the_brake_switch_is_off(config):
    """With the switch check off, a brake switch saying off gives the drums no friction heat."""
    truth = simulate(config, road((3000.0, -0.07)), duration_s=60.0)
    off = [m._replace(value=0.0) if m.name == 'brake_switch' else m
           for m in truth.measurements]
    unchecked = dict(load_parameters().for_node('estimator'),
                     **{'plausibility.brake_switch_sigma_s': 10000.0})
    estimates = Estimator(config, unchecked).update_all(off)
    assert all(e.service_brake_power_w == 0.0 for e in estimates)
    assert all(e.braking is False for e in estimates)
    assert max(estimates[-1].drum_temperature_c) < estimates[0].drum_temperature_c[0] + 0.5
    on = Estimator(config).update_all(truth.measurements)
    assert max(on[-1].drum_temperature_c) > 25.0
    # Issue 8: a steep descent the switch calls unbraked disagrees with the energy balance;
    # by default the switch is then distrusted and the heat follows the balance.
    est = Estimator(config)
    checked = est.update_all(off)
    assert est.counters['brake_switch_disagreements'] == 1
    # (what the first seconds of evidence cost: 3.4 K of a 45 K rise, no thermocouples)
    assert abs(max(checked[-1].drum_temperature_c) - max(on[-1].drum_temperature_c)) < 5.0


def test_engine_braking_needs_gear_clutch_and_fuel_cut(config):
    """Clutch pressed or fuel on: no engine braking; else Table 6 at the engine speed."""
    truth = simulate(config, road((3000.0, -0.07)), duration_s=20.0, gear=9)
    base = Estimator(config).update_all(truth.measurements)
    assert all(e.engine_braking and e.gear == 9 for e in base[5:])
    assert base[-1].engine_brake_force_n > 10000.0
    clutch = [m._replace(value=1.0) if m.name == 'clutch_switch' else m
              for m in truth.measurements]
    pressed = Estimator(config).update_all(clutch)
    assert all(e.engine_brake_force_n == 0.0 for e in pressed)
    assert pressed[-1].service_brake_power_w > base[-1].service_brake_power_w
    fuel = [m._replace(value=0.3) if m.name == 'driver_demand_torque_fraction' else m
            for m in truth.measurements]
    assert all(not e.engine_braking for e in Estimator(config).update_all(fuel))


def test_gear_from_engine_and_wheel_speed_when_etc2_is_missing(config):
    """Without SPN 523 the gear follows from the engine/wheel speed ratio (Eq. 15)."""
    truth = simulate(config, road((3000.0, -0.07)), duration_s=10.0, gear=8)
    no_gear = [m for m in truth.measurements if m.name != 'current_gear']
    estimates = Estimator(config).update_all(no_gear)
    assert all(e.gear == 8 for e in estimates[3:])


def _with_retarder(truth, fraction=-0.5, reference=2000.0, sa=15):
    extra = [Measurement(0.001, 'retarder_reference_torque_nm', reference, sa)]
    extra += [Measurement(m.timestamp, 'retarder_torque_fraction', fraction, sa)
              for m in truth.measurements if m.name == 'wheel_speed_mps']
    return sorted(truth.measurements + extra, key=lambda m: m.timestamp)


def test_engine_retarder_torque_plus_friction_replaces_the_table6_model(config):
    """ERC1 of SA 0x0F is the compression brake alone (signals.md): 1,000 N m + friction."""
    truth = simulate(config, road((3000.0, -0.07)), duration_s=20.0, gear=9)
    estimator = Estimator(config)
    est = estimator.update_all(_with_retarder(truth))[-1]
    veh = config.vehicle
    per_nm = veh.gear_ratio(9) * veh.final_drive_ratio * veh.driveline_efficiency / \
        veh.tyre_rolling_radius_m
    friction = estimator.engine_torque.friction_model().torque_nm(est.engine_speed_rpm)
    assert friction > 50.0
    eq14 = (1000.0 + friction) * per_nm
    assert est.engine_brake_measured and est.retarder_force_n == 0.0
    assert est.engine_brake_force_n == pytest.approx(eq14)
    assert est.engine_friction_torque_nm == pytest.approx(friction)
    table6 = Estimator(config).update_all(truth.measurements)[-1]
    assert not table6.engine_brake_measured
    assert est.service_brake_force_n == pytest.approx(
        table6.service_brake_force_n + table6.engine_brake_force_n - eq14, rel=0.05, abs=50.0)


def test_driveline_retarder_takes_load_off_the_service_brakes(config):
    """retarder_location driveline: ERC1 torque through the final drive adds to Table 6."""
    truth = simulate(config, road((3000.0, -0.07)), duration_s=20.0, gear=9)
    params = dict(load_parameters().for_node('estimator'), retarder_location='driveline')
    with_ret = Estimator(config, params).update_all(_with_retarder(truth, sa=16))[-1]
    without = Estimator(config, params).update_all(truth.measurements)[-1]
    veh = config.vehicle
    expected = 1000.0 * veh.final_drive_ratio * veh.driveline_efficiency / \
        veh.tyre_rolling_radius_m
    assert with_ret.retarder_force_n == pytest.approx(expected)
    assert with_ret.engine_brake_force_n == pytest.approx(without.engine_brake_force_n)
    assert with_ret.service_brake_force_n == pytest.approx(
        max(without.service_brake_force_n - expected, 0.0), rel=0.05, abs=50.0)


def test_estimate_row_has_the_replay_columns(config):
    """The CSV row: time_s, distance_m, speed_mps, grade, grade_std, drum_<group>_c/_std_c."""
    truth = simulate(config, PROFILE, duration_s=2.0)
    row = Estimator(config).update_all(truth.measurements)[-1].row()
    keys = list(row)
    assert keys[:7] == ['time_s', 'distance_m', 'speed_mps', 'acceleration_mps2', 'grade',
                        'grade_std', 'altitude_m']
    for g in config.drums.names:
        assert f'drum_{g}_c' in row and f'drum_{g}_std_c' in row
    assert all(isinstance(v, (int, float)) for v in row.values())


@pytest.mark.parametrize('name, value, problem', [
    ('speed_measurement', 'gps_speed', 'is not one of'),
    ('retarder_location', 'gearbox', 'is not one of engine, driveline'),
    ('acceleration_window_s', 0.0, 'is below the minimum 0.1'),
])
def test_bad_settings_are_refused(name, value, problem):
    """Impossible top-level settings: one-line ConfigError naming the parameter."""
    params = dict(load_parameters().for_node('estimator'))
    params[name] = value
    with pytest.raises(ConfigError) as err:
        EstimatorSettings.from_params(params, 'truck.yaml')
    assert str(err.value).startswith(f"truck.yaml: parameter '{name}': ")
    assert problem in str(err.value)


def test_estimates_are_frozen_records():
    """Estimate is an immutable dataclass (safe to share between replay sinks)."""
    from brake_monitor.estimation.estimator import Estimate
    assert dataclasses.is_dataclass(Estimate)
    assert Estimate.__dataclass_params__.frozen
    assert math.isinf(float('inf'))
