# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Pieces shared by the frame sources and writers: the FrameReader base and the reader registry.

As python-can's ``can/io/generic.py`` (``MessageReader``: an iterable context manager) and
``can/io/player.py`` (``LogReader`` choosing the reader class by suffix from a mapping):
every reader derives from :class:`FrameReader`, and :func:`register_reader` maps file
suffixes (and bag folders) to reader classes, so that ``open_frame_source`` opens a new
format once it is registered.
"""

from abc import ABC, abstractmethod
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from types import TracebackType
from typing import ClassVar, Optional, Self

from brake_monitor.frames import CanFrame, FrameArrays, iter_frame_arrays
from brake_monitor.sources.stamps import StampFilter, StampStats


def one_line(err: BaseException) -> str:
    """Return ``'ExceptionType: first line of message'`` for an error message."""
    text = str(err).strip().splitlines()
    return f"{type(err).__name__}: {text[0] if text else ''}".rstrip(': ')


class FrameReader(ABC):
    """
    Base of the frame readers: iterate for CanFrames, ``read_arrays`` for columns, ``with``.

    The counters below are what the commands report; a reader that keeps one sets it.
    """

    #: Which per-kind options of ``open_frame_source`` apply: ``'bag'``, ``'log'`` or None.
    kind: ClassVar[Optional[str]] = None
    #: The format read, for summaries: ``'ROS 2 bag'``, ``'candump'``, ``'mf4'``, ...
    format: str = 'CAN frames'  # noqa: A003 - the name LogFrameReader has always used
    #: Frames the source holds, known before reading (a bag's message count), else None.
    message_count: Optional[int] = None
    #: Input lines skipped as malformed, and the first few as ``(line number, reason)``.
    malformed: int = 0
    malformed_examples: Sequence[tuple[int, str]] = ()
    #: False when frames without a time stamp were read (their timestamp is 0.0).
    timed: bool = True
    #: What the stamp checks of :meth:`read_checked_arrays` did (a StampStats), else None.
    stamps: Optional[StampStats] = None
    #: One line per damage read past (a truncated or corrupt file), naming the file.
    warnings: Sequence[str] = ()

    @abstractmethod
    def __iter__(self) -> Iterator[CanFrame]:
        """Yield the CanFrames in source order."""

    def read_arrays(self, chunk_size: int = 65536) -> Iterator[FrameArrays]:
        """
        Yield the frames as FrameArrays of ``chunk_size`` rows (the last fewer).

        The same frames, order and errors as iterating (an error comes after the frames read
        before it). This default packs the iterated frames; readers with a faster columnar
        path (bags) override it.
        """
        return iter_frame_arrays(self, chunk_size)

    def read_checked_arrays(self, stamp_filter: Optional[StampFilter] = None,
                            chunk_size: int = 65536) -> Iterator[FrameArrays]:
        """
        Yield :meth:`read_arrays` after the time-stamp checks (:mod:`.stamps`), in time order.

        ``stamp_filter``: a :class:`~brake_monitor.sources.stamps.StampFilter` (default
        settings when None); its counters are ``self.stamps`` (a StampStats).
        """
        stamp_filter = stamp_filter if stamp_filter is not None else StampFilter()
        self.stamps = stamp_filter.stats
        return stamp_filter.apply(self.read_arrays(chunk_size))

    def iter_checked(self, stamp_filter: Optional[StampFilter] = None) -> Iterator[CanFrame]:
        """Yield the CanFrames of :meth:`read_checked_arrays` (checked, in time order)."""
        for arrays in self.read_checked_arrays(stamp_filter):
            yield from arrays.to_frames()

    def close(self) -> None:
        """Release what the reader holds open (nothing by default)."""

    @classmethod
    def opens_folder(cls, path: Path) -> bool:
        """Return True when a reader registered for FOLDER reads the directory ``path``."""
        return True

    def __enter__(self) -> Self:
        """Return self."""
        return self

    def __exit__(self, exc_type: Optional[type[BaseException]], exc: Optional[BaseException],
                 tb: Optional[TracebackType]) -> None:
        """Close the reader."""
        self.close()


# ---------------------------------------------------------------------------------------------
# Registry: which reader opens a path
# ---------------------------------------------------------------------------------------------

#: Registry key for directories (ROS 2 bag folders).
FOLDER = '/'
#: Registry key for files whose suffix no reader registered (the log reader sniffs them).
OTHER = '*'

# lower-case suffix, FOLDER or OTHER -> FrameReader subclass
_READERS: dict[str, type[FrameReader]] = {}


def register_reader(cls: type[FrameReader], *keys: str) -> type[FrameReader]:
    """
    Register reader class ``cls`` for file suffixes (``'.mcap'``), FOLDER and/or OTHER.

    ``cls(path, **options)`` opens a path. The FOLDER reader's ``opens_folder(path)`` may
    decline a directory (it then goes to the OTHER reader, which names the problem). A later
    registration of a key replaces the earlier one. Returns ``cls``.
    """
    for key in keys:
        _READERS[key.lower()] = cls
    return cls


def registered_readers() -> dict[str, type[FrameReader]]:
    """Return a copy of the registry: ``{key: reader class}``."""
    return dict(_READERS)


def reader_class(path: Path | str) -> type[FrameReader] | None:
    """
    Return the registered reader class for an existing ``path``, or None.

    A directory: the FOLDER reader, if it opens that folder; a file: the reader of its
    lower-case suffix (``Path.suffix``); anything else: the OTHER reader.
    """
    path = Path(path)
    if path.is_dir():
        cls = _READERS.get(FOLDER)
        if cls is not None and cls.opens_folder(path):
            return cls
    else:
        cls = _READERS.get(path.suffix.lower())
        if cls is not None:
            return cls
    return _READERS.get(OTHER)


class FrameWriter:
    """Base of the frame writers: ``write(frame)`` (subclass), ``write_frames``, ``with``."""

    frames_written: int = 0

    def write(self, frame: CanFrame) -> None:
        """Record one CanFrame."""
        raise NotImplementedError

    def close(self) -> None:
        """Finish the file."""

    def write_frames(self, frames: Iterable[CanFrame]) -> int:
        """Record every CanFrame of an iterable; return how many were written."""
        n = self.frames_written
        for frame in frames:
            self.write(frame)
        return self.frames_written - n

    def __enter__(self) -> Self:
        """Return self."""
        return self

    def __exit__(self, exc_type: Optional[type[BaseException]], exc: Optional[BaseException],
                 tb: Optional[TracebackType]) -> None:
        """Close the file."""
        self.close()
