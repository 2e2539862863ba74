# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Replay output as MCAP: what can_ingest, the estimator and the advisor would publish.

It lives beside the nodes, not in the core, because it builds and serialises their rclpy
messages (:mod:`~brake_monitor.ros_messages.conversions`,
:mod:`~brake_monitor.ros_messages.estimate_messages`);
``brake-monitor replay --out`` imports it only when an MCAP is asked for.

What a viewer (Foxglove, PlotJuggler; ``layouts/``) finds in it:

- every topic under its absolute name, as ``ros2 bag record`` stores a graph's topics
  (``/vehicle/velocity``, ``/brake/drum_temperature/drive``, ``/diagnostics``);
- the nodes' messages, unchanged (``/vehicle/*``, ``/brake/*``, ``/road/grade``,
  ``/advice/*``), so a recording of the ROS graph and a replay open the same way;
- ``/signals/<measurement name>`` (:func:`signal_topic`): ``std_msgs/Float64``, one message
  per decoded signal update (SI value, log time = the frame's receive time): the
  plot-friendly form of the ``/vehicle/*`` groups, whose JointState and Joy slots a frame
  does not carry are NaN or -1;
- ``/diagnostics``: the estimator's and the advisor's DiagnosticArray on the stream clock
  (:mod:`~brake_monitor.ros_messages.diagnostic_messages`);
- the source bag's reference topics, copied as recorded (:meth:`McapOutput.copy`:
  ``/test_rig/drum_temperature/*`` thermocouples, ``/truth/*``);
- zstd-compressed chunks.
"""

import math
from pathlib import Path
import struct
from typing import Any, Callable, Iterable, Optional, Sequence, TYPE_CHECKING, Union

from brake_monitor.errors import InputError

if TYPE_CHECKING:  # annotations only
    import os

    from brake_monitor.advice.advisor import Advice
    from brake_monitor.estimation.estimator import Estimate
    from brake_monitor.measurement import Measurement
    from brake_monitor.replay.pipeline import Step

#: ``[(topic, rclpy message)]`` a node publishes for one Estimate or Advice.
Messages = list[tuple[str, Any]]
#: Topic prefix of the one-message-per-signal-update topics (``/signals/<measurement name>``).
SIGNALS_PREFIX = '/signals/'


FLOAT64 = 'std_msgs/msg/Float64'
_CDR_LE = b'\x00\x01\x00\x00'  # CDR encapsulation header: little-endian, no options
_DOUBLE = struct.Struct('<d')


def float64_cdr(value: float) -> bytes:
    """Return the CDR serialisation of std_msgs/msg/Float64 ``value`` (as rclpy writes it)."""
    return _CDR_LE + _DOUBLE.pack(value)


def stamp_ns(t: float) -> int:
    """Return ``t`` seconds as integer nanoseconds, rounded as ``conversions.to_stamp``."""
    sec = math.floor(t)
    return sec * 1_000_000_000 + int(round((t - sec) * 1e9))


def signal_topic(name: str) -> str:
    """
    Return the ``/signals/...`` topic of measurement ``name``, a valid ROS 2 topic name.

    ``drum_temperature_c.drive`` -> ``/signals/drum_temperature_c/drive``: a dot becomes a
    level, any other character a name may not hold an underscore.
    """
    tokens = ''.join(c if c.isascii() and (c.isalnum() or c == '_') else '/' if c == '.'
                     else '_' for c in name).split('/')
    return SIGNALS_PREFIX + '/'.join(t if t and not t[0].isdigit() else f'_{t}'
                                     for t in tokens)


def absolute(topic: str) -> str:
    """Return ``topic`` as ``ros2 bag record`` stores it: fully qualified, leading slash."""
    return topic if topic.startswith('/') else '/' + topic


class McapOutput:
    """
    Write decoded signals, estimates and advice to an MCAP file via rosbags.

    Topics and types are those the nodes publish; log time = header stamp = measurement time;
    readable by Foxglove, PlotJuggler and ``ros2 bag``. A sink of
    :meth:`brake_monitor.replay.pipeline.ReplayPipeline.run` like the CSV output.

    ``path`` ending in ``.mcap`` gives one MCAP file (a bag directory is written beside it and
    its storage file moved into place); any other path gives a ROS 2 bag directory (MCAP
    storage, with metadata.yaml). ``ingest_params``: can_ingest's flat parameters (frame ids,
    fallback reference torques) for its MessageBuilder; ``estimate_messages(estimate)`` and
    ``advice_messages(advice)`` return the ``[(topic, msg)]`` the estimator and advisor nodes
    publish (:mod:`brake_monitor.ros_messages.estimate_messages`).
    """

    def __init__(self, path: Union[str, 'os.PathLike[str]'],
                 ingest_params: Optional[dict[str, Any]] = None,
                 estimate_messages: Optional[Callable[['Estimate'], Messages]] = None,
                 advice_messages: Optional[Callable[['Advice'], Messages]] = None,
                 diagnostics_messages: Optional[Callable[['Step'], Messages]] = None,
                 signals: bool = True) -> None:
        from rclpy.serialization import serialize_message

        from brake_monitor.ros_messages import conversions
        from brake_monitor.sources.bag import BagFrameWriter
        from brake_monitor.sources.paths import PendingOutput

        self.path = Path(path)
        p = ingest_params or {}
        self._serialize = serialize_message
        self._conversions = conversions
        self.builder = conversions.MessageBuilder(
            p.get('frame_id', 'base_link'), p.get('fix_frame_id', 'gnss'),
            p.get('engine_reference_torque_nm') or None,
            p.get('retarder_reference_torque_nm') or None)
        self._estimate_messages = estimate_messages
        self._advice_messages = advice_messages
        self._diagnostics_messages = diagnostics_messages
        self._signals = signals
        self._signal_topics: dict[str, str] = {}
        # Written under a temporary name, renamed by close(): never a half-written bag.
        self._pending = PendingOutput(self.path, overwrite=False)
        self._bag = BagFrameWriter(self._pending.temp, storage='mcap', topic=None,
                                   compress=True)
        self._added: set[str] = set()
        self.messages = 0
        self.topics: dict[str, str] = {}

    def write(self, topic: str, msg: Any, timestamp: float) -> None:
        """
        Write one rclpy message on ``topic`` (made absolute).

        Log time: the message's header stamp, else ``timestamp``.
        """
        topic = absolute(topic)
        if topic not in self._added:
            module = type(msg).__module__.split('.')[0]
            msgtype = f'{module}/msg/{type(msg).__name__}'
            self._bag.add_topic(topic, msgtype)
            self._added.add(topic)
            self.topics[topic] = msgtype
        header = getattr(msg, 'header', None)
        stamp = header.stamp if header is not None else self._conversions.to_stamp(timestamp)
        self._bag.write_raw(topic, self._serialize(msg),
                            stamp.sec * 1_000_000_000 + stamp.nanosec)
        self.messages += 1

    def measurements(self, measurements: Sequence['Measurement']) -> None:
        """Write the messages can_ingest would publish for one frame's measurements."""
        stamp = measurements[0].timestamp
        for topic, msg in self.builder.build(measurements):
            self.write(topic, msg, stamp)
        if self._signals:
            self.signals(measurements)

    def signals(self, measurements: Sequence['Measurement']) -> None:
        """
        Write one ``/signals/<name>`` std_msgs/Float64 per measurement (SI value).

        Serialised here (:func:`float64_cdr`, the bytes rclpy writes): one message per signal
        update is the most numerous topic of the file. Log time: the measurement's time.
        """
        write_raw = self._bag.write_raw
        topics = self._signal_topics
        for m in measurements:
            topic = topics.get(m.name)
            if topic is None:
                topic = topics[m.name] = signal_topic(m.name)
            if topic not in self._added:
                self._bag.add_topic(topic, FLOAT64)
                self._added.add(topic)
                self.topics[topic] = FLOAT64
            write_raw(topic, float64_cdr(m.value), stamp_ns(m.timestamp))
        self.messages += len(measurements)

    def copy(self, messages: Iterable[tuple[str, str, int, bytes]]) -> int:
        """
        Write messages recorded elsewhere as they are: ``(topic, type, log time ns, CDR)``.

        The reference topics of the source bag (``replay.outputs.carried_topics``); topics
        made absolute, types from the Jazzy typestore (a type it does not know is skipped).
        Return the number of messages written.
        """
        n = 0
        skipped: set[str] = set()
        for topic, msgtype, t_ns, raw in messages:
            topic = absolute(topic)
            if topic in skipped:
                continue
            if topic not in self._added:
                try:
                    self._bag.add_topic(topic, msgtype)
                except InputError:  # not a Jazzy type: not carried
                    skipped.add(topic)
                    continue
                self._added.add(topic)
                self.topics[topic] = msgtype
            self._bag.write_raw(topic, raw, t_ns)
            n += 1
        self.messages += n
        return n

    def step(self, step: 'Step') -> None:
        """Write the estimator's and the advisor's messages of one Step."""
        if self._estimate_messages is not None:
            for topic, msg in self._estimate_messages(step.estimate):
                self.write(topic, msg, step.timestamp)
        if self._advice_messages is not None and step.advice is not None:
            for topic, msg in self._advice_messages(step.advice):
                self.write(topic, msg, step.timestamp)
        if self._diagnostics_messages is not None:
            for topic, msg in self._diagnostics_messages(step):
                self.write(topic, msg, step.timestamp)

    def discard(self) -> None:
        """Close and delete what was written (the replay failed)."""
        self._bag.discard()
        self._pending.discard()

    def close(self) -> None:
        """Finish the bag and rename it to ``path``; a ``.mcap`` path becomes one MCAP file."""
        self._bag.close()
        self._pending.commit()
