# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Input discovery of ``brake-monitor fleet``: paths, folders and glob patterns -> drives.

A drive is one recording: a ROS 2 bag (a bag folder, an ``.mcap`` or ``.db3`` file) or a CAN
log file (any format :mod:`brake_monitor.sources.logfile` reads). An INPUT is

- a file: one drive, whatever its suffix (the frame reader decides; a wrong file is a failed
  drive, reported in its row);
- a bag folder (``metadata.yaml``, or one ``.mcap`` / ``.db3`` in it): one drive;
- any other folder: searched recursively for bag folders and for files with a recording suffix
  (:data:`FOLDER_SUFFIXES`); hidden names (``.partial`` outputs) are skipped;
- a glob pattern (``*``, ``?``, ``[``; ``**`` recursive): each match as above.

Each drive carries its resume key: resolved path, size in bytes (a bag folder: the sum of its
files) and modification time in ns (a bag folder: its newest file).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass
import glob
import os
from pathlib import Path

from brake_monitor.errors import InputError
from brake_monitor.sources.bag import BAG_SUFFIXES
from brake_monitor.sources.paths import printable

#: Suffixes of recordings found inside a searched folder. ``.csv`` and ``.txt`` are left out
#: there (tables and notes sit beside recordings); name such a log explicitly to replay it.
FOLDER_SUFFIXES = ('.mcap', '.db3', '.log', '.asc', '.blf', '.trc', '.mf4', '.gz')
GLOB_CHARS = frozenset('*?[')


@dataclass(frozen=True)
class Drive:
    """One recording to replay and its resume key (path, size, modification time)."""

    path: str  # absolute, resolved
    size_bytes: int
    mtime_ns: int

    @property
    def key(self) -> tuple[str, int, int]:
        """Return the resume key ``(path, size_bytes, mtime_ns)``."""
        return (self.path, self.size_bytes, self.mtime_ns)


def drive_of(path: str | os.PathLike[str]) -> Drive:
    """Return the Drive of an existing file or bag folder (its key read from the disk)."""
    p = Path(path).resolve()
    try:
        if p.is_dir():
            files = [f for f in p.rglob('*') if f.is_file()]
            stats = [f.stat() for f in files]
            size = sum(s.st_size for s in stats)
            mtime = max((s.st_mtime_ns for s in stats), default=p.stat().st_mtime_ns)
        else:
            st = p.stat()
            size, mtime = st.st_size, st.st_mtime_ns
    except OSError as err:
        raise InputError(f'{printable(p)}: cannot read: {err.strerror}') from None
    return Drive(str(p), size, mtime)


def is_bag_folder(folder: Path) -> bool:
    """
    Return True when ``folder`` is one bag: ``metadata.yaml``, or a single storage file alone.

    A folder without ``metadata.yaml`` (a recorder killed before writing it) is a bag only
    when its one ``.mcap`` / ``.db3`` file is its only recording and it has no subfolder;
    otherwise it is a folder of drives.
    """
    if (folder / 'metadata.yaml').exists():
        return True
    try:
        entries = [e for e in folder.iterdir() if not _is_hidden(e)]
    except OSError:
        return False
    storage = [e for e in entries if e.is_file() and e.suffix.lower() in BAG_SUFFIXES]
    recordings = [e for e in entries if e.is_dir() or e.suffix.lower() in FOLDER_SUFFIXES]
    return len(storage) == 1 and len(recordings) == 1


def _is_hidden(path: Path) -> bool:
    return path.name.startswith('.')


def _search_folder(folder: Path) -> Iterator[Path]:
    """Yield the bag folders and recording files under ``folder`` (sorted, not hidden)."""
    try:
        entries = sorted(folder.iterdir())
    except OSError as err:
        raise InputError(f'{printable(folder)}: cannot list: {err.strerror}') from None
    for entry in entries:
        if _is_hidden(entry):
            continue
        if entry.is_dir():
            if is_bag_folder(entry):
                yield entry
            else:
                yield from _search_folder(entry)
        elif entry.suffix.lower() in FOLDER_SUFFIXES:
            yield entry


def _expand(entry: str) -> Iterator[Path]:
    """Yield the recordings one INPUT names (file, bag folder, folder or glob pattern)."""
    if GLOB_CHARS & set(entry) and not os.path.exists(entry):
        matches = sorted(glob.glob(entry, recursive=True))
        for match in matches:
            p = Path(match)
            if _is_hidden(p):
                continue
            if p.is_dir() and not is_bag_folder(p):
                yield from _search_folder(p)
            elif p.is_dir() or p.suffix.lower() in FOLDER_SUFFIXES or p.is_file():
                yield p
        return
    p = Path(entry)
    if not p.exists():
        raise InputError(f'{printable(entry)}: no such file, folder or matching pattern')
    if p.is_dir() and not is_bag_folder(p):
        yield from _search_folder(p)
    else:
        yield p


def discover(inputs: Iterable[str | os.PathLike[str]]) -> list[Drive]:
    """
    Return the drives of ``inputs`` in the order given, each once (by resolved path).

    InputError (one line) for a path that does not exist, and when no drive is found at all.
    """
    texts = [os.fspath(i) for i in inputs]
    if not texts:
        raise InputError('no INPUT given: name bags, CAN logs, folders of them or glob '
                         'patterns')
    seen: set[str] = set()
    drives: list[Drive] = []
    for text in texts:
        for path in _expand(str(text)):
            drive = drive_of(path)
            if drive.path not in seen:
                seen.add(drive.path)
                drives.append(drive)
    if not drives:
        raise InputError(f'no drives found in {", ".join(printable(t) for t in texts)} '
                         f'(bags, or logs ending in {", ".join(FOLDER_SUFFIXES[2:])})')
    return drives
