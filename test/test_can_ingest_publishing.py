# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
can_ingest's per-signal topics by ``publish_signals`` (issue 11: CPU at bus load).

Real rclpy nodes in this process (one private context) and a real python-can ``virtual`` bus
(two buses on one channel in this process) carrying J1939 CCVS1 frames: with ``subscribed``
(the default) a per-signal topic is published while it has a subscriber, ``never`` publishes
only the ``vehicle/measurements`` batch, ``always`` every topic; the batch carries every
measurement in each mode.
"""

import itertools
import time

from brake_monitor.j1939.config import load_j1939_config
from brake_monitor.j1939.encoder import J1939Encoder
import pytest

pytestmark = pytest.mark.ros  # rclpy contexts and nodes

_CHANNELS = itertools.count()


def _spin_until(executor, predicate, timeout_s=10.0):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and not predicate():
        executor.spin_once(timeout_sec=0.02)
    return predicate()


def _ccvs1_frames(encoder, n, t0):
    return [f for i in range(n) for f in encoder.encode(
        65265, {84: 36.0 + i, 597: 0, 598: 0, 70: 0}, 0, timestamp=t0 + 0.1 * i)]


@pytest.fixture
def graph():
    """Yield a function (publish_signals) -> (node, listener, executor, send); clean up."""
    import can
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from brake_monitor.nodes.can_ingest_node import CanIngestNode
    context = rclpy.Context()
    rclpy.init(context=context)
    executor = SingleThreadedExecutor(context=context)
    made = []
    encoder = J1939Encoder(load_j1939_config().table())

    def make(mode):
        channel = f'publish_signals_{next(_CHANNELS)}'
        sender = can.Bus(interface='virtual', channel=channel, receive_own_messages=False)
        node = CanIngestNode(context=context, parameter_overrides=[
            Parameter('source.interface', value='virtual'),
            Parameter('source.channel', value=channel),
            Parameter('publish_signals', value=mode)])
        listener = rclpy.create_node(f'listener_{channel}', context=context)
        executor.add_node(node)
        executor.add_node(listener)
        made.append((sender, node, listener))

        def send(n):
            # a virtual bus delivers only to the buses open when a frame is sent
            assert _spin_until(executor, lambda: node.source.state().connected)
            for f in _ccvs1_frames(encoder, n, time.time()):
                sender.send(can.Message(arbitration_id=f.arbitration_id, is_extended_id=True,
                                        data=f.data))
        return node, listener, executor, send
    yield make
    for sender, node, listener in made:
        node.close()
        node.destroy_node()
        listener.destroy_node()
        sender.shutdown()
    executor.shutdown()
    rclpy.try_shutdown(context=context)


def _subscribe(listener, kind, topic, into):
    from rclpy.qos import QoSProfile
    return listener.create_subscription(kind, topic, into.append, QoSProfile(depth=1000))


def test_subscribed_publishes_a_signal_topic_only_while_it_has_a_subscriber(graph):
    from geometry_msgs.msg import TwistStamped
    from sensor_msgs.msg import JointState
    node, listener, executor, send = graph('subscribed')
    batches, speeds = [], []
    _subscribe(listener, JointState, 'vehicle/measurements', batches)
    assert _spin_until(executor, lambda: node.batch_pub.get_subscription_count() > 0)
    assert 'vehicle/velocity' not in node._published_signal_topics()  # nobody reads it
    _subscribe(listener, TwistStamped, 'vehicle/velocity', speeds)
    pub = node.publishers_by_topic['vehicle/velocity']
    assert _spin_until(executor, lambda: pub.get_subscription_count() > 0)
    time.sleep(0.15)  # the lookup is refreshed every SIGNAL_TOPICS_REFRESH_S
    assert 'vehicle/velocity' in node._published_signal_topics()
    send(5)
    assert _spin_until(executor, lambda: len(speeds) >= 5)
    assert [round(m.twist.linear.x * 3.6, 6) for m in speeds] == [36.0, 37.0, 38.0, 39.0, 40.0]
    names = [n for b in batches for n in b.name]
    assert names.count('wheel_speed_mps') == 5  # the batch carries them too


def test_never_publishes_the_batch_only_and_always_every_topic(graph):
    from geometry_msgs.msg import TwistStamped
    from sensor_msgs.msg import JointState
    for mode, expected_speeds in (('never', 0), ('always', 3)):
        node, listener, executor, send = graph(mode)
        batches, speeds = [], []
        _subscribe(listener, JointState, 'vehicle/measurements', batches)
        _subscribe(listener, TwistStamped, 'vehicle/velocity', speeds)
        pub = node.publishers_by_topic['vehicle/velocity']
        assert _spin_until(executor, lambda: pub.get_subscription_count() > 0 and
                           node.batch_pub.get_subscription_count() > 0)
        topics = node._published_signal_topics()
        assert set(topics) == (set() if mode == 'never' else set(node.publishers_by_topic))
        send(3)
        assert _spin_until(executor, lambda: sum(
            n == 'wheel_speed_mps' for b in batches for n in b.name) >= 3)
        _spin_until(executor, lambda: len(speeds) >= expected_speeds, 1.0)
        assert len(speeds) == expected_speeds, mode


def test_an_unknown_publish_signals_is_one_config_error(graph):
    from brake_monitor.errors import ConfigError
    with pytest.raises(ConfigError, match='publish_signals'):
        graph('sometimes')
