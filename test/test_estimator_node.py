# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The estimator and advisor nodes as separate processes over DDS, against the offline cores.

A test node publishes a descent's measurements on can_ingest's topics (the messages
:class:`~brake_monitor.ros_messages.conversions.MessageBuilder` makes, default reliable QoS as a
driver does, REP 2003); the ``estimator`` and ``advisor`` processes run exactly as
``ros2 run brake_monitor estimator`` would. Their estimates and advice must equal what the
same cores compute offline from the same measurements.
"""

import math
import subprocess

from brake_monitor.advice.advisor import Advisor
from brake_monitor.estimation.estimator import Estimator
from brake_monitor.ros_messages import conversions
from brake_monitor.ros_messages import estimate_messages as em
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseWithCovarianceStamped
from helpers.descent_truth import default_config, road, simulate
from helpers.node_graph import node_process, PublishingGraph, reliable_inputs, stop_node, \
    wait_until
import pytest
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState, Range, Temperature
from std_msgs.msg import UInt8

pytestmark = pytest.mark.ros
RATE = 10.0  # replay speed of the test publisher, x real time


@pytest.fixture(scope='module')
def descent():
    """Return a steep 60 s downgrade, one drive drum thermocouple, and the offline result."""
    cfg = default_config()
    truth = simulate(cfg, road((300.0, -0.01), (2000.0, -0.07)), speed_kmh=55.0,
                     gear=9, duration_s=60.0, thermocouples=('drive_1',), seed=3)
    estimates = Estimator(cfg).update_all(truth.measurements)
    advisor = Advisor(cfg)
    advice = [advisor.advise(e) for e in estimates]
    return cfg, truth, estimates, advice


class _Recorder:
    def __init__(self, node, groups):
        self.estimates, self.grade, self.gear, self.safe = [], [], [], []
        self.drum = {g: [] for g in groups}
        self.predicted = {g: [] for g in groups}
        self.diagnostics = []
        qos = QoSProfile(depth=5000)
        self.subs = [
            node.create_subscription(JointState, em.ESTIMATE_TOPIC,
                                     lambda m: self.estimates.append(m), qos),
            node.create_subscription(PoseWithCovarianceStamped, em.GRADE_TOPIC,
                                     lambda m: self.grade.append(m), qos),
            node.create_subscription(UInt8, em.GEAR_TOPIC, lambda m: self.gear.append(m), qos),
            node.create_subscription(Range, em.SAFE_DISTANCE_TOPIC,
                                     lambda m: self.safe.append(m), qos),
            node.create_subscription(DiagnosticArray, '/diagnostics',
                                     lambda m: self.diagnostics.append(m), qos)]
        for g in groups:
            self.subs.append(node.create_subscription(
                Temperature, em.DRUM_TOPIC + g, self.drum[g].append, qos))
            self.subs.append(node.create_subscription(
                Temperature, em.PREDICTED_TOPIC + g, self.predicted[g].append, qos))


def test_nodes_over_dds_match_offline_cores(descent, tmp_path):
    """Estimates and advice from the node processes equal the offline ones (same cores)."""
    cfg, truth, estimates, advice = descent
    groups = cfg.drums.names
    # Faster than real time the short best-effort queues of qos_profile_sensor_data drop
    # messages; a replay makes the subscriptions reliable through qos_overrides (README).
    est_qos = reliable_inputs(tmp_path / 'estimator_qos.yaml',
                              conversions.topic_types(['drive_1']), 'estimator')
    adv_qos = reliable_inputs(tmp_path / 'advisor_qos.yaml', [em.ESTIMATE_TOPIC], 'advisor')
    # the per-signal topics (input_batch false): their order across topics is the reorder
    # buffer's work, by each topic's measured period
    est_proc = node_process('estimator', '--params-file', est_qos, '-p', 'input_batch:=false')
    adv_proc = node_process('advisor', '--params-file', adv_qos)
    try:
        types = conversions.topic_types(['drive_1'])
        with PublishingGraph('estimator_node_test', types) as graph:
            rec = _Recorder(graph.listener, groups)
            graph.wait_matched(rec.subs, est_proc, 'estimator/advisor')
            # 10x real time, like can_ingest with replay.rate 10: measurement-time order across
            # topics then holds within the estimator's reorder window (0.5 s = 50 ms wall).
            graph.publish_paced(truth.measurements, RATE)
            n = len(estimates)
            if not wait_until(lambda: len(rec.estimates) >= n and len(rec.gear) >= n, 30.0):
                wait_until(lambda: False, 2.0)
                last = {s.name: {kv.key: kv.value for kv in s.values}
                        for d in rec.diagnostics for s in d.status}
                pytest.fail(f'{len(rec.estimates)} estimates, {len(rec.gear)} advice of {n}; '
                            f'{last}')
            wait_until(lambda: len(rec.diagnostics) >= 4, 5.0)
    finally:
        est_out = stop_node(est_proc)
        adv_out = stop_node(adv_proc)
    assert est_proc.returncode in (0, -2), est_out
    assert adv_proc.returncode in (0, -2), adv_out

    got = [em.estimate_from_joint_state(m) for m in rec.estimates]
    assert len(got) == len(estimates)
    for e, g in zip(estimates, got):
        assert g.timestamp == pytest.approx(e.timestamp, abs=1e-8)
        assert g.distance_m == pytest.approx(e.distance_m, rel=1e-9, abs=1e-9)
        assert g.grade == pytest.approx(e.grade, rel=1e-6, abs=1e-9)
        assert g.grade_std == pytest.approx(e.grade_std, rel=1e-6)
        assert g.drum_temperature_c == pytest.approx(e.drum_temperature_c, rel=1e-6)
        assert g.drum_temperature_std_c == pytest.approx(e.drum_temperature_std_c, rel=1e-6)
        assert g.gear == e.gear and g.braking == e.braking
    # The typed topics carry the same numbers, stamped with the measurement time.
    for g in groups:
        temps = [m.temperature for m in rec.drum[g]]
        assert temps == pytest.approx([e.temperature_of(g)[0] for e in estimates], rel=1e-6)
        var = [m.variance for m in rec.drum[g]]
        assert var == pytest.approx([e.temperature_of(g)[1] ** 2 for e in estimates],
                                    rel=1e-6)
        pred = [m.temperature for m in rec.predicted[g]]
        i = groups.index(g)
        assert pred == pytest.approx([a.predicted_temperature_c[i] for a in advice],
                                     rel=1e-6)
    stamps = [conversions.from_stamp(m.header.stamp) for m in rec.grade]
    assert stamps == pytest.approx([e.timestamp for e in estimates], abs=1e-8)
    grades = [em.grade_from_msg(m)[0] for m in rec.grade]
    assert grades == pytest.approx([e.grade for e in estimates], rel=1e-6, abs=1e-9)
    assert [m.data for m in rec.gear] == [a.gear_advice for a in advice]  # 0 = no change
    for m, a in zip(rec.safe, advice):
        if math.isfinite(a.safe_distance_m):
            assert m.range == pytest.approx(a.safe_distance_m, rel=1e-4)
        else:
            same_nan = math.isnan(m.range) and math.isnan(a.safe_distance_m)
            assert m.range == a.safe_distance_m or same_nan
    # The drive thermocouple reached the estimator through vehicle/drum_temperature/drive_1.
    assert estimates[-1].temperature_of('drive')[1] < estimates[-1].temperature_of('steer')[1]
    # Diagnostics from both nodes: named, non-empty hardware_id, a standard level.
    names = {s.name: s for d in rec.diagnostics for s in d.status}
    assert 'estimator: estimator' in names and 'advisor: brake advice' in names
    for s in names.values():
        assert s.hardware_id and s.level in (b'\x00', b'\x01', b'\x02', b'\x03')
    est_status = names['estimator: estimator']
    assert {kv.key for kv in est_status.values} >= {'estimates', 'grade_std', 'drum_drive_c'}


@pytest.mark.parametrize('args, parameter, problem', [
    (['-p', 'grade.initial_covariance:=[100.0, 0.0, 0.0]'], 'grade.initial_covariance',
     'expected 4 items'),
    (['-p', 'drum.initial_temperature_std_c:=[10.0, 10.0]'],
     'drum.initial_temperature_std_c', 'drums.groups has 3'),
    (['-p', 'grade.initial_covariance:=[100.0, 5.0, 0.0, 0.0025]'], 'grade.initial_covariance',
     'not a symmetric matrix'),
    (['-p', 'horizon_s:=300'], 'horizon_s', 'expected a double'),
])
def test_bad_parameters_stop_the_node_with_one_line(args, parameter, problem):
    """A wrong covariance length, per-group list or type: exit 1 and one fatal line."""
    node = 'advisor' if parameter == 'horizon_s' else 'estimator'
    proc = node_process(node, *args)
    try:
        proc.wait(30)
    except subprocess.TimeoutExpired:
        stop_node(proc)
        pytest.fail(f'{node} did not refuse {args}')
    out, err = proc.stdout.read(), proc.stderr.read()
    assert proc.returncode == 1, (out, err)
    lines = [line for line in (out + err).splitlines() if line.strip()]
    assert len(lines) == 1, lines
    assert parameter in lines[0] and problem in lines[0] and 'Traceback' not in lines[0]
