# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Time-stamp checks of recorded frames: reject impossible stamps, reorder, detect clock steps.

One check for every reader (:meth:`~brake_monitor.sources.base.FrameReader.read_checked_arrays`),
on columns (numpy masks on ``FrameArrays.timestamp``; a Python loop only over chunks that hold
a jump):

- Rejected at the source: NaN / inf, negative stamps, stamps after 2100 (``1e300``) and, in a
  log stamped in epoch seconds, stamps before 1990.
- Reordered within ``window_s``: frames up to ``window_s`` older than the newest come out in
  time order; older ones are late and dropped (counted).
- Jumps: a stamp more than ``window_s`` behind or ``jump_s`` ahead of the newest starts a new
  clock only when ``confirm_frames`` frames in a row agree with it (a clock step); a clock step
  back is re-based (the later stamps are shifted to continue from the newest), one forward is
  kept (a gap in the recording). Fewer agreeing frames are rejected (one frame a day late).
- A file whose first chunk runs mostly backwards (a log in reverse order) is read whole and
  reversed.

What was done is counted in :class:`StampStats`.
"""

from dataclasses import dataclass
from typing import Any, Iterable, Iterator, Optional

from brake_monitor.frames import FrameArrays
import numpy as np
from numpy.typing import ArrayLike

#: 1990-01-01 and 2100-01-01 in epoch seconds: the plausible span of epoch-stamped logs.
EPOCH_MIN_S = 631152000.0
EPOCH_MAX_S = 4102444800.0


@dataclass
class StampStats:
    """What the stamp checks did to a recording (frame counts unless said otherwise)."""

    non_finite: int = 0
    negative: int = 0
    out_of_range: int = 0  # before 1990 in an epoch-stamped log, or after 2100
    out_of_sequence: int = 0  # a jump fewer than confirm_frames frames agreed with
    late: int = 0  # older than the reorder window, dropped
    reordered: int = 0  # emitted in another order than read
    clock_steps_back: int = 0  # re-based
    clock_steps_back_s: float = 0.0
    jumps_forward: int = 0  # kept as gaps
    reversed_file: bool = False

    @property
    def rejected(self) -> int:
        """Return the frames rejected for their stamp alone."""
        return self.non_finite + self.negative + self.out_of_range + self.out_of_sequence

    @property
    def dropped(self) -> int:
        """Return every frame dropped for its stamp (rejected or late)."""
        return self.rejected + self.late

    @property
    def problems(self) -> bool:
        """Return True when frames were dropped or the time line was changed."""
        return bool(self.dropped or self.clock_steps_back or self.reversed_file)


class StampFilter:
    """
    Checks and reorders the stamps of a stream of FrameArrays; see the module docstring.

    ``window_s``: reorder window (s); ``jump_s``: largest step ahead of the newest stamp
    taken as the same clock (s); ``confirm_frames``: frames in a row that make a jump a clock
    step. Use one filter per recording.
    """

    def __init__(self, window_s: float = 2.0, jump_s: float = 2.0, confirm_frames: int = 20):
        self.window_s = float(window_s)
        self.jump_s = float(jump_s)
        self.confirm_frames = int(confirm_frames)
        self.stats = StampStats()
        self._epoch: Optional[bool] = None  # stamps are epoch seconds (decided on chunk 1)
        self._newest: Optional[float] = None  # newest accepted stamp (after re-basing)
        self._offset = 0.0  # added to raw stamps after a clock step back
        self._held = FrameArrays.empty()  # accepted, not yet older than the window
        self._group: list[tuple[int, float]] = []  # candidate jump: (row, raw stamp)
        self._group_rows = FrameArrays.empty()  # the rows of _group (earlier chunks' too)
        self._group_newest = 0.0
        self._normal_since_group = 0

    # -- public -----------------------------------------------------------------------------
    def apply(self, chunks: Iterable[FrameArrays]) -> Iterator[FrameArrays]:
        """Yield the checked frames of ``chunks`` in time order (re-based after clock steps)."""
        chunks = iter(chunks)
        first = next(chunks, None)
        if first is None:
            return
        first = self._valid(first)
        if _runs_backwards(first.timestamp):
            self.stats.reversed_file = True
            whole = FrameArrays.concatenate([first] + [self._valid(c) for c in chunks])
            self.stats.reordered += len(whole)
            chunks = iter([whole.take(slice(None, None, -1))])
        else:
            chunks = _prepend(first, (self._valid(c) for c in chunks))
        for arrays in chunks:
            out = self._accept(arrays)
            if len(out):
                yield out
        rest = self._drain()
        if len(rest):
            yield rest

    # -- steps ------------------------------------------------------------------------------
    def _valid(self, arrays: FrameArrays) -> FrameArrays:
        """Return the rows whose stamps are finite, not negative and in the plausible span."""
        ts = arrays.timestamp
        finite = np.isfinite(ts)
        signed = finite & (ts >= 0.0)
        ok = signed & (ts < EPOCH_MAX_S)
        if self._epoch is None and ok.any():
            self._epoch = bool(np.median(ts[ok]) >= EPOCH_MIN_S)
        if self._epoch:
            ok &= ts >= EPOCH_MIN_S
        if ok.all():
            return arrays
        st = self.stats
        st.non_finite += int((~finite).sum())
        st.negative += int((finite & ~signed).sum())
        st.out_of_range += int((signed & ~ok).sum())
        return arrays.take(ok)

    def _accept(self, arrays: FrameArrays) -> FrameArrays:
        """Take one valid chunk; return the frames now older than the reorder window."""
        ts = arrays.timestamp + self._offset if self._offset else arrays.timestamp
        if not len(ts):
            return FrameArrays.empty()
        newest = ts[0] if self._newest is None else self._newest
        prior = np.maximum.accumulate(np.concatenate(([newest], ts[:-1])))
        if not self._group and bool(np.all((ts >= prior - self.window_s)
                                           & (ts <= prior + self.jump_s))):
            accepted = arrays if not self._offset else _with_stamps(arrays, ts)
            self._newest = max(float(newest), float(prior[-1]), float(ts[-1]))
        else:
            accepted = self._accept_slowly(arrays)
        return self._release(accepted)

    def _accept_slowly(self, arrays: FrameArrays) -> FrameArrays:
        """Classify frame by frame a chunk that holds a jump; return the accepted rows."""
        keep: list[int] = []  # rows of arrays accepted, in order
        stamps: list[float] = []
        extra = []  # FrameArrays of confirmed groups (re-stamped)
        for i, raw in enumerate(arrays.timestamp.tolist()):
            t = raw + self._offset
            if self._newest is None or (self._newest - self.window_s <= t
                                        <= self._newest + self.jump_s):
                keep.append(i)
                stamps.append(t)
                self._newest = t if self._newest is None else max(self._newest, t)
                if self._group:
                    self._normal_since_group += 1
                    if self._normal_since_group >= self.confirm_frames:
                        self._abandon_group()
                continue
            if self._group and (self._group_newest - self.window_s <= raw
                                <= self._group_newest + self.jump_s):
                self._group.append((i, raw))
                self._group_newest = max(self._group_newest, raw)
            else:
                if self._group:
                    self._abandon_group()
                self._group = [(i, raw)]
                self._group_newest = raw
                self._normal_since_group = 0
            if len(self._group) >= self.confirm_frames:
                extra.append(self._confirm_group(arrays, keep, stamps))
                keep, stamps = [], []
        pending = [i for i, _ in self._group if i >= 0]
        if pending:
            # carry the candidate rows of this chunk over to the next one
            self._group_rows = FrameArrays.concatenate(
                [self._group_rows, arrays.take(np.array(pending, dtype=np.int64))])
            self._group = [(-1, raw) for _, raw in self._group]
        part = _with_stamps(arrays.take(np.array(keep, dtype=np.int64)), stamps)
        return FrameArrays.concatenate(extra + [part])

    def _confirm_group(self, arrays: FrameArrays, keep: list[int],
                       stamps: list[float]) -> FrameArrays:
        """Make the candidate group a new clock; return the rows accepted so far, re-stamped."""
        rows_here = [i for i, _ in self._group if i >= 0]
        group = FrameArrays.concatenate(
            [self._group_rows, arrays.take(np.array(rows_here, dtype=np.int64))])
        before = _with_stamps(arrays.take(np.array(keep, dtype=np.int64)), stamps)
        first = float(group.timestamp.min())
        newest = self._newest
        assert newest is not None  # a candidate group follows an accepted frame
        if first + self._offset < newest:
            shift = newest - (first + self._offset)
            self.stats.clock_steps_back += 1
            self.stats.clock_steps_back_s += shift
            self._offset += shift
        else:
            self.stats.jumps_forward += 1
        group = _with_stamps(group, group.timestamp + self._offset)
        self._newest = float(group.timestamp.max())
        self._group = []
        self._group_rows = FrameArrays.empty()
        return FrameArrays.concatenate([before, group])

    def _abandon_group(self) -> None:
        """Drop the candidate group: its frames were out of sequence (late when behind)."""
        newest = self._newest
        assert newest is not None  # a candidate group follows an accepted frame
        behind = sum(1 for _, raw in self._group if raw + self._offset < newest)
        self.stats.late += behind
        self.stats.out_of_sequence += len(self._group) - behind
        self._group = []
        self._group_rows = FrameArrays.empty()

    def _release(self, accepted: FrameArrays) -> FrameArrays:
        """Merge ``accepted`` with the held rows; return those older than the window, sorted."""
        held = FrameArrays.concatenate([self._held, accepted])
        ts = held.timestamp
        if not len(ts):
            return held
        assert self._newest is not None  # set with the first accepted frame
        cut = self._newest - self.window_s
        if len(ts) > 1 and bool(np.any(ts[1:] < ts[:-1])):
            # a frame older than one read before it arrived out of order
            self.stats.reordered += int((ts < np.maximum.accumulate(ts)).sum())
            held = held.take(np.argsort(ts, kind='stable'))
            ts = held.timestamp
        n_out = int(np.searchsorted(ts, cut, side='left'))
        self._held = held.take(slice(n_out, None))
        return held.take(slice(0, n_out))

    def _drain(self) -> FrameArrays:
        """End of input: drop an unconfirmed group; return the held rows."""
        if self._group:
            self._abandon_group()
        out, self._held = self._held, FrameArrays.empty()
        return out


def _with_stamps(arrays: FrameArrays, stamps: ArrayLike) -> FrameArrays:
    """Return ``arrays`` with other time stamps (its ``__len__`` breaks ``_replace``)."""
    rest: tuple[Any, ...] = tuple.__getitem__(arrays, slice(1, None))
    return FrameArrays(np.asarray(stamps, dtype=np.float64), *rest)


def _prepend(first: FrameArrays, rest: Iterable[FrameArrays]) -> Iterator[FrameArrays]:
    """Yield ``first``, then the chunks of ``rest``."""
    yield first
    yield from rest


def _runs_backwards(ts: np.ndarray) -> bool:
    """Return True when most steps between the stamps of a chunk go back in time."""
    if len(ts) < 3:
        return False
    d = np.diff(ts)
    return int((d < 0).sum()) > 2 * int((d > 0).sum())
