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

import os
from pathlib import Path
import subprocess
import sys
import threading
import time

from brake_monitor.estimation.estimator import Estimator
from brake_monitor.ros_messages import conversions
from brake_monitor.ros_messages import estimate_messages as em
from helpers.descent_truth import default_config, road, simulate
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile
from sensor_msgs.msg import JointState, Temperature

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parent.parent
RATE = 10.0
RIG_TOPIC = '/test_rig/drum_temperature/drive_1'


def _reliable(path, topics):
    # the test publishes the per-signal vehicle topics itself: input_batch false (issue 11)
    lines = ['estimator:', '  ros__parameters:', '    input_batch: false', '    thermocouples:',
             '      subscribe: true', '    qos_overrides:']
    for topic in topics:
        lines += [f'      /{topic.lstrip("/")}:', '        subscription:',
                  '          reliability: reliable', '          depth: 2000']
    path.write_text('\n'.join(lines) + '\n')
    return str(path)


def _wait(done, timeout):
    end = time.monotonic() + timeout
    while time.monotonic() < end and not done():
        time.sleep(0.02)
    return done()


def test_estimator_node_uses_test_rig_thermocouples(tmp_path):
    """Estimates over DDS with the rig's topic equal the offline ones with the measurement."""
    cfg = default_config()
    truth = simulate(cfg, road((300.0, -0.01), (2000.0, -0.07)), speed_kmh=55.0, gear=9,
                     duration_s=40.0, thermocouples=('drive_1',), seed=4)
    estimates = Estimator(cfg).update_all(truth.measurements)
    vehicle_topics = conversions.topic_types([])
    params = _reliable(tmp_path / 'estimator.yaml', [*vehicle_topics, RIG_TOPIC])
    proc = subprocess.Popen(
        [sys.executable, '-c', 'from brake_monitor.nodes.estimator_node import main; main()',
         '--ros-args', '--params-file', params], cwd=ROOT, env=dict(os.environ),
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    rclpy.init()
    node = rclpy.create_node('thermocouple_topic_test')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    got = []
    try:
        pubs = {t: node.create_publisher(k, t, QoSProfile(depth=2000))
                for t, k in vehicle_topics.items()}
        rig = node.create_publisher(Temperature, RIG_TOPIC, QoSProfile(depth=2000))
        sub = node.create_subscription(JointState, em.ESTIMATE_TOPIC, got.append,
                                       QoSProfile(depth=5000))
        spinner.start()
        assert _wait(lambda: sub.get_publisher_count() > 0 and rig.get_subscription_count() > 0
                     and all(p.get_subscription_count() > 0 for p in pubs.values()), 30.0), \
            'estimator did not come up: ' + str(proc.poll())
        time.sleep(1.0)
        builder = conversions.MessageBuilder()
        by_time = {}
        for m in truth.measurements:
            by_time.setdefault(m.timestamp, []).append(m)
        rig_readings = 0
        start = time.monotonic()
        for ts in sorted(by_time):
            delay = start + ts / RATE - time.monotonic()
            if delay > 0.0:
                time.sleep(delay)
            batch = by_time[ts]
            for m in batch:
                if m.name == 'drum_temperature_c.drive_1':
                    msg = Temperature(temperature=m.value, variance=0.0)
                    msg.header.stamp = conversions.to_stamp(m.timestamp)
                    rig.publish(msg)
                    rig_readings += 1
            others = [m for m in batch if m.name != 'drum_temperature_c.drive_1']
            for topic, msg in builder.build(others):
                pubs[topic].publish(msg)
        assert rig_readings > 10
        assert _wait(lambda: len(got) >= len(estimates), 30.0), \
            f'{len(got)} of {len(estimates)} estimates'
    finally:
        executor.shutdown()
        spinner.join(5.0)
        node.destroy_node()
        rclpy.try_shutdown()
        if proc.poll() is None:
            proc.send_signal(2)
            try:
                proc.wait(10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
    node_estimates = [em.estimate_from_joint_state(m) for m in got]
    assert len(node_estimates) == len(estimates)
    for e, g in zip(estimates, node_estimates):
        assert g.timestamp == pytest.approx(e.timestamp, abs=1e-8)
        assert g.drum_temperature_c == pytest.approx(e.drum_temperature_c, rel=1e-6)
        assert g.drum_temperature_std_c == pytest.approx(e.drum_temperature_std_c, rel=1e-6)
    # the rig's drive thermocouple made the drive group the best known
    last = estimates[-1]
    assert last.temperature_of('drive')[1] < last.temperature_of('steer')[1]
