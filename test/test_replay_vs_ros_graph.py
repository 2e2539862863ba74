# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Offline replay and the ROS graph give the same decoded signals, estimates and advice.

The graph is the three nodes as separate processes (their console scripts, what ``ros2 run``
runs) over DDS: ``can_ingest`` replays a simulated field-test bag
(bag source, ``/clock`` from the frame times, a multiple of real time) and ``estimator`` and
``advisor`` run with ``use_sim_time``. An rclpy recorder in this process subscribes to every
topic. The same bag goes through :class:`brake_monitor.replay.pipeline.ReplayPipeline` offline. The
two are matched by header stamp (timing tolerance: 1 us; stamps carry nanoseconds).

QoS: the consumers subscribe with ``qos_profile_sensor_data`` (best effort, REP 2003); for a
test that must see every message their subscriptions are overridden to reliable with a deep
history through the standard ``qos_overrides`` parameters, as a deployment that cannot afford
to lose a sample would. DDS isolation: test/conftest.py (own ROS_DOMAIN_ID, localhost only).
"""

import math
import struct
import time

from brake_monitor.nodes.estimator_node import thermocouple_names
from brake_monitor.replay.pipeline import ReplayPipeline
from brake_monitor.ros_messages import conversions as cv
from brake_monitor.ros_messages import estimate_messages as em
from brake_monitor.settings.files import load_parameters
from brake_monitor.settings.model import load_config
from brake_monitor.sources.bag import BagFrameReader
from helpers.bag_replay_helpers import simulate_bag
from helpers.graph_processes import start_process, stop_process
import pytest

pytestmark = [pytest.mark.ros, pytest.mark.slow]

REPLAY_RATE = 4.0  # x real time
TIME_TOLERANCE_S = 1e-6
DURATION_S = 40.0


def _ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def _qos_params(path, groups, drums):
    """Write the parameter file making every consumer subscription reliable and deep."""
    est_topics = cv.topic_types(thermocouple_names(drums))
    lines = ['estimator:', '  ros__parameters:', '    qos_overrides:']
    for topic in est_topics:
        lines += [f'      /{topic}:', '        subscription:',
                  '          reliability: reliable', '          depth: 5000']
    lines += ['advisor:', '  ros__parameters:', '    qos_overrides:',
              f'      /{em.ESTIMATE_TOPIC}:', '        subscription:',
              '          reliability: reliable', '          depth: 5000']
    path.write_text('\n'.join(lines) + '\n')
    return path


class Recorder:
    """An rclpy node subscribing (reliable, deep) to every topic of the three nodes."""

    def __init__(self, topics):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.qos import QoSProfile
        self.rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = Node('replay_vs_graph_recorder', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.messages = {t: [] for t in topics}
        self.last_arrival = time.monotonic()
        self.subs = [self.node.create_subscription(kind, topic, self._cb(topic),
                                                   QoSProfile(depth=10000))
                     for topic, kind in topics.items()]

    def _cb(self, topic):
        def callback(msg):
            self.messages[topic].append(msg)
            self.last_arrival = time.monotonic()
        return callback

    def spin_until(self, predicate, timeout_s):
        """Spin until ``predicate()`` is true or ``timeout_s`` passed; return the predicate."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.05)
            if predicate():
                return True
        return predicate()

    def close(self):
        """Destroy the node and shut its context down."""
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.context)


