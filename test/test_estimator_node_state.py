# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Issue 9: the estimator node writes its drum state at shutdown and reads it back at start.

Real ``estimator`` processes over DDS (as ``ros2 run brake_monitor estimator``), stopped with
SIGINT as Ctrl-C stops them; a test node publishes a descent on can_ingest's per-signal
topics. The restarted node's estimates must equal the offline core started from the same
state file (the same :class:`~brake_monitor.estimation.estimator.Estimator`).
"""

import json

from brake_monitor.estimation.estimator import Estimator
from brake_monitor.measurement import Measurement
from brake_monitor.nodes.publishing import latched_qos, VIN_TOPIC
from brake_monitor.ros_messages import conversions
from brake_monitor.ros_messages import estimate_messages as em
from brake_monitor.settings.files import load_parameters
from diagnostic_msgs.msg import DiagnosticArray
from helpers.descent_truth import default_config, road, simulate
from helpers.node_graph import node_process, PublishingGraph, reliable_inputs, stop_node, \
    wait_until
import pytest
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState
from std_msgs.msg import String

pytestmark = pytest.mark.ros
RATE = 10.0  # x real time
#: the warm prior's std the node starts with (config/estimator.yaml drum_state)
WARM_STD_C = load_parameters().for_node('estimator')['drum_state.warm_prior_std_c']
GAP_S = 600.0  # the vehicle computer is off this long between the two runs
SENSORS = ('steer_1', 'drive_1', 'trailer_1')  # thermocouples of the first run only


def _params_file(path, state_file):
    return reliable_inputs(path, conversions.topic_types(SENSORS), 'estimator',
                           ['input_batch: false', f'drum_state.file: "{state_file}"',
                            'drum_state.period_s: 0.0'])


def _shifted(measurements, dt):
    return [Measurement(m.timestamp + dt, m.name, m.value, m.source_address)
            for m in measurements]


def _run_node(params, measurements, expected, vin=''):
    """
    Run one estimator process over ``measurements``; return (estimates, diagnostics, logs).

    ``vin``: published first on can_ingest's latched vehicle/vin (std_msgs/String).
    """
    proc = node_process('estimator', '--params-file', params)
    got, diags = [], []
    try:
        types = conversions.topic_types(SENSORS)
        with PublishingGraph('state_test_publisher', types) as graph:
            listener = graph.listener
            subs = [listener.create_subscription(JointState, em.ESTIMATE_TOPIC, got.append,
                                                 QoSProfile(depth=5000)),
                    listener.create_subscription(DiagnosticArray, '/diagnostics', diags.append,
                                                 QoSProfile(depth=100))]
            vin_pub = graph.node.create_publisher(String, VIN_TOPIC, latched_qos())
            if vin:
                vin_pub.publish(String(data=vin))
            graph.wait_matched(subs, proc, also=lambda: vin_pub.get_subscription_count() > 0)
            graph.publish_paced(measurements, RATE, t0=min(m.timestamp for m in measurements))
            assert wait_until(lambda: len(got) >= expected, 30.0), \
                f'{len(got)} of {expected} estimates'
            wait_until(lambda: len(diags) >= 2, 5.0)
    finally:
        logs = stop_node(proc, 15.0)
    assert proc.returncode in (0, -2), logs
    return [em.estimate_from_joint_state(m) for m in got], diags, logs


def _diag_values(diags):
    return {kv.key: kv.value for d in diags for s in d.status if s.name.endswith('estimator')
            for kv in s.values}


def test_node_writes_state_at_shutdown_and_restarts_from_it(tmp_path):
    cfg = default_config()
    truth = simulate(cfg, road((300.0, -0.01), (2000.0, -0.07)), speed_kmh=55.0, gear=9,
                     duration_s=40.0, seed=3, start_temp_c=150.0, thermocouples=SENSORS)
    first = truth.measurements
    offline1 = Estimator(cfg).update_all(first)
    state_file = tmp_path / 'drums.json'
    params = _params_file(tmp_path / 'estimator.yaml', state_file)

    est1, _, _ = _run_node(params, first, len(offline1))
    assert state_file.exists(), 'no state written at shutdown'
    doc = json.loads(state_file.read_text())
    assert doc['stamp_s'] == pytest.approx(est1[-1].timestamp, abs=1e-6)
    assert doc['mean'][:3] == pytest.approx(list(est1[-1].drum_temperature_c), rel=1e-6)

    # the computer was off GAP_S; the truck drives on (moving: without a state, warm prior)
    second = _shifted([m for m in first if not m.name.startswith('drum_temperature_c.')],
                      doc['stamp_s'] + GAP_S - first[0].timestamp)
    offline = Estimator(cfg)
    offline.load_state(state_file)
    offline2 = offline.update_all(second)
    assert offline.initial_state == 'state'
    est2, diags, logs = _run_node(params, second, len(offline2))
    assert len(est2) == len(offline2)
    for e, g in zip(offline2, est2):
        assert g.drum_temperature_c == pytest.approx(e.drum_temperature_c, rel=1e-6)
        assert g.drum_temperature_std_c == pytest.approx(e.drum_temperature_std_c, rel=1e-6)
    # not the warm prior: the state's drums, cooled over the gap
    prior = Estimator(cfg).update_all(second)
    k = next(i for i, e in enumerate(offline2) if e.drum_initialised)
    assert prior[k].drum_temperature_std_c[0] == pytest.approx(WARM_STD_C, rel=0.05)
    assert est2[k].drum_temperature_std_c[0] < 15.0
    assert abs(est2[k].drum_temperature_c[0] - prior[k].drum_temperature_c[0]) > 10.0
    assert _diag_values(diags).get('drum_initial_state') == 'state'
    assert 'drum state read from' in logs[1] or 'drum state read from' in logs[0]
    # and written again at this shutdown, stamped with the second run's last step
    assert json.loads(state_file.read_text())['stamp_s'] == pytest.approx(
        est2[-1].timestamp, abs=1e-6)


def test_state_written_by_the_node_carries_the_vin_can_ingest_heard(tmp_path):
    """vehicle/vin (latched, from can_ingest) is the state file's vehicle (was VIN '')."""
    cfg = default_config()
    truth = simulate(cfg, road((300.0, -0.01), (2000.0, -0.07)), speed_kmh=55.0, gear=9,
                     duration_s=10.0, seed=3)
    expected = len(Estimator(cfg).update_all(truth.measurements))
    state_file = tmp_path / 'drums.json'
    params = _params_file(tmp_path / 'estimator.yaml', state_file)
    _run_node(params, truth.measurements, expected, vin='LZZ5BLSJ9JN123456')
    assert json.loads(state_file.read_text())['vin'] == 'LZZ5BLSJ9JN123456'
