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
from typing import Any, NamedTuple, Optional, TextIO, Union

from brake_monitor.errors import InputError
from brake_monitor.frames import CanFrame, FrameArrays, new_frame
from brake_monitor.sources.base import FrameReader, FrameWriter, one_line, OTHER
from brake_monitor.sources.base import register_reader
import numpy as np
from numpy.typing import NDArray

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


# ---------------------------------------------------------------------------------------------
# candump -l in columns: numpy over whole blocks of lines (brake-monitor decode, replay)
# ---------------------------------------------------------------------------------------------

#: Bytes parsed at a time by the columnar candump reader (whole lines; about 90,000 frames).
CHUNK_BYTES = 1 << 22
#: A line still without its newline after this many bytes has MAX_LINE characters or more
#: (UTF-8: at most 4 bytes a character); it is dropped in pieces, never held whole.
_LONG_BYTES = 4 * MAX_LINE


#: Longest line the columnar parser reads itself (a candump -l line has about 45 characters).
_PLAIN_MAX = 127


def _nibbles(x: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """Return the values of ASCII hex digits ``x`` (``0-9``, ``A-F``, ``a-f``)."""
    return (x & np.uint8(15)) + np.uint8(9) * (x >> np.uint8(6))


class _Layout(NamedTuple):
    """
    Columns of a plain candump -l line: ``)`` at p1, spaces at p2 and p3, ``#`` at p4.

    ``dot``: the column of the time stamp's decimal point (None: a stamp of digits only).
    """

    p1: int
    p2: int
    p3: int
    p4: int
    length: int
    dot: Optional[int]


def _layout(row: NDArray[np.uint8]) -> Optional[_Layout]:
    """Return the layout of one line (``(stamp) chan ID#DATA``), or None if it is not plain."""
    text = row.tobytes()
    p1 = text.find(b')')
    p3 = text.find(b' ', p1 + 2)
    p4 = text.find(b'#', p3 + 1)
    n = len(text)
    dot = text.find(b'.', 1, max(p1, 1))
    if text[:1] != b'(' or p1 < 2 or text[p1 + 1:p1 + 2] != b' ' or p3 < p1 + 3 or \
            p4 - p3 - 1 not in (3, 8) or (n - p4 - 1) % 2 or n - p4 - 1 > 16 or \
            (dot >= 0 and p1 == 2):
        return None
    return _Layout(p1, p1 + 1, p3, p4, n, dot if dot >= 0 else None)


def _class_table() -> bytes:
    """
    Return the ``bytes.translate`` table of byte classes :func:`_match` compares.

    Printable non-space bytes have bit 7 set: digits 0xC0, hex letters 0xA0, ``( ) # .``
    0x81 .. 0x84, the others 0x88; space 0x01, newline 0x02; everything else 0 (never valid).
    OR-ing a column's mask merges the classes it accepts: 0x60 makes digits and hex letters
    0xE0 (a hex digit), 0x7F makes every printable byte 0xFF (a channel name).
    """
    table = bytearray(256)
    for c in range(33, 127):
        table[c] = 0x88
    for c in b'0123456789':
        table[c] = 0xC0
    for c in b'abcdefABCDEF':
        table[c] = 0xA0
    for char, code in zip(b'()#. \n', (0x81, 0x82, 0x83, 0x84, 0x01, 0x02)):
        table[char] = code
    return bytes(table)


_CLASSES = _class_table()
_HEX, _HEX_MASK, _PRINTABLE, _PRINTABLE_MASK, _DIGIT = 0xE0, 0x60, 0xFF, 0x7F, 0xC0


def _pattern(lay: _Layout, width: int) -> tuple[NDArray[np.uint8], NDArray[np.uint8]]:
    """Return the per-column OR mask and expected class of layout ``lay`` (``width`` columns)."""
    mask = np.zeros(width, np.uint8)
    want = np.zeros(width, np.uint8)
    p1, p2, p3, p4, n = lay.p1, lay.p2, lay.p3, lay.p4, lay.length
    want[1:p1] = _DIGIT
    if lay.dot is not None:
        want[lay.dot] = _CLASSES[46]
    want[p2 + 1:p3], mask[p2 + 1:p3] = _PRINTABLE, _PRINTABLE_MASK
    want[p3 + 1:n], mask[p3 + 1:n] = _HEX, _HEX_MASK
    for col, char in ((0, 40), (p1, 41), (p2, 32), (p3, 32), (p4, 35)):
        want[col], mask[col] = _CLASSES[char], 0
    if width > n:
        want[n] = _CLASSES[10]  # the newline, when the rows carry it
    return mask, want


def _match(classes: NDArray[np.uint8], lay: _Layout) -> NDArray[np.bool_]:
    """
    Return which lines are plain lines of layout ``lay``, from their byte classes.

    ``classes``: the lines' bytes translated by ``_CLASSES`` (one row each, ``lay.length``
    columns, or one more with the newline). Every byte is checked against its column's class
    (digit, the separators, printable channel name, hex digit): one OR of the column masks
    and one XOR with the expected classes leave zeros on a plain line; checked over the whole
    matrix at once, row by row only when some line is not plain.
    """
    mask, want = _pattern(lay, classes.shape[1])
    diff = classes | mask
    diff ^= want
    if not diff.any():
        return np.ones(len(classes), bool)
    return np.logical_not(np.any(diff, axis=1))


#: Largest integer a double holds exactly (2**53): stamps of fewer digits convert by division.
_EXACT_INT = 1 << 53


def _digits_value(digits: NDArray[np.uint8], dot: Optional[int]) -> NDArray[np.int64]:
    """
    Return the integer of each row's decimal digits (at most 18; the ``.`` at ``dot`` left out).

    Eight digits at a time (SWAR: a row's digits, left-padded with ``0`` to a multiple of 8,
    read as little-endian uint64 words): pairs, quads and octets of digits are combined by
    three multiply-add-mask steps on the words, then the octets by ``* 10**8``.
    """
    n, width = digits.shape
    k = width - (dot is not None)
    pad = -k % 8
    padded = np.empty((n, pad + k), np.uint8)
    padded[:, :pad] = 48
    if dot is None:
        padded[:, pad:] = digits
    else:
        padded[:, pad:pad + dot] = digits[:, :dot]
        padded[:, pad + dot:] = digits[:, dot + 1:]
    words = padded.view('<u8') - np.uint64(0x3030303030303030)
    for factor, shift, keep in ((10, 8, 0x00FF00FF00FF00FF), (100, 16, 0x0000FFFF0000FFFF),
                                (10000, 32, 0x00000000FFFFFFFF)):
        words = words * np.uint64(factor) + (words >> np.uint64(shift))
        words &= np.uint64(keep)
    octets = words.astype(np.int64)
    value = octets[:, 0].copy()
    for j in range(1, octets.shape[1]):
        value *= 10 ** 8
        value += octets[:, j]
    return value


def _stamps(digits: NDArray[np.uint8], dot: Optional[int]) -> NDArray[np.float64]:
    """
    Return the time stamps of the digit columns ``digits`` (a ``.`` at column ``dot``).

    As ``float(text)``: the digits as one integer N and ``N / 10**decimals``, one correctly
    rounded IEEE division of two exact doubles while N < 2**53 (Clinger's fast path; a
    candump stamp of 10 + 6 digits is about 1.7e15); longer stamps by numpy's string
    conversion (correctly rounded too).
    """
    cols = [j for j in range(digits.shape[1]) if j != dot]
    if len(cols) > 18:  # int64 would overflow: the string conversion
        return np.ascontiguousarray(digits).view(f'S{digits.shape[1]}').reshape(-1).astype(
            np.float64)
    value = _digits_value(digits, dot)
    decimals = 0 if dot is None else digits.shape[1] - dot - 1
    ts = value.astype(np.float64) / (10.0 ** decimals)
    if decimals > 22 or not (value < _EXACT_INT).all():
        ts = np.ascontiguousarray(digits).view(f'S{digits.shape[1]}').reshape(-1).astype(
            np.float64)
    return ts


class _Plain(NamedTuple):
    """The frames of the plain lines of one layout, as columns."""

    line: NDArray[np.intp]
    timestamp: NDArray[np.float64]
    can_id: NDArray[np.int64]
    extended: NDArray[np.bool_]
    error: NDArray[np.bool_]
    length: int
    data: NDArray[np.uint8]
    channel: NDArray[np.int16]
    channels: tuple[str, ...]


def _plain_frames(line: NDArray[np.intp], rows: NDArray[np.uint8], lay: _Layout) -> _Plain:
    """
    Return the frames of plain lines ``rows`` (line indices ``line``).

    An identifier out of range (11-bit above 0x7FF, 29-bit with bit 30 or 31 and no error
    flag) is left to :func:`parse_candump_line`, which names it.
    """
    p1, p3, p4 = lay.p1, lay.p3, lay.p4
    ts = _stamps(rows[:, 1:p1], None if lay.dot is None else lay.dot - 1)
    n = len(rows)
    nib = _nibbles(rows[:, p3 + 1:])  # ID, '#' (ignored) and data digits
    digits = p4 - p3 - 1
    extended = digits == 8
    id_nib = nib[:, :digits] if extended else np.concatenate(
        [np.zeros((n, 1), np.uint8), nib[:, :digits]], axis=1)  # 0x7FF -> 0 7 F F
    id_bytes = np.ascontiguousarray((id_nib[:, 0::2] << np.uint8(4)) | id_nib[:, 1::2])
    cid = id_bytes.view('>u4' if extended else '>u2').reshape(-1).astype(np.int64)
    err = (cid & CAN_ERR_FLAG != 0) if extended else np.zeros(n, bool)
    in_range = err | (cid <= (CAN_EFF_MASK if extended else CAN_SFF_MASK))
    nbytes = (lay.length - p4 - 1) // 2
    data = np.zeros((n, 8), np.uint8)
    if nbytes:
        pairs = nib[:, digits + 1:].reshape(n, nbytes, 2)
        data[:, :nbytes] = (pairs[:, :, 0] << np.uint8(4)) | pairs[:, :, 1]
    chan = np.ascontiguousarray(rows[:, lay.p2 + 1:p3])
    if (chan == chan[0]).all():
        names = (chan[0].tobytes().decode('ascii'),)
        channel = np.zeros(len(rows), np.int16)
    else:
        texts, inverse = np.unique(chan.view(f'S{p3 - lay.p2 - 1}').reshape(-1),
                                   return_inverse=True)
        names = tuple(t.decode('ascii') for t in texts.tolist())
        channel = inverse.reshape(-1).astype(np.int16)
    if not in_range.all():
        k = in_range
        line, ts, cid, err = line[k], ts[k], cid[k], err[k]
        data, channel = data[k], channel[k]
    return _Plain(line, ts, cid & CAN_EFF_MASK, np.full(len(line), extended), err, nbytes,
                  data, channel, names)


def _join_plain(parts: list[_Plain]) -> tuple[FrameArrays, NDArray[np.intp]]:
    """Return the FrameArrays of ``parts`` in line order, and each frame's line index."""
    if not parts:
        return FrameArrays.empty(), np.zeros(0, np.intp)
    names: dict[str, int] = {}
    channel = []
    for p in parts:
        remap = np.array([names.setdefault(c, len(names)) for c in p.channels], np.int16)
        channel.append(remap[p.channel])
    line = np.concatenate([p.line for p in parts])
    lengths = np.concatenate([np.full(len(p.line), p.length, np.int16) for p in parts])
    arrays = FrameArrays(np.concatenate([p.timestamp for p in parts]),
                         np.concatenate([p.can_id for p in parts]).astype(np.uint32),
                         np.concatenate([p.extended for p in parts]),
                         np.concatenate([p.error for p in parts]),
                         np.zeros(len(line), bool), lengths, lengths,
                         np.concatenate([p.data for p in parts]), np.concatenate(channel),
                         tuple(names))
    if len(parts) > 1:
        order = np.argsort(line, kind='stable')
        arrays, line = arrays.take(order), line[order]
    return arrays, line


class CandumpBlock(NamedTuple):
    """One block of candump ``-l`` lines parsed in columns, before merging with the others."""

    arrays: FrameArrays  # the plain lines' frames, in line order
    line: NDArray[np.intp]  # each frame's line index in the block
    other: NDArray[np.intp]  # indices of the lines the line parser must read
    starts: NDArray[np.intp]  # byte offset of every line
    ends: NDArray[np.intp]  # byte offset of every line's newline


def parse_candump_block(block: bytes) -> CandumpBlock:
    """
    Parse the plain lines of ``block`` (complete, newline-terminated candump ``-l`` lines).

    A plain line is ``(digits.digits) channel ID#DATA``: single spaces, printable ASCII, a 3-
    or 8-digit hex ID and 0 to 8 hex bytes. Lines of one length and one layout (the columns of
    ``)``, the spaces and ``#``) are read as one byte matrix. Their frames are exactly what
    :func:`parse_candump_line` returns (time stamps by numpy's correctly rounded string
    conversion, as ``float()``); every other line (remote, CAN FD, DLC 9..F, R/T flag, tabs,
    damage, out-of-range IDs) is listed in ``other`` for that function.
    """
    b = np.frombuffer(block, np.uint8)
    ends = np.flatnonzero(b == 10)
    starts = np.empty_like(ends)
    starts[:1] = 0
    starts[1:] = ends[:-1] + 1
    lens = ends - starts
    plain = np.zeros(ends.size, bool)
    parts: list[_Plain] = []
    uniform = ends.size > 0 and bool((lens == lens[0]).all())
    # byte classes of the whole block (bytes.translate: one C pass), checked by _match
    classes_b = np.frombuffer(block.translate(_CLASSES), np.uint8)
    for length in (lens[:1] if uniform else np.unique(lens, return_counts=True)[0]).tolist():
        if length < 8 or length > _PLAIN_MAX:
            continue
        if uniform:
            line = np.arange(ends.size)
            matrix = b.reshape(ends.size, length + 1)[:, :length]
            classes = classes_b.reshape(ends.size, length + 1)  # with the newline column
        else:
            line = np.flatnonzero(lens == length)
            cells = starts[line][:, None] + np.arange(length)
            matrix, classes = b[cells], classes_b[cells]
        for _ in range(4):  # a few layouts per line length (e.g. two channel names)
            if not line.size:
                break
            lay = _layout(matrix[0])
            if lay is None:
                line, matrix, classes = line[1:], matrix[1:], classes[1:]
                continue
            ok = _match(classes, lay)
            if ok.all():
                found = _plain_frames(line, matrix, lay)
                parts.append(found)
                plain[found.line] = True
                break
            if ok.any():
                found = _plain_frames(line[ok], matrix[ok], lay)
                parts.append(found)
                plain[found.line] = True
            rest = ~ok
            rest[0] = False  # the line the layout came from is not plain: the line parser's
            line, matrix, classes = line[rest], matrix[rest], classes[rest]
    arrays, line_of = _join_plain(parts)
    return CandumpBlock(arrays, line_of, np.flatnonzero(~plain), starts, ends)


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

    # -- candump -l in columns ------------------------------------------------------------------

    def read_arrays(self, chunk_size: int = 65536) -> Iterator[FrameArrays]:
        """
        Yield the frames as FrameArrays of ``chunk_size`` rows (the last fewer).

        candump ``-l`` logs are parsed in columns, ``CHUNK_BYTES`` of lines at a time
        (:func:`parse_candump_block`); the lines that are not plain go through
        :func:`parse_candump_line`. The same frames, order, counters (``malformed``, with line
        numbers), line bound and errors as iterating. Other formats: packed frames.
        """
        if chunk_size < 1:
            raise InputError(f'{self.path}: chunk_size must be at least 1, not {chunk_size}')
        if self.format != 'candump':
            return super().read_arrays(chunk_size)
        return self._candump_arrays(chunk_size)

    def _candump_arrays(self, chunk_size: int) -> Iterator[FrameArrays]:
        self.frames = self.malformed = 0
        self.malformed_examples = []
        pending: list[FrameArrays] = []
        held = 0
        lineno = 0
        blocks = self._line_blocks()
        while True:
            try:
                block = next(blocks, None)
            except InputError:  # unreadable past here: the frames before it, then the error
                if held:
                    yield FrameArrays.concatenate(pending)
                raise
            if block is None:
                break
            arrays, error, block_lines = self._block_arrays(block, lineno)
            lineno += block_lines
            if len(arrays):
                pending.append(arrays)
                held += len(arrays)
                self.frames += len(arrays)
            if held >= chunk_size or error is not None:
                whole = FrameArrays.concatenate(pending)
                cut = len(whole) if error is not None else len(whole) // chunk_size * chunk_size
                for i in range(0, cut, chunk_size):
                    yield whole.take(slice(i, min(i + chunk_size, cut)))
                pending = [whole.take(slice(cut, None))]
                held = len(pending[0])
            if error is not None:
                raise error
        if held:
            yield FrameArrays.concatenate(pending)
        self._finish()

    def _block_arrays(self, block: bytes,
                      lineno: int) -> tuple[FrameArrays, Optional[InputError], int]:
        """
        Return ``(frames, strict error, lines)`` of one block (line ``lineno`` + 1 first).

        With ``strict``, the error of the first malformed line comes back with the frames of
        the lines before it (raised by the caller after yielding them).
        """
        parsed = parse_candump_block(block)
        arrays = parsed.arrays
        if not parsed.other.size:
            return arrays, None, len(parsed.ends)
        frames: list[CanFrame] = []
        lines: list[int] = []
        error: Optional[InputError] = None
        stop = len(parsed.ends)
        starts, ends = parsed.starts.tolist(), parsed.ends.tolist()
        for i in parsed.other.tolist():
            text = block[starts[i]:ends[i]].decode('utf-8', 'replace')
            try:
                if len(text) >= MAX_LINE:
                    self._bad_line(lineno + i + 1, f'line of {MAX_LINE} characters or more '
                                                   '(skipped unread)')
                    continue
                try:
                    frames.append(parse_candump_line(text))
                    lines.append(i)
                except (ValueError, IndexError) as err:
                    if text.strip():
                        self._bad_line(lineno + i + 1, str(err))
            except InputError as err:
                error, stop = err, i
                break
        line = parsed.line
        if frames:
            arrays = FrameArrays.concatenate([arrays, FrameArrays.from_frames(frames)])
            line = np.concatenate([line, np.array(lines, np.intp)])
            order = np.argsort(line, kind='stable')
            arrays, line = arrays.take(order), line[order]
        if error is not None:
            arrays = arrays.take(line < stop)
        return arrays, error, len(parsed.ends)

    def _line_blocks(self) -> Iterator[bytes]:
        """
        Yield the file as blocks of whole lines, each ending in a newline (LF).

        CR LF and a lone CR end lines too, as text mode reads them (universal newlines). A
        line without its newline after ``_LONG_BYTES`` is dropped as it is read and stands as
        a line of MAX_LINE ``x`` (counted as too long where it was). A read error yields the
        whole lines before it, then raises InputError.
        """
        _, gz = _suffixes(self.path)
        try:
            f: io.BufferedIOBase = gzip.open(self.path, 'rb') if gz else open(self.path, 'rb')
        except OSError as err:
            raise InputError(f'{self.path}: cannot read: {err}') from None
        carry = b''
        skipping = False
        with f:
            while True:
                piece, failure = _read_piece(f, gz)
                data = carry + piece
                cr = b''
                if data.endswith(b'\r') and piece:
                    data, cr = data[:-1], b'\r'  # may be the first half of \r\n
                if b'\r' in data:
                    data = data.replace(b'\r\n', b'\n').replace(b'\r', b'\n')
                if not piece and failure is None and data and not data.endswith(b'\n'):
                    data += b'\n'  # the last line, without its newline
                if skipping:
                    nl = data.find(b'\n')
                    if nl >= 0:
                        data = b'x' * MAX_LINE + data[nl:]
                        skipping = False
                    else:
                        data = b''
                cut = data.rfind(b'\n') + 1
                if cut:
                    yield data[:cut]
                carry = data[cut:] + cr
                if failure is not None:
                    raise InputError(f'{self.path}: cannot read: {failure}') from None
                if not piece:
                    if skipping:
                        yield b'x' * MAX_LINE + b'\n'
                    return
                if len(carry) >= _LONG_BYTES:
                    skipping, carry = True, b''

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


def _read_piece(f: io.BufferedIOBase, gz: bool) -> tuple[bytes, Optional[BaseException]]:
    """
    Return the next ``CHUNK_BYTES`` (fewer at the end) of ``f`` and the error that stopped it.

    A gzip stream is read in the small pieces its decompressor gives, so a corrupt or
    truncated stream still gives the bytes before the damage (as the text reader does).
    """
    if not gz:
        try:
            return f.read(CHUNK_BYTES), None
        except OSError as err:
            return b'', err
    parts: list[bytes] = []
    size = 0
    read1 = f.read1
    try:
        while size < CHUNK_BYTES:
            part = read1(CHUNK_BYTES - size)
            if not part:
                break
            parts.append(part)
            size += len(part)
    except (OSError, EOFError) as err:
        return b''.join(parts), err
    return b''.join(parts), None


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