@pytest.fixture(scope='module')
def graph_and_offline(tmp_path_factory):
    """Run the bag through the ROS graph and offline; return (recorded, offline, groups)."""
    tmp = tmp_path_factory.mktemp('graph')
    bag = simulate_bag(tmp / 'steep', '--profile', 'steep_short',
                       '--duration', str(DURATION_S))
    config = load_config()
    groups = config.drums.names
    qos = _qos_params(tmp / 'qos.yaml', groups, config.drums)

    class Collect:
        def __init__(self):
            self.values, self.steps = [], []

        def measurements(self, ms):
            self.values.extend(ms)

        def step(self, step):
            self.steps.append(step)

    offline = Collect()
    ReplayPipeline().run_source(BagFrameReader(bag), offline)  # what replay runs

    topics = dict(cv.topic_types(groups))
    topics.update(em.estimate_topics(groups))
    topics.update(em.advice_topics(groups))
    recorder = Recorder(topics)
    sim = ('-p', 'use_sim_time:=true', '--params-file', str(qos))
    procs = {}
    try:
        procs['estimator'] = start_process('estimator', *sim)
        procs['advisor'] = start_process('advisor', *sim)
        # the advisor and this recorder on brake/estimate, the estimator on the vehicle topics
        node = recorder.node
        assert recorder.spin_until(
            lambda: node.count_subscribers(em.ESTIMATE_TOPIC) >= 2 and
            node.count_publishers(em.ESTIMATE_TOPIC) >= 1 and
            node.count_subscribers('vehicle/measurements') >= 1, 60.0), \
            'estimator and advisor did not come up'
        procs['can_ingest'] = start_process(
            'can_ingest', '-p', 'use_sim_time:=true', '-p', 'source.type:=bag',
            '-p', f'source.bag_path:={bag}', '-p', f'replay.rate:={REPLAY_RATE}',
            '-p', 'replay.exit_at_end:=true', '-p', 'replay.wait_for_subscribers:=2',
            '-p', 'replay.start_delay_s:=30.0')
        ingest = procs['can_ingest']
        assert recorder.spin_until(lambda: ingest.poll() is not None,
                                   DURATION_S / REPLAY_RATE + 90.0), 'replay did not end'
        n_steps = len(offline.steps)
        # the estimator drains its reorder buffer after a second without input
        recorder.spin_until(lambda: len(recorder.messages[em.GEAR_TOPIC]) >= n_steps and
                            time.monotonic() - recorder.last_arrival > 1.0, 30.0)
        recorder.spin_until(lambda: time.monotonic() - recorder.last_arrival > 1.5, 10.0)
    finally:
        outputs = {name: stop_process(p, 10.0) for name, p in procs.items()}
        recorder.close()
    assert procs['can_ingest'].returncode == 0, outputs['can_ingest']
    pset = load_parameters()
    as_graph = _as_the_graph_sees_it(offline, (pset.for_node('estimator'),
                                               pset.for_node('advisor')))
    return recorder.messages, offline, groups, outputs, as_graph


def test_same_decoded_signals(graph_and_offline):
    """Every vehicle message of can_ingest equals what offline replay decoded, by stamp."""
    recorded, offline, groups, outputs, _ = graph_and_offline
    builder = cv.MessageBuilder()
    expected = {}
    by_frame = {}
    for m in offline.values:
        by_frame.setdefault(m.timestamp, []).append(m)
    for ts in sorted(by_frame):
        for topic, msg in builder.build(by_frame[ts]):
            expected.setdefault(topic, []).append(msg)
    for topic in cv.topic_types(groups):
        want = expected.get(topic, [])
        got = recorded[topic]
        assert len(got) == len(want), (topic, len(got), len(want), outputs['can_ingest'])
        for w, g in zip(want, got):
            assert abs(_ns(g.header.stamp) - _ns(w.header.stamp)) <= TIME_TOLERANCE_S * 1e9
            mw, mg = cv.measurements_from_msg(topic, w), cv.measurements_from_msg(topic, g)
            assert [m.name for m in mg] == [m.name for m in mw], topic
            assert [m.value for m in mg] == pytest.approx([m.value for m in mw],
                                                          rel=1e-12, abs=1e-12), topic
    # and directly against the decoded measurements (not through the message builder)
    speeds = [m for m in offline.values if m.name == 'wheel_speed_mps']
    got = recorded['vehicle/velocity']
    assert [g.twist.linear.x for g in got] == [m.value for m in speeds]
    stamps = [_ns(cv.to_stamp(m.timestamp)) for m in speeds]
    assert [_ns(g.header.stamp) for g in got] == stamps


