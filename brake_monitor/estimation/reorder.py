# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Reorder buffer: measurements from several topics back into measurement-time order.

DDS keeps each topic in order, not the topics among themselves. Measurements wait here and
leave sorted by time once they are ``window_s`` (measurement time) older than the newest one
received *and* no fast topic (stamp interval within the window) that is still delivering can
bring an older one: the release point never passes the last stamp of such a topic (a
watermark). So a replay faster than real time, where the executor serves a backlog topic by
topic, still feeds the core in the offline order. A topic silent for ``silent_wall_s`` of wall
time stops holding the others back; after ``idle_flush_s`` without input (a replay ended)
:meth:`ReorderBuffer.idle_due` says the buffer should be drained.

Plain Python: wall-clock times (``now``, seconds of a monotonic clock) are arguments, so the
policy is tested without ROS or sleeps; the estimator node passes ``time.monotonic()``.
"""

from collections.abc import Iterable
import heapq
import itertools
import math
from typing import Optional

from brake_monitor.measurement import Measurement

#: Wall time without input after which the buffer is drained (s).
IDLE_FLUSH_S = 1.0
#: Wall time after which a silent topic no longer holds back the release point (s).
SILENT_WALL_S = 0.5


class TopicClock:
    """Last stamp, smallest stamp interval and last wall arrival of one input topic."""

    __slots__ = ('last', 'interval', 'wall')

    def __init__(self) -> None:
        self.last = -math.inf
        self.interval: Optional[float] = None
        self.wall = -math.inf  # never heard: does not hold the release point

    def update(self, timestamp: float) -> None:
        """Take one measurement time: the smallest positive step and the latest stamp."""
        step = timestamp - self.last
        if step > 0.0 and math.isfinite(step):
            self.interval = step if self.interval is None else min(self.interval, step)
        self.last = max(self.last, timestamp)


class ReorderBuffer:
    """Pending measurements and per-topic clocks; releases them in measurement-time order."""

    def __init__(self, window_s: float, silent_wall_s: float = SILENT_WALL_S,
                 idle_flush_s: float = IDLE_FLUSH_S) -> None:
        self.window_s = window_s
        self.silent_wall_s = silent_wall_s
        self.idle_flush_s = idle_flush_s
        self.clocks: dict[str, TopicClock] = {}
        self._heap: list[tuple[float, int, Measurement]] = []  # (time, arrival seq, m)
        self._seq = itertools.count()
        self._newest = -math.inf
        self._last_input_wall: Optional[float] = None

    def __len__(self) -> int:
        """Return the number of measurements waiting."""
        return len(self._heap)

    def push(self, topic: str, measurements: Iterable[Measurement], now: float) -> None:
        """Add the measurements of one message of ``topic`` received at wall time ``now``."""
        clock = self.clocks.get(topic)
        if clock is None:
            clock = self.clocks[topic] = TopicClock()
        for m in measurements:
            heapq.heappush(self._heap, (m.timestamp, next(self._seq), m))
            if m.timestamp > self._newest:
                self._newest = m.timestamp
            clock.update(m.timestamp)
        clock.wall = now
        self._last_input_wall = now

    def release_point(self, now: float) -> float:
        """Return the measurement time up to which the buffer can go to the core at ``now``."""
        release = self._newest - self.window_s
        for clock in self.clocks.values():
            fast = clock.interval is None or clock.interval <= self.window_s
            if fast and now - clock.wall < self.silent_wall_s and clock.last < release:
                release = clock.last
        return release

    def pop_until(self, until: float) -> list[Measurement]:
        """Remove and return, in time order (ties: arrival order), measurements <= ``until``."""
        heap, out = self._heap, []
        while heap and heap[0][0] <= until:
            out.append(heapq.heappop(heap)[2])
        return out

    def pop_ready(self, now: float) -> list[Measurement]:
        """Remove and return what may go to the core at wall time ``now``, in time order."""
        return self.pop_until(self.release_point(now))

    def idle_due(self, now: float) -> bool:
        """Return True when input stopped ``idle_flush_s`` ago and was not drained since."""
        last = self._last_input_wall
        return last is not None and now - last >= self.idle_flush_s

    def pop_all(self) -> list[Measurement]:
        """Remove and return every measurement in time order (idle, end of input)."""
        self._last_input_wall = None
        return self.pop_until(math.inf)
