# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The nodes' output publishers: without rclpy's default QoS-event handler; matched before use.

rclpy gives every publisher, unless told otherwise, an event handler that logs an incompatible
subscriber's QoS; the executor adds each handler to its wait set on every wake-up (Python work
that grows with the number of publishers: about 20 in the estimator, 30 in can_ingest). The
subscribing side gets the same event and logs it (rclpy's default for subscriptions, kept), so
an incompatible pair is still reported once.
"""

import math
import time
from typing import Any, Optional

from rclpy.event_handler import PublisherEventCallbacks


#: The vehicle's VIN (VI PGN 65260, SPN 237) as can_ingest heard it: std_msgs/msg/String,
#: latched (:func:`latched_qos`: a node started later still gets it), published when it
#: changes; the estimator notes it for its drum state file's vehicle check (issue 9).
VIN_TOPIC = 'vehicle/vin'


def latched_qos() -> Any:
    """Return the QoS of a latched topic: reliable, transient local, the last message kept."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def create_output_publisher(node: Any, msg_type: Any, topic: str, qos: Any) -> Any:
    """Return ``node.create_publisher(msg_type, topic, qos)`` without QoS-event handlers."""
    return node.create_publisher(msg_type, topic, qos,
                                 event_callbacks=PublisherEventCallbacks(
                                     use_default_callbacks=False))


class OutputsMatched:
    """
    Latch: True once each output publisher has matched every subscriber the graph shows.

    A reliable, volatile topic delivers nothing published before a reader is matched, and DDS
    discovery can show a subscriber some time before its matching is complete (usually
    0.04 s, sometimes 2-3 s). A node holds its first outputs (inputs stay buffered, nothing is
    lost) until this is true, at most ``timeout_s`` of wall time from the first call; then it
    stays true (a subscriber that comes later gets what is published from then on).
    """

    def __init__(self, node: Any, publishers: Any, timeout_s: float = 3.0,
                 check_period_s: float = 0.02) -> None:
        self._node = node
        self._publishers = list(publishers)
        self._timeout_s = timeout_s
        self._check_period_s = check_period_s
        self._first: Optional[float] = None
        self._checked = -math.inf
        self.ready = False

    def add(self, publishers: Any) -> None:
        """Hold the outputs for ``publishers`` too (created after this latch; until ready)."""
        self._publishers.extend(publishers)

    @property
    def topics(self) -> list[str]:
        """Return the topic names of the publishers it holds the outputs for."""
        return [pub.topic_name for pub in self._publishers]

    def __call__(self) -> bool:
        """Return True when the outputs may be published (checked every check_period_s)."""
        if self.ready:
            return True
        now = time.monotonic()
        if self._first is None:
            self._first = now
        if now - self._checked < self._check_period_s:
            return False
        self._checked = now
        count = self._node.count_subscribers
        self.ready = now - self._first >= self._timeout_s or all(
            pub.get_subscription_count() >= count(pub.topic_name) for pub in self._publishers)
        return self.ready
