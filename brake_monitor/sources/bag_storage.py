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
  overlapping chunks return None here and go through rosbags. Chunk CRCs are not checked.

Frame by frame, both storages go through one decoding loop (:func:`decode_frames`, with the
:mod:`brake_monitor.sources.frame_cdr` layouts); in columns through :func:`_gathered`. Bytes that
do not form a Frame raise struct.error / ValueError, which the reader turns into an InputError.
"""

from collections.abc import Iterable, Iterator
from operator import gt, itemgetter
from pathlib import Path
import sqlite3
import struct

from brake_monitor.frames import CanFrame, FrameArrays, new_frame
from brake_monitor.sources.frame_cdr import BE_U32, cdr_frame_arrays, channel_name, layout
from brake_monitor.sources.frame_cdr import LE_U32
import numpy as np

MCAP_MAGIC = b'\x89MCAP0\r\n'
_REC = struct.Struct('<BQ')
_MSG = struct.Struct('<HIQQ')
_CHUNK = struct.Struct('<QQQI')
_U32 = struct.Struct('<I')
_U64 = struct.Struct('<Q')
_HH = struct.Struct('<HH')
_OP_CHANNEL, _OP_MESSAGE, _OP_CHUNK, _OP_DATA_END, _OP_FOOTER = 0x04, 0x05, 0x06, 0x0F, 0x02


def storage_files(path):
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


# --- sqlite3 ---------------------------------------------------------------------------------

def _sqlite_cursors(files, topic):
    """Yield, per file, a cursor over ``(log_time_ns, cdr_bytes)`` of ``topic`` in order."""
    for file in files:
        con = sqlite3.connect(Path(file).resolve().as_uri() + '?mode=ro', uri=True)
        try:
            ids = [row[0] for row in con.execute('SELECT id FROM topics WHERE name = ?',
                                                 (topic,))]
            if not ids:
                continue
            marks = ','.join('?' * len(ids))
            yield con.execute(f'SELECT timestamp, data FROM messages WHERE topic_id IN '
                              f'({marks}) ORDER BY timestamp', ids)
        finally:
            con.close()


def sqlite_frames(files: list[Path], topic: str, use_log: bool) -> Iterator[CanFrame]:
    """Yield the CanFrames of ``topic`` from rosbag2 sqlite3 files, in log-time order."""
    for cursor in _sqlite_cursors(files, topic):
        yield from decode_frames(cursor, use_log)


def decode_frames(messages: Iterable[tuple[int, bytes]], use_log: bool) -> Iterator[CanFrame]:
    """
    Yield the CanFrame of each ``(log_time_ns, cdr)`` Frame message (bytes or memoryview).

    Time: the header stamp, or the log time when ``use_log`` or the stamp is zero. The layout
    (Struct) of the previous message is tried first and kept while byte order and frame_id
    length stay the same. Raises struct.error / ValueError for bytes that are not a Frame.
    """
    unpack = None
    slen = endian = -1
    names = {}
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

def _decompress(data, compression, size):
    if not compression:
        return data
    if compression == 'zstd':
        import zstandard
        return zstandard.ZstdDecompressor().decompress(bytes(data), max_output_size=size)
    if compression == 'lz4':
        import lz4.frame
        return lz4.frame.decompress(bytes(data))
    raise ValueError(f'unknown MCAP chunk compression {compression!r}')


def _top_level(f):
    """Yield ``(opcode, content)`` of the top-level records (chunk contents read whole)."""
    if f.read(8) != MCAP_MAGIC:
        raise ValueError('not an MCAP file (bad magic)')
    while True:
        head = f.read(9)
        if len(head) < 9:
            raise ValueError('MCAP file ends inside a record (truncated)')
        op, size = _REC.unpack(head)
        if op in (_OP_DATA_END, _OP_FOOTER):
            return
        if op in (_OP_CHUNK, _OP_MESSAGE, _OP_CHANNEL):
            content = f.read(size)
            if len(content) < size:
                raise ValueError('MCAP file ends inside a record (truncated)')
            yield op, memoryview(content)
        else:
            f.seek(size, 1)


def mcap_in_order(file):
    """Return True when the chunks' time ranges do not overlap and follow each other."""
    previous_end = -1
    with open(file, 'rb') as f:
        if f.read(8) != MCAP_MAGIC:
            return False
        while True:
            head = f.read(9)
            if len(head) < 9:
                return False
            op, size = _REC.unpack(head)
            if op in (_OP_DATA_END, _OP_FOOTER):
                return True
            if op == _OP_CHUNK:
                start, end = struct.unpack('<QQ', f.read(16))
                if start < previous_end:
                    return False
                previous_end = end
                f.seek(size - 16, 1)
            else:
                f.seek(size, 1)


