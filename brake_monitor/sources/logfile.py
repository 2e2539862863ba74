# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
CAN log files: everything python-can's LogReader reads, plus candump's console format.

Formats and how they are chosen:

- ``.log``, ``.txt``, no suffix, and those with ``.gz``: detected by content — candump ``-l``
  (``(1553794338.000001) can0 18FEF200#1801940185``), candump's console output (``candump can0
  > file``: ``(000.005)  can0  18FEF100   [8]  00 11 ...``, with any ``-t`` time stamp mode or
  none, with ``-x`` RX/TX columns, ``-a`` ASCII columns and ``-e`` error text), or the headers
  of ASC, TRC and python-can CSV. candump ``-l`` and console lines are parsed here (faster than
  python-can, and error frames keep their error class); the others go to python-can.
- ``.asc``, ``.blf``, ``.trc``, ``.csv``, ``.db`` (python-can sqlite), ``.mf4`` (needs asammdf),
  and their ``.gz``: python-can's ``LogReader``.

Line length is bounded (candump formats): a line longer than ``MAX_LINE`` characters (4 KiB;
a CAN FD candump line has under 200) is read in pieces, never held whole, and counted and
skipped as malformed.

Malformed lines (candump formats): a real log of hours often has a few damaged lines, so each is
counted and skipped (``reader.malformed``, the first few kept in ``reader.malformed_examples``
with their line numbers) and the decode summary reports them; ``strict=True`` makes the first
one fatal. When nothing at all parses the file is not a CAN log: InputError. Errors inside a
python-can reader stop the file (InputError naming the frame), since its iterator cannot resume.

