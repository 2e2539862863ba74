# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Reorder buffer: measurements from several topics back into measurement-time order.

DDS keeps each topic in order, not the topics among themselves. Measurements wait here and
leave sorted by time once no input topic can still bring an older one. The release point is
the smallest *bound* over the topics that hold it; a topic's bound is computed in the stream's
own time (measurement stamps), from what that topic has shown:

- an **ordered stream** (``push(..., ordered=True)``: one message carries everything one
  source sent up to its stamp, e.g. can_ingest's ``vehicle/measurements`` batch) is complete
  up to its last stamp: bound = last stamp. With all inputs from one ordered stream nothing
  waits at all.
- a **periodic topic** will not send before its next period: bound = last stamp + measured
  period - jitter margin (``min(JITTER_S, period / 4)``). The period is the smallest of the
  last :data:`PERIOD_HISTORY` steps between bursts; steps shorter than :data:`BURST_GAP_S`
  are one burst (``vehicle/fix``: VP and VDS 1.4 ms apart twice a second has a 0.5 s period,
  not 1.4 ms), and a bursty topic holds at its last stamp only until the stream has moved
  :data:`BURST_GAP_S` past it.
- a topic with one burst so far (period unknown) holds at its last stamp.
- a topic never heard does not hold, unless declared with :meth:`ReorderBuffer.expect`:
  then it holds everything from the first input of any topic until it is heard, at most
  ``silent_wall_s`` of wall time.

A topic whose bound lies more than ``window_s`` of stream time behind the newest stamp is
*overdue* (stopped sending, or its backlog is not served yet). It stops holding once it has
also been silent for ``silent_wall_s`` of wall time: a replay faster than real time, where the
executor serves a backlog topic by topic, thus still feeds the core in the offline order,
while a live topic that stops delays the others once, by about ``window_s``. Measurements
that arrive older than what already left are counted (``late``) and still released (the
estimator counts and ignores them). After ``idle_flush_s`` without input (a replay ended)
:meth:`ReorderBuffer.idle_due` says the buffer should be drained.

Plain Python: wall-clock times (``now``, seconds of a monotonic clock) are arguments, so the
policy is tested without ROS or sleeps; the estimator node passes ``time.monotonic()``.
"""

from collections import deque
from collections.abc import Iterable
import heapq
import itertools
import math
from typing import Optional

from brake_monitor.measurement import Measurement

#: Wall time without input after which the buffer is drained (s).
IDLE_FLUSH_S = 1.0
#: Wall time after which an overdue topic no longer holds back the release point (s).
SILENT_WALL_S = 0.5
#: Stamp steps shorter than this are one burst of a topic (s): J1939 sends the PGNs of one
#: message group back to back (VP and VDS 1.4 ms apart on ``vehicle/fix``).
BURST_GAP_S = 0.005
#: Largest jitter margin taken off a topic's expected next stamp (s).
JITTER_S = 0.01
#: Burst-to-burst steps kept per topic; the period is their minimum.
PERIOD_HISTORY = 16


class TopicClock:
    """What one input topic has shown: last stamp, burst period, last wall arrival."""

    __slots__ = ('last', 'steps', 'bursty', 'wall', 'ordered', 'expected')

    def __init__(self, ordered: bool = False) -> None:
        self.last = -math.inf
        self.steps: deque[float] = deque(maxlen=PERIOD_HISTORY)
        self.bursty = False
        self.wall = -math.inf  # never heard: does not hold the release point
        self.ordered = ordered
        self.expected = False  # declared by ReorderBuffer.expect: holds until first heard

    @property
    def period(self) -> Optional[float]:
        """Return the measured period between bursts (s), None before a second burst."""
        return min(self.steps) if self.steps else None

    def update(self, timestamp: float) -> None:
        """Take one measurement time: a burst step, a period step, and the latest stamp."""
        step = timestamp - self.last
        if math.isfinite(step) and step > 0.0:
            if step < BURST_GAP_S:
                self.bursty = True
            else:
                self.steps.append(step)
        if timestamp > self.last:
            self.last = timestamp

    def bound(self, newest: float) -> float:
        """Return the stamp up to which this topic will send nothing more (stream time)."""
        if self.ordered:
            return self.last
        period = self.period
        if period is None or (self.bursty and newest - self.last < BURST_GAP_S):
            return self.last
        return self.last + period - min(JITTER_S, period / 4.0)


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
        self._released = -math.inf  # the newest stamp that left
        self._last_input_wall: Optional[float] = None
        self._first_input_wall: Optional[float] = None
        #: measurements that arrived older than what had already left (released anyway)
        self.late = 0

    def __len__(self) -> int:
        """Return the number of measurements waiting."""
        return len(self._heap)

    def push(self, topic: str, measurements: Iterable[Measurement], now: float,
             ordered: bool = False, watermark: Optional[float] = None) -> None:
        """
        Add the measurements of one message of ``topic`` received at wall time ``now``.

        ``ordered``: the topic is one ordered stream, complete up to its newest stamp, or up
        to ``watermark`` when the message says so (can_ingest's last frame time).
        """
        clock = self.clocks.get(topic)
        if clock is None:
            clock = self.clocks[topic] = TopicClock(ordered)
        heap, seq = self._heap, self._seq
        for m in measurements:
            t = m.timestamp
            if t < self._released:
                self.late += 1
            heapq.heappush(heap, (t, next(seq), m))
            if t > self._newest:
                self._newest = t
            clock.update(t)
        if watermark is not None and watermark > clock.last:
            clock.last = watermark
            self._newest = max(self._newest, watermark)
        clock.wall = now
        self._last_input_wall = now
        if self._first_input_wall is None:
            self._first_input_wall = now

    def expect(self, topic: str, ordered: bool = False) -> None:
        """
        Declare an input ``topic`` before it is heard: it holds until its first message.

        From the first input of any topic on, it holds the release point (at minus infinity)
        until its first message, for at most ``silent_wall_s`` of wall time (then it is
        overdue, as a topic that stopped).

        For the input that carries the vehicle signals (``vehicle/measurements``): a
        thermocouple message taken by the executor before the first batch would otherwise be
        released alone, and every older measurement of that batch would arrive late.
        """
        clock = self.clocks.get(topic)
        if clock is None:
            clock = self.clocks[topic] = TopicClock(ordered)
        clock.expected = True

    def holds(self, clock: TopicClock, now: float) -> Optional[float]:
        """Return the bound ``clock``'s topic puts on the release point at ``now``, or None."""
        if clock.wall == -math.inf:
            first = self._first_input_wall
            if clock.expected and first is not None and now - first < self.silent_wall_s:
                return -math.inf  # expected, not heard yet
            return None
        bound = clock.bound(self._newest)
        if self._newest - bound > self.window_s and now - clock.wall >= self.silent_wall_s:
            return None  # overdue in stream time and silent in wall time: stopped
        return bound

    def release_point(self, now: float) -> float:
        """Return the measurement time up to which the buffer can go to the core at ``now``."""
        release = math.inf
        for clock in self.clocks.values():
            bound = self.holds(clock, now)
            if bound is not None and bound < release:
                release = bound
        return release if release != math.inf else self._newest

    def pop_until(self, until: float) -> list[Measurement]:
        """Remove and return, in time order (ties: arrival order), measurements <= ``until``."""
        heap, out = self._heap, []
        while heap and heap[0][0] <= until:
            out.append(heapq.heappop(heap)[2])
        if out and out[-1].timestamp > self._released:
            self._released = out[-1].timestamp
        return out

    def pop_ready(self, now: float) -> list[Measurement]:
        """Remove and return what may go to the core at wall time ``now``, in time order."""
        if not self._heap:
            return []
        return self.pop_until(self.release_point(now))

    def idle_due(self, now: float) -> bool:
        """Return True when input stopped ``idle_flush_s`` ago and was not drained since."""
        last = self._last_input_wall
        return last is not None and now - last >= self.idle_flush_s

    def pop_all(self) -> list[Measurement]:
        """Remove and return every measurement in time order (idle, end of input)."""
        self._last_input_wall = None
        return self.pop_until(math.inf)