def _chunk_records(content):
    """Return the (decompressed) records of a chunk record's content."""
    _, _, usize, _ = _CHUNK.unpack_from(content, 0)
    clen = _U32.unpack_from(content, 28)[0]
    compression = bytes(content[32:32 + clen]).decode()
    off = 32 + clen
    rlen = _U64.unpack_from(content, off)[0]
    records = content[off + 8:off + 8 + rlen]
    if len(records) < rlen:
        raise ValueError('MCAP chunk shorter than its header says')
    return memoryview(_decompress(records, compression, usize))


def mcap_frames(files, topic, use_log):
    """Yield the CanFrames of ``topic`` from MCAP files (see module docstring for order)."""
    for file in files:
        wanted = set()
        with open(file, 'rb') as f:
            for op, content in _top_level(f):
                if op == _OP_CHUNK:
                    buf = _chunk_records(content)
                else:  # a record outside chunks: parse it as a one-record buffer
                    buf = memoryview(bytes((op,)) + _U64.pack(len(content)) + bytes(content))
                frames, error = _frames_in(buf, wanted, topic, use_log)
                yield from frames
                if error is not None:  # after the good frames, so the count names the bad one
                    raise error


def _channel_topic(buf, body):
    tlen = _U32.unpack_from(buf, body + 4)[0]
    return _HH.unpack_from(buf, body)[0], bytes(buf[body + 8:body + 8 + tlen]).decode()


def _frames_in(buf, wanted, topic, use_log):
    """
    Return ``(frames, error)``: the CanFrames of the Message records in ``buf``.

    Sorted by log time; ``error`` is the exception that stopped the parse (None at the end).
    """
    logs, messages, error = _frame_messages(buf, wanted, topic)
    out = []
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


def _frame_messages(buf, wanted, topic):
    """
    Return ``(log_times_ns, cdr_bytes, error)`` of the wanted Message records in ``buf``.

    Notes the channels of ``topic`` in ``wanted``; ``error`` is the exception that stopped
    the walk (the lists hold the records before it), or None.
    """
    logs, views = [], []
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
        return logs, views, err
    return logs, views, None


# --- columnar reading (FrameArrays): many frames per numpy call ------------------------------

def sqlite_arrays(files, topic, use_log, chunk_size):
    """
    Yield ``(FrameArrays, error)`` of ``topic`` from rosbag2 sqlite3 files, in order.

    Rows are fetched ``chunk_size`` at a time and decoded together. ``error`` is None, or the
    exception for the first message that is not a Frame (the arrays then end before it, and
    nothing follows).
    """
    for cursor in _sqlite_cursors(files, topic):
        while True:
            rows = cursor.fetchmany(chunk_size)
            if not rows:
                break
            arrays, error = _blob_arrays(rows, use_log)
            yield arrays, error
            if error is not None:
                return


def _blob_arrays(rows, use_log):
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


def _gathered(u, starts, sizes, log_ns, use_log):
    """Return ``(FrameArrays, bad)`` of messages at ``starts`` in buffer ``u`` (any sizes)."""
    if sizes.min() == sizes.max():
        return cdr_frame_arrays(_rows(u, starts, int(sizes[0])), log_ns, use_log)
    parts, order, bad = [], [], None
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


