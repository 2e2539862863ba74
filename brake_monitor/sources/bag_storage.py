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

Every message is decoded with :mod:`brake_monitor.sources.frame_cdr` layouts; bytes that do not
form a Frame raise struct.error / ValueError, which the reader turns into an InputError.
"""

from operator import gt
from pathlib import Path
import sqlite3
import struct

from brake_monitor.can_frame import CanFrame
from brake_monitor.sources.frame_cdr import BE_U32, channel_name, layout, LE_U32, new_frame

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

def sqlite_rows(files, topic):
    """Yield ``(log_time_ns, cdr_bytes)`` of ``topic`` from rosbag2 sqlite3 files, in order."""
    for file in files:
        con = sqlite3.connect(Path(file).resolve().as_uri() + '?mode=ro', uri=True)
        try:
            ids = [row[0] for row in con.execute('SELECT id FROM topics WHERE name = ?',
                                                 (topic,))]
            if not ids:
                continue
            marks = ','.join('?' * len(ids))
            yield from con.execute(f'SELECT timestamp, data FROM messages WHERE topic_id IN '
                                   f'({marks}) ORDER BY timestamp', ids)
        finally:
            con.close()


def frames_from_rows(rows, use_log):
    """Yield the CanFrame of each ``(log_time_ns, cdr_bytes)``; the layout is reused."""
    lay = None
    slen = endian = -1
    names = {}
    for t, raw in rows:
        try:
            f = lay.unpack_from(raw, 4)
            ok = f[2] == slen and raw[1] == endian
        except (AttributeError, struct.error):
            ok = False
        if not ok:
            endian = raw[1]
            slen = (LE_U32 if endian & 1 else BE_U32).unpack_from(raw, 12)[0]
            lay = layout(endian & 1, slen)
            f = lay.unpack_from(raw, 4)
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
        yield new_frame(CanFrame, (stamp, cid, ext != 0, data, dlc, err != 0, rtr != 0, chan))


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
    out = []
    logs = []
    end = len(buf)
    off = 0
    rec, msg = _REC.unpack_from, _MSG.unpack_from
    error = None
    try:
        _parse(buf, off, end, rec, msg, wanted, topic, use_log, out, logs)
    except (struct.error, ValueError, UnicodeDecodeError) as err:
        error = err
    if any(map(gt, logs, logs[1:])):  # C speed; sorting only when out of order
        order = sorted(range(len(out)), key=logs.__getitem__)
        out = [out[i] for i in order]
    return out, error


def _parse(buf, off, end, rec, msg, wanted, topic, use_log, out, logs):
    lay = None
    slen = endian = -1
    names = {}
    while off < end:
        op, size = rec(buf, off)
        body = off + 9
        off = body + size
        if op == _OP_MESSAGE:
            cid, _, t, _ = msg(buf, body)
            if cid not in wanted:
                continue
            o = body + 22
            if lay is None or buf[o + 1] != endian or \
                    (LE_U32 if endian & 1 else BE_U32).unpack_from(buf, o + 12)[0] != slen:
                endian = buf[o + 1]
                slen = (LE_U32 if endian & 1 else BE_U32).unpack_from(buf, o + 12)[0]
                lay = layout(endian & 1, slen)
            if size - 22 < lay.size + 4 or off > end:
                raise ValueError(f'message of {size - 22} bytes is too short for a Frame')
            sec, nsec, _, fid, can_id, rtr, ext, err, dlc, data = lay.unpack_from(buf, o + 4)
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
            out.append(new_frame(CanFrame, (stamp, can_id, ext != 0, data, dlc, err != 0,
                                            rtr != 0, chan)))
            logs.append(t)
        elif op == _OP_CHANNEL:
            cid, name = _channel_topic(buf, body)
            if name == topic:
                wanted.add(cid)