Console time stamps: ``-t a`` (absolute, ``(1553794338.000001)``), ``-t A`` (date and time),
``-t z`` (since start) are used as they are; ``-t d`` (delta to the previous frame) is summed.
``console_time='auto'`` treats 3-digit stamps as deltas when they ever decrease within the first
256 frames. Lines without a time stamp get timestamp 0.0 (``reader.timed`` is False).
"""

from collections.abc import Iterable, Iterator
from datetime import datetime
import gzip
import io
import os
from pathlib import Path
import re
from typing import Any, Optional, TextIO, Union

from brake_monitor.errors import InputError
from brake_monitor.frames import CanFrame, new_frame
from brake_monitor.sources.base import FrameReader, FrameWriter, one_line, OTHER
from brake_monitor.sources.base import register_reader

StrPath = Union[str, 'os.PathLike[str]']
#: A console line's ``(stamp text, stamp value, frame)`` waiting for the stamp mode.
_Pending = tuple[Optional[str], Optional[float], CanFrame]

CAN_ERR_FLAG = 0x20000000
CAN_EFF_MASK = 0x1FFFFFFF
CAN_SFF_MASK = 0x7FF

#: Suffixes python-can's LogReader reads itself.
PYTHON_CAN_SUFFIXES = ('.asc', '.blf', '.trc', '.csv', '.db', '.mf4')
#: Suffixes whose content decides the format.
SNIFFED_SUFFIXES = ('.log', '.txt', '')
SUPPORTED = ('.log', '.txt', '.asc', '.blf', '.trc', '.csv', '.db', '.mf4', '(+ .gz)')
FORMATS = ('candump', 'candump-console', 'asc', 'blf', 'trc', 'csv', 'db', 'mf4')
MAX_EXAMPLES = 5
#: Longest text line read (characters); longer lines are skipped in pieces (bounded memory).
MAX_LINE = 4096

_CANDUMP_L = re.compile(r'^\(\s*\d+(\.\d+)?\)\s+\S+\s+[0-9A-Fa-f]{1,8}#')
_CONSOLE = re.compile(
    r'^(\([^)]*\)\s+)?\S+\s+((RX|TX)\s+\S+\s+\S+\s+)?[0-9A-Fa-f]{3,8}\s+\[\s*\d+\s*\]')


def _suffixes(path: StrPath) -> tuple[str, bool]:
    """Return (inner suffix, gzipped) of a path such as ``x.log.gz``."""
    sfx = [s.lower() for s in Path(path).suffixes]
    if sfx and sfx[-1] == '.gz':
        return (sfx[-2] if len(sfx) > 1 else ''), True
    return (sfx[-1] if sfx else ''), False


def _open_text(path: StrPath, gz: bool) -> TextIO:
    if gz:
        return io.TextIOWrapper(gzip.open(path, 'rb'), encoding='utf-8', errors='replace')
    return open(path, 'r', encoding='utf-8', errors='replace')


def bounded_lines(f: TextIO, limit: int = MAX_LINE) -> Iterator[Optional[str]]:
    """
    Yield the lines of text file ``f``; a line of ``limit`` characters or more yields None.

    A long line is read ``limit`` characters at a time and dropped, so memory stays bounded.
    """
    readline = f.readline
    while True:
        line = readline(limit)
        if not line:
            return
        if len(line) < limit or line[-1] == '\n':
            yield line
            continue
        while line and line[-1] != '\n':
            line = readline(limit)
        yield None


def sniff_format(path: StrPath) -> Optional[str]:
    """Return the format name of the text log at ``path`` from its first lines, or None."""
    _, gz = _suffixes(path)
    try:
        with _open_text(path, gz) as f:
            head = [ln for _, ln in zip(range(50), bounded_lines(f)) if ln is not None]
    except (OSError, EOFError, gzip.BadGzipFile) as err:
        raise InputError(f'{path}: cannot read: {err}') from None
    lines = [ln for ln in head if ln.strip()]
    for ln in lines:
        s = ln.strip()
        low = s.lower()
        if _CANDUMP_L.match(s):
            return 'candump'
        if _CONSOLE.match(s):
            return 'candump-console'
        if low.startswith(('date ', 'base hex', 'base dec')):
            return 'asc'
        if s.startswith(';$FILEVERSION') or s.startswith(';$STARTTIME'):
            return 'trc'
        if low.startswith('timestamp,arbitration_id'):
            return 'csv'
    return None


def detect_format(path: StrPath) -> str:
    """Return the format name for ``path`` (by suffix, by content for .log/.txt), or raise."""
    path = Path(path)
    inner, _ = _suffixes(path)
    if inner in PYTHON_CAN_SUFFIXES:
        return inner[1:]
    if inner in SNIFFED_SUFFIXES:
        fmt = sniff_format(path)
        if fmt is None:
            raise InputError(f'{path}: not a CAN log: no candump, ASC, TRC or CSV lines found')
        return fmt
    raise InputError(f"{path}: unknown log format '{''.join(path.suffixes)}' "
                     f"(supported: {' '.join(SUPPORTED)}, ROS 2 bags)")


def _hex_bytes(text: str) -> bytes:
    return bytes.fromhex(text)


def parse_candump_line(line: str) -> CanFrame:
    """
    Return the CanFrame of one candump ``-l`` line, or raise ValueError saying what is wrong.

    ``(ts) chan ID#DATA``, ``ID#R[len]`` remote, ``ID##<flags>DATA`` CAN FD (``is_fd``),
    ``ID#DATA_<dlc>`` a classic 8-byte frame with DLC 9..F, an optional trailing ``R``/``T``
    (rx/tx); an 8-digit ID with bit 0x20000000 is an error frame whose arbitration_id is the
    error class (0x40 = bus-off). More than 8 classic bytes are kept (the decoder counts such
    frames as over-length).
    """
    tok = line.split()
    if len(tok) == 4 and tok[3] in ('R', 'T', 'r', 't'):
        tok = tok[:3]
    if len(tok) != 3:
        raise ValueError(f'expected "(time) channel ID#DATA", got {len(tok)} fields')
    ts, chan, frame = tok
    if ts[0] != '(' or ts[-1] != ')':
        raise ValueError(f'time stamp {ts!r} not in parentheses')
    stamp = float(ts[1:-1])
    cid_s, sep, data_s = frame.partition('#')
    if not sep:
        raise ValueError(f"no '#' in frame {frame!r}")
    ncid = len(cid_s)
    if ncid not in (3, 8):
        raise ValueError(f'CAN ID {cid_s!r} must have 3 or 8 hex digits')
    cid = int(cid_s, 16)
    extended = ncid == 8
    if data_s[:1] in ('R', 'r'):
        dlc = int(data_s[1:], 16) if len(data_s) > 1 else 0
        return CanFrame(stamp, cid & CAN_EFF_MASK, extended, b'', dlc, False, True, chan)
    fd = data_s[:1] == '#'
    dlc = 0
    if fd:
        data_s = data_s[2:]  # CAN FD: skip the flags nibble
    elif data_s[-2:-1] == '_':  # len8_dlc: 8 bytes, DLC 9..F
        dlc = int(data_s[-1], 16)
        data_s = data_s[:-2]
    data = _hex_bytes(data_s)
    if extended and cid & CAN_ERR_FLAG:
        return CanFrame(stamp, cid & CAN_EFF_MASK, True, data, len(data), True, False, chan)
    if cid > (CAN_EFF_MASK if extended else CAN_SFF_MASK):
        raise ValueError(f'CAN ID {cid_s} out of range')
    # tuple.__new__: CanFrame without its Python-level __new__ (the per-line hot path)
    return new_frame(CanFrame, (stamp, cid, extended, data, dlc or len(data), False, False,
                                chan, fd))


def parse_console_line(line: str) -> tuple[Optional[str], CanFrame]:
    """
    Return (time text or None, CanFrame with timestamp 0.0) of one candump console line.

    ``(stamp)  can0  18FEF100   [8]  00 11 22 33 44 55 66 77`` with the stamp optional, ``-x``
    RX/TX columns, trailing ``-a`` ASCII or ``ERRORFRAME`` text ignored. A two-digit length
    (``[08]``, ``[64]``: candump prints CAN FD lengths so) is a CAN FD frame (``is_fd``).
    Raises ValueError.
    """
    tok = line.split()
    stamp: Optional[str] = None
    if tok and tok[0].startswith('('):
        i = 0
        while not tok[i].endswith(')'):
            i += 1
            if i >= len(tok):
                raise ValueError('unclosed time stamp parenthesis')
        stamp = ' '.join(tok[:i + 1])[1:-1]
        tok = tok[i + 1:]
    if len(tok) < 3:
        raise ValueError('expected "channel ID [len] bytes"')
    chan = tok[0]
    k = 1
    if tok[1] in ('RX', 'TX'):
        k = 4
    if len(tok) < k + 2:
        raise ValueError('expected "channel ID [len] bytes"')
    cid_s = tok[k]
    dlc_tok = tok[k + 1]
    k += 2
    if dlc_tok == '[':  # '[ 8]' split in two
        dlc_tok += tok[k]
        k += 1
    if not (dlc_tok.startswith('[') and dlc_tok.endswith(']')):
        raise ValueError(f'length {dlc_tok!r} not in brackets')
    dlc = int(dlc_tok[1:-1])
    fd = len(dlc_tok.strip('[] ')) == 2
    ncid = len(cid_s)
    if ncid not in (3, 8):
        raise ValueError(f'CAN ID {cid_s!r} must have 3 or 8 hex digits')
    cid = int(cid_s, 16)
    extended = ncid == 8
    rest = tok[k:]
    if rest[:2] == ['remote', 'request']:
        return stamp, CanFrame(0.0, cid & CAN_EFF_MASK, extended, b'', dlc, False, True, chan)
    if len(rest) < dlc:
        raise ValueError(f'[{dlc}] but {len(rest)} data bytes')
    data = _hex_bytes(''.join(rest[:dlc]))
    if len(data) != dlc:
        raise ValueError(f'data bytes {" ".join(rest[:dlc])!r} malformed')
    if extended and cid & CAN_ERR_FLAG:
        return stamp, CanFrame(0.0, cid & CAN_EFF_MASK, True, data, dlc, True, False, chan)
    if cid > (CAN_EFF_MASK if extended else CAN_SFF_MASK):
        raise ValueError(f'CAN ID {cid_s} out of range')
    return stamp, CanFrame(0.0, cid, extended, data, dlc, False, False, chan, fd)


def _parse_date_stamp(text: str) -> float:
    """Return epoch seconds of a candump ``-t A`` stamp ``2019-03-28 17:32:18.000001``."""
    return datetime.strptime(text, '%Y-%m-%d %H:%M:%S.%f').timestamp()


class LogFrameReader(FrameReader):
    """
    Iterate over the CanFrames of a CAN log file.

    ``fmt``: one of FORMATS, or None to detect. ``strict``: a malformed line is fatal.
    ``console_time``: ``'auto'``, ``'absolute'`` or ``'delta'`` for candump console stamps.
    After iteration: ``frames``, ``malformed``, ``malformed_examples`` [(line, reason)],
    ``timed``.
    """

    kind = 'log'

    def __init__(self, path: StrPath, fmt: Optional[str] = None, strict: bool = False,
                 console_time: str = 'auto') -> None:
        self.path = Path(path)
        if not self.path.exists():
            raise InputError(f'{self.path}: no such file')
        if self.path.is_dir():
            raise InputError(f'{self.path}: is a directory, not a log file or ROS 2 bag')
        if fmt is not None and fmt not in FORMATS:
            raise InputError(f"{self.path}: unknown log format '{fmt}' "
                             f"(known: {', '.join(FORMATS)})")
        if console_time not in ('auto', 'absolute', 'delta'):
            raise InputError(f'{self.path}: console_time must be auto, absolute or delta, '
                             f'not {console_time!r}')
        self.format = fmt or detect_format(self.path)
        self.strict = strict
        self.console_time = console_time
        self.frames = 0
        self.malformed = 0
        self.malformed_examples: list[tuple[int, str]] = []
        self.timed = True

    # -- bookkeeping ------------------------------------------------------------------------

    def _bad_line(self, lineno: int, reason: str) -> None:
        self.malformed += 1
        if len(self.malformed_examples) < MAX_EXAMPLES:
            self.malformed_examples.append((lineno, reason))
        if self.strict:
            raise InputError(f'{self.path}:{lineno}: malformed {self.format} line: {reason}')

    def _finish(self) -> None:
        if self.frames == 0:
            if self.malformed:
                line, reason = self.malformed_examples[0]
                raise InputError(f'{self.path}: no valid {self.format} line '
                                 f'({self.malformed} malformed; line {line}: {reason})')
            raise InputError(f'{self.path}: no CAN frames in file')

    def __iter__(self) -> Iterator[CanFrame]:
        """Yield the file's frames in file order."""
        self.frames = self.malformed = 0
        self.malformed_examples = []
        if self.format == 'candump':
            gen = self._candump()
        elif self.format == 'candump-console':
            gen = self._console()
        else:
            gen = self._python_can()
        for frame in gen:
            self.frames += 1
            yield frame
        self._finish()

    # -- candump -l ---------------------------------------------------------------------------

    def _lines(self) -> Iterator[tuple[int, str]]:
        """Yield ``(line number, line)``; lines over MAX_LINE are counted as malformed."""
        _, gz = _suffixes(self.path)
        try:
            with _open_text(self.path, gz) as f:
                readline = f.readline  # bounded_lines inlined: the per-line hot path
                lineno = 0
                while True:
                    line = readline(MAX_LINE)
                    if not line:
                        return
                    lineno += 1
                    if len(line) < MAX_LINE or line[-1] == '\n':
                        yield lineno, line
                        continue
                    while line and line[-1] != '\n':
                        line = readline(MAX_LINE)
                    self._bad_line(lineno, f'line of {MAX_LINE} characters or more '
                                           '(skipped unread)')
        except (OSError, EOFError, gzip.BadGzipFile) as err:
            raise InputError(f'{self.path}: cannot read: {err}') from None

    def _candump(self) -> Iterator[CanFrame]:
        parse = parse_candump_line
        for lineno, line in self._lines():
            try:
                yield parse(line)
            except (ValueError, IndexError) as err:
                if line.strip():
                    self._bad_line(lineno, str(err))

    # -- candump console ----------------------------------------------------------------------

    def _console(self) -> Iterator[CanFrame]:
        # (stamp text, frame) of the first frames, to decide the stamp mode
        pending: list[_Pending] = []
        mode: Optional[str] = None if self.console_time == 'auto' else self.console_time
        last_error = False
        clock = 0.0
        for lineno, line in self._lines():
            if not line.strip():
                continue
            if last_error and line[:1] == '\t':
                continue  # candump -e: error-frame explanation
            try:
                stamp, frame = parse_console_line(line)
                value = None
                if stamp is not None:
                    value = _parse_date_stamp(stamp) if '-' in stamp else float(stamp)
            except (ValueError, IndexError) as err:
                self._bad_line(lineno, str(err))
                continue
            last_error = frame.is_error
            if mode is None:
                pending.append((stamp, value, frame))
                if len(pending) < 256:
                    continue
                mode = self._console_mode(pending)
                for item in pending:
                    clock, out = self._stamp(mode, clock, *item)
                    yield out
                pending = []
                continue
            clock, out = self._stamp(mode, clock, stamp, value, frame)
            yield out
        if pending:
            mode = self._console_mode(pending)
            for item in pending:
                clock, out = self._stamp(mode, clock, *item)
                yield out

    @staticmethod
    def _console_mode(pending: list[_Pending]) -> str:
        # a stamp value always comes with its stamp text (mypy cannot follow the pairing)
        values = [v for s, v, _ in pending
                  if v is not None and '-' not in s]  # type: ignore[operator]
        short = all(len(s.split('.')[0]) < 10  # type: ignore[union-attr]
                    for s, v, _ in pending if v is not None)
        if short and any(b < a for a, b in zip(values, values[1:])):
            return 'delta'
        return 'absolute'

    def _stamp(self, mode: str, clock: float, stamp: Optional[str], value: Optional[float],
               frame: CanFrame) -> tuple[float, CanFrame]:
        if value is None:
            self.timed = False
            return clock, frame
        if mode == 'delta':
            clock += value
            return clock, frame._replace(timestamp=clock)
        return clock, frame._replace(timestamp=value)

    # -- python-can ---------------------------------------------------------------------------

    def _python_can(self) -> Iterator[CanFrame]:
        n = 0
        try:
            reader = _python_can_reader(self.path)
        except ImportError as err:
            raise InputError(f'{self.path}: cannot read {self.format}: {err}') from None
        except Exception as err:
            raise InputError(f'{self.path}: cannot open as {self.format}: '
                             f'{one_line(err)}') from None
        try:
            for msg in reader:
                n += 1
                self._long_lines(reader)
                chan = msg.channel
                yield CanFrame(msg.timestamp, msg.arbitration_id, msg.is_extended_id,
                               bytes(msg.data), msg.dlc, msg.is_error_frame,
                               msg.is_remote_frame, None if chan is None else str(chan),
                               bool(msg.is_fd))
            self._long_lines(reader)
        except InputError:
            raise
        except GeneratorExit:
            raise
        except Exception as err:
            raise InputError(f'{self.path}: unreadable {self.format} at frame {n + 1}: '
                             f'{one_line(err)}') from None
        finally:
            stop = getattr(reader, 'stop', None)
            if stop is not None:
                try:
                    stop()
                except Exception:  # closing a broken file must not mask the real error
                    pass

    def _long_lines(self, reader: Any) -> None:
        """Count the lines a python-can text reader had dropped for their length."""
        f = getattr(reader, 'file', None)
        if isinstance(f, BoundedTextFile) and f.long_lines:
            for lineno in f.long_lines:
                self._bad_line(lineno, f'line of {MAX_LINE} characters or more (skipped unread)')
            f.long_lines.clear()


