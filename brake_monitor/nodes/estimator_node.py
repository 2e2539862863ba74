# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
``estimator`` node: road grade and drum temperatures from can_ingest's measurements.

Thin: parameters from the schema (:mod:`brake_monitor.nodes.ros_params`); inputs: can_ingest's
``vehicle/measurements`` batch (:mod:`brake_monitor.ros_messages.batch`; reliable, depth 100:
one ordered stream, one wake-up per batch instead of one per message of about 30 topics),
or with ``input_batch: false`` the per-signal topics
(:data:`brake_monitor.ros_messages.conversions.TOPICS`), and the drum thermocouples on
``vehicle/drum_temperature/<group>`` and ``<group>_<k>`` (with ``thermocouples.subscribe``
the test rig's ``thermocouples.topic_pattern`` topics too), with ``qos_profile_sensor_data``
(REP 2003); depth and reliability of every subscription are overridable through
``qos_overrides``. The messages become :class:`~brake_monitor.j1939.ingest.Measurement` s
again and go, in measurement-time order, to the same
:class:`~brake_monitor.estimation.estimator.Estimator` offline replay uses.

Time order across topics: DDS keeps each topic in order, not the topics among themselves, so
the measurements pass through the core's :class:`~brake_monitor.estimation.reorder.ReorderBuffer`
(the batch is an ordered stream and waits for nothing, and is expected: nothing leaves before
the first batch; a per-signal topic holds the others
until its next period, measured in stamp time; an overdue topic stops holding after
``reorder_window_s`` of stamp time), fed with the node's monotonic wall clock; when it
reports idle (nothing for
:data:`~brake_monitor.estimation.reorder.IDLE_FLUSH_S`, a replay ended) the buffer is drained
and the pending step finished. Outputs
(:mod:`brake_monitor.ros_messages.estimate_messages`) are stamped with the time of the speed
measurement they came from; diagnostics (levels from
:func:`brake_monitor.advice.status.estimator_status`) use the node's clock (``use_sim_time``
honoured). Nothing a topic carries stops the node: non-finite values are dropped at the
conversion and counted per name (``dropped_<name>``), measurements the core refuses are counted
(``rejected_inputs``); either makes the next diagnostics WARN
(:func:`brake_monitor.advice.status.with_input_drops`). The first outputs wait until
brake/estimate's readers the graph shows are matched
(:class:`~brake_monitor.nodes.publishing.OutputsMatched`; the inputs stay buffered).
"""

import math
import time

from brake_monitor.advice import status
from brake_monitor.errors import BrakeMonitorError, ConfigError
from brake_monitor.estimation.estimator import Estimator
from brake_monitor.estimation.reorder import ReorderBuffer
from brake_monitor.measurement import DRUM_TEMPERATURE_PREFIX, Measurement
from brake_monitor.nodes import diagnostics as diag
from brake_monitor.nodes.node_main import main_for
from brake_monitor.nodes.publishing import create_output_publisher, latched_qos, \
    OutputsMatched, VIN_TOPIC
from brake_monitor.nodes.ros_params import declare_node_parameters, NODE_OPTIONS
from brake_monitor.ros_messages import batch as batch_messages
from brake_monitor.ros_messages import conversions, estimate_messages
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data, QoSProfile
from rclpy.qos_overriding_options import QoSOverridingOptions
from sensor_msgs.msg import JointState
from std_msgs.msg import String

NODE_NAME = 'estimator'
# vehicle/measurements: reliable, as published; 1 s of 10 ms batches.
BATCH_QOS = QoSProfile(depth=100)


def thermocouple_names(drums):
    """Return the thermocouple names subscribed: each group and its drums ``<group>_<k>``."""
    names = []
    for g in drums.groups:
        names.append(g.name)
        names.extend(f'{g.name}_{k + 1}' for k in range(g.count))
    return names


class EstimatorNode(Node):
    """Measurements in, estimates out, through the core :class:`~.estimator.Estimator`."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **{**NODE_OPTIONS, **kwargs})
        self.params = declare_node_parameters(self, NODE_NAME)
        p = self.params
        self.core = Estimator(p.config, p.values, source='ROS parameters')
        self._frame_id = p['frame_id']
        self._profile_frame_id = p['profile_frame_id']
        self._hardware_id = p['hardware_id'] or 'truck'
        self._stale_s = p['diagnostics.stale_s']
        self._reorder = ReorderBuffer(p['reorder_window_s'])
        self._fed_last = -math.inf  # newest stamp given to the core
        self._last_estimate_clock = None
        self.published = 0
        self.dropped = {}  # measurement name -> non-finite values received
        self.rejected = 0  # measurements the core refused (the node goes on)
        self._reported_drops = 0
        self._pubs = {topic: create_output_publisher(self, kind, topic, QoSProfile(depth=50))
                      for topic, kind in estimate_messages.estimate_topics(
                          p.config.drums.names).items()}
        self._outputs_matched = OutputsMatched(self, self._pubs.values())
        topics = conversions.topic_types(thermocouple_names(p.config.drums))
        overrides = QoSOverridingOptions.with_default_policies()
        self.input_batch = p['input_batch']
        if self.input_batch:  # the vehicle signals come in the batch
            topics = {t: k for t, k in topics.items() if t not in conversions.TOPICS}
        self._subs = [self.create_subscription(kind, topic, self._callback(topic),
                                               qos_profile_sensor_data,
                                               qos_overriding_options=overrides)
                      for topic, kind in topics.items()]
        if not self.input_batch:  # a same-stamp signal heard later must not arrive late
            for topic in topics:
                if topic in conversions.TOPICS:
                    self._reorder.expect(topic)
        if self.input_batch:  # nothing leaves the reorder buffer before the first batch
            self._reorder.expect(batch_messages.BATCH_TOPIC, ordered=True)
            self._subs.append(self.create_subscription(
                JointState, batch_messages.BATCH_TOPIC, self._on_batch, BATCH_QOS,
                qos_overriding_options=overrides))
        self._subs.extend(self._subscribe_test_rig(p, overrides))
        self._subs.append(self.create_subscription(String, VIN_TOPIC, self._on_vin,
                                                   latched_qos()))
        self._diag = diag.DiagnosticsPublisher(self)
        self.create_timer(p['diagnostics.period_s'], self._publish_diagnostics)
        self.create_timer(0.2, self._idle_flush, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._start_state_file(p)

    # -- issue 9: drum state that survives restarts (drum_state.*) ---------------------------
    def _start_state_file(self, p):
        """
        Read ``drum_state.file`` (if set) for the drums' start; write it periodically.

        The state is checked and propagated at the first step (the measurement time of the
        bus, which on a truck is wall-clock time); it is written every
        ``drum_state.period_s`` of steady time and at shutdown (:meth:`close`).
        """
        self._state_file = p['drum_state.file']
        self._state_reported = 0
        self.state_writes = 0
        if not self._state_file:
            return
        if self.core.load_state(self._state_file, required=False):
            self.get_logger().info(f'drum state read from {self._state_file}')
        self._report_state_messages()
        if p['drum_state.period_s'] > 0.0:
            self.create_timer(p['drum_state.period_s'], self.write_state,
                              clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _on_vin(self, msg):
        """Note the VIN can_ingest heard (``vehicle/vin``): the drum state's vehicle (issue 9)."""
        self.core.note_vehicle(str(msg.data).strip())
        self._report_state_messages()

    def _report_state_messages(self):
        for m in self.core.state_messages[self._state_reported:]:
            self.get_logger().warn(m)
        self._state_reported = len(self.core.state_messages)

    def write_state(self):
        """Write the drum state file now (atomically); a failure is logged, never fatal."""
        if not self._state_file:
            return False
        self._report_state_messages()
        try:
            written = self.core.save_state(self._state_file)
        except BrakeMonitorError as err:
            self.get_logger().warn(str(err), throttle_duration_sec=60.0)
            return False
        self.state_writes += written
        return written

    # -- input ------------------------------------------------------------------------------
    def _decoded(self, topic, decode, refused):
        """
        Return ``decode()``'s measurements, or None when it raised one of ``refused``.

        Each is one throttled warning naming ``topic``, as is a non-finite value the decoder
        dropped (counted in ``self.dropped``).
        """
        dropped = sum(self.dropped.values())
        try:
            measurements = decode()
        except refused as err:
            self.get_logger().warn(f'{topic}: {err}', throttle_duration_sec=5.0)
            return None
        if sum(self.dropped.values()) > dropped:
            self.get_logger().warn(f'{topic}: non-finite value dropped',
                                   throttle_duration_sec=5.0)
        return measurements

    def _take(self, topic, measurements):
        """Push one topic's measurements into the reorder buffer; feed what is ready."""
        now = time.monotonic()
        self._reorder.push(topic, measurements, now)
        if self._outputs_matched():
            self._feed(self._reorder.pop_ready(now))

    def _callback(self, topic):
        def on_message(msg):
            measurements = self._decoded(topic, lambda: conversions.measurements_from_msg(
                topic, msg, self.dropped), (KeyError, ValueError))
            if measurements is not None:
                self._take(topic, measurements)
        return on_message

    def _subscribe_test_rig(self, p, overrides):
        """
        Subscribe to the test rig's thermocouples when ``thermocouples.subscribe`` (issue 9).

        One ``sensor_msgs/msg/Temperature`` topic per drum of ``drums.*`` from
        ``thermocouples.topic_pattern``; each reading becomes ``drum_temperature_c.<sensor>``
        stamped with its header, as replay reads them from a bag.
        """
        if not p['thermocouples.subscribe']:
            return []
        from brake_monitor.sources.topics import thermocouple_topics
        from sensor_msgs.msg import Temperature
        try:
            topics = thermocouple_topics(p['thermocouples.topic_pattern'],
                                         [(g.name, g.count) for g in p.config.drums.groups])
        except ValueError as err:
            raise ConfigError('thermocouples.topic_pattern', str(err)) from None
        return [self.create_subscription(Temperature, topic, self._test_rig_callback(
            topic, sensor), qos_profile_sensor_data, qos_overriding_options=overrides)
            for topic, sensor in topics.items()]

    def _test_rig_callback(self, topic, sensor):
        name = DRUM_TEMPERATURE_PREFIX + sensor

        def on_message(msg):
            value = float(msg.temperature)
            if not math.isfinite(value):
                self.dropped[name] = self.dropped.get(name, 0) + 1
                self.get_logger().warn(f'{topic}: non-finite value dropped',
                                       throttle_duration_sec=5.0)
                return
            self._take(topic, [Measurement(conversions.from_stamp(msg.header.stamp), name,
                                           value, None)])
        return on_message

    def _on_batch(self, msg):
        topic = batch_messages.BATCH_TOPIC
        measurements = self._decoded(topic, lambda: batch_messages.measurements_from_batch(
            msg, self.dropped), (KeyError, ValueError, TypeError))
        if measurements is None:
            return
        now = time.monotonic()
        watermark = conversions.from_stamp(msg.header.stamp)
        self._reorder.push(topic, measurements, now, ordered=True, watermark=watermark)
        if not self._outputs_matched():
            return  # held in the reorder buffer until brake/estimate's readers are matched
        self._feed(self._reorder.pop_ready(now))
        # Every measurement up to the watermark is in: the step pending at an older stamp
        # would be finished by the next measurement, so finish it now (same result).
        if self._fed_last < watermark and not len(self._reorder) and \
                self._reorder.release_point(now) >= watermark:
            self._fed_last = watermark
            self._flush_core()

    def _feed(self, measurements):
        if measurements:
            self._fed_last = max(self._fed_last, measurements[-1].timestamp)
        for m in measurements:
            try:
                estimates = self.core.update(m)
            except (BrakeMonitorError, ArithmeticError, ValueError) as err:
                self._rejected(m, err)
                continue
            self._publish(estimates)

    def _rejected(self, m, err):
        """Count a measurement the core could not use; a value a topic carries never kills."""
        self.rejected += 1
        self.get_logger().warn(f'{m.name} = {m.value!r} refused: {err}',
                               throttle_duration_sec=5.0)

    def _flush_core(self):
        try:
            self._publish(self.core.flush())
        except (BrakeMonitorError, ArithmeticError, ValueError) as err:
            self.rejected += 1
            self.get_logger().warn(f'last step refused: {err}', throttle_duration_sec=5.0)

    def _idle_flush(self):
        if not self._outputs_matched():
            return
        if self._reorder.idle_due(time.monotonic()):
            self._feed(self._reorder.pop_all())
            self._flush_core()

    # -- output -----------------------------------------------------------------------------
    def _publish(self, estimates):
        for est in estimates:
            for topic, msg in estimate_messages.estimate_messages(est, self._frame_id,
                                                                  self._profile_frame_id):
                self._pubs[topic].publish(msg)
            self.published += 1
            self._last_estimate_clock = self.get_clock().now()

    def _publish_diagnostics(self):
        age = None
        if self._last_estimate_clock is not None:
            age = (self.get_clock().now() - self._last_estimate_clock).nanoseconds * 1e-9
        core = self.core
        state = status.estimator_status(core.last_estimate, core.counters, core.drum.counters,
                                        len(self._reorder), age, self._stale_s)
        problems = sum(self.dropped.values()) + self.rejected
        state = status.with_input_drops(state, self.dropped, self.rejected,
                                        problems > self._reported_drops)
        self._reported_drops = problems
        state.values.update(core.model_diagnostics())  # engine braking source, std (issue 9)
        state.values.update(core.start_diagnostics())  # the drums' initial state (issue 9)
        self._report_state_messages()
        self._diag.publish([diag.from_status(f'{self.get_name()}: estimator',
                                             self._hardware_id, state)])

    def close(self):
        """Finish what is buffered (called by run_node before destroy_node)."""
        try:
            self._feed(self._reorder.pop_all())
            self._publish(self.core.flush())
        except Exception:  # noqa: BLE001 - the context may be shut down already (Ctrl-C)
            pass
        try:
            self.write_state()  # issue 9: the drums survive the restart
        except Exception:  # noqa: BLE001 - logging may be gone at shutdown; written or not
            pass


main = main_for(EstimatorNode, NODE_NAME)


if __name__ == '__main__':
    main()
