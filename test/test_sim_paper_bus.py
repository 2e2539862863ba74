# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The paper truth reports its engine braking on the bus as a real ECU (issue 9).

Table 6 (the paper's engine braking) stays the paper truth's physics; on the bus it is split as
J1939 defines it (../shared/j1939/signals.md, "Engine braking as the bus reports it"): the
friction in EEC3 SPN 514 (percent of EC1 SPN 544), the compression-brake remainder in ERC1 SPN
520 of the engine retarder (SA 0x0F), EEC1 SPN 513 the indicated torque (0 % in fuel cut).
"""

import csv

from brake_monitor import cli
from brake_monitor.j1939.decoder import J1939Decoder
from brake_monitor.physics.engine_brake import engine_brake_torque_nm
from brake_monitor.physics.engine_torque import FrictionModel
from brake_monitor.settings.files import load_parameters
from brake_monitor.sim.driver import Ambient
from brake_monitor.sim.profiles import builtin_profile
from brake_monitor.sim.truck import simulate, Truck, TruckSettings
from brake_monitor.sim.writer import FieldLogger, LoggerSettings
from brake_monitor.sources.bag import read_bag
from helpers.bag_replay_helpers import ROOT
import numpy as np
import pytest

SA_ENGINE, SA_ENGINE_RETARDER = 0x00, 0x0F
PGN_EEC1, PGN_ERC1, PGN_EEC3, PGN_RC = 61444, 61440, 65247, 65249
BUNDLED = ROOT / 'bags' / 'steep_short'


@pytest.fixture(scope='module')
def truck(config):
    """Return the paper truth truck of the package's default config."""
    return Truck(config, TruckSettings(), Ambient(), np.random.default_rng(0))


def test_paper_friction_is_the_estimators_default_model():
    estimator = load_parameters().for_node('estimator')
    assert TruckSettings().paper_friction_nm == tuple(estimator['engine_torque.friction_nm'])


@pytest.mark.parametrize('rpm', [700.0, 1100.0, 1680.0, 2200.0])
def test_parts_add_up_to_table6_never_negative(truck, config, rpm):
    e = truck.engine_torques(rpm, 0.0, True, 0.0)
    total = truck.engine_brake_torque_nm(rpm)
    assert e.brake_nm == total                               # the physics is unchanged
    assert e.friction_nm + e.compression_nm == pytest.approx(total, rel=1e-12)
    assert e.compression_nm >= 0.0 and e.parasitic_nm == 0.0 and e.indicated_nm == 0.0
    model = FrictionModel(TruckSettings().paper_friction_nm, 0.0)
    assert e.friction_nm == pytest.approx(min(model.torque_nm(rpm), total))
    if rpm >= 1100.0:  # inside Table 6 (paper, Table 6 at the rated power of Table 2)
        table6 = engine_brake_torque_nm(rpm, config.vehicle.rated_power_kw,
                                        config.engine_brake).torque_nm
        assert total == pytest.approx(float(table6), rel=1e-3)


def test_friction_is_clamped_to_the_total_near_standstill(truck):
    e = truck.engine_torques(50.0, 0.0, True, 0.0)           # Table 6 fades to 0 at 0 rpm
    assert 0.0 < e.friction_nm == pytest.approx(truck.engine_brake_torque_nm(50.0))
    assert e.compression_nm == 0.0


def test_fuel_on_reports_indicated_torque_and_engine_brake_off_reports_nothing(truck):
    e = truck.engine_torques(1680.0, 0.5, True, 0.0)
    assert e.drive_nm == 0.5 * truck.max_engine_torque_nm(1680.0) and e.brake_nm == 0.0
    assert e.indicated_nm == pytest.approx(e.drive_nm + e.friction_nm)
    assert e.friction_nm > 100.0 and e.compression_nm == 0.0
    off = truck.engine_torques(1680.0, 0.0, False, 0.0)     # nothing brakes in the paper truth
    assert off.brake_nm == off.friction_nm == off.compression_nm == 0.0


@pytest.fixture(scope='module')
def bundled(config):
    """Return the bundled bag's documented run (seed 1) and its frames, decoded."""
    r = simulate(builtin_profile('steep_short'), config, seed=1)
    decoder = J1939Decoder()
    out = {}
    for frame in read_bag(BUNDLED):
        for v in decoder.decode(frame):
            out.setdefault((v.pgn, v.source_address, v.spn), []).append((v.timestamp, v.value))
    return r, {k: np.array(v) for k, v in out.items()}


def test_bundled_bag_reports_engine_braking_as_an_ecu(bundled):
    r, d = bundled
    ref = r.config.vehicle.max_torque_nm
    t0 = float(d[(PGN_EEC1, SA_ENGINE, 190)][0, 0]) - 0.05   # first EEC1, stamped on receipt
    assert [k for k in d if k[0] == PGN_EEC3 and k[1] != SA_ENGINE] == []
    fric = d[(PGN_EEC3, SA_ENGINE, 514)]
    assert len(fric) / (fric[-1, 0] - fric[0, 0]) == pytest.approx(4.0, rel=0.05)  # 250 ms
    assert np.all(d[(PGN_EEC3, SA_ENGINE, 2978)][:, 1] == 0.0)   # accessories: in Table 6
    truth_fric = np.interp(fric[:, 0] - t0, r.time_s, r.friction_torque_nm) / ref * 100.0
    assert np.abs(fric[:, 1] - truth_fric).max() <= 1.0       # SPN 514: 1 %/bit
    erc = d[(PGN_ERC1, SA_ENGINE_RETARDER, 520)]
    rc_ref = d[(PGN_RC, SA_ENGINE_RETARDER, 556)][0, 1]
    braking = np.interp(erc[:, 0] - t0, r.time_s, r.engine_brake_torque_nm) > 500.0
    assert np.all(erc[:, 1] <= 0.0)                            # never a negative brake
    reported = -erc[:, 1] * rc_ref / 100.0 + np.interp(erc[:, 0], fric[:, 0], fric[:, 1]) * \
        ref / 100.0
    total = np.interp(erc[:, 0] - t0, r.time_s, r.engine_brake_torque_nm)
    # friction + compression brake is Table 6 within the two 1 % resolutions
    assert np.abs(reported - total)[braking].max() < 0.01 * (rc_ref + ref)
    assert np.median((reported - total)[braking]) == pytest.approx(0.0, abs=0.005 * ref)
    assert np.all(d[(PGN_EEC1, SA_ENGINE, 513)][:, 1] == 0.0)  # fuel cut all the way


def test_replay_counts_friction_once(config, tmp_path):
    r = simulate(builtin_profile('steep_short'), config, seed=1, duration_s=60.0)
    FieldLogger(r, LoggerSettings.ideal()).write_bag(tmp_path / 'bag')
    out = tmp_path / 'replay.csv'
    assert cli.main(['replay', str(tmp_path / 'bag'), '--csv', str(out), '--quiet']) == 0
    with open(out, newline='') as f:
        rows = [row for row in csv.DictReader(f) if float(row['engine_brake_force_n']) > 0]
    start = float(rows[0]['time_s'])
    # Table 6 only until the engine retarder's RC (SPN 556, BAM every 5 s) has come
    assert {row['engine_brake_source'] for row in rows
            if float(row['time_s']) - start > 5.0} == {'eec3+erc1'}
    assert {row['engine_brake_source'] for row in rows} <= {'eec3+erc1', 'table6'}
    rows = [row for row in rows if row['engine_brake_source'] == 'eec3+erc1']
    est = np.median([float(row['engine_brake_force_n']) for row in rows])
    braking = r.engine_brake_force_n > 0
    # double counting the friction would read ~13 % high (150 of 1,150 N m)
    assert est == pytest.approx(np.median(r.engine_brake_force_n[braking]), rel=0.02)
