# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
``advisor`` node: drum temperature ahead, safe distance, gear advice, maximum safe speed, status.

Thin: parameters from the schema (:mod:`brake_monitor.nodes.ros_params`); subscribes to the
estimator's ``brake/estimate`` (reliable, depth 100: one message per step, each one an advice;
overridable through ``qos_overrides``), rebuilds the exact
:class:`~brake_monitor.estimation.estimator.Estimate` and feeds the same
:class:`~brake_monitor.advice.advisor.Advisor` offline replay uses; publishes, stamped with the
estimate's time (:mod:`brake_monitor.ros_messages.estimate_messages`):
``advice/drum_temperature_predicted/<group>``, ``advice/safe_distance``,
``advice/safe_distance_conservative``, ``advice/recommended_gear`` (the gear advice, 0 = no
change), ``advice/max_safe_speed``, ``advice/max_safe_speed_gsrs`` and ``advice/status``.
``/diagnostics`` carries the brake state for the driver's display
(:func:`brake_monitor.advice.status.advice_status`): the advice's level and reasons, STALE
when no estimate came for ``diagnostics.stale_s`` (checked every ``status.check_period_s`` and
published at once on a change of level, so within 1 s), ERROR (no speed) when none came in
``status.no_speed_s``; one console line per change of level. An estimate it cannot use (a
non-finite drum temperature, ...) is dropped, counted (``rejected_inputs``) and WARN.