def mcap_arrays(files, topic, use_log):
    """
    Yield ``(FrameArrays, error)`` of ``topic`` from MCAP files, one item per chunk.

    Same order as :func:`mcap_frames` (chunk by chunk, sorted by log time inside a chunk).
    Message records are located by a scan that jumps over runs of equal-sized records with
    numpy; the Frames are decoded column-wise. ``error`` (after the good frames of a chunk)
    ends the file.
    """
    for file in files:
        wanted = set()
        pending = bytearray()  # records outside chunks, parsed together
        with open(file, 'rb') as f:
            for op, content in _top_level(f):
                if op != _OP_CHUNK:
                    pending += bytes((op,)) + _U64.pack(len(content)) + bytes(content)
                    continue
                if pending:
                    arrays, error = _chunk_arrays(memoryview(bytes(pending)), wanted, topic,
                                                  use_log)
                    pending = bytearray()
                    yield arrays, error
                    if error is not None:
                        return
                arrays, error = _chunk_arrays(_chunk_records(content), wanted, topic,
                                              use_log)
                yield arrays, error
                if error is not None:
                    return
            if pending:
                yield _chunk_arrays(memoryview(bytes(pending)), wanted, topic, use_log)


_RUN_MIN = 16  # equal records needed before a run is taken with numpy
_WALK = 256  # records walked one by one after a failed run check


def _scan(buf, u, wanted, topic):
    """
    Return ``(starts, sizes, log_ns, error)`` of the wanted Message records in ``buf``.

    ``starts`` / ``sizes``: offsets and lengths of the CDR bytes; ``error`` stops the scan
    (the arrays hold the records before it). The walk notes only where Message records
    start; runs of records with the same 9-byte head (one topic recorded back to back) are
    checked and jumped over with numpy; channel, log time and size are then read with numpy.
    """
    offs = []
    runs = []  # (first record, stride, count)
    end = len(buf)
    off = 0
    rec = _REC.unpack_from
    append = offs.append
    walk = 0
    error = None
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
        error = err
    pos = np.array(offs, np.int64)
    if runs:
        parts, last = [], 0
        for at, first, stride, k in runs:
            parts.append(pos[last:at])
            parts.append(first + stride * np.arange(k, dtype=np.int64))
            last = at
        parts.append(pos[last:])
        pos = np.concatenate(parts)
    if pos.size and pos[-1] + 31 > end:  # a last record cut inside its header
        error = error or ValueError('MCAP message record runs past the end of its chunk')
        pos = pos[pos + 31 <= end]
    if not pos.size or not wanted:
        return pos[:0], pos[:0], pos[:0], error
    size = _gather(u, pos + 1, 8, '<u8').astype(np.int64)
    if error is None and (pos + 9 + size > end).any():  # the last record, cut short
        error = ValueError('MCAP message record runs past the end of its chunk')
    keep = np.isin(_gather(u, pos + 9, 2, '<u2'), np.fromiter(wanted, np.int64, len(wanted)))
    pos, size = pos[keep], size[keep]
    short = np.flatnonzero((size < 22) | (pos + 9 + size > end))
    if short.size:
        error = error or ValueError(f'message record of {int(size[short[0]])} bytes')
        pos, size = pos[:short[0]], size[:short[0]]
    log_ns = _gather(u, pos + 15, 8, '<u8').astype(np.int64)
    return pos + 31, size - 22, log_ns, error


def _gather(u, pos, nbytes, dtype):
    """Return the ``dtype`` numbers of ``nbytes`` bytes at each of ``pos`` in ``u``."""
    return np.ascontiguousarray(_rows(u, pos, nbytes)).view(dtype)[:, 0]


def _rows(u, pos, nbytes):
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


def _run(u, off, stride, end):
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


def _chunk_arrays(buf, wanted, topic, use_log):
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