def _as_the_graph_sees_it(offline, config_params):
    """
    Offline, through the nodes' message conversions: the reference for an exact comparison.

    The decoded measurements go through can_ingest's MessageBuilder and back through
    ``measurements_from_msg`` (what the estimator node does with what it receives), in
    measurement-time order (the node's reorder buffer), into a fresh Estimator; each Estimate
    through brake/estimate and back into a fresh Advisor (what the advisor node does).
    """
    from brake_monitor.advice.advisor import Advisor
    from brake_monitor.settings.model import config_from_params
    from brake_monitor.estimation.estimator import Estimator
    builder = cv.MessageBuilder()
    by_frame = {}
    for m in offline.values:
        by_frame.setdefault(m.timestamp, []).append(m)
    received = []
    for ts in sorted(by_frame):
        for topic, msg in builder.build(by_frame[ts]):
            received.extend(cv.measurements_from_msg(topic, msg))
    received.sort(key=lambda m: m.timestamp)
    est_params, adv_params = config_params
    estimator = Estimator(config_from_params(est_params), est_params)
    estimates = [em.estimate_from_joint_state(em.estimate_to_joint_state(e))
                 for e in estimator.update_all(received)]
    advisor = Advisor(config_from_params(adv_params), adv_params)
    return estimates, [advisor.advise(e) for e in estimates]


def _fields(est):
    """Return every number of an Estimate by name (per-group tuples spread out)."""
    out = {}
    for name in ('distance_m', 'speed_mps', 'acceleration_mps2', 'grade', 'grade_std',
                 'altitude_m', 'mass_kg', 'ambient_c', 'engine_speed_rpm',
                 'engine_brake_force_n', 'retarder_force_n', 'service_brake_force_n',
                 'service_brake_power_w', 'force_std_n'):
        out[name] = getattr(est, name)
    for g, t, s, p in zip(est.group_names, est.drum_temperature_c, est.drum_temperature_std_c,
                          est.drum_power_w):
        out[f'drum_{g}_c'], out[f'drum_{g}_std_c'], out[f'drum_{g}_power_w'] = t, s, p
    return out


def _close(a, b, rel):
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b or abs(a - b) <= rel * max(abs(a), abs(b), 1.0)


def _float32(x):
    """Return ``x`` rounded to float32, as a float32 message field carries it."""
    return struct.unpack('<f', struct.pack('<f', x))[0]


def _graph_estimates(recorded):
    return {_ns(m.header.stamp): em.estimate_from_joint_state(m)
            for m in recorded[em.ESTIMATE_TOPIC]}


def test_same_estimates(graph_and_offline):
    """
    brake/estimate equals offline estimation, matched by stamp.

    Exactly (1e-9) the offline estimation through the nodes' message conversions; the plain
    offline replay (measurements straight from the ingest) within 0.01 deg C: the messages
    carry torque fractions only once the reference torque (EC1/RC, every 5 s) is known, so
    the first seconds differ slightly (measured: a few 1e-3 deg C at most).
    """
    recorded, offline, groups, outputs, as_graph = graph_and_offline
    got = _graph_estimates(recorded)
    exact = {_ns(cv.to_stamp(e.timestamp)): e for e in as_graph[0]}
    plain = {_ns(cv.to_stamp(s.timestamp)): s.estimate for s in offline.steps}
    assert len(got) == len(recorded[em.ESTIMATE_TOPIC])  # one message per stamp
    assert set(got) == set(exact) == set(plain), outputs['estimator']
    for stamp, g in got.items():
        e, p = exact[stamp], plain[stamp]
        assert (g.gear, g.braking, g.engine_braking) == (e.gear, e.braking, e.engine_braking)
        gf, ef, pf = _fields(g), _fields(e), _fields(p)
        bad = {k: (gf[k], ef[k]) for k in ef if not _close(gf[k], ef[k], 1e-9)}
        assert not bad, (stamp, bad)
        for k in ('distance_m', 'speed_mps'):
            assert gf[k] == pytest.approx(pf[k], rel=1e-12)
        for g_name in groups:
            assert abs(gf[f'drum_{g_name}_c'] - pf[f'drum_{g_name}_c']) < 0.01
            assert gf[f'drum_{g_name}_std_c'] == pytest.approx(pf[f'drum_{g_name}_std_c'],
                                                               rel=1e-2)
    # the drum temperature topics carry the same numbers (variance = std^2)
    for g_name in groups:
        temps = recorded[em.DRUM_TOPIC + g_name]
        assert len(temps) == len(got)
        for msg in temps:
            t, s = got[_ns(msg.header.stamp)].temperature_of(g_name)
            assert msg.temperature == t and math.sqrt(msg.variance) == pytest.approx(s)


