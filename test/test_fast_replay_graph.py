# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
A replay as fast as possible (``replay.rate:=0.0``) through the ROS graph loses no step.

Issue 11: through the graph, the bundled bag gave the estimator 1,701 of the 3,624 steps the
offline replay gives. Now can_ingest feeds the estimator one reliable ``vehicle/measurements``
batch per decoding cycle and paces itself by the estimator (``replay.max_lead_s``: at most 1 s
of frame time ahead of the newest ``brake/estimate``), and the advisor subscribes to
``brake/estimate`` reliable: every step arrives, with the default QoS of every node (no
``qos_overrides``). Before its first frame can_ingest waits until the estimator and the
advisor the graph shows are matched in DDS (``replay.wait_for_consumers_s``): before, in about
one run of three of the three-process graph, the batch publisher had not yet matched the
estimator's reader when the replay started, and the first 15-20 s of batches went to nobody.
Both ways of running the nodes: three processes (their console scripts) and the
single-process ``suite``.
"""

import time

from brake_monitor.replay.pipeline import ReplayPipeline
from brake_monitor.ros_messages import estimate_messages as em
from brake_monitor.ros_messages.conversions import to_stamp
from brake_monitor.sources.bag import BagFrameReader
from helpers.graph_processes import ROOT, start_process, stop_process
import pytest

pytestmark = [pytest.mark.ros, pytest.mark.slow]

BAG = ROOT / 'bags' / 'steep_short'  # the bundled field-test bag (3,624 steps)


@pytest.fixture(scope='module')
def offline_steps():
    """Return the stamps (ns) of the steps the offline replay gives for the bundled bag."""
    if not BAG.exists():
        pytest.skip(f'{BAG} is not bundled')

    class Stamps:
        steps = []

        def measurements(self, ms):
            pass

        def step(self, step):
            stamp = to_stamp(step.timestamp)
            self.steps.append(stamp.sec * 1_000_000_000 + stamp.nanosec)
    sink = Stamps()
    ReplayPipeline().run_source(BagFrameReader(BAG), sink)
    return sink.steps


def _missing(got, offline):
    """Describe the offline steps missing from ``got``: how many, where (s from the start)."""
    missing = sorted(set(offline) - set(got))
    at = [round((m - offline[0]) * 1e-9, 1) for m in missing]
    return f'{len(missing)} of {len(offline)} steps missing, at {at[:5]} ... {at[-5:]} s'


@pytest.mark.parametrize('layout', ['three_processes', 'suite'])
def test_fast_replay_gives_every_step(layout, offline_steps):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile
    from sensor_msgs.msg import JointState, Range
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node('fast_replay_recorder', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    estimates, advice = [], []
    node.create_subscription(JointState, em.ESTIMATE_TOPIC, estimates.append,
                             QoSProfile(depth=10000))
    node.create_subscription(Range, em.SAFE_DISTANCE_TOPIC, advice.append,
                             QoSProfile(depth=10000))
    ingest = ('-p', 'source.type:=bag', '-p', f'source.bag_path:={BAG}',
              '-p', 'replay.rate:=0.0', '-p', 'replay.exit_at_end:=true',
              '-p', 'replay.start_delay_s:=2.0', '-p', 'replay.expect_consumers:=true')
    procs = []
    try:
        if layout == 'suite':
            procs.append(start_process('suite', '-p', 'use_sim_time:=true',
                                       *[a.replace('source.', 'can_ingest:source.')
                                         .replace('replay.', 'can_ingest:replay.')
                                         for a in ingest]))
        else:
            procs.append(start_process('estimator', '-p', 'use_sim_time:=true'))
            procs.append(start_process('advisor', '-p', 'use_sim_time:=true'))
            end = time.monotonic() + 60.0
            while time.monotonic() < end and not (
                    node.count_publishers(em.ESTIMATE_TOPIC) and
                    node.count_subscribers(em.ESTIMATE_TOPIC) >= 2 and
                    node.count_subscribers('vehicle/measurements')):
                executor.spin_once(timeout_sec=0.05)
            procs.append(start_process('can_ingest', '-p', 'use_sim_time:=true', *ingest))
        started = time.monotonic()
        last = (0, time.monotonic())
        while time.monotonic() - started < 240.0:
            executor.spin_once(timeout_sec=0.05)
            if len(advice) != last[0]:
                last = (len(advice), time.monotonic())
            quiet = time.monotonic() - last[1]
            if procs[-1].poll() is not None and (
                    quiet > 10.0 or (quiet > 1.0 and len(advice) >= len(offline_steps))):
                break  # can_ingest (or the suite) ended and nothing more arrives
        elapsed = last[1] - started
    finally:
        outputs = [stop_process(p) for p in procs]
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    assert procs[-1].returncode == 0, outputs[-1][-3000:]
    stamps = [m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec for m in estimates]
    assert len(set(stamps)) == len(stamps), 'a step published twice'
    assert stamps == offline_steps, (_missing(stamps, offline_steps), outputs[0][-1500:],
                                     outputs[-1][-1500:])
    advised = [m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec for m in advice]
    assert advised == offline_steps, (_missing(advised, offline_steps),
                                      outputs[min(1, len(outputs) - 1)][-1500:])
    print(f'{layout}: {len(estimates)} of {len(offline_steps)} steps in {elapsed:.1f} s')
