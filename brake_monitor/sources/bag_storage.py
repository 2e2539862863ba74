# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Direct readers of the two rosbag2 storage formats for the can_msgs/msg/Frame hot path.

rosbags opens and validates the bag (metadata, topics, types, counts); the frames themselves
are then read here, several times faster than through rosbags' generic message iterator:

- sqlite3: one ``SELECT timestamp, data ... ORDER BY timestamp`` per file (read-only), the
  order rosbags uses;
- MCAP: a linear scan of the chunks (none, zstd or lz4 compression), Frame CDR decoded
  straight out of the chunk buffer. rosbags yields messages in log-time order (a heap merge
  over chunks); the scan gives the same order when chunk time ranges do not overlap (what
  recorders write), messages inside a chunk being sorted by log time if needed. Bags with
  overlapping chunks return None here and go through rosbags.

Damaged files (a logger that lost power, bit flips) are read as far as they can be, each damage
reported as one line to the reader's ``warn``: an MCAP that ends inside a record is read up to
there (the complete records of a cut chunk included, as ``mcap recover`` does); a chunk whose
records fail its CRC (``uncompressed_crc``, zlib CRC-32, where the file has one), that does not
decompress or whose records run past it is skipped (its records before the damage kept); a
data-section CRC (DataEnd) is checked when set. :func:`mcap_connections` lists the topics of a
file rosbags cannot open (no summary). sqlite3: a page that sqlite reports as corrupt ends the
file's rows there, with a warning.

