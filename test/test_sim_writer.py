# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The field-test logger: bags read back with rosbags and with the independent mcap reader.

Checks topics and types, J1939 rates (J1939-71 via ../shared/j1939/signals.md), that frames
decode (the package's J1939 decoder) to the truth within the SPN resolution, GNSS outages,
thermocouples, sqlite3 storage, candump files read by python-can, and background traffic.
"""

from collections import Counter, defaultdict
import math
from pathlib import Path

from brake_monitor.errors import InputError
from brake_monitor.j1939.config import load_j1939_config
from brake_monitor.j1939.ingest import J1939Ingest
from brake_monitor.j1939.signals import pgn_of
from brake_monitor.settings.model import load_config
from brake_monitor.sim.profiles import builtin_profile
from brake_monitor.sim.truck import simulate
from brake_monitor.sim.writer import FieldLogger, LoggerSettings
from brake_monitor.sources.bag import read_bag
import can
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import numpy as np
import pytest
from rosbags.highlevel import AnyReader

EEC1, CCVS1, ETC2, ERC1, EBC1, EBC5 = 61444, 65265, 61445, 61440, 61441, 64964
VP, VDS, AMB, VDHR, CVW, TCO1 = 65267, 65256, 65269, 65217, 65136, 65132
TP_CM, TP_DT = 0xEC00, 0xEB00
KMH = 1 / 3.6


@pytest.fixture(scope='module')
def result():
    return simulate(builtin_profile('steep_short'), load_config())


@pytest.fixture(scope='module')
def j1939():
    return load_j1939_config()


@pytest.fixture(scope='module')
def bag(result, tmp_path_factory):
    """Write the default (realistic sensors) recording as MCAP."""
    path = tmp_path_factory.mktemp('sim') / 'steep'
    logger = FieldLogger(result)
    logger.write_bag(path)
    return path, logger


@pytest.fixture(scope='module')
def ideal(result, tmp_path_factory):
    """Write the same descent with perfect sensors."""
    path = tmp_path_factory.mktemp('sim') / 'ideal'
    logger = FieldLogger(result, LoggerSettings.ideal())
    logger.write_bag(path)
    return path, logger


def rosbags_messages(path, topics=None):
    out = defaultdict(list)
    with AnyReader([Path(path)]) as reader:
        conns = [c for c in reader.connections if topics is None or c.topic in topics]
        types = {c.topic: c.msgtype for c in reader.connections}
        for c, t, raw in reader.messages(connections=conns):
            out[c.topic].append((t, reader.deserialize(raw, c.msgtype)))
    return out, types


def mcap_file(path):
    return next(Path(path).glob('*.mcap'))


def test_topics_and_types(bag, result):
    path, logger = bag
    msgs, types = rosbags_messages(path, topics={'from_can_bus', 'truth/parameters'})
    assert types['from_can_bus'] == 'can_msgs/msg/Frame'
    for name in result.drums.names:
        assert types[f'test_rig/drum_temperature/{name}'] == 'sensor_msgs/msg/Temperature'
        assert types[f'truth/drum_temperature/{name}'] == 'sensor_msgs/msg/Temperature'
    for group in ('steer', 'drive', 'trailer'):
        assert types[f'truth/drum_temperature/{group}'] == 'sensor_msgs/msg/Temperature'
    for topic in ('truth/speed', 'truth/distance', 'truth/grade', 'truth/elevation',
                  'truth/engine_speed', 'truth/brake_power', 'truth/chainage'):
        assert types[topic] == 'std_msgs/msg/Float64'
    assert types['truth/gear'] == 'std_msgs/msg/Int32'
    assert types['truth/fix'] == 'sensor_msgs/msg/NavSatFix'
    assert len(msgs['from_can_bus']) == len(logger.frames())
    frame = msgs['from_can_bus'][0][1]
    assert frame.header.frame_id == 'can' and frame.is_extended and frame.dlc == 8
    text = msgs['truth/parameters'][0][1].data
    assert 'brake_factor' in text and 'steep_short' in text


def test_independent_mcap_reader_agrees(bag):
    path, logger = bag
    counts = Counter()
    first = []
    with open(mcap_file(path), 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, channel, message, msg in reader.iter_decoded_messages():
            counts[channel.topic] += 1
            if channel.topic == 'from_can_bus' and len(first) < 500:
                first.append((message.log_time, msg.id, bytes(msg.data)))
    msgs, _ = rosbags_messages(path)
    assert counts == Counter({k: len(v) for k, v in msgs.items()})
    frames = logger.frames()
    for k, (log_time, cid, data) in enumerate(first):
        f = frames.frame(k)
        assert cid == f.arbitration_id and data == f.data
        assert abs(log_time * 1e-9 - f.timestamp) < 1e-6
    stamps = [t for t, _ in msgs['from_can_bus']]
    assert stamps == sorted(stamps)


def frames_by_group(path):
    groups = defaultdict(list)
    for f in read_bag(path):
        pgn, sa, _, _ = pgn_of(f.arbitration_id)
        groups[(pgn, sa)].append(f.timestamp)
    return {k: np.array(v) for k, v in groups.items()}


# J1939-71 nominal periods (signals.md; the issue: EEC1 10-20 ms, ... RC/EC1 by BAM every 5 s).
PERIODS = {(CCVS1, 0x00): 0.1, (CCVS1, 0x21): 0.1, (ETC2, 0x03): 0.1, (ERC1, 0x0F): 0.1,
           (EBC1, 0x0B): 0.1, (EBC5, 0x0B): 0.1, (TCO1, 0xEE): 0.05, (VP, 0x1C): 1.0,
           (VDS, 0x1C): 1.0, (AMB, 0x00): 1.0, (VDHR, 0x00): 1.0, (CVW, 0x0B): 10.0,
           (0xFF10, 0x80): 1.0}


def test_pgn_rates(bag, result):
    path, _ = bag
    groups = frames_by_group(path)
    duration = result.duration_s
    for key, period in PERIODS.items():
        t = groups[key]
        assert len(t) == pytest.approx(duration / period, abs=2), key
        gaps = np.diff(t)
        assert np.median(gaps) == pytest.approx(period, rel=0.01), key
        assert gaps.max() < period + 0.01 and gaps.min() > period - 0.01, key
    eec1 = np.diff(groups[(EEC1, 0x00)])
    assert 0.0095 < np.median(eec1) < 0.0205 and eec1.max() < 0.025
    rpm = result.engine_speed_rpm.mean()
    assert len(groups[(EEC1, 0x00)]) / duration == pytest.approx(
        min(max(rpm / 20.0, 50.0), 100.0), rel=0.02)
    # BAM: one TP.CM per 5 s from the engine (EC1) and the engine retarder (RC).
    for sa, packets in ((0x00, 6), (0x0F, 3)):
        cm = groups[(TP_CM, sa)]
        assert len(cm) == pytest.approx(duration / 5.0, abs=1)
        assert np.median(np.diff(cm)) == pytest.approx(5.0, rel=0.01)
        assert len(groups[(TP_DT, sa)]) == pytest.approx(packets * len(cm), abs=packets)


def test_frames_are_serialised_on_the_bus(bag):
    stamps = bag[1].frames().stamps
    assert np.diff(stamps).min() >= 138 / 250000 - 1e-6     # one 250 kbit/s frame at a time


def decoded(path, j1939):
    ingest = J1939Ingest(j1939)
    out = defaultdict(list)
    for frame in read_bag(path):
        for m in ingest.feed(frame):
            out[m.name].append((m.timestamp, m.value))
    return {k: np.array(v) for k, v in out.items()}


def test_frames_decode_to_the_truth(ideal, result, j1939):
    """SPN 84 (1/256 km/h), 190 (0.125 rpm), 524/523, 917 (5 m), 171, 1760 (10 kg)."""
    path, logger = ideal
    values = decoded(path, j1939)
    t0 = logger.t0

    def truth(name, ts):
        return result.at(name, ts - t0)

    ts, v = values['wheel_speed_mps'].T
    assert np.abs(v - truth('speed_mps', ts)).max() < 0.5 / 256 * KMH + 0.002
    ts, v = values['tacho_speed_mps'].T
    assert np.abs(v - truth('speed_mps', ts)).max() < 0.5 / 256 * KMH + 0.002
    ts, v = values['engine_speed_rad_s'].T
    rpm = v * 30.0 / math.pi
    assert np.abs(rpm - truth('engine_speed_rpm', ts)).max() < 0.0625 + 0.3
    ts, v = values['current_gear'].T
    assert np.all(v == result.step_at('gear', ts - t0 - 0.01))
    ts, v = values['total_distance_m'].T
    dist = v - logger.s.odometer_start_m
    assert np.abs(dist - truth('distance_m', ts)).max() < 2.5 + 0.5
    ts, v = values['ambient_temperature_c'].T
    assert np.abs(v - truth('ambient_c', ts)).max() < 0.03125
    assert values['gross_combination_weight_kg'][0, 1] == pytest.approx(result.mass_kg, abs=5)
    ts, v = values['retarder_torque_fraction'].T
    ref = values['retarder_reference_torque_nm'][0, 1]
    assert ref == result.retarder_reference_torque_nm
    # ERC1 SPN 520: the compression brake only; EEC3 SPN 514 the friction (issue 9)
    assert np.abs(-v * ref - truth('compression_brake_torque_nm', ts)).max() < \
        0.005 * ref + 5.0
    ts, v = values['nominal_friction_torque_fraction'].T
    eng_ref = values['engine_reference_torque_nm'][0, 1]
    assert np.abs(v * eng_ref - truth('friction_torque_nm', ts)).max() < 0.005 * eng_ref + 5.0
    ts, v = values['altitude_m'].T
    assert np.abs(v - truth('elevation_m', ts)).max() < 0.0625 + 0.05


def test_sensor_errors_of_the_realistic_logger(bag, result, j1939):
    path, logger = bag
    values = decoded(path, j1939)
    t0 = logger.t0
    ts, v = values['wheel_speed_mps'].T
    ratio = v / result.at('speed_mps', ts - t0)
    assert np.median(ratio) == pytest.approx(1 + logger.s.wheel_speed_error, abs=1e-4)
    ts, v = values['altitude_m'].T
    err = v - result.at('elevation_m', ts - t0)
    assert 0.5 < np.std(err) < 15.0                      # GNSS vertical error
    # Tunnels: the GNSS keeps sending VP with not-available values, so no latitude there.
    assert logger.tunnels
    (a, b), = logger.tunnels[:1]
    lat_t = values['latitude_deg'][:, 0] - t0
    x_at = result.at('chainage_m', lat_t - logger.s.gnss_latency_s)
    assert not np.any((x_at > a + 1.0) & (x_at < b - 1.0))
    vp_total = len(frames_by_group(path)[(VP, 0x1C)])
    assert len(lat_t) < vp_total - (b - a) / result.speed_mps.max() + 2


def test_thermocouples(bag, result, j1939):
    path, logger = bag
    times, reading = logger.thermocouples()
    truth = result.at('drum_temp_c', times)
    late = times > 30.0
    err = reading[late] - truth[late]
    assert np.abs(err).max() < 6.0                        # lag + offset + noise, type K
    assert np.abs(err).mean() > 0.2                       # not the truth itself
    msgs, _ = rosbags_messages(path, topics={'test_rig/drum_temperature/drive_2'})
    topic = [m.temperature for _, m in msgs['test_rig/drum_temperature/drive_2']]
    j = result.drums.names.index('drive_2')
    assert np.allclose(topic, reading[:, j])
    # The proprietary PGN (config/j1939.yaml) carries drum <group>_1 of each group.
    values = decoded(path, j1939)
    for group in ('steer', 'drive', 'trailer'):
        ts, v = values[f'drum_temperature_c.{group}'].T
        j = result.drums.names.index(f'{group}_1')
        idx = np.searchsorted(times + logger.t0, ts, side='right') - 1
        assert np.abs(v - reading[idx, j]).max() <= 0.03125 / 2 + 1e-9


def test_truth_topics_match_the_simulation(bag, result):
    path, logger = bag
    msgs, _ = rosbags_messages(path, topics={'truth/speed', 'truth/drum_temperature/trailer_3',
                                             'truth/drum_temperature/drive'})
    t = np.array([ns * 1e-9 for ns, _ in msgs['truth/speed']]) - logger.t0
    v = np.array([m.data for _, m in msgs['truth/speed']])
    assert np.allclose(v, result.at('speed_mps', t), atol=1e-9)
    j = result.drums.names.index('trailer_3')
    temps = [m.temperature for _, m in msgs['truth/drum_temperature/trailer_3']]
    ts = [m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 - logger.t0
          for _, m in msgs['truth/drum_temperature/trailer_3']]
    assert np.allclose(temps, result.at('drum_temp_c', np.array(ts))[:, j], atol=1e-6)
    group = [m.temperature for _, m in msgs['truth/drum_temperature/drive']]
    members = [k for k, g in enumerate(result.drums.group) if g == 'drive']
    assert np.allclose(group, result.at('drum_temp_c', np.array(ts))[:, members].mean(axis=1))


def test_sqlite3_storage(result, tmp_path):
    short = simulate(builtin_profile('steep_short'), load_config(), duration_s=20.0)
    logger = FieldLogger(short)
    path = tmp_path / 'bag_sqlite'
    n = logger.write_bag(path, storage='sqlite3')
    assert list(path.glob('*.db3'))
    frames = list(read_bag(path))
    assert len(frames) == n
    assert [f.arbitration_id for f in frames[:200]] == logger.frames().ids[:200].tolist()
    msgs, types = rosbags_messages(path, topics={'truth/gear'})
    assert types['from_can_bus'] == 'can_msgs/msg/Frame' and msgs['truth/gear']
    with pytest.raises(InputError, match='exists already'):
        logger.write_bag(path, storage='sqlite3')


def test_candump_is_readable_by_python_can(tmp_path):
    short = simulate(builtin_profile('steep_short'), load_config(), duration_s=20.0)
    logger = FieldLogger(short)
    path = tmp_path / 'drive.log'
    n = logger.write_candump(path)
    messages = list(can.LogReader(str(path)))
    assert len(messages) == n
    frames = logger.frames()
    for k in (0, 1, n // 2, n - 1):
        m, f = messages[k], frames.frame(k)
        assert m.arbitration_id == f.arbitration_id and bytes(m.data) == f.data
        assert m.is_extended_id and m.timestamp == pytest.approx(f.timestamp, abs=1e-6)
        assert m.channel == 'can0'


def test_background_traffic_reaches_the_asked_rate():
    short = simulate(builtin_profile('steep_short'), load_config(), duration_s=20.0)
    logger = FieldLogger(short, LoggerSettings(extra_rate_fps=1000.0))
    frames = logger.frames()
    assert len(frames) / short.duration_s == pytest.approx(1000.0, rel=0.01)
    # The monitor's own PGNs are unchanged by the extra traffic.
    plain = FieldLogger(short).frames()
    assert frames.count('CCVS1') == plain.count('CCVS1')
    assert 'TSC1_engine' in frames.stream_names and 'ETC1' in frames.stream_names
    ids = set(frames.ids.tolist())
    assert 0x0C000F0B in ids                              # TSC1 brakes -> engine retarder


def test_rate_scale_and_fixed_eec1_period():
    short = simulate(builtin_profile('steep_short'), load_config(), duration_s=30.0)
    half = FieldLogger(short, LoggerSettings(rate_scale=0.5, eec1_period_s=0.01)).frames()
    assert half.count('CCVS1') == pytest.approx(short.duration_s / 0.2, abs=2)
    assert half.count('EEC1') == pytest.approx(short.duration_s / 0.02, abs=2)
