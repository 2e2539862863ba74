# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The MCAP that ``brake-monitor replay --out`` writes, as Foxglove and PlotJuggler open it.

A real simulated field-test bag (``brake-monitor simulate``) is replayed through the command
line; its MCAP is read back with the ``mcap`` + ``mcap_ros2`` packages (what the viewers use)
and with rosbags. Checked: absolute topic names, zstd chunks, ``/diagnostics``, the source
bag's thermocouple and truth topics copied byte for byte, ``/signals/*`` with one finite value
per decoded signal update, and that every topic and field the layouts in ``layouts/`` name
exists in this file.
"""

import json
import math
from pathlib import Path
import xml.etree.ElementTree as ElementTree

from brake_monitor import cli
from brake_monitor.ros_messages.mcap_output import float64_cdr, signal_topic, stamp_ns
from brake_monitor.ros_messages.mcap_output import SIGNALS_PREFIX
from brake_monitor.settings.model import load_config
from helpers.bag_replay_helpers import ROOT, steep_minute_bag
import pytest

LAYOUTS = ROOT / 'layouts'


@pytest.fixture(scope='module')
def bag(tmp_path_factory):
    """One minute of the steep descent with thermocouples and truth, as the bundled bag."""
    return steep_minute_bag(tmp_path_factory)


@pytest.fixture(scope='module')
def mcap(bag, tmp_path_factory):
    out = tmp_path_factory.mktemp('mcap_out')
    path, csv_path = out / 'replay.mcap', out / 'replay.csv'
    assert cli.main(['replay', str(bag), '--out', str(path), '--csv', str(csv_path),
                     '--quiet']) == 0
    return path


@pytest.fixture(scope='module')
def contents(mcap):
    """Return ``(summary, {topic: [decoded messages]}, {topic: [(log time, raw)]})``."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    messages, raw = {}, {}
    with open(mcap, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        for _, channel, message, decoded in reader.iter_decoded_messages():
            messages.setdefault(channel.topic, []).append(decoded)
            raw.setdefault(channel.topic, []).append((message.log_time, message.data))
    return summary, messages, raw


def test_topics_are_absolute_and_chunks_zstd(contents):
    summary, messages, _ = contents
    topics = {c.topic for c in summary.channels.values()}
    assert topics and all(t.startswith('/') and not t.startswith('//') for t in topics)
    for t in ('/vehicle/velocity', '/brake/estimate', '/road/grade', '/advice/safe_distance',
              '/diagnostics'):
        assert t in topics, t
    assert summary.chunk_indexes
    assert {c.compression for c in summary.chunk_indexes} == {'zstd'}


def test_reference_topics_are_copied_as_recorded(bag, contents):
    """Thermocouples and truth: same topics (absolute), types, times and bytes as the source."""
    from rosbags.highlevel import AnyReader
    _, _, raw = contents
    source = {}
    with AnyReader([Path(bag)]) as reader:
        conns = [c for c in reader.connections
                 if c.topic.startswith(('test_rig/', 'truth/', '/test_rig/', '/truth/'))]
        for conn, t_ns, data in reader.messages(connections=conns):
            source.setdefault('/' + conn.topic.lstrip('/'), []).append((t_ns, bytes(data)))
    groups = load_config().drums.names
    assert len([t for t in source if t.startswith('/test_rig/drum_temperature/')]) >= 4
    assert {f'/truth/drum_temperature/{g}' for g in groups} <= set(source)
    for topic, items in source.items():
        assert raw.get(topic) == items, topic


def test_signals_one_finite_value_per_update(contents, mcap, bag):
    """/signals/<name>: Float64, as many messages as the replay decoded values of the signal."""
    from brake_monitor.replay.pipeline import ReplayPipeline
    from brake_monitor.sources import open_frame_source
    _, messages, raw = contents
    pipeline = ReplayPipeline(())
    summary = pipeline.run_arrays(pipeline.read_source(open_frame_source(bag)))
    expected = {signal_topic(name): n for name, n in summary.measurement_counts.items()}
    got = {t: len(m) for t, m in messages.items() if t.startswith(SIGNALS_PREFIX)}
    assert got == expected
    for topic in got:
        values = [m.data for m in messages[topic]]
        assert all(math.isfinite(v) for v in values), topic
        times = [t for t, _ in raw[topic]]
        assert times == sorted(times), topic
    speeds = [m.data for m in messages['/signals/wheel_speed_mps']]
    assert 5.0 < max(speeds) < 30.0  # m/s (SI), not km/h


def test_float64_cdr_and_stamps_are_what_rclpy_writes():
    from brake_monitor.ros_messages.conversions import to_stamp
    from rclpy.serialization import serialize_message
    from std_msgs.msg import Float64
    for v in (0.0, -1.5, 1e300, math.pi, 23.456):
        assert float64_cdr(v) == serialize_message(Float64(data=v))
    for t in (1_700_000_000.123456789, 0.9999999999, 12.5, 1_699_999_999.9999999996):
        s = to_stamp(t)
        assert stamp_ns(t) == s.sec * 1_000_000_000 + s.nanosec
    assert signal_topic('drum_temperature_c.drive') == '/signals/drum_temperature_c/drive'


def test_diagnostics_of_estimator_and_advisor(contents):
    """One DiagnosticArray per node per diagnostics.period_s of recording time."""
    _, messages, raw = contents
    arrays = messages['/diagnostics']
    names = {s.name for a in arrays for s in a.status}
    assert names == {'estimator: estimator', 'advisor: brake advice'}
    for a in arrays:
        for s in a.status:
            assert s.hardware_id and s.level in (0, 1, 2, 3)
            assert all(kv.key for kv in s.values)
    est = [a for a in arrays if a.status[0].name == 'estimator: estimator']
    stamps = [a.header.stamp.sec + a.header.stamp.nanosec * 1e-9 for a in est]
    assert 50 <= len(est) <= 62  # a minute at the default period of 1 s
    gaps = [b - a for a, b in zip(stamps, stamps[1:])]
    assert all(0.85 < g < 1.25 for g in gaps), gaps  # at the next step (CCVS1, 10 Hz)
    assert abs(sum(gaps) / len(gaps) - 1.0) < 0.01
    keys = {kv.key for kv in est[-1].status[0].values}
    assert {'estimates', 'speed_mps', 'grade'} <= keys
    assert {f'drum_{g}_c' for g in load_config().drums.names} <= keys


def test_mcap_read_back_by_rosbags(mcap):
    from rosbags.highlevel import AnyReader
    with AnyReader([mcap]) as reader:
        topics = {c.topic for c in reader.connections}
        assert '/signals/wheel_speed_mps' in topics and '/diagnostics' in topics
        conns = [c for c in reader.connections if c.topic in
                 ('/brake/drum_temperature/drive', '/signals/engine_speed_rad_s')]
        n = 0
        for conn, _, data in reader.messages(connections=conns):
            msg = reader.deserialize(data, conn.msgtype)
            n += 1
            assert math.isfinite(msg.temperature if hasattr(msg, 'temperature') else msg.data)
        assert n > 100


# --- the layouts (layouts/README.md) reference only what this MCAP holds --------------------

def _field(msg, path):
    """Return the value at a Foxglove-style ``a.b[3]`` path of a decoded message."""
    value = msg
    for part in path.split('.'):
        name, _, index = part.partition('[')
        value = getattr(value, name)
        if index:
            value = value[int(index.rstrip(']'))]
    return value


def foxglove_paths(layout):
    return [p['value'] for key, cfg in layout['configById'].items() if key.startswith('Plot!')
            for p in cfg['paths']]


def test_foxglove_layout_references_only_topics_and_fields_of_the_mcap(contents):
    _, messages, _ = contents
    layout = json.loads((LAYOUTS / 'foxglove_replay.json').read_text())
    paths = foxglove_paths(layout)
    assert len(paths) > 20
    for value in paths:
        topic, _, field = value.partition('.')
        assert topic in messages, value
        assert isinstance(_field(messages[topic][-1], field), (int, float)), value
    for key, cfg in layout['configById'].items():
        if key.startswith('DiagnosticSummary!'):
            assert cfg['topicToRender'] in messages
    # the grade entry of brake/estimate is the index the layout plots
    grade_path = [v for v in paths if v.startswith('/brake/estimate.')]
    msg = messages['/brake/estimate'][-1]
    for v in grade_path:
        index = int(v.split('[')[1].rstrip(']'))
        assert msg.name[index] == 'grade', v
    # every panel of the configuration is placed in the layout tree
    placed = set()

    def walk(node):
        if isinstance(node, str):
            placed.add(node)
        else:
            walk(node['first'])
            walk(node['second'])
    walk(layout['layout'])
    assert placed == set(layout['configById'])


def plotjuggler_curves(path):
    root = ElementTree.parse(path).getroot()
    return [c.get('name') for c in root.iter('curve')]


def test_plotjuggler_layout_references_only_topics_and_fields_of_the_mcap(contents):
    _, messages, _ = contents
    curves = plotjuggler_curves(LAYOUTS / 'plotjuggler_replay.xml')
    assert len(curves) > 20
    topics = sorted(messages, key=len, reverse=True)
    for curve in curves:
        topic = next((t for t in topics if curve.startswith(t + '/')), None)
        assert topic is not None, curve
        rest = curve[len(topic) + 1:].split('/')
        msg = messages[topic][-1]
        if hasattr(msg, 'name') and hasattr(msg, 'position'):  # JointState: <joint>/<field>
            joint, fld = rest
            assert joint in msg.name, curve
            value = getattr(msg, fld)[list(msg.name).index(joint)]
        else:
            value = _field(msg, '.'.join(rest))
        assert isinstance(value, (int, float)), curve


def test_layouts_are_installed_by_setup_py():
    text = (ROOT / 'setup.py').read_text()
    assert "'/layouts'" in text and "glob('layouts/*.json')" in text
    assert (LAYOUTS / 'README.md').read_text().count('`/') > 20
