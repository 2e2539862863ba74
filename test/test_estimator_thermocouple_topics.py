# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The estimator node subscribes to a test rig's thermocouple topics (issue 9) when told to.

The ``estimator`` runs as a process (``thermocouples.subscribe:=true``); a test node publishes
a descent's measurements on can_ingest's topics, but its drum thermocouple on the test rig's
``/test_rig/drum_temperature/drive_1`` (``sensor_msgs/msg/Temperature``, as a field-test rig
publishes it). The node's estimates must equal the offline core's on the same measurements,
where the thermocouple is ``drum_temperature_c.drive_1``.
"""

from brake_monitor.estimation.estimator import Estimator
from brake_monitor.ros_messages import conversions
from brake_monitor.ros_messages import estimate_messages as em
from helpers.descent_truth import default_config, road, simulate
from helpers.node_graph import node_process, PublishingGraph, reliable_inputs, stop_node, \
    wait_until
import pytest
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState, Temperature

pytestmark = pytest.mark.ros
RATE = 10.0
RIG_TOPIC = '/test_rig/drum_temperature/drive_1'


def test_estimator_node_uses_test_rig_thermocouples(tmp_path):
    """Estimates over DDS with the rig's topic equal the offline ones with the measurement."""
    cfg = default_config()
    truth = simulate(cfg, road((300.0, -0.01), (2000.0, -0.07)), speed_kmh=55.0, gear=9,
                     duration_s=40.0, thermocouples=('drive_1',), seed=4)
    estimates = Estimator(cfg).update_all(truth.measurements)
    vehicle_topics = conversions.topic_types([])
    # the test publishes the per-signal vehicle topics itself: input_batch false (issue 11)
    params = reliable_inputs(tmp_path / 'estimator.yaml', [*vehicle_topics, RIG_TOPIC],
                             'estimator', ['input_batch: false', 'thermocouples:',
                                           '  subscribe: true'])
    proc = node_process('estimator', '--params-file', params)
    got = []
    rig_readings = 0
    try:
        with PublishingGraph('thermocouple_topic_test', vehicle_topics,
                             listener=False) as graph:
            rig = graph.node.create_publisher(Temperature, RIG_TOPIC, QoSProfile(depth=2000))
            sub = graph.node.create_subscription(JointState, em.ESTIMATE_TOPIC, got.append,
                                                 QoSProfile(depth=5000))
            graph.wait_matched([sub], proc, also=lambda: rig.get_subscription_count() > 0)

            def on_the_rig(ts, batch):
                nonlocal rig_readings
                for m in batch:
                    if m.name == 'drum_temperature_c.drive_1':
                        msg = Temperature(temperature=m.value, variance=0.0)
                        msg.header.stamp = conversions.to_stamp(m.timestamp)
                        rig.publish(msg)
                        rig_readings += 1
                return [m for m in batch if m.name != 'drum_temperature_c.drive_1']
            graph.publish_paced(truth.measurements, RATE, each=on_the_rig)
            assert rig_readings > 10
            assert wait_until(lambda: len(got) >= len(estimates), 30.0), \
                f'{len(got)} of {len(estimates)} estimates'
    finally:
        stop_node(proc)
    node_estimates = [em.estimate_from_joint_state(m) for m in got]
    assert len(node_estimates) == len(estimates)
    for e, g in zip(estimates, node_estimates):
        assert g.timestamp == pytest.approx(e.timestamp, abs=1e-8)
        assert g.drum_temperature_c == pytest.approx(e.drum_temperature_c, rel=1e-6)
        assert g.drum_temperature_std_c == pytest.approx(e.drum_temperature_std_c, rel=1e-6)
    # the rig's drive thermocouple made the drive group the best known
    last = estimates[-1]
    assert last.temperature_of('drive')[1] < last.temperature_of('steer')[1]