Frame by frame, both storages go through one decoding loop (:func:`decode_frames`, with the
:mod:`brake_monitor.sources.frame_cdr` layouts); in columns through :func:`_gathered`. Bytes that
do not form a Frame raise struct.error / ValueError, which the reader turns into an InputError.
"""

from collections.abc import Callable, Iterable, Iterator, Sequence
from operator import gt, itemgetter
import os
from pathlib import Path
import sqlite3
import struct
from typing import Any, BinaryIO, Optional, Union
import zlib

from brake_monitor.frames import CanFrame, FrameArrays, new_frame
from brake_monitor.sources.base import one_line
from brake_monitor.sources.frame_cdr import BE_U32, cdr_frame_arrays, channel_name, layout
from brake_monitor.sources.frame_cdr import LE_U32
import numpy as np
from numpy.typing import NDArray

StrPath = Union[str, 'os.PathLike[str]']
#: CDR or MCAP bytes as read: bytes, or a view into a chunk buffer.
Buffer = Union[bytes, memoryview]
#: ``(FrameArrays, error)``: the frames decoded, and the error that stopped decoding or None.
ArraysAndError = tuple[FrameArrays, Optional[Exception]]
#: Where the readers report damage they read past: one line each.
Warn = Callable[[str], None]

MCAP_MAGIC = b'\x89MCAP0\r\n'
_REC = struct.Struct('<BQ')
_MSG = struct.Struct('<HIQQ')
_CHUNK = struct.Struct('<QQQI')
_U32 = struct.Struct('<I')
_U64 = struct.Struct('<Q')
_HH = struct.Struct('<HH')
_OP_CHANNEL, _OP_MESSAGE, _OP_CHUNK, _OP_DATA_END, _OP_FOOTER = 0x04, 0x05, 0x06, 0x0F, 0x02


def storage_files(path: StrPath) -> Optional[tuple[str, list[Path]]]:
    """
    Return ``(storage_id, files)`` for a bag path, or None when rosbags must handle it.

    None for bags with file or message compression (rosbags decompresses those).
    """
    path = Path(path)
    if path.is_file():
        return ('mcap' if path.suffix == '.mcap' else 'sqlite3'), [path]
    meta = path / 'metadata.yaml'
    if not meta.exists():
        files = sorted(p for p in path.iterdir() if p.suffix in ('.mcap', '.db3'))
        return ('mcap' if files[0].suffix == '.mcap' else 'sqlite3'), files
    import yaml
    info = yaml.safe_load(meta.read_text())['rosbag2_bagfile_information']
    mode = str(info.get('compression_mode', '') or '').lower()
    if mode not in ('', 'none'):
        return None
    files = [path / Path(p).name for p in info['relative_file_paths']]
    return info['storage_identifier'], files


class McapDamage(ValueError):
    """A damaged part of an MCAP file: reading warns and goes on past it (or stops there)."""


def _ignore(message: str) -> None:
    """Drop a warning (the default of the readers' ``warn``)."""


# --- sqlite3 ---------------------------------------------------------------------------------

def _sqlite_connect(file: StrPath, recover: bool) -> sqlite3.Connection:
    """Open a rosbag2 sqlite3 file read-only; ``recover``: ignore a damaged schema."""
    con = sqlite3.connect(Path(file).resolve().as_uri() + '?mode=ro', uri=True)
    if recover:  # read the tables of a truncated file (not written: the file is read-only)
        con.execute('PRAGMA writable_schema=ON')
    return con


def _sqlite_cursors(files: Iterable[StrPath], topic: str, warn: Optional[Warn] = None,
                    recover: bool = False) -> Iterator[tuple[StrPath, sqlite3.Cursor]]:
    """
    Yield, per file, ``(file, cursor)`` over ``(log_time_ns, cdr_bytes)`` of ``topic`` in order.

    ``recover`` (a damaged file): rows in insertion order (the timestamp index may be lost);
    a file whose tables cannot be read at all is warned and skipped.
    """
    order = 'id' if recover else 'timestamp'
    for file in files:
        con = _sqlite_connect(file, recover)
        try:
            try:
                ids = [row[0] for row in con.execute('SELECT id FROM topics WHERE name = ?',
                                                     (topic,))]
            except sqlite3.DatabaseError as err:
                if warn is None:
                    raise
                warn(f'unreadable sqlite3 file {Path(file).name} skipped: {one_line(err)}')
                continue
            if not ids:
                continue
            marks = ','.join('?' * len(ids))
            yield file, con.execute(f'SELECT timestamp, data FROM messages WHERE topic_id IN '
                                    f'({marks}) ORDER BY {order}', ids)
        finally:
            con.close()


def sqlite_connections(file: StrPath) -> dict[str, str]:
    """Return ``{topic: message type}`` of a damaged rosbag2 sqlite3 file, or raise."""
    con = _sqlite_connect(file, True)
    try:
        return dict(con.execute('SELECT name, type FROM topics').fetchall())
    finally:
        con.close()


def _sqlite_damage(file: StrPath, err: Exception, warn: Warn) -> None:
    """Warn that a sqlite3 file stops being readable (damaged page)."""
    warn(f'sqlite3 reports damage in {Path(file).name} ({one_line(err)}); the rows after '
         'it skipped')


def sqlite_frames(files: list[Path], topic: str, use_log: bool,
                  warn: Callable[[str], None] = _ignore,
                  recover: bool = False) -> Iterator[CanFrame]:
    """
    Yield the CanFrames of ``topic`` from rosbag2 sqlite3 files, in log-time order.

    A page sqlite reports as damaged ends the file's rows there (``warn``); ``recover``: the
    file could not be opened as a bag (see :func:`_sqlite_cursors`).
    """
    for file, cursor in _sqlite_cursors(files, topic, warn, recover):
        try:
            yield from decode_frames(cursor, use_log)
        except sqlite3.DatabaseError as err:
            _sqlite_damage(file, err, warn)


def decode_frames(messages: Iterable[tuple[int, Buffer]], use_log: bool) -> Iterator[CanFrame]:
    """
    Yield the CanFrame of each ``(log_time_ns, cdr)`` Frame message (bytes or memoryview).

    Time: the header stamp, or the log time when ``use_log`` or the stamp is zero. The layout
    (Struct) of the previous message is tried first and kept while byte order and frame_id
    length stay the same. Raises struct.error / ValueError for bytes that are not a Frame.
    """
    # None until the first message: calling it raises the TypeError that picks a layout
    unpack: Callable[[Buffer, int], tuple[Any, ...]] = None  # type: ignore[assignment]
    slen = endian = -1
    names: dict[bytes, str] = {}
    for t, raw in messages:
        try:
            f = unpack(raw, 4)
            ok = f[2] == slen and raw[1] == endian
        except (TypeError, struct.error):  # the first message, or one too short for the layout
            ok = False
        if not ok:
            endian = raw[1]
            slen = (LE_U32 if endian & 1 else BE_U32).unpack_from(raw, 12)[0]
            lay = layout(endian & 1, slen)
            if len(raw) < lay.size + 4:
                raise ValueError(f'message of {len(raw)} bytes is too short for a Frame')
            unpack = lay.unpack_from
            f = unpack(raw, 4)
        sec, nsec, _, fid, cid, rtr, ext, err, dlc, data = f
        chan = names.get(fid)
        if chan is None:
            chan = names[fid] = channel_name(fid)
        if use_log or not (sec or nsec):
            stamp = t / 1e9
        else:
            stamp = (sec * 1_000_000_000 + nsec) / 1e9
        if rtr:
            data = b''
        elif dlc < 8:
            data = data[:dlc]
        yield new_frame(CanFrame, (stamp, cid, ext != 0, data, dlc, err != 0, rtr != 0, chan,
                                   False))


# --- MCAP ------------------------------------------------------------------------------------

def _decompress(data: Buffer, compression: str, size: int, partial: bool = False) -> Buffer:
    """
    Return the records of a chunk; ``partial``: the chunk was cut short, give what decodes.

    Raises McapDamage when the data do not decompress.
    """
    if not compression:
        return data
    try:
        if compression == 'zstd':
            import zstandard
            if partial:
                return zstandard.ZstdDecompressor().decompressobj().decompress(bytes(data))
            return zstandard.ZstdDecompressor().decompress(bytes(data), max_output_size=size)
        if compression == 'lz4':
            import lz4.frame
            if partial:
                return lz4.frame.LZ4FrameDecompressor().decompress(bytes(data))
            return lz4.frame.decompress(bytes(data))
    except Exception as err:  # zstandard.ZstdError, lz4's RuntimeError
        raise McapDamage(f'chunk does not decompress ({compression}): {one_line(err)}') from None
    raise ValueError(f'unknown MCAP chunk compression {compression!r}')


def _top_level(f: BinaryIO,
               warn: Warn = _ignore) -> Iterator[tuple[int, memoryview, int, bool]]:
    """
    Yield ``(opcode, content, offset, cut)`` of the top-level records (chunk contents whole).

    A file that ends inside a record (a logger that lost power) ends the records with a
    warning naming where, as ``mcap recover`` does; a chunk cut short is yielded with
    ``cut`` True (its complete records are still read). The data-section CRC of the DataEnd
    record is checked when the file has one (non-zero).
    """
    if f.read(8) != MCAP_MAGIC:
        raise ValueError('not an MCAP file (bad magic)')
    total = os.fstat(f.fileno()).st_size
    while True:
        off = f.tell()
        head = f.read(9)
        if not head:
            warn(f'MCAP ends at byte {off:,} without its data-end record (truncated); '
                 'read up to there')
            return
        if len(head) < 9:
            warn(f'MCAP ends inside a record header at byte {off:,} of {total:,} (truncated); '
                 'read up to there')
            return
        op, size = _REC.unpack(head)
        if op == _OP_DATA_END:
            _check_data_crc(f, off, warn)
            return
        if op == _OP_FOOTER:
            return
        cut = off + 9 + size > total
        if cut:
            warn(f'MCAP ends inside a {_OP_NAMES.get(op, f"0x{op:02x}")} record at byte '
                 f'{off:,} of {total:,} ({total - off - 9:,} of its {size:,} bytes present, '
                 'truncated); read up to there')
        if op in (_OP_CHUNK, _OP_MESSAGE, _OP_CHANNEL):
            if cut and op != _OP_CHUNK:
                return
            yield op, memoryview(f.read(size)), off, cut
        elif not cut:
            f.seek(size, 1)
        if cut:
            return


def _check_data_crc(f: BinaryIO, off: int, warn: Warn) -> None:
    """Check the DataEnd record's data-section CRC (CRC-32 of the bytes before it), if set."""
    head = f.read(4)
    stored = _U32.unpack(head)[0] if len(head) == 4 else 0
    if not stored:
        return
    f.seek(0)
    crc = 0
    left = off
    while left > 0:
        block = f.read(min(left, 1 << 20))
        if not block:
            break
        crc = zlib.crc32(block, crc)
        left -= len(block)
    if crc != stored:
        warn(f'MCAP data-section CRC mismatch (stored {stored:08x}, computed {crc:08x}): '
             'the file is damaged; frames of chunks that passed their own CRC were read')


def mcap_in_order(file: StrPath) -> bool:
    """
    Return True when the chunks' time ranges do not overlap and follow each other.

    A truncated file is judged by the chunks before the damage.
    """
    previous_end = -1
    with open(file, 'rb') as f:
        if f.read(8) != MCAP_MAGIC:
            return False
        while True:
            head = f.read(9)
            if len(head) < 9:
                return True
            op, size = _REC.unpack(head)
            if op in (_OP_DATA_END, _OP_FOOTER):
                return True
            if op == _OP_CHUNK:
                times = f.read(16)
                if len(times) < 16:
                    return True
                start, end = struct.unpack('<QQ', times)
                if start < previous_end:
                    return False
                previous_end = end
                f.seek(size - 16, 1)
            else:
                f.seek(size, 1)


def _chunk_records(content: memoryview, cut: bool = False) -> memoryview:
    """
    Return the (decompressed) records of a chunk record's content.

    Raises McapDamage for a chunk that does not decompress, or whose records fail the chunk's
    CRC (``uncompressed_crc``, when the file has one). ``cut``: the chunk was truncated.
    """
    try:
        _, _, usize, crc = _CHUNK.unpack_from(content, 0)
        clen = _U32.unpack_from(content, 28)[0]
        compression = bytes(content[32:32 + clen]).decode()
        off = 32 + clen
        rlen = _U64.unpack_from(content, off)[0]
    except (struct.error, UnicodeDecodeError) as err:
        raise McapDamage(f'chunk header unreadable: {one_line(err)}') from None
    records = content[off + 8:off + 8 + rlen]
    if len(records) < rlen and not cut:
        raise McapDamage('chunk shorter than its header says')
    out = _decompress(records, compression, usize, partial=cut)
    if crc and not cut and zlib.crc32(out) != crc:
        raise McapDamage(f'chunk CRC mismatch (stored {crc:08x}, computed '
                         f'{zlib.crc32(out):08x})')
    return memoryview(out)


def _records_of(op: int, content: memoryview, off: int, cut: bool,
                warn: Warn) -> Optional[memoryview]:
    """Return the record buffer of a top-level record, or None for a chunk skipped (warned)."""
    if op != _OP_CHUNK:  # a record outside chunks: parse it as a one-record buffer
        return memoryview(bytes((op,)) + _U64.pack(len(content)) + bytes(content))
    try:
        return _chunk_records(content, cut)
    except McapDamage as err:
        warn(f'MCAP chunk at byte {off:,} skipped: {err}')
        return None


def _damage_in_chunk(error: Optional[Exception], off: int, cut: bool,
                     warn: Warn) -> Optional[Exception]:
    """
    Return ``error`` unless it is chunk damage, which is warned (the chunk's rest skipped).

    ``cut``: the chunk was truncated (warned already), so its records end early anyway.
    """
    if isinstance(error, McapDamage):
        if not cut:
            warn(f'MCAP chunk at byte {off:,} damaged, its records after the damage skipped: '
                 f'{error}')
        return None
    return error


def _wanted_channels(f: BinaryIO, topic: str) -> set[int]:
    """
    Check the MCAP magic of ``f`` (ValueError) and return its summary's channel ids of ``topic``.

    ``f`` is left at its start, for :func:`_top_level`.
    """
    if f.read(8) != MCAP_MAGIC:
        raise ValueError('not an MCAP file (bad magic)')
    wanted = _summary_channels(f, topic)
    f.seek(0)
    return wanted


def _summary_channels(f: BinaryIO, topic: str) -> set[int]:
    """
    Return the ids of the channels of ``topic`` listed in the summary section (none: empty).

    So that messages after a damaged chunk that held the channel record are still found.
    """
    try:
        total = os.fstat(f.fileno()).st_size
        if total < 8 + 29 + 8:
            return set()
        f.seek(total - 8 - 29)
        tail = f.read(29 + 8)
        op, size = _REC.unpack_from(tail, 0)
        if op != _OP_FOOTER or size != 20 or tail[29:] != MCAP_MAGIC:
            return set()
        start, offsets = struct.unpack_from('<QQ', tail, 9)
        end = offsets or total - 8 - 29
        if not 8 <= start < end <= total:
            return set()
        f.seek(start)
        buf = memoryview(f.read(end - start))
        schemas: dict[int, str] = {}
        channels: dict[int, tuple[str, int]] = {}
        _note_connections(buf, schemas, channels)
        return {cid for cid, (name, _) in channels.items() if name == topic}
    finally:
        f.seek(8)


def mcap_frames(files: Iterable[StrPath], topic: str, use_log: bool,
                warn: Warn = _ignore) -> Iterator[CanFrame]:
    """
    Yield the CanFrames of ``topic`` from MCAP files (see module docstring for order).

    Damage (truncation, a chunk that fails its CRC or does not decompress, records that run
    past their chunk) is reported to ``warn`` (one line each) and read past.
    """
    for file in files:
        with open(file, 'rb') as f:
            wanted = _wanted_channels(f, topic)
            for op, content, off, cut in _top_level(f, warn):
                buf = _records_of(op, content, off, cut, warn)
                if buf is None:
                    continue
                frames, error = _frames_in(buf, wanted, topic, use_log)
                yield from frames
                error = _damage_in_chunk(error, off, cut, warn)
                if error is not None:  # after the good frames, so the count names the bad one
                    raise error


_OP_NAMES = {0x03: 'schema', _OP_CHANNEL: 'channel', _OP_MESSAGE: 'message', _OP_CHUNK: 'chunk',
             0x07: 'message index', 0x08: 'chunk index', 0x09: 'attachment',
             0x0C: 'metadata'}
_OP_SCHEMA = 0x03


def mcap_connections(file: StrPath, warn: Warn = _ignore) -> dict[str, str]:
    """
    Return ``{topic: message type}`` of an MCAP file read without its summary (damaged).

    From the schema and channel records of the data section (inside chunks and out).
    """
    schemas: dict[int, str] = {}
    channels: dict[int, tuple[str, int]] = {}
    with open(file, 'rb') as f:
        for op, content, off, cut in _top_level(f, warn):
            buf = _records_of(op, content, off, cut, _ignore)
            if buf is None:
                continue
            _note_connections(buf, schemas, channels)
    return {topic: schemas.get(sid, '?') for topic, sid in channels.values()}


def _note_connections(buf: memoryview, schemas: dict[int, str],
                      channels: dict[int, tuple[str, int]]) -> None:
    """Add the schema names and channel ``(topic, schema id)`` of the records in ``buf``."""
    off, end = 0, len(buf)
    try:
        while off + 9 <= end:
            op, size = _REC.unpack_from(buf, off)
            body = off + 9
            if op == _OP_SCHEMA:
                sid, nlen = _HH.unpack_from(buf, body)[0], _U32.unpack_from(buf, body + 2)[0]
                schemas[sid] = bytes(buf[body + 6:body + 6 + nlen]).decode()
            elif op == _OP_CHANNEL:
                cid, topic = _channel_topic(buf, body)
                channels[cid] = (topic, _HH.unpack_from(buf, body)[1])
            off = body + size
    except (struct.error, UnicodeDecodeError):
        return


def _channel_topic(buf: Buffer, body: int) -> tuple[int, str]:
    tlen = _U32.unpack_from(buf, body + 4)[0]
    return _HH.unpack_from(buf, body)[0], bytes(buf[body + 8:body + 8 + tlen]).decode()


def _frames_in(buf: memoryview, wanted: set[int], topic: str,
               use_log: bool) -> tuple[list[CanFrame], Optional[Exception]]:
    """
    Return ``(frames, error)``: the CanFrames of the Message records in ``buf``.

    Sorted by log time; ``error`` is the exception that stopped the parse (None at the end).
    """
    logs, messages, error = _frame_messages(buf, wanted, topic)
    out: list[CanFrame] = []
    append = out.append
    try:
        for frame in decode_frames(zip(logs, messages), use_log):
            append(frame)
    except (struct.error, ValueError) as err:  # before the walk's error, if any
        error = err
        del logs[len(out):]
    if any(map(gt, logs, logs[1:])):  # C speed; sorting only when out of order
        order = sorted(range(len(out)), key=logs.__getitem__)
        out = [out[i] for i in order]
    return out, error


def _frame_messages(buf: memoryview, wanted: set[int],
                    topic: str) -> tuple[list[int], list[bytes], Optional[Exception]]:
    """
    Return ``(log_times_ns, cdr_bytes, error)`` of the wanted Message records in ``buf``.

    Notes the channels of ``topic`` in ``wanted``; ``error`` is the exception that stopped
    the walk (the lists hold the records before it), or None.
    """
    logs: list[int] = []
    views: list[bytes] = []
    end = len(buf)
    off = 0
    rec, msg = _REC.unpack_from, _MSG.unpack_from
    data = bytes(buf)  # slices of bytes are cheap copies the garbage collector ignores
    try:
        while off < end:
            op, size = rec(buf, off)
            body = off + 9
            off = body + size
            if op == _OP_MESSAGE:
                cid, _, t, _ = msg(buf, body)
                if cid not in wanted:
                    continue
                if off > end:
                    raise ValueError(f'message of {size - 22} bytes is too short for a Frame')
                logs.append(t)
                views.append(data[body + 22:off])
            elif op == _OP_CHANNEL:
                cid, name = _channel_topic(buf, body)
                if name == topic:
                    wanted.add(cid)
    except (struct.error, ValueError, UnicodeDecodeError) as err:
        return logs, views, McapDamage(one_line(err))
    return logs, views, None


# --- columnar reading (FrameArrays): many frames per numpy call ------------------------------

def sqlite_arrays(files: Iterable[StrPath], topic: str, use_log: bool, chunk_size: int,
                  warn: Warn = _ignore, recover: bool = False) -> Iterator[ArraysAndError]:
    """
    Yield ``(FrameArrays, error)`` of ``topic`` from rosbag2 sqlite3 files, in order.

    Rows are fetched ``chunk_size`` at a time and decoded together. ``error`` is None, or the
    exception for the first message that is not a Frame (the arrays then end before it, and
    nothing follows). Damage is warned and ends the file's rows, as in :func:`sqlite_frames`.
    """
    for file, cursor in _sqlite_cursors(files, topic, warn, recover):
        # row by row when recovering: a damaged page loses no rows before it
        fetch = _rows_until_damage(cursor, file, chunk_size, warn).fetchmany if recover else \
            cursor.fetchmany
        while True:
            try:
                rows = fetch(chunk_size)
            except sqlite3.DatabaseError as err:
                _sqlite_damage(file, err, warn)
                break
            if not rows:
                break
            arrays, error = _blob_arrays(rows, use_log)
            yield arrays, error
            if error is not None:
                return


def _blob_arrays(rows: Sequence[tuple[int, bytes]], use_log: bool) -> ArraysAndError:
    """Return ``(FrameArrays, error)`` of sqlite ``(log_time_ns, cdr)`` rows (one query page)."""
    n = len(rows)
    log_ns = np.fromiter(map(_FIRST, rows), dtype=np.int64, count=n)
    blobs = list(map(_SECOND, rows))
    sizes = np.fromiter(map(len, blobs), dtype=np.int64, count=n)
    joined = np.frombuffer(b''.join(blobs), np.uint8)
    if sizes.min() == sizes.max():
        arrays, bad = cdr_frame_arrays(joined.reshape(n, int(sizes[0])), log_ns, use_log)
    else:
        starts = np.cumsum(sizes) - sizes
        arrays, bad = _gathered(joined, starts, sizes, log_ns, use_log)
    return arrays, (None if bad is None else ValueError(
        f'message of {int(sizes[bad])} bytes is not a Frame'))


_FIRST, _SECOND = itemgetter(0), itemgetter(1)


class _rows_until_damage:  # noqa: N801 - stands in for a sqlite3 cursor
    """A cursor's rows fetched one by one up to a damaged page (warned), with ``fetchmany``."""

    def __init__(self, cursor: sqlite3.Cursor, file: StrPath, chunk_size: int,
                 warn: Warn) -> None:
        self._rows: Iterator[Any] = iter(cursor)
        self._file, self._warn = file, warn

    def fetchmany(self, size: int) -> list[Any]:
        """Return up to ``size`` rows; fewer at the damage, then none."""
        rows: list[Any] = []
        try:
            for row in self._rows:
                rows.append(row)
                if len(rows) >= size:
                    break
        except sqlite3.DatabaseError as err:
            _sqlite_damage(self._file, err, self._warn)
            self._rows = iter(())
        return rows


def _gathered(u: NDArray[np.uint8], starts: NDArray[np.int64], sizes: NDArray[np.int64],
              log_ns: NDArray[np.int64], use_log: bool) -> tuple[FrameArrays, Optional[int]]:
    """Return ``(FrameArrays, bad)`` of messages at ``starts`` in buffer ``u`` (any sizes)."""
    if sizes.min() == sizes.max():
        return cdr_frame_arrays(_rows(u, starts, int(sizes[0])), log_ns, use_log)
    parts: list[FrameArrays] = []
    order: list[NDArray[np.intp]] = []
    bad: Optional[int] = None
    for size in np.unique(sizes).tolist():
        idx = np.flatnonzero(sizes == size)
        rows = _rows(u, starts[idx], size)
        arrays, bad_here = cdr_frame_arrays(rows, log_ns[idx], use_log)
        if bad_here is not None:
            bad = int(idx[bad_here]) if bad is None else min(bad, int(idx[bad_here]))
        parts.append(arrays)
        order.append(idx[:len(arrays)])
    merged = FrameArrays.concatenate(parts)
    merged = merged.take(np.argsort(np.concatenate(order), kind='stable'))
    if bad is not None:  # keep only the messages before the first bad one
        merged = merged.take(slice(0, int(np.count_nonzero(np.concatenate(order) < bad))))
    return merged, bad


def mcap_arrays(files: Iterable[StrPath], topic: str, use_log: bool,
                warn: Warn = _ignore) -> Iterator[ArraysAndError]:
    """
    Yield ``(FrameArrays, error)`` of ``topic`` from MCAP files, one item per chunk.

    Same order as :func:`mcap_frames` (chunk by chunk, sorted by log time inside a chunk).
    Message records are located by a scan that jumps over runs of equal-sized records with
    numpy; the Frames are decoded column-wise. ``error`` (after the good frames of a chunk)
    ends the file. Damage is warned and read past, as in :func:`mcap_frames`.
    """
    for file in files:
        pending = bytearray()  # records outside chunks, parsed together
        pending_at = 0
        with open(file, 'rb') as f:
            wanted = _wanted_channels(f, topic)
            for op, content, off, cut in _top_level(f, warn):
                if op != _OP_CHUNK:
                    if not pending:
                        pending_at = off
                    pending += bytes((op,)) + _U64.pack(len(content)) + bytes(content)
                    continue
                if pending:
                    arrays, error = _chunk_arrays(memoryview(bytes(pending)), wanted, topic,
                                                  use_log)
                    pending = bytearray()
                    error = _damage_in_chunk(error, pending_at, False, warn)
                    yield arrays, error
                    if error is not None:
                        return
                buf = _records_of(op, content, off, cut, warn)
                if buf is None:
                    continue
                arrays, error = _chunk_arrays(buf, wanted, topic, use_log)
                error = _damage_in_chunk(error, off, cut, warn)
                yield arrays, error
                if error is not None:
                    return
            if pending:
                arrays, error = _chunk_arrays(memoryview(bytes(pending)), wanted, topic,
                                              use_log)
                yield arrays, _damage_in_chunk(error, pending_at, False, warn)


_RUN_MIN = 16  # equal records needed before a run is taken with numpy
_WALK = 256  # records walked one by one after a failed run check


def _scan(buf: memoryview, u: NDArray[np.uint8], wanted: set[int], topic: str
          ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64], Optional[Exception]]:
    """
    Return ``(starts, sizes, log_ns, error)`` of the wanted Message records in ``buf``.

    ``starts`` / ``sizes``: offsets and lengths of the CDR bytes; ``error`` stops the scan
    (the arrays hold the records before it). The walk notes only where Message records
    start; runs of records with the same 9-byte head (one topic recorded back to back) are
    checked and jumped over with numpy; channel, log time and size are then read with numpy.
    """
    offs: list[int] = []
    runs: list[tuple[int, int, int, int]] = []  # (at, first record, stride, count)
    end = len(buf)
    off = 0
    rec = _REC.unpack_from
    append = offs.append
    walk = 0
    error: Optional[Exception] = None
    try:
        while off < end:
            op, size = rec(buf, off)
            if op == _OP_MESSAGE:
                if not walk:
                    k = _run(u, off, size + 9, end)
                    if k:
                        runs.append((len(offs), off, size + 9, k))
                        off += k * (size + 9)
                        continue
                    walk = _WALK
                walk -= 1
                append(off)
            elif op == _OP_CHANNEL:
                cid, name = _channel_topic(buf, off + 9)
                if name == topic:
                    wanted.add(cid)
            off += 9 + size
        if off > end:
            raise ValueError('MCAP record runs past the end of its chunk')
    except (struct.error, ValueError, UnicodeDecodeError) as err:
        error = McapDamage(one_line(err))
    pos = np.array(offs, np.int64)
    if runs:
        parts: list[NDArray[np.int64]] = []
        last = 0
        for at, first, stride, k in runs:
            parts.append(pos[last:at])
            parts.append(first + stride * np.arange(k, dtype=np.int64))
            last = at
        parts.append(pos[last:])
        pos = np.concatenate(parts)
    if pos.size and pos[-1] + 31 > end:  # a last record cut inside its header
        error = error or McapDamage('MCAP message record runs past the end of its chunk')
        pos = pos[pos + 31 <= end]
    if not pos.size or not wanted:
        return pos[:0], pos[:0], pos[:0], error
    size = _gather(u, pos + 1, 8, '<u8').astype(np.int64)
    if error is None and (pos + 9 + size > end).any():  # the last record, cut short
        error = McapDamage('MCAP message record runs past the end of its chunk')
    keep = np.isin(_gather(u, pos + 9, 2, '<u2'), np.fromiter(wanted, np.int64, len(wanted)))
    pos, size = pos[keep], size[keep]
    short = np.flatnonzero((size < 22) | (pos + 9 + size > end))
    if short.size:
        error = error or McapDamage(f'message record of {int(size[short[0]])} bytes')
        pos, size = pos[:short[0]], size[:short[0]]
    log_ns = _gather(u, pos + 15, 8, '<u8').astype(np.int64)
    return pos + 31, size - 22, log_ns, error


