# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The independent truth truck (issue 9 part 4): its own engine, road loads and two-node drums.

Its bags are written and read for real (rosbags MCAP, the package's J1939 decoder); nothing is
mocked.
"""

import math

from brake_monitor import cli
from brake_monitor.j1939.decoder import J1939Decoder
from brake_monitor.j1939.encoder import J1939Encoder
from brake_monitor.physics.engine_brake import engine_brake_torque_nm
from brake_monitor.physics.resistances import rolling_resistance_coefficient
from brake_monitor.sim.engine import EngineMaps, TruthEngine
from brake_monitor.sim.profiles import builtin_profile
from brake_monitor.sim.roadload import air_force_n, RoadLoadLaw, rolling_coefficient
from brake_monitor.sim.truck import simulate, TruckSettings
from brake_monitor.sim.writer import bus_capacity_fps, can_frame_bits, FieldLogger, \
    LoggerSettings, stuffed_frame_bits
from brake_monitor.sources.bag import read_bag
import numpy as np
import pytest

SA_ENGINE, SA_ENGINE_RETARDER = 0x00, 0x0F


@pytest.fixture(scope='module')
def steep(config):
    """Return the independent truth on the steep descent (4 km at 6-8 %)."""
    return simulate(builtin_profile('steep_short'), config,
                    truck=TruckSettings(truth='independent'))


@pytest.fixture(scope='module')
def decoded(steep, tmp_path_factory):
    """Return the first 90 s of the steep run written as a bag, read back and decoded."""
    r = simulate(builtin_profile('steep_short'), steep.config, duration_s=90.0,
                 truck=TruckSettings(truth='independent'))
    path = tmp_path_factory.mktemp('independent') / 'bag'
    FieldLogger(r, LoggerSettings.ideal()).write_bag(path, leading_slash=True)
    decoder = J1939Decoder()
    out = {}
    for frame in read_bag(path, topic='/from_can_bus'):
        for v in decoder.decode(frame):
            out.setdefault((v.pgn, v.source_address, v.spn), []).append((v.timestamp, v.value))
    return r, {k: np.array(v) for k, v in out.items()}


def test_engine_braking_is_not_table6(steep, config):
    engaged = (steep.gear > 0) & (steep.engine_brake_on > 0) & (steep.time_s > 5.0)
    rpm = steep.engine_speed_rpm[engaged]
    table6 = np.asarray(engine_brake_torque_nm(rpm, config.vehicle.rated_power_kw,
                                               config.engine_brake).torque_nm)
    total = steep.engine_brake_torque_nm[engaged]
    assert np.median(np.abs(total / table6 - 1.0)) > 0.1
    # The truth's braking is friction + accessories + compression brake, never counted twice.
    parts = (steep.friction_torque_nm + steep.parasitic_torque_nm
             + steep.compression_brake_torque_nm)[engaged]
    assert np.allclose(total, parts, rtol=1e-9)
    assert np.all(steep.friction_torque_nm[engaged] > 100.0)
    assert np.all(steep.indicated_torque_nm[engaged] == 0.0)   # fuel cut


def test_friction_is_the_fmep_law():
    """T_f = FMEP V_d / (4 pi) for a four-stroke engine, FMEP = a + b n + c n^2 (n: 1,000 rpm)."""
    maps = EngineMaps(displacement_l=12.0, fmep_bar=(1.0, 0.3, 0.1), warmup_extra=0.0)
    eng = TruthEngine(maps, 400.0, 2500.0)
    fmep_pa = (1.0 + 0.3 * 1.5 + 0.1 * 1.5 ** 2) * 1e5
    assert eng.friction_nm(1500.0, 3600.0) == pytest.approx(fmep_pa * 0.012 / (4 * math.pi))
    warm = TruthEngine(EngineMaps(warmup_extra=0.1, warmup_tau_s=600.0), 400.0, 2500.0)
    assert warm.friction_nm(1500.0, 0.0) == pytest.approx(1.1 * warm.friction_nm(1500.0, 1e6))
    # The compression brake weakens in thin air and is zero at idle.
    assert eng.compression_brake_nm(1800.0, 1.0) < eng.compression_brake_nm(1800.0, 1.2)
    assert eng.compression_brake_nm(600.0) == 0.0


def test_road_loads_are_its_own_laws(config):
    law = RoadLoadLaw()
    v = 60.0 / 3.6
    f_own = rolling_coefficient(law, v, 1e6)
    f_eq4 = float(rolling_resistance_coefficient(v, config.road))
    assert abs(f_own / f_eq4 - 1.0) > 0.2
    assert rolling_coefficient(law, v, 0.0) > f_own                 # cold tyres at the start
    still, psi0 = air_force_n(law, 5.0, 1.2, v, 0.0, 0.0)
    assert still == pytest.approx(0.5 * 1.2 * 5.0 * v * v) and psi0 == 0.0
    head, _ = air_force_n(law, 5.0, 1.2, v, 3.0, 0.0)
    cross, psi = air_force_n(law, 5.0, 1.2, v, 0.0, 3.0)
    assert head > still and cross > still * (1.0 + law.yaw_drag_per_rad2 * psi * psi) * 0.99
    assert psi == pytest.approx(math.atan2(3.0, v))


def test_two_node_drums_start_warm_and_conduct_into_the_hubs(steep):
    amb0 = steep.ambient_c[0]
    drum, hub = steep.drum_temp_c, steep.hub_temp_c
    assert drum.shape == hub.shape
    assert np.all(drum[0] > amb0 + 25.0)                 # a drive that starts with warm drums
    assert np.ptp(drum[0]) > 3.0                         # spread over the drums
    assert np.all(hub[0] < drum[0])
    assert np.all(hub[-1] > hub[0] + 1.0)                # the flange heats the hubs
    assert np.all(hub[-1] < drum[-1])
    e = steep.energy
    assert e['hub_conduction'] > 0.05 * e['drum_heat_in']
    assert abs(steep.drum_energy_residual_j()) < 1e-3 * e['drum_heat_in']
    assert abs(steep.energy_residual_j()) < 1e-6 * e['potential']


def test_bus_reports_engine_braking_as_an_ecu(decoded):
    """EEC3 SPN 514 friction and ERC1 SPN 520 compression brake, apart (signals.md)."""
    r, d = decoded
    ref = r.config.vehicle.max_torque_nm
    t0 = float(d[(61444, SA_ENGINE, 190)][0, 0]) - 0.05   # first EEC1, stamped on receipt
    fric = d[(65247, SA_ENGINE, 514)]
    rate = len(fric) / (fric[-1, 0] - fric[0, 0])
    assert rate == pytest.approx(4.0, rel=0.05)          # every 250 ms
    truth = np.interp(fric[:, 0] - t0, r.time_s, r.friction_torque_nm) / ref * 100.0
    assert np.abs(fric[:, 1] - truth).max() <= 1.0       # 1 %/bit
    para = d[(65247, SA_ENGINE, 2978)]
    assert set(np.unique(para[:, 1])) <= {1.0, 2.0, 3.0}  # 24-66 N m of 2,500
    erc = d[(61440, SA_ENGINE_RETARDER, 520)]
    rc_ref = d[(65249, SA_ENGINE_RETARDER, 556)][0, 1]
    assert rc_ref == r.retarder_reference_torque_nm
    cb = np.interp(erc[:, 0] - t0, r.time_s, r.compression_brake_torque_nm)
    braking = cb > 200.0
    assert np.abs(-erc[braking, 1] * rc_ref / 100.0 - cb[braking]).max() < 0.02 * rc_ref
    assert d[(65251, SA_ENGINE, 544)][0, 1] == ref
    actual = d[(61444, SA_ENGINE, 513)]
    fuel_cut = np.interp(actual[:, 0] - t0, r.time_s, r.throttle) == 0.0
    assert np.all(actual[fuel_cut, 1] == 0.0)             # SPN 513 does not carry friction


def test_eec3_is_encoded_as_the_example_frame_of_signals_md():
    """``18FEDF00#82FFFFFF7DE70300`` is 5 % friction, 0 % parasitic (signals.md)."""
    data = J1939Encoder().payload(65247, {514: 5.0, 2978: 0.0}, 0x00)
    assert data[0] == 0x82 and data[4] == 0x7D


def test_paper_truth_is_the_default_and_sends_its_own_eec3_only(config, tmp_path):
    r = simulate(builtin_profile('steep_short'), config, duration_s=20.0)
    assert r.truck_settings.truth == 'paper' and 'hub_temp_c' not in r.arrays
    frames = FieldLogger(r, LoggerSettings(extra_rate_fps=1500.0)).frames()
    eec3 = (frames.ids >> 8 & 0xFFFF) == 0xFEDF
    # the engine's own EEC3 (friction, issue 9) every 250 ms; the background adds none
    assert np.all(frames.ids[eec3] & 0xFF == SA_ENGINE)
    assert np.sum(eec3) == pytest.approx(20.0 / 0.25, abs=1)


def test_can_frame_length_and_bus_capacity():
    """ISO 11898-1: 131 bits unstuffed, at most 160 with stuffing (29-bit id, 8 bytes)."""
    assert can_frame_bits(8, 0) == 131 and can_frame_bits(8, 29) == 160
    assert can_frame_bits() == 138
    assert bus_capacity_fps(500000) == pytest.approx(3623, abs=1)
    assert bus_capacity_fps(1000000) == pytest.approx(7246, abs=1)


def test_simulate_rate_beyond_the_bus_is_an_error(tmp_path, capsys):
    code = cli.main(['simulate', '--rate', '4000', '--bitrate', '500000',
                     '--out', str(tmp_path / 'x')])
    err = capsys.readouterr().err.strip().splitlines()
    assert code != 0 and len(err) == 1
    assert '--rate' in err[0] and '3,623' in err[0] and '500 kbit/s' in err[0]
    assert not (tmp_path / 'x').exists()


def test_simulate_bitrate_carries_the_rate(tmp_path):
    out = tmp_path / 'fast'
    assert cli.main(['simulate', '--rate', '4000', '--bitrate', '1000000', '--duration', '20',
                     '--truth', 'independent', '--quiet', '--out', str(out)]) == 0
    stamps = np.array([f.timestamp for f in read_bag(out)])
    span = stamps[-1] - stamps[0]
    assert span < 20.5                                    # not stretched by a full bus
    assert len(stamps) / span == pytest.approx(4000, rel=0.03)


def test_exact_stuffing_of_j1939_traffic(config):
    """Stuffed lengths stay within ISO 11898-1's 131..160 bits; J1939's 0xFF bytes stuff more."""
    rng = np.random.default_rng(3)
    random_bits = stuffed_frame_bits(rng.integers(0, 1 << 29, 20000),
                                     rng.integers(0, 256, (20000, 8)))
    assert 131 <= random_bits.min() and random_bits.max() <= 160
    assert 133.0 < random_bits.mean() < 137.0
    r = simulate(builtin_profile('steep_short'), config, duration_s=10.0)
    frames = FieldLogger(r, LoggerSettings(exact_stuffing=True)).frames()
    bits = stuffed_frame_bits(frames.ids, frames.data)
    assert bits.mean() > random_bits.mean() + 3.0       # not-available bytes are runs of ones
    assert bits.max() <= 160
    # Serialised with each frame's own length: no frame starts before the previous one ends.
    start = frames.stamps - frames.stamps[0] - bits / 250000
    assert np.all(np.diff(start) >= bits[:-1] / 250000 - 1e-6)   # epoch stamps: ~0.2 us
    assert np.any(np.diff(start) < bits[:-1] / 250000 + 1e-6)    # back to back somewhere
