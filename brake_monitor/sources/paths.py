# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
r"""
Files the commands write and the paths they print.

- :class:`PendingOutput` / :func:`atomic_output`: an output (file or bag folder) is written
  under a hidden temporary name in its own folder and renamed to its real name only when it
  is complete, so a failure (an error, Ctrl-C, a killed process) never leaves a half-written
  file under the name the user asked for, nor spoils the file an earlier run wrote there.
- :func:`printable`: a path (or a message naming one) as text that any UTF-8 stream prints,
  also when the name is not valid UTF-8 (its bytes are shown as ``\xNN``).
"""

from contextlib import contextmanager
import os
from pathlib import Path
import shutil
import stat
from typing import Iterator, Union
import uuid

from brake_monitor.errors import InputError

PathText = Union[str, bytes, 'os.PathLike[str]']


def printable(path_or_text: PathText) -> str:
    r"""
    Return a path or message as text a strict UTF-8 stream can print.

    Bytes that are not UTF-8 (kept by ``os.fsdecode`` as lone surrogates) become ``\xNN``,
    as ``ls -b`` shows them; any other text is returned unchanged.
    """
    text = os.fsdecode(path_or_text)
    try:
        return text.encode('utf-8', 'surrogateescape').decode('utf-8', 'backslashreplace')
    except UnicodeEncodeError:  # surrogates os.fsdecode does not make
        return text.encode('utf-8', 'backslashreplace').decode('utf-8')


class PendingOutput:
    """
    One output written under a temporary name beside ``path``, renamed to ``path`` at the end.

    ``temp`` is where to write: ``.<stem>.<random>.partial<suffix>`` in the same folder (the
    suffix is kept, for writers that choose the format by it). :meth:`commit` renames it to
    ``path`` (replacing an older file); :meth:`discard` deletes what was written (the temporary
    file or folder, or ``path`` itself once committed; never raises). ``overwrite=False``: an
    existing ``path`` is an InputError, and so is an existing folder. A ``path`` that exists
    but is neither a file nor a folder (a pipe, ``/dev/stdout``) is written directly.
    """

    def __init__(self, path: PathText, overwrite: bool = True) -> None:
        self.path = Path(os.fsdecode(path))
        try:
            mode = self.path.stat().st_mode  # follows a symbolic link
        except OSError:
            mode = None
        if mode is not None and not overwrite:
            raise InputError(f'{printable(self.path)}: exists already; not overwritten')
        if mode is not None and stat.S_ISDIR(mode):
            raise InputError(f'{printable(self.path)}: is a folder; not overwritten')
        self.direct = mode is not None and not stat.S_ISREG(mode)
        # A symbolic link keeps pointing at its file: the file is replaced, not the link.
        target = self.path.resolve() if mode is not None and self.path.is_symlink() else \
            self.path
        self._target = target
        name = f'.{target.stem}.{uuid.uuid4().hex[:8]}.partial{target.suffix}'
        self.temp = self.path if self.direct else target.with_name(name)
        self.committed = False

    def commit(self) -> None:
        """Rename the finished output to its real name (InputError when that fails)."""
        if self.direct or self.committed:
            return
        try:
            os.replace(self.temp, self._target)
        except OSError as err:
            self.discard()
            raise InputError(f'{printable(self.path)}: cannot write: {err.strerror}') from None
        self.committed = True

    def discard(self) -> None:
        """Delete what was written (the temporary output, or the output once committed)."""
        if self.direct:
            return
        victim = self._target if self.committed else self.temp
        try:
            if victim.is_dir() and not victim.is_symlink():
                shutil.rmtree(victim, ignore_errors=True)
            else:
                victim.unlink(missing_ok=True)
        except OSError:
            pass


@contextmanager
def atomic_output(path: PathText, overwrite: bool = True) -> Iterator[Path]:
    """
    Yield the temporary path to write ``path`` at; rename it on success, delete it on failure.

    ``with atomic_output('out.csv') as tmp: write(tmp)``: ``out.csv`` appears complete or not
    at all (see :class:`PendingOutput`).
    """
    pending = PendingOutput(path, overwrite)
    try:
        yield pending.temp
    except BaseException:
        pending.discard()
        raise
    pending.commit()