Look-ahead on a known road (:mod:`brake_monitor.advice.lookahead`): the profile comes from the
parameter ``lookahead.road_profile_file`` or the latched ``road/profile`` topic (nav_msgs/Path,
frames ``wgs84`` or ``road_profile``: :mod:`brake_monitor.ros_messages.road_messages`; a newer
message replaces the profile, a bad one is refused with one WARN line); GNSS fixes from
``vehicle/fix`` (NavSatFix, can_ingest) place the truck on it. While a profile is loaded the
node also publishes ``advice/distance_to_bottom``, ``advice/distance_to_warning``,
``advice/distance_to_fade`` (Range) and ``advice/bottom_temperature_predicted/<group>``
(Temperature), stamped with the estimate's time.
"""

import collections

from brake_monitor.advice import status
from brake_monitor.advice.advisor import Advisor
from brake_monitor.errors import BrakeMonitorError
from brake_monitor.nodes import diagnostics as diag
from brake_monitor.nodes.node_main import main_for
from brake_monitor.nodes.publishing import create_output_publisher, OutputsMatched
from brake_monitor.nodes.ros_params import declare_node_parameters, NODE_OPTIONS
from brake_monitor.ros_messages import estimate_messages
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data, QoSProfile
from rclpy.qos_overriding_options import QoSOverridingOptions
from sensor_msgs.msg import JointState

NODE_NAME = 'advisor'
# brake/estimate as the estimator publishes it (reliable): a fast replay loses no step.
ESTIMATE_QOS = QoSProfile(depth=100)


class AdvisorNode(Node):
    """Estimates in, advice out, through :class:`~brake_monitor.advice.advisor.Advisor`."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **{**NODE_OPTIONS, **kwargs})
        self.params = declare_node_parameters(self, NODE_NAME)
        p = self.params
        self.core = Advisor(p.config, p.values, source='ROS parameters')
        self._frame_id = p['frame_id']
        self._hardware_id = p['hardware_id'] or 'truck'
        self._stale_s = p['diagnostics.stale_s']
        self.last_advice = None
        self.last_estimate = None
        self._last_clock = None
        self.advised = 0
        self.rejected = 0  # estimates refused (non-finite, or the advisor could not use them)
        self._reported_rejected = 0
        self._pubs = {topic: create_output_publisher(self, kind, topic, QoSProfile(depth=50))
                      for topic, kind in estimate_messages.advice_topics(
                          p.config.drums.names).items()}
        self._outputs_matched = OutputsMatched(self, self._pubs.values())
        self._held = collections.deque()  # estimates received before the outputs matched
        self._sub = self.create_subscription(
            JointState, estimate_messages.ESTIMATE_TOPIC, self._on_estimate, ESTIMATE_QOS,
            qos_overriding_options=QoSOverridingOptions.with_default_policies())
        self._no_speed_s = p['status.no_speed_s']
        self._started = self.get_clock().now()
        self._diag = diag.DiagnosticsPublisher(self)
        self.create_timer(p['diagnostics.period_s'], self._publish_diagnostics)
        self.create_timer(p['status.check_period_s'], self._check_level)
        self._init_road()

    def _on_estimate(self, msg):
        """Advise on ``msg``; held (in order) until the advice topics' readers are matched."""
        self._held.append(msg)
        self._release_held()

    def _release_held(self):
        if not self._held or not self._outputs_matched():
            return
        while self._held:
            self._advise(self._held.popleft())

    def _advise(self, msg):
        try:
            estimate = estimate_messages.estimate_from_joint_state(msg)
            advice = self.core.advise(estimate)
        except (KeyError, ValueError, ArithmeticError, BrakeMonitorError) as err:
            self.rejected += 1
            self.get_logger().warn(f'brake/estimate refused: {err}', throttle_duration_sec=5.0)
            return
        s = self.core.settings
        for topic, out in estimate_messages.advice_messages(advice, self._frame_id,
                                                            s.max_distance_m,
                                                            s.confidence_sigma,
                                                            self._hardware_id):
            self._pubs[topic].publish(out)
        self._publish_road_ahead(advice)
        self.last_estimate, self.last_advice = estimate, advice
        self.advised += 1
        self._last_clock = self.get_clock().now()
        self._check_level()

    def _state(self):
        now = self.get_clock().now()
        age = None
        if self._last_clock is not None:
            age = (now - self._last_clock).nanoseconds * 1e-9
        waiting = (now - self._started).nanoseconds * 1e-9
        return status.advice_status(self.last_advice, self.last_estimate, self.advised, age,
                                    self._stale_s, waiting, self._no_speed_s)

    def _status_name(self):
        return f'{self.get_name()}: brake advice'

    def _check_level(self):
        """Publish /diagnostics at once when the level changed (STALE within 1 s)."""
        self._release_held()
        before = self._diag.last_level(self._status_name())
        if before is None or int(self._state().level) != before:
            self._publish_diagnostics()

    def _publish_diagnostics(self):
        state = status.with_input_drops(self._state(), {}, self.rejected,
                                        self.rejected > self._reported_rejected)
        self._reported_rejected = self.rejected
        self._diag.publish([diag.from_status(self._status_name(), self._hardware_id, state)])

    # -- look-ahead on a known road --------------------------------------------------------

    def _init_road(self):
        """Subscribe to road/profile (latched) and vehicle/fix; the look-ahead publishers."""
        from brake_monitor.ros_messages import road_messages
        from nav_msgs.msg import Path
        from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
        from sensor_msgs.msg import NavSatFix
        self._road = road_messages
        self.road_profiles = 0          # profiles received on the topic and loaded
        self.road_profiles_refused = 0
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self._road_sub = self.create_subscription(Path, road_messages.PROFILE_TOPIC,
                                                  self._on_profile, latched)
        self._fix_sub = self.create_subscription(NavSatFix, 'vehicle/fix', self._on_fix,
                                                 qos_profile_sensor_data)
        self._road_pubs = {topic: create_output_publisher(self, kind, topic,
                                                          QoSProfile(depth=50))
                           for topic, kind in road_messages.road_ahead_topics(
                               self.params.config.drums.names).items()}
        # the first advice waits for the look-ahead topics' readers too
        self._outputs_matched.add(self._road_pubs.values())

    def _on_profile(self, msg):
        try:
            profile = self._road.profile_from_path(msg, self.core.config.road.max_abs_grade)
        except BrakeMonitorError as err:
            self.road_profiles_refused += 1
            self.get_logger().warn(f'road/profile refused: {err}')
            return
        self.core.set_road_profile(profile)
        self.road_profiles += 1
        self.get_logger().info(f'road/profile: {profile.length_m / 1000:.3f} km, '
                               f'{profile.drop_m:.1f} m drop, '
                               f'{"GNSS matching" if profile.has_positions else "odometry"}')

    def _on_fix(self, msg):
        la = self.core.lookahead
        if la is not None and msg.status.status >= 0:
            la.fix(float(msg.latitude), float(msg.longitude))

    def _publish_road_ahead(self, advice):
        ahead = advice.road_ahead
        if ahead is None:
            return
        for topic, out in self._road.road_ahead_messages(
                ahead, advice.group_names, self._frame_id, self.core.settings.max_distance_m,
                advice.timestamp):
            self._road_pubs[topic].publish(out)


main = main_for(AdvisorNode, NODE_NAME)


if __name__ == '__main__':
    main()
