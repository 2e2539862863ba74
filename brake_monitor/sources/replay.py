# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Paced replay of any frame source by the frames' own timestamps.

``PacedReplay(source, speed=1.0)``: real time; ``speed=N``: N times real time; ``speed=0`` (or
``math.inf``): as fast as possible. ``loop=True`` starts the source again at its end (the source
must be re-iterable, as the bag and log readers are, or a callable returning an iterator); by
default looped passes are re-stamped so timestamps keep increasing (each pass is shifted by the
recording's span plus its mean frame gap). ``max_gap_s`` caps how long one pause in the
recording may last in replay time (logs with hours-long holes). ``stop`` (a threading.Event)
ends the replay early. Frames are emitted when their due time arrives; a slow consumer is not
made up for by dropping frames, lateness is measured (``max_late_s``).
"""

from collections.abc import Callable, Iterable, Iterator
import math
import threading
import time
from typing import Any, Optional, Union

from brake_monitor.errors import ConfigError
from brake_monitor.frames import CanFrame
from brake_monitor.sources.base import FrameReader

#: What PacedReplay replays: frames, or a callable returning them afresh for each pass.
FrameSource = Union[Iterable[CanFrame], Callable[[], Iterable[CanFrame]]]


class PacedReplay(FrameReader):
    """
    Iterate over ``source`` paced by frame timestamps.

    Counters after (or during) iteration: ``frames``, ``loops`` (completed passes),
    ``max_late_s`` (how far behind the schedule a frame was emitted at worst).
    """

    def __init__(self, source: FrameSource, speed: float = 1.0, loop: bool = False,
                 restamp_loops: bool = True, max_gap_s: Optional[float] = None,
                 stop: Optional[threading.Event] = None,
                 clock: Callable[[], float] = time.monotonic) -> None:
        if speed is None or speed < 0 or (isinstance(speed, float) and math.isnan(speed)):
            raise ConfigError('speed', f'must be >= 0 (0 = as fast as possible), not {speed}')
        self.source = source
        self.speed = math.inf if speed == 0 else float(speed)
        self.loop = loop
        self.restamp_loops = restamp_loops
        self.max_gap_s = max_gap_s
        self.stop = stop if stop is not None else threading.Event()
        self.clock = clock
        self.frames = 0
        self.loops = 0
        self.max_late_s = 0.0

    def close(self) -> None:
        """End the replay (sets ``stop``) and close the source when it is a FrameReader."""
        self.stop.set()
        if isinstance(self.source, FrameReader):
            self.source.close()

    def _iterate(self) -> Iterator[CanFrame]:
        return iter(self.source() if callable(self.source) else self.source)

    def __iter__(self) -> Iterator[CanFrame]:
        """Yield the frames, each at its due time."""
        fast = math.isinf(self.speed)
        offset = 0.0  # added to timestamps of looped passes
        wall0: Optional[float] = None  # replay clock at the schedule origin
        sched0 = 0.0  # recording time at the schedule origin
        shifted = 0.0  # total replay time removed by max_gap_s
        previous: Optional[float] = None
        while not self.stop.is_set():
            first = last = 0.0  # of this pass; set by its first frame (count 0)
            count = 0
            for frame in self._iterate():
                if self.stop.is_set():
                    return
                ts = frame.timestamp + offset
                if count == 0:
                    first = ts
                last = ts
                count += 1
                if not fast:
                    if wall0 is None:
                        wall0, sched0 = self.clock(), ts
                    elif self.max_gap_s is not None and previous is not None:
                        gap = ts - previous
                        if gap > self.max_gap_s:
                            shifted += gap - self.max_gap_s
                    previous = ts
                    due = wall0 + (ts - sched0 - shifted) / self.speed
                    wait = due - self.clock()
                    if wait > 0:
                        if self.stop.wait(wait):
                            return
                    elif -wait > self.max_late_s:
                        self.max_late_s = -wait
                if offset:
                    frame = frame._replace(timestamp=ts)
                self.frames += 1
                yield frame
            self.loops += 1
            if not self.loop or count == 0:
                return
            if self.restamp_loops:
                gap = (last - first) / (count - 1) if count > 1 else 1.0
                offset += last - first + gap
            elif not fast:
                # same timestamps again: restart the schedule at the next pass's first frame
                wall0 = None
                previous = None
                shifted = 0.0


def paced(source: FrameSource, speed: float = 1.0, loop: bool = False,
          **kwargs: Any) -> PacedReplay:
    """Return a PacedReplay of ``source`` (see there)."""
    return PacedReplay(source, speed=speed, loop=loop, **kwargs)