def _python_can_reader(path: Path) -> Any:
    """
    Return python-can's reader for ``path`` (``.gz`` included).

    Done here rather than by ``can.LogReader`` because that drops keyword arguments for
    ``.gz`` files, and ASC needs ``relative_timestamp=False`` to keep absolute receive times.
    """
    from brake_monitor.sources.can_import import import_can
    inner, gz = _suffixes(path)
    can = import_can(mf4=inner == '.mf4')  # asammdf (+ pandas) only for MF4
    from can.io.generic import TextIOMessageReader
    from can.io.player import MESSAGE_READERS
    cls = MESSAGE_READERS.get(inner)
    if cls is None:
        return can.LogReader(path)
    kwargs = {'relative_timestamp': False} if inner == '.asc' else {}
    text = issubclass(cls, TextIOMessageReader)
    if text:  # lines bounded as in the candump parsers
        text_file = gzip.open(path, 'rt', encoding='utf-8') if gz else \
            open(path, 'r', encoding='utf-8')
        # python-can's readers take an open file as well as a path (their hints name paths)
        return cls(BoundedTextFile(text_file), **kwargs)
    if not gz:
        return cls(file=path, **kwargs)
    if inner == '.db':
        raise InputError(f'{path}: a python-can sqlite log cannot be read gzipped')
    return cls(gzip.open(path, 'rb'), **kwargs)  # type: ignore[arg-type]