def test_same_advice(graph_and_offline):
    """The advisor node's safe distance, predictions and gears equal offline advice."""
    recorded, offline, groups, outputs, as_graph = graph_and_offline
    exact = as_graph[1]
    plain = [s.advice for s in offline.steps]
    got = recorded[em.SAFE_DISTANCE_TOPIC]
    assert len(got) == len(exact) == len(plain), outputs['advisor']
    for msg, e, p in zip(got, exact, plain):
        assert _ns(msg.header.stamp) == _ns(cv.to_stamp(e.timestamp))
        assert _close(msg.range, _float32(e.safe_distance_m), 0.0)  # Range.range: float32
        if math.isfinite(p.safe_distance_m):
            assert msg.range == pytest.approx(p.safe_distance_m, rel=1e-3)
        else:
            assert msg.range == p.safe_distance_m or (math.isnan(msg.range) and
                                                      math.isnan(p.safe_distance_m))
    gears = [m.data for m in recorded[em.GEAR_TOPIC]]
    assert gears == [a.gear_advice for a in exact]
    assert gears == [a.gear_advice for a in plain]
    assert any(a.recommended_gear for a in plain)  # a gear in range throughout
    for g_name in groups:
        i = groups.index(g_name)
        msgs = recorded[em.PREDICTED_TOPIC + g_name]
        assert [m.temperature for m in msgs] == pytest.approx(
            [a.predicted_temperature_c[i] for a in exact], rel=1e-9)
        assert [m.temperature for m in msgs] == pytest.approx(
            [a.predicted_temperature_c[i] for a in plain], abs=0.05)


def test_same_speeds_status_and_conservative_distance(graph_and_offline):
    """
    The maximum safe speeds, the conservative distance and advice/status equal offline advice.

    By stamp: exactly the offline advice through the nodes' conversions; the plain offline
    replay within one grid step (its drum temperatures differ by < 0.01 K).
    """
    recorded, offline, groups, outputs, as_graph = graph_and_offline
    exact = as_graph[1]
    plain = [s.advice for s in offline.steps]
    step = load_parameters().for_node('advisor')['max_speed.step_mps']
    for topic, field in ((em.MAX_SPEED_TOPIC, 'max_safe_speed_mps'),
                         (em.GSRS_SPEED_TOPIC, 'gsrs_safe_speed_mps')):
        got = recorded[topic]
        assert len(got) == len(exact) == len(plain), (topic, outputs['advisor'])
        for msg, e, p in zip(got, exact, plain):
            assert _ns(msg.header.stamp) == _ns(cv.to_stamp(e.timestamp))
            assert msg.twist.linear.x == getattr(e, field), topic
            assert abs(msg.twist.linear.x - getattr(p, field)) <= step + 1e-9, topic
    cons = recorded[em.SAFE_DISTANCE_CONSERVATIVE_TOPIC]
    assert [_close(m.range, _float32(e.safe_distance_conservative_m), 0.0)
            for m, e in zip(cons, exact)] == [True] * len(exact)
    arrays = recorded[em.STATUS_TOPIC]
    assert len(arrays) == len(exact)
    for msg, e in zip(arrays, exact):
        assert _ns(msg.header.stamp) == _ns(cv.to_stamp(e.timestamp))
        (st,) = msg.status
        assert st.level == bytes([e.status_level]) and st.message == e.status_message
        values = {kv.key: kv.value for kv in st.values}
        assert values['gear_advice'] == (str(e.gear_advice) if e.gear_advice else 'no change')
    levels = [a.status_level for a in plain]
    assert [a.status_level for a in exact] == levels
    assert max(levels) >= 1  # the steep descent warns
