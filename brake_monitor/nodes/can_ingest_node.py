# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Node ``can_ingest``: J1939 frames (live bus, bag or log) -> SI vehicle topics.

A thin node around :class:`~brake_monitor.j1939.ingest.J1939Ingest` (decoding, source
selection) and the frame sources of :mod:`brake_monitor.sources`. A live bus is read by a
receive thread that only receives and queues (:meth:`LiveFrameSource.start`, the socket
receive buffer sized for 1 s of a full bus); a bag or log by a reader thread (paced,
``replay.rate``). A decoding thread takes what is queued every ``batch_period_s``, decodes it
in columns (:meth:`J1939Ingest.feed_arrays`) and publishes the messages of
:mod:`brake_monitor.ros_messages.conversions`, each stamped with its frame's receive time
(``publish_signals``: by default a per-signal topic only while it has a subscriber), and the
same measurements as one ``vehicle/measurements`` batch
(:mod:`brake_monitor.ros_messages.batch`, reliable, always), the estimator's input. With a bag
or log it publishes ``/clock`` from the frame times, waits before the first frame until the
consumers the graph shows are matched (``replay.wait_for_consumers_s``), and paces itself by
them (``replay.max_lead_s``: at most that far ahead of the newest ``brake/estimate`` and
``advice/safe_distance``), so a replay as fast as possible loses nothing. Frames lost on a
live bus (the kernel's socket drop counter, decoder queue overflow) are counted in the source
diagnostics (``frames_lost``). ``/diagnostics`` reports the source (frames/s, malformed,
error frames, bus state, age of the last frame; level from
:func:`brake_monitor.advice.status.source_level`; a live bus without any frame for
``diagnostics.source_stale_s`` is ERROR) and every signal (stale or not; one never received
in ``stale.learning_period_s`` of traffic is OK "not sent by this vehicle", or ERROR when in
``stale.required_signals``), on the node's clock. It never transmits on the CAN bus: live
buses are opened receive-only (:mod:`brake_monitor.sources.live`)
and reopened after ``source.silence_reopen_s`` without a frame.
"""

import collections
import math
import threading
import time

from brake_monitor.advice import status
from brake_monitor.errors import BrakeMonitorError, ConfigError
from brake_monitor.frames import FrameArrays
from brake_monitor.j1939.config import J1939Config
from brake_monitor.j1939.ingest import J1939Ingest, SPN_MEASUREMENTS
from brake_monitor.measurement import DRUM_TEMPERATURE_PREFIX
from brake_monitor.nodes import diagnostics
from brake_monitor.nodes.node_main import main_for
from brake_monitor.nodes.publishing import create_output_publisher, latched_qos, VIN_TOPIC
from brake_monitor.nodes.ros_params import declare_node_parameters, NODE_OPTIONS
from brake_monitor.ros_messages import batch as batch_messages
from brake_monitor.ros_messages import conversions
from brake_monitor.ros_messages.estimate_messages import ESTIMATE_TOPIC, SAFE_DISTANCE_TOPIC
from brake_monitor.sources import open_frame_source
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data, QoSProfile
from rclpy.task import Future
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState, Range
from std_msgs.msg import String

NODE_NAME = 'can_ingest'
# REP 2003: a driver publishes sensor data reliable (consumers use qos_profile_sensor_data).
SENSOR_QOS = QoSProfile(depth=10)
# A replay faster than real time bursts: a deeper writer history keeps reliable delivery.
REPLAY_QOS = QoSProfile(depth=1000)
# vehicle/measurements, reliable: 1 s of 10 ms batches live; a replay paces itself on top.
BATCH_QOS = QoSProfile(depth=100)
#: Most frames decoded as one batch (a replay as fast as possible; live: 1/4 s at 4,000/s).
MAX_BATCH_FRAMES = 1000
#: Most frame time in one batch of a replay (s), so that pacing keeps several in flight.
REPLAY_BATCH_SPAN_S = 0.25
#: Frames the replay reader thread may queue ahead of the decoder.
REPLAY_QUEUE_FRAMES = 20000
#: A replay stops waiting for the estimator when no brake/estimate came for this long (s of
#: wall time), until the next one comes: a recording without speed, or no estimator.
PACE_TIMEOUT_S = 1.0
#: A consumer that went quiet for PACE_TIMEOUT_S may be slow, not gone (a loaded machine):
#: up to this many batches and this much frame time are sent past its last output (half the
#: estimator's batch depth, half the advisor's 100 steps of 0.1 s, so nothing is overwritten
#: in their readers) before the replay waits again; pacing stops only after PACE_GIVE_UP_S
#: of wall time without any output.
PACE_IN_FLIGHT_BATCHES = 50
PACE_STALL_LEAD_S = 5.0
PACE_GIVE_UP_S = 10.0
#: publish_signals subscribed: how often the subscribed per-signal topics are looked up (s).
SIGNAL_TOPICS_REFRESH_S = 0.1
#: Wall time the end of a replay waits for every subscriber to acknowledge (s).
FLUSH_TIMEOUT_S = 10.0
#: Before the consumers' first output (they are still starting): lead allowed from the first
#: frame (s of stream time; the first step needs a speed frame, 10 Hz) and the wall-time wait
#: for that first output (s), so a replay does not outrun consumers that are still importing.
STARTUP_LEAD_S = 2.0
STARTUP_TIMEOUT_S = 20.0
_SPN_OF = {name: spn for spn, (name, _) in SPN_MEASUREMENTS.items()}


def _failure_line(err: Exception) -> str:
    """Return a worker thread's exception as the node's one fatal line (errors: their text)."""
    return str(err) if isinstance(err, BrakeMonitorError) else f'{type(err).__name__}: {err}'


def _open_live(p):
    """Return the receive-only live bus of the ``source.*`` parameters (open_frame_source)."""
    try:
        return open_frame_source({
            'interface': p['source.interface'], 'channel': p['source.channel'] or None,
            'bitrate': p['source.bitrate'], 'reconnect_initial_s': p['source.reconnect_min_s'],
            'reconnect_max_s': max(p['source.reconnect_max_s'], p['source.reconnect_min_s']),
            'silence_reopen_s': p['source.silence_reopen_s'] or None})
    except ConfigError as err:
        name = {'reconnect_initial_s': 'reconnect_min_s'}.get(err.parameter, err.parameter)
        raise ConfigError(f'source.{name}', err.problem) from None


def _open_file(kind, path, bag_topic):
    """Return the reader of ``source.<kind>_path`` (kind bag or log) from open_frame_source."""
    key = f'source.{kind}_path'
    if not path:
        raise ConfigError(key, f'empty: set it when source.type is {kind}')
    from brake_monitor.sources.bag import BagFrameReader
    source = open_frame_source(path, bag_options={'topic': bag_topic})
    is_bag = isinstance(source, BagFrameReader)
    if is_bag != (kind == 'bag'):
        found = 'a ROS 2 bag' if is_bag else \
            'not a ROS 2 bag (a folder with metadata.yaml, a .mcap or .db3 file)'
        raise ConfigError(key, f'{path} is {found}, but source.type is {kind}')
    return source


class CanIngestNode(Node):
    """Decode J1939 frames from one source and publish vehicle measurements."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **{**NODE_OPTIONS, **kwargs})
        self.params = declare_node_parameters(self, NODE_NAME)
        p = self.params.values
        self.source_type = p['source.type']
        self.j1939_config = J1939Config.from_params(p)
        self.ingest = J1939Ingest(self.j1939_config)
        self.builder = conversions.MessageBuilder(
            p['frame_id'], p['fix_frame_id'], p['engine_reference_torque_nm'],
            p['retarder_reference_torque_nm'])
        self.signal_names = self._signal_names()
        drums = [n[len(DRUM_TEMPERATURE_PREFIX):] for n in self.signal_names
                 if n.startswith(DRUM_TEMPERATURE_PREFIX)]
        self.replaying = self.source_type in ('bag', 'log')
        qos = REPLAY_QOS if self.replaying else SENSOR_QOS
        self.publishers_by_topic = {
            topic: create_output_publisher(self, msg_type, topic, qos)
            for topic, msg_type in conversions.topic_types(drums).items()}
        self.batch_pub = create_output_publisher(self, JointState, batch_messages.BATCH_TOPIC,
                                                 REPLAY_QOS if self.replaying else BATCH_QOS)
        # the VIN the bus carries (VI by BAM), latched, when it changes (issue 9)
        self.vin_pub = create_output_publisher(self, String, VIN_TOPIC, latched_qos())
        self._vin_published = ''
        self._frame_id = p['frame_id']
        self.batch_period_s = p['batch_period_s']
        self.publish_signals = p['publish_signals']
        self._signal_topics = frozenset()  # per-signal topics published (publish_signals)
        self._signal_topics_at = -math.inf  # when they were last looked up (monotonic s)
        self.diagnostics = diagnostics.DiagnosticsPublisher(self)
        self.clock_pub = None
        if self.replaying and p['replay.publish_clock']:
            self.clock_pub = self.create_publisher(ClockMsg, '/clock', qos)
        slow = dict(zip(p['stale.slow_signals'], p['stale.slow_timeouts_s']))
        self.stale_timeouts = {n: slow.get(n, p['stale.timeout_s']) for n in self.signal_names}
        self.required_signals = self._required_signals(p['stale.required_signals'])
        self.learning_period_s = p['stale.learning_period_s']

        self._lock = threading.Lock()
        self._last_value = {}  # name -> (frame timestamp, value, count)
        self._last_frame_ts = None
        self._first_frame_ts = None
        self._frames = 0
        self._rate = (None, 0)  # (node time s, frames) at the previous diagnostics
        self._frames_per_s = 0.0
        self._last_clock_ts = None
        self._ended = False
        self._end_reported = False
        self._end_wait_started = None
        self._failure = None
        self._stop = threading.Event()
        self._replay_queue = collections.deque()
        self._replay_read = False  # the reader thread reached the end of the recording
        self._progress = {}  # consumer output topic -> (newest stamp, wall time)
        self._pacing_off = False
        self._first_paced_ts = None  # stream time of the first paced batch
        self.paced_waits = 0  # batches held back for the estimator (replay)
        self._sent_since_progress = 0  # batches published since the last consumer output
        self.source, self.frames, self.hardware_id = self._open_source(p)
        self._opened_at = time.monotonic()
        self.done = Future()
        self._exit_at_end = self.replaying and p['replay.exit_at_end']

        if self.replaying and self.clock_pub is not None and \
                not self.get_parameter('use_sim_time').value:
            self.get_logger().info('replaying with /clock; run with use_sim_time:=true so that '
                                   'diagnostic ages are measured in replay time')
        self._max_lead_s = p['replay.max_lead_s'] if self.replaying else 0.0
        self._progress_subs = []
        if self._max_lead_s > 0:  # the last outputs of the chain: estimator, then advisor
            for kind, topic in ((JointState, ESTIMATE_TOPIC), (Range, SAFE_DISTANCE_TOPIC)):
                self._progress_subs.append(self.create_subscription(
                    kind, topic, self._on_progress(topic), qos_profile_sensor_data))
        self.create_timer(p['diagnostics.period_s'], self.publish_diagnostics)
        # Wall-clock housekeeping: notices the end of a replay even when sim time stands still.
        self.create_timer(0.1, self._housekeeping,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._thread = threading.Thread(target=self._run, name='can_ingest-source',
                                        daemon=True)
        self._thread.start()
        self.get_logger().info(f'{self.source_type} source {self.hardware_id}: publishing '
                               f'{len(self.publishers_by_topic)} vehicle topics')

    # -- set-up -------------------------------------------------------------------------------

    def _signal_names(self):
        names = [n for n in (name for name, _ in SPN_MEASUREMENTS.values())
                 if conversions.topic_for(n) is not None]
        for d in self.j1939_config.proprietary:
            names += [s.name for s in d.signals if conversions.topic_for(s.name)]
        return names

    def _required_signals(self, names):
        """Return the set of ``stale.required_signals``; a name no topic carries is refused."""
        unknown = [n for n in names if n not in self.signal_names]
        if unknown:
            raise ConfigError('stale.required_signals',
                              f'unknown signal(s) {", ".join(unknown)} (known: '
                              f'{", ".join(self.signal_names)})')
        return frozenset(names)

    def _open_source(self, p):
        """Return (source, frames to iterate, hardware_id) through ``open_frame_source``."""
        from brake_monitor.sources.replay import PacedReplay
        from brake_monitor.sources.stamps import StampFilter
        if self.source_type == 'live':
            source = _open_live(p)
            hardware = p['hardware_id'] or f"{p['source.interface']}:{p['source.channel']}"
            return source, source.frames(self._stop), hardware
        path = p[f'source.{self.source_type}_path']
        source = _open_file(self.source_type, path, p['source.bag_topic'])
        source.on_warning = self.get_logger().warning  # damage read past (bags)

        def checked():  # each pass through the stamp checks, as brake-monitor replay reads
            return source.iter_checked(StampFilter(
                p['source.reorder_window_s'], p['source.clock_jump_s'],
                p['source.clock_confirm_frames']))
        replay = PacedReplay(checked, speed=p['replay.rate'], loop=p['replay.loop'],
                             stop=self._stop)
        return source, replay, p['hardware_id'] or path

    # -- the worker thread: frames in, messages out --------------------------------------------

    def _run(self):
        try:
            if self.replaying:
                if not self._wait_before_replay() or not self._wait_for_consumers():
                    return
                reader = threading.Thread(target=self._read_replay, name='can_ingest-reader',
                                          daemon=True)
                reader.start()
                self._decode_loop(self._take_replay,
                                  lambda: self._replay_read and not self._replay_queue)
            else:
                self.source.start(self._stop)
                self._decode_loop(self.source.take, lambda: False)
            if self._failure is not None:
                return
            with self._lock:
                self.ingest.finish()
                last_ts = self._last_frame_ts
            if self.clock_pub is not None and last_ts is not None and \
                    last_ts != self._last_clock_ts:
                self._last_clock_ts = last_ts  # the clock ends at the last frame
                self.clock_pub.publish(ClockMsg(clock=conversions.to_stamp(last_ts)))
        except Exception as err:  # noqa: BLE001 - reported as one line, the node ends
            self._failure = _failure_line(err)
        finally:
            self._ended = True

    def _read_replay(self):
        """Reader thread of a bag or log: paced frames into the decoder's queue."""
        queue, stop = self._replay_queue, self._stop
        try:
            for frame in self.frames:
                while len(queue) >= REPLAY_QUEUE_FRAMES and not stop.is_set():
                    stop.wait(0.002)
                if stop.is_set():
                    break
                queue.append(frame)
        except Exception as err:  # noqa: BLE001 - reported as one line, the node ends
            self._failure = _failure_line(err)
        finally:
            self._replay_read = True

    def _take_replay(self, limit):
        """Return up to ``limit`` queued replay frames within REPLAY_BATCH_SPAN_S."""
        queue, out = self._replay_queue, []
        while queue and len(out) < limit:
            if out and queue[0].timestamp - out[0].timestamp > REPLAY_BATCH_SPAN_S:
                break
            out.append(queue.popleft())
        return out

    def _decode_loop(self, take, finished):
        """Every batch_period_s (at once while a full batch waits): take, decode, publish."""
        period, stop = self.batch_period_s, self._stop
        next_tick = time.monotonic()
        while not stop.is_set() and self._failure is None:
            frames = take(MAX_BATCH_FRAMES)
            if frames:
                self._handle_batch(frames)
                if self._max_lead_s > 0:
                    self._pace(frames[-1].timestamp)
            elif finished():
                break
            if len(frames) >= MAX_BATCH_FRAMES or (self.replaying and
                                                   len(self._replay_queue) > len(frames)):
                next_tick = time.monotonic()
                continue
            next_tick += period
            delay = next_tick - time.monotonic()
            if delay > 0:
                stop.wait(delay)
            else:
                next_tick = time.monotonic()

    def _publish_clock(self, frames):
        """Publish /clock at the frame times due (replay.clock_period_s apart, or back)."""
        period = self.params['replay.clock_period_s']
        for frame in frames:
            ts, last = frame.timestamp, self._last_clock_ts
            if last is None or ts - last >= period or ts < last:
                self._last_clock_ts = ts
                self.clock_pub.publish(ClockMsg(clock=conversions.to_stamp(ts)))

    def _on_progress(self, topic):
        def on_message(msg):
            self._progress[topic] = (conversions.from_stamp(msg.header.stamp), time.monotonic())
            self._pacing_off = False
            self._sent_since_progress = 0
        return on_message

    def _pace(self, ts):
        """
        Flow control of a replay: wait until the consumers are within max_lead_s of ``ts``.

        The consumers' progress is the newest stamp of brake/estimate and of
        advice/safe_distance (one per step each), the slower of those heard from.
        """
        if self._pacing_off or self.batch_pub.get_subscription_count() == 0:
            return
        start = time.monotonic()
        if self._first_paced_ts is None:
            self._first_paced_ts = ts
        waited = False
        while not self._stop.is_set():
            progress = list(self._progress.values())
            stamp = min(p[0] for p in progress) if progress else None
            wall = max(p[1] for p in progress) if progress else -math.inf
            if stamp is not None and ts - stamp <= self._max_lead_s:
                break
            if stamp is None and ts - self._first_paced_ts <= STARTUP_LEAD_S:
                break  # consumers starting: the first step needs a little stream time
            quiet = time.monotonic() - max(wall, start)
            if progress and quiet > PACE_TIMEOUT_S and ts - stamp <= PACE_STALL_LEAD_S and \
                    self._sent_since_progress < PACE_IN_FLIGHT_BATCHES:
                break  # slow or gone: a few batches more, within the readers' depth
            if quiet > (PACE_GIVE_UP_S if progress else STARTUP_TIMEOUT_S):
                self._pacing_off = True  # until the next brake/estimate
                break
            waited = True
            self._stop.wait(0.001)
        self.paced_waits += waited

    def _all_publishers(self):
        pubs = list(self.publishers_by_topic.values()) + [self.batch_pub,
                                                          self.diagnostics.publisher]
        return pubs + ([self.clock_pub] if self.clock_pub is not None else [])

    def _wait_before_replay(self):
        """Wait start_delay_s, or until every topic has wait_for_subscribers; False: stop."""
        delay = self.params['replay.start_delay_s']
        need = self.params['replay.wait_for_subscribers']
        if need <= 0:
            return not self._stop.wait(delay)
        deadline = time.monotonic() + delay
        while not all(p.get_subscription_count() >= need for p in self._all_publishers()):
            if time.monotonic() >= deadline:
                self.get_logger().warning(f'starting the replay after {delay:g} s without '
                                          f'{need} subscriber(s) on every topic')
                break
            if self._stop.wait(0.02):
                return False
        return True

    def consumers_ready(self):
        """
        Return True when every consumer of a paced replay the graph shows is matched in DDS.

        The consumers are the subscribers of vehicle/measurements (the estimator) and the
        publishers of brake/estimate and advice/safe_distance (the estimator, the advisor:
        the progress the replay is paced by). Each must be matched with this node's
        publisher or subscription: what a reliable, volatile topic sends before its reader is
        matched is lost for good, and progress not heard stops the pacing. The graph
        (discovery) can know a node some time before the matching is complete. None when the
        graph shows no consumer at all (a replay for a recorder only: nothing to wait for),
        unless ``replay.expect_consumers``: then an estimator and an advisor must appear.
        """
        batch = batch_messages.BATCH_TOPIC
        expect = 1 if self.params['replay.expect_consumers'] else 0  # estimator and advisor
        known = self.count_subscribers(batch) + sum(
            self.count_publishers(sub.topic_name) for sub in self._progress_subs)
        if not known and not expect:
            return None
        if self.batch_pub.get_subscription_count() < max(1, self.count_subscribers(batch)):
            return False
        return all(sub.get_publisher_count() >= max(expect, self.count_publishers(sub.topic_name))
                   for sub in self._progress_subs)

    def _wait_for_consumers(self):
        """
        Before the first frame of a paced replay, wait until consumers_ready(); False: stop.

        At most replay.wait_for_consumers_s of wall time (then a warning, and the replay
        starts for whoever is matched); no wait without pacing (replay.max_lead_s 0) or when
        the graph shows no consumer.
        """
        limit = self.params['replay.wait_for_consumers_s']
        if self._max_lead_s <= 0 or limit <= 0:
            return True
        deadline = time.monotonic() + limit
        while self.consumers_ready() is False:
            if time.monotonic() >= deadline:
                self.get_logger().warning(
                    f'starting the replay after {limit:g} s with consumers not yet matched '
                    f'({batch_messages.BATCH_TOPIC}, {ESTIMATE_TOPIC}, {SAFE_DISTANCE_TOPIC})')
                return True
            if self._stop.wait(0.01):
                return False
        return True

    def _decode(self, frames):
        """Return the Measurements of ``frames`` in frame order, grouped by frame."""
        try:
            arrays = FrameArrays.from_frames(frames, keep_dlc=False, keep_channel=False)
        except (OverflowError, TypeError, ValueError):  # frames numpy cannot hold
            return [self.ingest.feed(f) for f in frames]
        batch = self.ingest.feed_arrays(arrays)
        measurements, index = batch.to_list(), batch.frame_index.tolist()
        groups, start = [], 0
        for i in range(1, len(measurements) + 1):
            if i == len(measurements) or index[i] != index[start]:
                groups.append(measurements[start:i])
                start = i
        return groups

    def _handle_batch(self, frames):
        """Decode ``frames`` (in order) and publish their messages and one batch."""
        with self._lock:
            groups = self._decode(frames)
            self._frames += len(frames)
            newest = max(f.timestamp for f in frames)
            if self._last_frame_ts is None or newest > self._last_frame_ts:
                self._last_frame_ts = newest
            if self._first_frame_ts is None:
                self._first_frame_ts = frames[0].timestamp
            last_value = self._last_value
            messages = []
            for measurements in groups:
                for m in measurements:
                    prev = last_value.get(m.name)
                    last_value[m.name] = (m.timestamp, m.value, (prev[2] if prev else 0) + 1)
                if measurements:
                    messages += self.builder.build(measurements)
            vin = self.ingest.identification.vin
        if self.clock_pub is not None:
            self._publish_clock(frames)
        pubs, vehicle = self.publishers_by_topic, conversions.TOPICS
        published = self._published_signal_topics()
        carried = []
        for topic, msg in messages:
            if topic in published:
                pubs[topic].publish(msg)
            if topic in vehicle:
                carried += conversions.measurements_from_msg(topic, msg)
        watermark = max(frames[-1].timestamp, self._last_frame_ts)
        self.batch_pub.publish(batch_messages.batch_message(carried, self._frame_id, watermark))
        self._sent_since_progress += 1
        if vin != self._vin_published:
            self._vin_published = vin
            self.vin_pub.publish(String(data=vin))

    def _published_signal_topics(self):
        """
        Return the per-signal topics to publish now (``publish_signals``).

        ``subscribed``: those with a matched subscriber, looked up every
        SIGNAL_TOPICS_REFRESH_S (a new subscriber is served within that, after DDS matching);
        what nobody reads costs no serialization. The vehicle/measurements batch is always
        published.
        """
        mode = self.publish_signals
        if mode != 'subscribed':
            return self.publishers_by_topic if mode == 'always' else ()
        now = time.monotonic()
        if now - self._signal_topics_at >= SIGNAL_TOPICS_REFRESH_S:
            self._signal_topics_at = now
            self._signal_topics = frozenset(
                topic for topic, pub in self.publishers_by_topic.items()
                if pub.get_subscription_count() > 0)
        return self._signal_topics

    def _housekeeping(self):
        if self.done.done():
            return
        if self._failure is not None:
            self.get_logger().fatal(self._failure)
            self.publish_diagnostics()
            self.done.set_result(1)
        elif self._ended and self.replaying and not self._end_reported:
            if not self._clock_caught_up():
                return
            self._end_reported = True
            self.publish_diagnostics()
            self.get_logger().info(f'end of {self.hardware_id}: {self._frames} frames')
            if self._exit_at_end:
                self.flush()
                self.done.set_result(0)

    def _clock_caught_up(self, timeout_s=2.0):
        """
        Return True once this node's clock has seen the last /clock it published.

        With use_sim_time the node's clock follows its own /clock through DDS; a replay as fast
        as possible can end before that loop closes, and the final diagnostics would then be
        stamped with time zero. Waits at most ``timeout_s`` of wall time.
        """
        if self.clock_pub is None or self._last_clock_ts is None or \
                not self.get_parameter('use_sim_time').value:
            return True
        if self._end_wait_started is None:
            self._end_wait_started = time.monotonic()
        now = self.get_clock().now().nanoseconds * 1e-9
        return now >= self._last_clock_ts - 1e-6 or \
            time.monotonic() - self._end_wait_started > timeout_s

    def flush(self, timeout_s=FLUSH_TIMEOUT_S):
        """Wait until every subscriber acknowledged what was published (before exiting)."""
        end = time.monotonic() + timeout_s  # one deadline for all of them
        acked = [pub.wait_for_all_acked(Duration(seconds=max(end - time.monotonic(), 0.0)))
                 for pub in self._all_publishers()]
        return all(acked)

    # -- diagnostics --------------------------------------------------------------------------

    def publish_diagnostics(self):
        """Publish the source status and one status per signal on /diagnostics."""
        now = self.get_clock().now().nanoseconds * 1e-9
        with self._lock:
            stats = self.ingest.stats
            frames = self._frames
            last_ts = self._last_frame_ts
            first_ts = self._first_frame_ts
            values = dict(self._last_value)
        t0, f0 = self._rate
        if t0 is not None and now > t0:
            self._frames_per_s = (frames - f0) / (now - t0)
        self._rate = (now, frames)
        statuses = [self._source_status(now, stats, frames, last_ts)]
        traffic = None if first_ts is None else last_ts - first_ts
        for name in self.signal_names:
            statuses.append(self._signal_status(now, name, values.get(name), stats, traffic))
        return self.diagnostics.publish(statuses)

    def _source_status(self, now, stats, frames, last_ts):
        age = None if last_ts is None else max(now - last_ts, 0.0)
        values = {
            'source_type': self.source_type, 'frames': frames,
            'frames_per_s': self._frames_per_s, 'j1939_frames': stats.j1939_frames,
            'malformed_frames': stats.malformed, 'error_frames': stats.error_frames,
            'non_j1939_frames': stats.non_j1939, 'unknown_pgn_frames': stats.unknown_pgn,
            'last_frame_age_s': math.nan if age is None else age,
        }
        stamps = self.source.stamps  # recorded sources: the stamp checks (None: live)
        if stamps is not None:
            values.update({'stamps_rejected': stamps.rejected, 'late_frames': stamps.late,
                           'reordered_frames': stamps.reordered,
                           'clock_steps_back': stamps.clock_steps_back})
        bus_state, last_error, waiting = None, '', None
        if self.source_type == 'live':
            st = self.source.state()
            values.update({'bus_state': st.bus_state, 'connected': st.connected,
                           'listen_only': st.listen_only, 'bus_off_count': st.bus_off_count,
                           'reconnects': st.reconnects, 'retry_in_s': st.retry_in_s,
                           'last_error': st.last_error, 'frames_lost': st.frames_lost,
                           'receive_buffer_bytes': st.receive_buffer_bytes,
                           'receive_buffer_s': st.receive_buffer_s,
                           'queued_frames': st.queued})
            bus_state, last_error = st.bus_state, st.last_error
            if last_ts is None:
                waiting = time.monotonic() - self._opened_at
        else:
            values['bus_state'] = 'replay'
        level, message = status.source_level(bus_state, last_error, self._ended, self._failure,
                                             age, self.params['diagnostics.source_stale_s'],
                                             waiting)
        return diagnostics.make_status(f'{NODE_NAME}: source', self.hardware_id, level,
                                       message, values)

    def _signal_status(self, now, name, last, stats, traffic_s):
        timeout = self.stale_timeouts[name]
        age = None if last is None else max(now - last[0], 0.0)
        level, message = diagnostics.stale_check(age, timeout, name in self.required_signals,
                                                 traffic_s, self.learning_period_s)
        spn = _SPN_OF.get(name, name)
        values = {'topic': conversions.topic_for(name), 'stale_timeout_s': timeout,
                  'last_value_age_s': math.nan if age is None else age,
                  'required': name in self.required_signals,
                  'values': 0 if last is None else last[2],
                  'last_value': math.nan if last is None else float(last[1]),
                  'spn': spn if isinstance(spn, int) else 'proprietary',
                  'not_available': stats.spn_not_available.get(spn, 0),
                  'error_codes': stats.spn_error.get(spn, 0),
                  'truncated': stats.spn_truncated.get(spn, 0)}
        source = stats.measurements.get(name, {}).get('source')
        values['source_address'] = '' if source is None else source
        return diagnostics.make_status(f'{NODE_NAME}: signal {name}', self.hardware_id,
                                       level, message, values)

    # -- shutdown -----------------------------------------------------------------------------

    def close(self):
        """Stop the worker thread and close the source (called by run_node)."""
        self._stop.set()
        self.source.close()  # every FrameReader has close()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)


main = main_for(CanIngestNode, NODE_NAME)


if __name__ == '__main__':
    main()