class BoundedTextFile:
    """
    A text file for python-can's text readers whose lines over MAX_LINE are dropped unread.

    ``long_lines`` holds the line numbers dropped; other attributes are the file's.
    """

    def __init__(self, f: TextIO) -> None:
        self._file = f
        self._lines = bounded_lines(f)
        self._lineno = 0
        self.long_lines: list[int] = []

    def __iter__(self) -> 'BoundedTextFile':
        """Return self (an iterator of lines)."""
        return self

    def __next__(self) -> str:
        """Return the next line of fewer than MAX_LINE characters."""
        for line in self._lines:
            self._lineno += 1
            if line is not None:
                return line
            self.long_lines.append(self._lineno)
        raise StopIteration

    def __getattr__(self, name: str) -> Any:
        """Delegate ``close``, ``closed``, ... to the file."""
        return getattr(self._file, name)


register_reader(LogFrameReader, *PYTHON_CAN_SUFFIXES, *SNIFFED_SUFFIXES, '.gz', OTHER)


def read_log(path: StrPath, **kwargs: Any) -> LogFrameReader:
    """Return a LogFrameReader (an iterable of CanFrame) over the log file at ``path``."""
    return LogFrameReader(path, **kwargs)


# ---------------------------------------------------------------------------------------------
# Writers
# ---------------------------------------------------------------------------------------------

