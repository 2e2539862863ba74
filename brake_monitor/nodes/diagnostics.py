# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
``diagnostic_msgs/DiagnosticArray`` on ``/diagnostics`` without diagnostic_updater.

Statuses use the ``DiagnosticStatus.OK/WARN/ERROR/STALE`` constants (bytes), a non-empty
``hardware_id`` and key/values whose keys carry their units (``frames_per_s``,
``last_frame_age_s``). The array is stamped with the node's clock (``use_sim_time`` honoured).
Which level for which state is decided in :mod:`brake_monitor.advice.status` (plain Python);
:func:`from_status` turns its :class:`~brake_monitor.advice.status.Status` into a message.
"""

import math

from brake_monitor.advice import status as policy
from brake_monitor.ros_messages.diagnostic_messages import format_value
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.qos import QoSProfile

OK = DiagnosticStatus.OK
WARN = DiagnosticStatus.WARN
ERROR = DiagnosticStatus.ERROR
STALE = DiagnosticStatus.STALE
TOPIC = '/diagnostics'
LEVEL_NAMES = {OK: 'OK', WARN: 'WARN', ERROR: 'ERROR', STALE: 'STALE'}


def level_value(level):
    """Return a level (bytes or int) as an int 0..3."""
    return level[0] if isinstance(level, (bytes, bytearray)) else int(level)


def as_level(value):
    """Return an int 0..3 (or a level) as the bytes constant DiagnosticStatus uses."""
    return bytes([level_value(value)])


def make_status(name, hardware_id, level, message, values=None):
    """Return a DiagnosticStatus; ``values`` is a mapping of key (with unit) to value."""
    if not hardware_id:
        raise ValueError('diagnostics need a non-empty hardware_id')
    return DiagnosticStatus(
        level=as_level(level), name=name, message=message, hardware_id=hardware_id,
        values=[KeyValue(key=str(k), value=format_value(v)) for k, v in (values or {}).items()])


def from_status(name, hardware_id, status):
    """Return the DiagnosticStatus of a :class:`~brake_monitor.advice.status.Status`."""
    return make_status(name, hardware_id, status.level, status.message, status.values)


def status_values(status):
    """Return the key/values of a DiagnosticStatus as a dict of strings (for consumers, tests)."""
    return {kv.key: kv.value for kv in status.values}


def make_array(stamp, statuses):
    """Return a DiagnosticArray stamped ``stamp`` (a builtin_interfaces/Time)."""
    array = DiagnosticArray()
    array.header.stamp = stamp
    array.status = list(statuses)
    return array


class DiagnosticsPublisher:
    """
    Publish statuses on ``/diagnostics`` stamped with the node's clock.

    Logs one console line per change of a status's level (and its first level): INFO for
    OK, WARN for WARN and STALE, ERROR for ERROR, e.g. ``advisor: brake advice: OK -> WARN:
    drive drums reach warning 200 degC within 5 min``.
    """

    def __init__(self, node, qos=None):
        self._node = node
        self._pub = node.create_publisher(DiagnosticArray, TOPIC, qos or QoSProfile(depth=10))
        self._levels = {}

    def last_level(self, name):
        """Return the level (int 0..3) last published for status ``name`` (None: none yet)."""
        return self._levels.get(name)

    def _log_changes(self, statuses):
        logger = self._node.get_logger()
        for st in statuses:
            level = level_value(st.level)
            before = self._levels.get(st.name)
            if before == level:
                continue
            self._levels[st.name] = level
            names = {level_value(k): v for k, v in LEVEL_NAMES.items()}
            line = f'{st.name}: {names.get(before, "none")} -> {names.get(level, level)}: ' \
                f'{st.message}'
            if level == level_value(ERROR):
                logger.error(line)
            elif level == level_value(OK):
                logger.info(line)
            else:
                logger.warn(line)

    @property
    def publisher(self):
        """Return the underlying rclpy publisher."""
        return self._pub

    def publish(self, statuses):
        """Publish ``statuses`` (an iterable of DiagnosticStatus) as one array."""
        statuses = list(statuses)
        stamp = self._node.get_clock().now().to_msg()
        msg = make_array(stamp, statuses)
        self._pub.publish(msg)
        self._log_changes(statuses)
        return msg


def stale_check(age_s, timeout_s, required=True, traffic_s=None, learning_period_s=math.inf):
    """Return (level as bytes, message) of :func:`brake_monitor.advice.status.stale_check`."""
    level, message = policy.stale_check(age_s, timeout_s, required, traffic_s, learning_period_s)
    return as_level(level), message