def _gather(u: NDArray[np.uint8], pos: NDArray[np.int64], nbytes: int,
            dtype: str) -> NDArray[Any]:
    """Return the ``dtype`` numbers of ``nbytes`` bytes at each of ``pos`` in ``u``."""
    return np.ascontiguousarray(_rows(u, pos, nbytes)).view(dtype)[:, 0]


def _rows(u: NDArray[np.uint8], pos: NDArray[np.int64], nbytes: int) -> NDArray[np.uint8]:
    """
    Return the ``nbytes`` bytes at each of ``pos`` in ``u`` as rows (``len(pos) x nbytes``).

    Evenly spaced positions (one topic recorded back to back) give a strided view of ``u``,
    without copying; others a gather.
    """
    if pos.size > 1:
        step = int(pos[1] - pos[0])
        if step >= nbytes and int(pos[-1] - pos[0]) == step * (pos.size - 1) and \
                (np.diff(pos) == step).all():
            return np.lib.stride_tricks.as_strided(u[int(pos[0]):], (pos.size, nbytes),
                                                   (step, 1), writeable=False)
    return u[pos[:, None] + np.arange(nbytes)]


def _run(u: NDArray[np.uint8], off: int, stride: int, end: int) -> int:
    """Return how many records from ``off`` on, ``stride`` apart, share the first's head."""
    total = (end - off) // stride
    if total < _RUN_MIN:
        return 0
    head = u[off:off + 9]
    k = 0
    window = _RUN_MIN
    while k < total:
        m = min(window, total - k)
        block = u[off + k * stride:off + (k + m) * stride].reshape(m, stride)[:, :9]
        same = (block == head).all(axis=1)
        if not same.all():
            k += int(np.argmin(same))
            break
        k += m
        window *= 4
    return k if k >= _RUN_MIN else 0


def _chunk_arrays(buf: memoryview, wanted: set[int], topic: str,
                  use_log: bool) -> ArraysAndError:
    """Return ``(FrameArrays, error)`` of the wanted messages of one chunk (log-time order)."""
    u = np.frombuffer(buf, np.uint8)
    starts, sizes, log_ns, error = _scan(buf, u, wanted, topic)
    if not starts.size:
        return FrameArrays.empty(), error
    arrays, bad = _gathered(u, starts, sizes, log_ns, use_log)
    if bad is not None:
        error = ValueError(f'message of {int(sizes[bad])} bytes is too short for a Frame')
        log_ns = log_ns[:bad]
    if log_ns.size > 1 and (log_ns[1:] < log_ns[:-1]).any():
        arrays = arrays.take(np.argsort(log_ns, kind='stable'))
    return arrays, error
