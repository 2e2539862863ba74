# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""The advisor node's look-ahead: road/profile (latched Path), vehicle/fix, advice/distance_*."""

import math
import time

from brake_monitor.estimation.estimator import Estimate
from brake_monitor.physics.resistances import air_density
from brake_monitor.physics.road_profile import RoadProfile
from brake_monitor.ros_messages import estimate_messages, road_messages
import pytest

pytestmark = pytest.mark.ros


def _estimate(config, t, distance_m):
    return Estimate(
        timestamp=t, distance_m=distance_m, speed_mps=16.0, acceleration_mps2=0.0,
        grade=-0.06, grade_std=0.0, altitude_m=900.0, altitude_std_m=1.0, grade_outage=False,
        group_names=config.drums.names, drum_temperature_c=(80.0, 90.0, 85.0),
        drum_temperature_std_c=(5.0, 5.0, 5.0), drum_initialised=True, ambient_c=15.0,
        ambient_known=True, air_density_kg_m3=air_density(15.0, 101.325),
        mass_kg=config.vehicle.mass_kg, gear=10, engine_speed_rpm=math.nan,
        engine_braking=True, engine_brake_measured=False, engine_brake_force_n=0.0,
        engine_brake_in_range=True, retarder_force_n=0.0, braking=True,
        service_brake_force_n=0.0, service_brake_power_w=0.0, drum_power_w=(0.0, 0.0, 0.0),
        force_std_n=0.0)


def test_profile_topic_gives_distance_to_bottom(config):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from nav_msgs.msg import Path
    from sensor_msgs.msg import JointState, Range
    from brake_monitor.nodes.advisor_node import AdvisorNode
    context = rclpy.Context()
    rclpy.init(context=context)
    advisor = AdvisorNode(context=context)
    tester = Node('road_tester', context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(advisor)
    executor.add_node(tester)
    got = {}
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    try:
        # descent 6 km at 6 %, then a 2 km climb: the bottom is 6 km from the start
        profile = RoadProfile.from_grades(((6000.0, -0.06), (2000.0, 0.04)), 1000.0)
        pub_path = tester.create_publisher(Path, road_messages.PROFILE_TOPIC, latched)
        pub_path.publish(road_messages.path_from_profile(profile))   # before anyone listens
        pub_est = tester.create_publisher(JointState, estimate_messages.ESTIMATE_TOPIC,
                                          QoSProfile(depth=10))
        for topic in (road_messages.BOTTOM_TOPIC, road_messages.WARNING_TOPIC):
            tester.create_subscription(Range, topic, lambda m, t=topic: got.setdefault(t, m),
                                       QoSProfile(depth=10))
        deadline = time.monotonic() + 10.0
        while advisor.road_profiles == 0 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        assert advisor.road_profiles == 1 and advisor.core.lookahead is not None
        k = 0
        while len(got) < 2 and time.monotonic() < deadline:
            if pub_est.get_subscription_count() > 0:
                pub_est.publish(estimate_messages.estimate_to_joint_state(
                    _estimate(config, 100.0 + k, 500.0 + 16.0 * k)))
                k += 1
            executor.spin_once(timeout_sec=0.05)
        bottom = got[road_messages.BOTTOM_TOPIC]
        # odometry from the profile's start (a chainage path has no positions)
        assert bottom.range == pytest.approx(profile.distances_m[1],
                                             abs=50.0)
        assert bottom.header.stamp.sec == 100
        assert got[road_messages.WARNING_TOPIC].range > 0.0
        # a bad profile is refused with one WARN, the good one stays
        bad = road_messages.path_from_profile(profile)
        bad.header.frame_id = 'map'
        pub_path.publish(bad)
        deadline = time.monotonic() + 5.0
        while advisor.road_profiles_refused == 0 and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        assert advisor.road_profiles_refused == 1 and advisor.core.lookahead is not None
    finally:
        executor.shutdown()
        advisor.destroy_node()
        tester.destroy_node()
        rclpy.try_shutdown(context=context)


class _Publisher:
    """A publisher as OutputsMatched sees it (a stand-in: DDS cannot be held half-matched)."""

    def __init__(self, topic, matched):
        self.topic_name = topic
        self.matched = matched

    def get_subscription_count(self):
        return self.matched


class _Graph:
    """The node's view of the graph: ``shown`` subscribers per topic (stand-in, as above)."""

    def __init__(self, shown):
        self.shown = shown

    def count_subscribers(self, topic):
        return self.shown.get(topic, 0)


def test_outputs_wait_for_publishers_added_later():
    """OutputsMatched.add: a publisher created after the latch holds the outputs as well."""
    from brake_monitor.nodes.publishing import OutputsMatched
    advice = _Publisher('advice/safe_distance', 1)
    road = _Publisher('advice/distance_to_bottom', 0)
    latch = OutputsMatched(_Graph({'advice/safe_distance': 1, 'advice/distance_to_bottom': 1}),
                           [advice], timeout_s=60.0, check_period_s=0.0)
    latch.add([road])
    assert latch.topics == ['advice/safe_distance', 'advice/distance_to_bottom']
    assert not latch()          # the look-ahead reader is shown, not matched yet
    road.matched = 1
    assert latch() and latch()  # matched: latched true


def test_advisor_holds_its_first_advice_for_every_output_topic(config):
    """The advisor's latch covers the advice topics and the look-ahead ones (road/*)."""
    import rclpy
    from brake_monitor.nodes.advisor_node import AdvisorNode
    context = rclpy.Context()
    rclpy.init(context=context)
    advisor = AdvisorNode(context=context)
    try:
        names = config.drums.names
        expected = {*estimate_messages.advice_topics(names),
                    *road_messages.road_ahead_topics(names)}
        assert {t.lstrip('/') for t in advisor._outputs_matched.topics} == \
            {t.lstrip('/') for t in expected}
    finally:
        advisor.destroy_node()
        rclpy.try_shutdown(context=context)
