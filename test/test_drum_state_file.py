# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Issue 9: drum state that survives restarts, and the initial prior when there is none.

Real files on disk (JSON, atomic writes), the real estimator on simulated descents
(helpers/descent_truth.py), and the replay CLI on the bundled bag.
"""

from dataclasses import replace
import json
import math
import os
from pathlib import Path
import subprocess
import sys

from brake_monitor.errors import InputError
from brake_monitor.estimation.drum_state_file import read_state, refusal, write_state
from brake_monitor.estimation.estimator import Estimator
from brake_monitor.measurement import Measurement
from brake_monitor.settings.files import load_parameters
from helpers.descent_truth import default_config, road, simulate
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope='module')
def config():
    return default_config()


@pytest.fixture(scope='module')
def hot_run(config):
    """Return (estimator, truth) after a 60 s steep descent: the drums well above ambient."""
    truth = simulate(config, road((300.0, -0.01), (2000.0, -0.08)), speed_kmh=50.0, gear=9,
                     duration_s=60.0, seed=5, start_temp_c=180.0)
    est = Estimator(config)
    est.update_all(truth.measurements)
    return est, truth


def _params(**changes):
    params = dict(load_parameters().for_node('estimator'))
    params.update(changes)
    return params


def _stream(config, t0, seconds, speed_mps, ambient_c=15.0):
    """Return a minimal measurement stream: wheel speed 10 Hz and ambient (AMB) 1 Hz."""
    out = []
    for k in range(int(seconds * 10)):
        t = t0 + 0.1 * k
        if k % 10 == 0:
            out.append(Measurement(t, 'ambient_temperature_c', ambient_c, 0))
        out.append(Measurement(t, 'wheel_speed_mps', speed_mps, 0))
    return out


def test_state_round_trip_is_atomic_and_named(hot_run, tmp_path):
    est, _ = hot_run
    path = tmp_path / 'drums.json'
    assert est.save_state(path)
    assert [p.name for p in tmp_path.iterdir()] == ['drums.json']  # no temporary left
    doc = json.loads(path.read_text())
    assert doc['format'] == 'brake_monitor.drum_state'
    assert doc['model'] == 'paper'
    assert doc['state_names'][:3] == ['T.steer', 'T.drive', 'T.trailer']
    state = read_state(path)
    assert state.stamp_s == pytest.approx(est.drum.time)
    np.testing.assert_allclose(state.mean[:3], est.drum.temperatures_c)
    np.testing.assert_allclose(np.sqrt(np.diag(state.covariance)[:3]), est.drum.stds_c)


def test_restart_propagates_the_drums_over_the_gap_at_zero_power(config, hot_run, tmp_path):
    """After a gap the drums follow Eq. 7-8 with P = 0 at standstill: T_inf + dT e^(-a dt)."""
    est, truth = hot_run
    path = tmp_path / 'drums.json'
    est.save_state(path)
    state = read_state(path)
    gap = 900.0
    t1 = state.stamp_s + gap
    ambient = 10.0
    new = Estimator(config)
    # Eq. 10 as the paper has it at standstill (h0): parked_cooling off (its own test below)
    new.drum.parked = replace(new.drum.parked, enabled=False)
    new.load_state(path)
    new.update_all(_stream(config, t1, 2.0, 0.0, ambient_c=ambient))
    assert new.initial_state == 'state'
    a0, _ = new.drum.model.rate_coefficients(np.zeros(3), 0.0, ambient)
    eps = state.mean[state.state_names.index('cooling_eps')]
    expected = ambient + (state.mean[:3] - ambient) * np.exp(-np.asarray(a0) * (1 + eps) * gap)
    # the filter ran ~2 s more at standstill after the gap
    np.testing.assert_allclose(new.last_estimate.drum_temperature_c, expected, atol=0.3)
    assert np.all(np.asarray(new.last_estimate.drum_temperature_c) > ambient + 30.0)
    # sigma: the cooled share of the old sigma, plus the process noise and cooling-rate error
    phi = np.exp(-np.asarray(a0) * gap)
    old_std = np.sqrt(np.diag(state.covariance)[:3])
    assert np.all(np.asarray(new.last_estimate.drum_temperature_std_c) > phi * old_std)


def test_a_model_with_more_states_fits_without_a_format_change(config, hot_run, tmp_path):
    """Unknown state names are ignored; known ones taken by name, wherever they stand."""
    est, _ = hot_run
    path = tmp_path / 'drums.json'
    est.save_state(path)
    doc = json.loads(path.read_text())
    n = len(doc['state_names'])
    doc['state_names'] = ['T_hub.steer'] + doc['state_names']  # a hub node in front
    doc['mean'] = [60.0] + doc['mean']
    cov = np.zeros((n + 1, n + 1))
    cov[0, 0] = 25.0
    cov[1:, 1:] = np.array(doc['covariance'])
    doc['covariance'] = cov.tolist()
    path.write_text(json.dumps(doc))
    new = Estimator(config)
    new.load_state(path)
    t1 = doc['stamp_s'] + 1.0
    new.update_all(_stream(config, t1, 1.0, 0.0, ambient_c=est.drum.inputs.ambient_c))
    assert new.initial_state == 'state'
    np.testing.assert_allclose(new.last_estimate.drum_temperature_c, est.drum.temperatures_c,
                               atol=1.0)


@pytest.mark.parametrize('change, reason', [
    ({'model': 'gsrs'}, "thermal model 'gsrs'"),
    ({'groups': ['front', 'rear']}, 'drum groups'),
    ({'stamp_s': +3600.0}, 'in the future'),
    ({'stamp_s': -3.0 * 86400.0}, 'older than drum_state.max_age_s'),
    ({'vin': 'OTHERVIN000000001'}, 'VIN OTHERVIN000000001'),
])
def test_a_foreign_future_or_stale_state_is_refused_in_one_line(config, hot_run, tmp_path,
                                                                change, reason):
    est, _ = hot_run
    path = tmp_path / 'drums.json'
    est.save_state(path)
    doc = json.loads(path.read_text())
    t1 = doc['stamp_s'] + 60.0
    for k, v in change.items():
        doc[k] = doc['stamp_s'] + 60.0 + v if k == 'stamp_s' else v
    if 'groups' in change:
        doc['state_names'] = ['T.front', 'T.rear'] + doc['state_names'][2:]
    path.write_text(json.dumps(doc))
    new = Estimator(config)
    new.load_state(path)
    new.vehicle_vin = 'YS2R4X20005399401' if 'vin' in change else ''
    new.update_all(_stream(config, t1, 1.0, 12.0))
    assert new.initial_state == 'warm_prior'
    assert len(new.state_messages) == 1
    line = new.state_messages[0]
    assert str(path) in line and reason in line and 'prior used' in line
    assert '\n' not in line


def test_a_state_of_another_vehicle_is_dropped_when_its_vin_arrives(config, hot_run,
                                                                    tmp_path):
    est, _ = hot_run
    path = tmp_path / 'drums.json'
    est.vehicle_vin = 'AAAAAAAAAAAAAAAAA'
    est.save_state(path)
    est.vehicle_vin = ''
    new = Estimator(config)
    new.load_state(path)
    stream = _stream(config, read_state(path).stamp_s + 30.0, 3.0, 12.0)
    for m in stream[:10]:
        new.update(m)
    assert new.initial_state == 'state' and new.wants_vin
    new.note_vehicle('BBBBBBBBBBBBBBBBB')
    assert new.initial_state == 'warm_prior'
    assert 'VIN AAAAAAAAAAAAAAAAA' in new.state_messages[0]
    assert not new.wants_vin


def test_unreadable_state_files_name_the_file(config, tmp_path):
    bad = tmp_path / 'bad.json'
    bad.write_text('{"format": "brake_monitor.drum_state", "state_names": ["T.steer"]')
    with pytest.raises(InputError, match='bad.json: not a drum state file'):
        read_state(bad)
    with pytest.raises(InputError, match='missing.json: drum state file not found'):
        Estimator(config).load_state(tmp_path / 'missing.json')
    est = Estimator(config)  # the node's way: never fatal, the prior is used
    assert not est.load_state(bad, required=False)
    assert 'bad.json' in est.state_messages[0]
    est2 = Estimator(config)
    assert not est2.load_state(tmp_path / 'missing.json', required=False)
    assert est2.state_messages == []  # the first start: noted, not warned


def test_non_positive_covariance_is_refused(hot_run, tmp_path):
    est, _ = hot_run
    path = tmp_path / 'drums.json'
    est.save_state(path)
    doc = json.loads(path.read_text())
    doc['covariance'][0][0] = -5.0
    path.write_text(json.dumps(doc))
    with pytest.raises(InputError, match='not positive semi-definite'):
        read_state(path)


def test_cold_start_at_standstill_and_warm_start_moving(config):
    """Parked: ambient, small sigma; moving: ambient + 15 K +- 48 K (config/estimator.yaml)."""
    cold = Estimator(config)
    cold.update_all(_stream(config, 1000.0, 2.0, 0.0, ambient_c=8.0))
    e = cold.last_estimate
    assert cold.initial_state == 'cold_prior'
    assert e.drum_temperature_c[0] == pytest.approx(8.0, abs=0.5)
    assert e.drum_temperature_std_c[0] == pytest.approx(10.0, rel=0.05)
    warm = Estimator(config)
    warm.update_all(_stream(config, 1000.0, 2.0, 15.0, ambient_c=8.0))
    e = warm.last_estimate
    assert warm.initial_state == 'warm_prior'
    assert e.drum_temperature_c[0] == pytest.approx(23.0, abs=1.0)
    assert e.drum_temperature_std_c[0] == pytest.approx(48.0, rel=0.05)
    assert e.drum_initial_state == 2.0
    # the prior is configurable
    other = Estimator(config, _params(**{'drum_state.warm_prior_offset_c': 20.0,
                                         'drum_state.warm_prior_std_c': 15.0}))
    other.update_all(_stream(config, 1000.0, 2.0, 15.0, ambient_c=8.0))
    assert other.last_estimate.drum_temperature_c[0] == pytest.approx(28.0, abs=1.0)
    assert other.last_estimate.drum_temperature_std_c[0] == pytest.approx(15.0, rel=0.05)


def test_warm_prior_covers_the_field_set_warm_starts():
    """+-2 sigma of the warm prior spans the warm starts of the legacy field set (FIELD_SET.md)."""
    params = load_parameters().for_node('estimator')
    offset = params['drum_state.warm_prior_offset_c']
    std = params['drum_state.warm_prior_std_c']
    # legacy field set: drums 55-110 K above ambient (+- 8 K per drum), 25 K on pass_50
    for rise in (25.0, 55.0, 75.0, 110.0):
        assert abs(rise - offset) <= 2.0 * std
    assert offset - 2.0 * std <= 0.0  # and a truck that had been parked


def test_refusal_reasons_directly(hot_run, tmp_path):
    est, _ = hot_run
    state = est.drum_state()
    groups = tuple(est.drum.names)
    assert refusal(state, 'paper', groups, '', state.stamp_s + 10.0, 3600.0) is None
    assert refusal(state, 'paper', groups, '', state.stamp_s - 0.5, 3600.0) is None  # clock
    assert 'future' in refusal(state, 'paper', groups, '', state.stamp_s - 5.0, 3600.0)
    assert 'old' in refusal(state, 'paper', groups, '', state.stamp_s + 7200.0, 3600.0)
    write_state(tmp_path / 'sub' / 'x.json', state)  # creates the folder
    assert (tmp_path / 'sub' / 'x.json').exists()


def _cli(*args):
    env = dict(os.environ, BRAKE_MONITOR_PROGRESS='never')
    return subprocess.run([sys.executable, '-m', 'brake_monitor.cli', *args], cwd=ROOT,
                          capture_output=True, text=True, env=env, timeout=300)


def test_replay_writes_and_reads_the_state(tmp_path):
    """Replay --state-out, then --state-in: the same bag again is a future stamp (refused)."""
    bag = ROOT / 'bags' / 'steep_short'
    state = tmp_path / 'state.json'
    csv = tmp_path / 'a.csv'
    r = _cli('replay', str(bag), '--no-thermocouples', '--state-out', str(state),
             '--csv', str(csv), '--progress', 'never')
    assert r.returncode == 0, r.stderr
    assert 'initial drum state: warm prior' in r.stdout
    doc = json.loads(state.read_text())
    assert doc['model'] == 'paper' and len(doc['mean']) == len(doc['state_names'])
    header = csv.read_text().splitlines()[0].split(',')
    assert 'drum_initial_state' in header
    row = csv.read_text().splitlines()[-1].split(',')
    assert row[header.index('drum_initial_state')] == 'warm_prior'
    r = _cli('replay', str(bag), '--no-thermocouples', '--state-in', str(state),
             '--progress', 'never', '--quiet')
    assert r.returncode == 0
    assert 'refused: state stamped' in r.stderr and 'in the future' in r.stderr
    r = _cli('replay', str(bag), '--state-in', str(tmp_path / 'none.json'), '--quiet')
    assert r.returncode == 1
    assert r.stderr.strip().count('\n') == 0 and 'none.json' in r.stderr


def test_propagation_is_finite_over_a_long_gap(config, hot_run, tmp_path):
    est, _ = hot_run
    path = tmp_path / 'drums.json'
    est.save_state(path)
    new = Estimator(config)
    new.load_state(path)
    t1 = read_state(path).stamp_s + 40.0 * 3600.0  # under the 48 h default limit
    new.update_all(_stream(config, t1, 1.0, 0.0, ambient_c=5.0))
    e = new.last_estimate
    assert new.initial_state == 'state'
    assert all(math.isfinite(x) for x in e.drum_temperature_c + e.drum_temperature_std_c)
    assert e.drum_temperature_c[0] == pytest.approx(5.0, abs=0.5)  # parked overnight: cold
    assert np.all(np.linalg.eigvalsh(new.drum.covariance) > 0.0)


def test_two_node_hubs_survive_the_restart(config, tmp_path):
    """thermal_model two_node: the hub states are saved by name and propagated with the drums."""
    params = _params(**{'drum.thermal_model': 'two_node'})
    truth = simulate(config, road((300.0, -0.01), (2000.0, -0.08)), speed_kmh=50.0, gear=9,
                     duration_s=60.0, seed=5, start_temp_c=180.0)
    est = Estimator(config, params)
    est.update_all(truth.measurements)
    path = tmp_path / 'two.json'
    est.save_state(path)
    state = read_state(path)
    assert state.model == 'two_node'
    assert {'T_hub.steer', 'T_hub.drive', 'T_hub.trailer'} <= set(state.state_names)
    new = Estimator(config, params)
    new.load_state(path)
    new.update_all(_stream(config, state.stamp_s + 600.0, 1.0, 0.0, ambient_c=10.0))
    assert new.initial_state == 'state'
    hubs = new.drum.hub_temperatures_c
    saved = [state.mean[state.state_names.index(f'T_hub.{g}')] for g in new.drum.names]
    assert np.all(hubs > 10.0 + 0.5 * (np.array(saved) - 10.0))  # hubs cool slowly
    assert np.all(np.isfinite(hubs)) and np.all(np.linalg.eigvalsh(new.drum.covariance) > 0)
    # a paper-model estimator refuses it
    paper = Estimator(config)
    paper.load_state(path)
    paper.update_all(_stream(config, state.stamp_s + 600.0, 1.0, 0.0, ambient_c=10.0))
    assert paper.initial_state == 'cold_prior' and "'two_node'" in paper.state_messages[0]
