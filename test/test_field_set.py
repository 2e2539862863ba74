# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""benchmarks/field_set.py: one field bag, its blind variant and truth.yaml, written for real."""

import importlib.util
from pathlib import Path
import sys

from brake_monitor.physics.engine_brake import engine_brake_torque_nm
from brake_monitor.settings.model import load_config
import numpy as np
import pytest
from rosbags.highlevel import AnyReader
import yaml

_SCRIPT = Path(__file__).resolve().parents[1] / 'benchmarks' / 'field_set.py'


@pytest.fixture(scope='module')
def field_set():
    """Return the field_set module (benchmarks/ is not a package)."""
    spec = importlib.util.spec_from_file_location('field_set', _SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules['field_set'] = module       # its dataclasses look their module up
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope='module')
def written(field_set, tmp_path_factory):
    """Return the folder with steep_short_35 and its blind variant."""
    out = tmp_path_factory.mktemp('field')
    assert field_set.main(['--out', str(out), '--only', 'steep_short_35']) == 0
    return out


def topics(path):
    with AnyReader([path]) as reader:
        counts = {c.topic: c.msgcount for c in reader.connections}
    return counts


def test_the_field_truck_is_not_the_package_default(field_set):
    field = load_config([field_set.VEHICLE_YAML])
    default = load_config()
    fv, dv = field.vehicle, default.vehicle
    assert fv.mass_kg != dv.mass_kg and fv.rated_power_kw != dv.rated_power_kw
    assert fv.max_torque_nm != dv.max_torque_nm
    for f, d in zip(field.drums.groups, default.drums.groups):
        assert f.mass_kg != d.mass_kg and f.brake_force_share != d.brake_force_share
    maps = field_set.FIELD_TRUTH.engine
    assert maps != type(maps)()                        # not even the independent default


def test_bag_and_blind_variant(written):
    full, blind = topics(written / 'steep_short_35'), topics(written / 'steep_short_35_blind')
    tc = [t for t in full if t.startswith('/test_rig/drum_temperature/')]
    assert len(tc) == 12 and '/test_rig/drum_temperature/steer_1' in tc
    assert not any('test_rig' in t for t in blind)
    assert '/from_can_bus' in blind and '/truth/drum_temperature/steer' in blind
    # the blind bag lacks only the thermocouple module's frames (PGN 0xFF10, 1 Hz)
    missing = full['/from_can_bus'] - blind['/from_can_bus']
    assert 0 < missing <= 420


def test_truth_yaml_gives_the_true_parameters(written):
    truth = yaml.safe_load((written / 'truth.yaml').read_text())
    truck, bag = truth['truck'], truth['bags']['steep_short_35']
    shares = [truck['groups'][g]['brake_force_share'] for g in ('steer', 'drive', 'trailer')]
    assert sum(shares) == pytest.approx(1.0, abs=1e-3)
    assert truck['vehicle']['mass_kg'] == bag['mass_kg'] == 44000.0
    assert len(truck['drums']['mass_kg']) == len(truck['hubs']['mass_kg']) == 12
    # its engine brake is not Table 6 at its rated power: another shape over engine speed
    tab = truck['tabulated']
    rpm = np.array([1400.0, 1800.0, 2200.0])
    own = [tab['friction_nm_at_rpm_warm'][str(int(r))] + tab[
        'compression_brake_nm_at_rpm_sea_level'][str(int(r))] + tab['mean_parasitic_nm']
        for r in rpm]
    table6 = engine_brake_torque_nm(rpm, truck['vehicle']['rated_power_kw']).torque_nm
    assert np.abs(np.array(own) / table6 - 1.0).max() > 0.2
    assert bag['start_drum_c']['steer'] > bag['ambient_c_at_start'] + 80.0   # hot at the start
    assert (written / 'profiles' / 'steep_short.csv').exists()