def _frame_id_text(frame: CanFrame) -> str:
    if frame.is_error:
        return f'{(frame.arbitration_id & CAN_EFF_MASK) | CAN_ERR_FLAG:08X}'
    if frame.is_extended:
        return f'{frame.arbitration_id:08X}'
    return f'{frame.arbitration_id:03X}'


def format_candump_line(frame: CanFrame, channel: Optional[str] = None) -> str:
    """Return the candump ``-l`` line (without newline) of ``frame``."""
    chan = channel or frame.channel or 'can0'
    if frame.is_remote:
        dlc = frame.dlc or 0
        data = 'R' + (f'{dlc:X}' if dlc else '')
    else:
        data = bytes(frame.data).hex().upper()
    return f'({frame.timestamp:.6f}) {chan} {_frame_id_text(frame)}#{data}'


def format_console_line(frame: CanFrame, channel: Optional[str] = None,
                        stamp: Optional[str] = 'absolute', previous: Optional[float] = None,
                        start: Optional[float] = None) -> str:
    """
    Return the candump console line of ``frame``: ``(stamp)  can0  18FEF100   [8]  00 11 ..``.

    ``stamp``: 'absolute' (``-t a``), 'delta' (``-t d``, needs ``previous`` time), 'zero'
    (``-t z``, needs ``start``) or None (no stamp, candump's default).
    """
    chan = channel or frame.channel or 'can0'
    cid = _frame_id_text(frame)
    if not frame.is_extended and not frame.is_error:
        cid = f'{cid:>8}'
    dlc = frame.dlc if frame.dlc is not None else len(frame.data)
    if frame.is_remote:
        body = 'remote request'
    else:
        body = ' '.join(f'{b:02X}' for b in frame.data)
        if frame.is_error:
            body += '   ERRORFRAME'
    text = f'  {chan}  {cid}   [{dlc}]  {body}'
    if stamp is None:
        return text
    if stamp == 'absolute':
        us = round(frame.timestamp * 1e6)
        return f'({us // 1000000:010d}.{us % 1000000:06d}){text}'
    ref = previous if stamp == 'delta' else start
    us = max(round((frame.timestamp - (frame.timestamp if ref is None else ref)) * 1e6), 0)
    return f'({us // 1000000:03d}.{us % 1000000:06d}){text}'


