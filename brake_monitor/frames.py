# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The CAN frame types every frame source yields and the decoder consumes.

Sources (live python-can buses, ROS 2 bags of ``can_msgs/msg/Frame``, CAN log files) convert
to this; nothing downstream knows where a frame came from. :class:`FrameArrays` holds many
frames as numpy columns (the bag-replay hot path).
"""

from operator import itemgetter
from typing import Any, Callable, Iterable, Iterator, NamedTuple, Optional, Sequence, Union

import numpy as np
from numpy.typing import NDArray

#: What ``FrameArrays.take`` accepts: a slice, an index array or a bool mask.
RowIndex = Union[slice, NDArray[np.integer], NDArray[np.bool_]]


class CanFrame(NamedTuple):
    """
    One received CAN frame.

    ``timestamp`` is the receive time in seconds (epoch for live buses and logs; bag time for
    bags); ``data`` holds ``dlc`` bytes (fewer if the frame was truncated). ``is_fd``: a CAN FD
    frame (up to 64 bytes; never decoded as J1939, which is classic CAN: J1939-21).
    """

    timestamp: float
    arbitration_id: int
    is_extended: bool
    data: bytes
    dlc: Optional[int] = None
    is_error: bool = False
    is_remote: bool = False
    channel: Optional[str] = None
    is_fd: bool = False

    @property
    def length(self) -> int:
        """Return the number of data bytes actually present."""
        return len(self.data)


new_frame = tuple.__new__  # CanFrame without its Python-level __new__ (hot path)


# ---------------------------------------------------------------------------------------------
# Columnar frames: many Frame messages at once (numpy), the bag-replay hot path
# ---------------------------------------------------------------------------------------------

class FrameArrays(NamedTuple):
    """
    Many CAN frames as columns (numpy): the columnar counterpart of :class:`CanFrame`.

    Row ``i`` is the frame ``CanFrame(timestamp[i], arbitration_id[i], is_extended[i],
    bytes(data[i, :length[i]]), dlc[i], is_error[i], is_remote[i], channels[channel[i]],
    is_fd[i])`` (:meth:`frame`); ``dlc`` -1 stands for None. ``data`` is ``N x W`` uint8,
    ``W >= 8``; bytes at and beyond ``length`` are zero. ``arbitration_id`` is uint32 (int64
    for frames built from CanFrames with larger identifiers). ``channel`` may be None (not
    kept); ``is_fd`` None means no CAN FD frame (bags: can_msgs/msg/Frame is classic CAN).
    """

    timestamp: NDArray[np.float64]
    arbitration_id: NDArray[np.integer]  # uint32, or int64
    is_extended: NDArray[np.bool_]
    is_error: NDArray[np.bool_]
    is_remote: NDArray[np.bool_]
    dlc: NDArray[np.int16]
    length: NDArray[np.int16]
    data: NDArray[np.uint8]
    channel: Optional[NDArray[np.int16]] = None  # index into channels
    channels: tuple[Optional[str], ...] = ()
    is_fd: Optional[NDArray[np.bool_]] = None

    def __len__(self) -> int:
        """Return the number of frames."""
        return len(self.timestamp)

    @property
    def size(self) -> int:
        """Return the number of frames (as numpy's ``size``)."""
        return len(self.timestamp)

    def frame(self, i: int) -> CanFrame:
        """Return row ``i`` as a CanFrame."""
        dlc = int(self.dlc[i])
        chan = self.channels[int(self.channel[i])] if self.channel is not None else None
        return CanFrame(float(self.timestamp[i]), int(self.arbitration_id[i]),
                        bool(self.is_extended[i]), self.data[i, :self.length[i]].tobytes(),
                        None if dlc < 0 else dlc, bool(self.is_error[i]),
                        bool(self.is_remote[i]), chan,
                        self.is_fd is not None and bool(self.is_fd[i]))

    def to_frames(self) -> list[CanFrame]:
        """Return every row as a CanFrame (tests, and sinks that need frame objects)."""
        rows = self.data.tobytes()
        width = self.data.shape[1]
        chans = [None] * len(self) if self.channel is None else \
            [self.channels[c] for c in self.channel.tolist()]
        fds = [False] * len(self) if self.is_fd is None else self.is_fd.tolist()
        return [new_frame(CanFrame, (t, cid, ext, rows[i * width:i * width + n],
                                     None if dlc < 0 else dlc, err, rem, ch, fd))
                for i, (t, cid, ext, n, dlc, err, rem, ch, fd) in enumerate(zip(
                    self.timestamp.tolist(), self.arbitration_id.tolist(),
                    self.is_extended.tolist(), self.length.tolist(), self.dlc.tolist(),
                    self.is_error.tolist(), self.is_remote.tolist(), chans, fds))]

    def take(self, index: RowIndex) -> 'FrameArrays':
        """Return the rows ``index`` (a slice, an index array or a bool mask)."""
        chan = None if self.channel is None else self.channel[index]
        fd = None if self.is_fd is None else self.is_fd[index]
        return FrameArrays(self.timestamp[index], self.arbitration_id[index],
                           self.is_extended[index], self.is_error[index],
                           self.is_remote[index], self.dlc[index], self.length[index],
                           self.data[index], chan, self.channels, fd)

    def payload_words(self) -> NDArray[np.uint64]:
        """Return the first 8 data bytes of every frame as little-endian uint64."""
        head = self.data[:, :8]
        if not head.flags.c_contiguous:
            head = np.ascontiguousarray(head)
        return head.view('<u8').reshape(-1)

    @classmethod
    def empty(cls) -> 'FrameArrays':
        """Return FrameArrays of no frames."""
        return cls(np.zeros(0), np.zeros(0, np.uint32), *(np.zeros(0, bool),) * 3,
                   np.zeros(0, np.int16), np.zeros(0, np.int16), np.zeros((0, 8), np.uint8),
                   np.zeros(0, np.int16), ())

    @classmethod
    def concatenate(cls, parts: Iterable['FrameArrays']) -> 'FrameArrays':
        """Return the rows of ``parts`` (FrameArrays) one after the other."""
        parts = [p for p in parts if len(p)]
        if not parts:
            return cls.empty()
        if len(parts) == 1:
            return parts[0]
        width = max(p.data.shape[1] for p in parts)
        data = np.concatenate([p.data if p.data.shape[1] == width else
                               np.pad(p.data, ((0, 0), (0, width - p.data.shape[1])))
                               for p in parts])
        channel: Optional[NDArray[np.int16]] = None
        channels: tuple[Optional[str], ...] = ()
        if all(p.channel is not None for p in parts):
            names: dict[Optional[str], int] = {}
            for p in parts:
                for c in p.channels:
                    names.setdefault(c, len(names))
            channels = tuple(names)
            channel = np.concatenate([
                np.array([names[c] for c in p.channels], np.int16)[p.channel]
                if p.channels != channels else p.channel for p in parts])
        ts, ids, ext, err, rem, dlc, lens = (np.concatenate([p[k] for p in parts])
                                             for k in range(7))
        fd = None
        if any(p.is_fd is not None for p in parts):
            fd = np.concatenate([np.zeros(len(p), bool) if p.is_fd is None else p.is_fd
                                 for p in parts])
        return cls(ts, ids, ext, err, rem, dlc, lens, data, channel, channels, fd)

    @classmethod
    def from_frames(cls, frames: Iterable[CanFrame], keep_dlc: bool = True,
                    keep_channel: bool = True) -> 'FrameArrays':
        """
        Return the FrameArrays of a sequence of CanFrame.

        ``keep_dlc=False`` / ``keep_channel=False`` skip those columns (dlc -1, channel None)
        for the decoder, which reads neither. Raises OverflowError / TypeError / ValueError
        for frames numpy cannot hold (identifiers beyond 63 bits, data that are not bytes).
        """
        frames = frames if isinstance(frames, (list, tuple)) else list(frames)
        n = len(frames)
        if not n:
            return cls.empty()
        ts = np.fromiter(map(_TS, frames), dtype=np.float64, count=n)
        ids = np.fromiter(map(_ID, frames), dtype=np.int64, count=n)
        if ids.size and ids.min() >= 0 and ids.max() <= 0xFFFFFFFF:
            ids = ids.astype(np.uint32)
        datas = list(map(_DATA, frames))
        lens = np.fromiter(map(len, datas), dtype=np.int16, count=n)
        width = max(8, int(lens.max()))
        joined = b''.join(datas)
        if lens.min() == width:
            data = np.frombuffer(joined, np.uint8).reshape(n, width)
        else:
            data = np.zeros((n, width), np.uint8)
            data[np.arange(width) < lens[:, None]] = np.frombuffer(joined, np.uint8)
        dlc = np.full(n, -1, np.int16)
        if keep_dlc:
            dlc = np.fromiter((-1 if d is None else d for d in map(_DLC, frames)),
                              dtype=np.int16, count=n)
        channel: Optional[NDArray[np.int16]] = None
        channels: tuple[Optional[str], ...] = ()
        if keep_channel:
            names: dict[Optional[str], int] = {}
            channel = np.fromiter((names.setdefault(c, len(names)) for c in
                                   map(_CHANNEL, frames)), dtype=np.int16, count=n)
            channels = tuple(names)
        fd = _flags(frames, _FD, n, False) if any(map(_FD, frames)) else None
        return cls(ts, ids, _flags(frames, _EXT, n, True), _flags(frames, _ERR, n, False),
                   _flags(frames, _REM, n, False), dlc, lens, data, channel, channels, fd)


_TS, _ID, _EXT, _DATA, _DLC, _ERR, _REM, _CHANNEL, _FD = (itemgetter(i) for i in range(9))


def _flags(frames: Sequence[CanFrame], getter: Callable[[CanFrame], Any], n: int,
           default: bool) -> NDArray[np.bool_]:
    """Return a bool array of one flag, built only when some frame differs from ``default``."""
    differs = not all(map(getter, frames)) if default else any(map(getter, frames))
    if not differs:
        return np.ones(n, dtype=bool) if default else np.zeros(n, dtype=bool)
    return np.fromiter(map(bool, map(getter, frames)), dtype=bool, count=n)


def iter_frame_arrays(frames: Iterable[CanFrame], chunk_size: int = 65536,
                      keep_channel: bool = True) -> Iterator[FrameArrays]:
    """
    Yield FrameArrays of ``chunk_size`` frames (the last fewer) from an iterable of CanFrame.

    An exception of ``frames`` is raised after the frames before it have been yielded.
    """
    chunk: list[CanFrame] = []
    append = chunk.append
    try:
        for f in frames:
            append(f)
            if len(chunk) >= chunk_size:
                yield FrameArrays.from_frames(chunk, keep_channel=keep_channel)
                chunk = []
                append = chunk.append
    except Exception:
        if chunk:
            yield FrameArrays.from_frames(chunk, keep_channel=keep_channel)
        raise
    if chunk:
        yield FrameArrays.from_frames(chunk, keep_channel=keep_channel)