class CandumpWriter(FrameWriter):
    """
    Write CanFrames as candump ``-l`` lines or candump console lines.

    ``CandumpWriter(path, console=False, stamp='absolute', channel=None)``; ``write(frame)``;
    a context manager. ``.gz`` paths are compressed.
    """

    def __init__(self, path: StrPath, console: bool = False, stamp: Optional[str] = 'absolute',
                 channel: Optional[str] = None) -> None:
        self.path = Path(path)
        self.console = console
        self.stamp = stamp
        self.channel = channel
        self._previous: Optional[float] = None
        self._start: Optional[float] = None
        self._file: TextIO
        _, gz = _suffixes(self.path)
        try:
            if gz:
                self._file = io.TextIOWrapper(gzip.open(self.path, 'wb'), encoding='ascii')
            else:
                self._file = open(self.path, 'w', encoding='ascii')
        except OSError as err:
            raise InputError(f'{self.path}: cannot write: {err.strerror}') from None
        self.frames_written = 0

    def write(self, frame: CanFrame) -> None:
        """Append one frame."""
        if self.console:
            if self._start is None:
                self._start = frame.timestamp
            line = format_console_line(frame, self.channel, self.stamp,
                                       self._previous, self._start)
            self._previous = frame.timestamp
        else:
            line = format_candump_line(frame, self.channel)
        self._file.write(line + '\n')
        self.frames_written += 1

    def close(self) -> None:
        """Flush and close the file."""
        if self._file is not None:
            self._file.close()
            self._file = None  # type: ignore[assignment]  # closed: write() now fails


def write_candump(path: StrPath, frames: Iterable[CanFrame], console: bool = False,
                  stamp: Optional[str] = 'absolute', channel: Optional[str] = None) -> int:
    """Write frames to a candump ``-l`` (or console) file; return the frame count."""
    with CandumpWriter(path, console=console, stamp=stamp, channel=channel) as writer:
        return writer.write_frames(frames)
