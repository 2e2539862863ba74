# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
CDR encoding of ``can_msgs/msg/Frame`` by hand with :mod:`struct` (the bag hot path).

Layout (XCDR1, 4-byte encapsulation header ``00 01 00 00`` little / ``00 00 00 00`` big
endian), offsets relative to the payload after that header: int32 sec, uint32 nanosec,
uint32 len(frame_id)+1, frame_id bytes with NUL, pad to 4, uint32 id, bool is_rtr,
bool is_extended, bool is_error, uint8 dlc, uint8[8] data. A whole message is one
``Struct.unpack_from`` once the frame_id length is known; the Struct is cached per length.

Many messages at once: :func:`cdr_frame_arrays` decodes a matrix of messages with one numpy
record view into :class:`FrameArrays` (columns: the bag-replay hot path, no CanFrame objects).
"""

import struct
from typing import Any, Optional

from brake_monitor.frames import CanFrame, FrameArrays, new_frame
import numpy as np
from numpy.typing import NDArray

DEFAULT_FRAME_ID = 'can'

LE_U32 = struct.Struct('<I')
BE_U32 = struct.Struct('>I')
# frame_id bytes (with NUL) -> str: each distinct frame_id is decoded once
_FRAME_IDS: dict[bytes, str] = {}
# frame_id -> (Struct, frame_id bytes) for encoding
_PACKERS: dict[str, tuple[struct.Struct, bytes]] = {}
# (little endian, len(frame_id) + 1) -> Struct of the message after its header
_LAYOUTS: dict[tuple[int, int], struct.Struct] = {}


def layout(little: int, slen: int) -> struct.Struct:
    """Return the Struct of a Frame message whose frame_id takes ``slen`` bytes (with NUL)."""
    key = (little, slen)
    found = _LAYOUTS.get(key)
    if found is None:
        if slen > 65536:
            raise ValueError(f'frame_id of {slen} bytes: not a can_msgs/msg/Frame')
        pad = -(12 + slen) & 3  # align the uint32 id to 4 (relative to the CDR payload)
        found = struct.Struct(f"{'<' if little else '>'}iII{slen}s{pad}xI4B8s")
        _LAYOUTS[key] = found
    return found


def channel_name(fid: bytes) -> str:
    """Return the frame_id text of the NUL-terminated bytes ``fid`` (cached)."""
    name = _FRAME_IDS.get(fid)
    if name is None:
        text = bytes(fid).rstrip(b'\0').decode('utf-8', 'replace')
        name = _FRAME_IDS.setdefault(bytes(fid), text)
    return name


def frame_from_fields(fields: tuple[Any, ...], log_time_ns: int) -> CanFrame:
    """Return the CanFrame of the unpacked fields; a zero header stamp takes the log time."""
    sec, nsec, _, fid, cid, rtr, ext, err, dlc, data = fields
    stamp = (sec * 1_000_000_000 + nsec) / 1e9 if (sec or nsec) else log_time_ns / 1e9
    if rtr:
        data = b''
    elif dlc < 8:
        data = data[:dlc]
    return new_frame(CanFrame, (stamp, cid, ext != 0, data, dlc, err != 0, rtr != 0,
                                channel_name(fid), False))


def decode_frame_cdr(raw: bytes, log_time_ns: int = 0) -> CanFrame:
    """
    Return the CanFrame held in the CDR bytes ``raw`` of one can_msgs/msg/Frame.

    The timestamp is the header stamp (receive time); a zero stamp falls back to the bag log
    time ``log_time_ns``. Raises struct.error / ValueError for bytes that are not a Frame.
    """
    little = raw[1] & 1
    slen = (LE_U32 if little else BE_U32).unpack_from(raw, 12)[0]
    return frame_from_fields(layout(little, slen).unpack_from(raw, 4), log_time_ns)


def _packer(frame_id: str) -> tuple[struct.Struct, bytes]:
    """Return (Struct, frame_id bytes with NUL) packing a whole Frame message (cached)."""
    found = _PACKERS.get(frame_id)
    if found is None:
        fid = frame_id.encode() + b'\0'
        found = (struct.Struct(f'<4siII{len(fid)}s{-(12 + len(fid)) & 3}xI4B8s'), fid)
        _PACKERS[frame_id] = found
    return found


def encode_frame_cdr(frame: CanFrame, frame_id: str = DEFAULT_FRAME_ID) -> bytes:
    """Return the CDR bytes of ``frame`` as a can_msgs/msg/Frame stamped with its timestamp."""
    packer, fid = _packer(frame_id)
    sec, nsec = divmod(round(frame.timestamp * 1e9), 1_000_000_000)
    data = frame.data
    dlc = frame.dlc if frame.dlc is not None else len(data)
    return packer.pack(b'\x00\x01\x00\x00', sec, nsec, len(fid), fid,
                       frame.arbitration_id & 0xFFFFFFFF, frame.is_remote, frame.is_extended,
                       frame.is_error, dlc & 0xFF, bytes(data[:8]))


def _cdr_dtype(little: int, slen: int) -> np.dtype[np.void]:
    """Return the numpy record of a Frame message (with its 4-byte header) of ``slen``."""
    pad = -(12 + slen) & 3
    o = 16 + slen + pad  # the uint32 id
    e = '<' if little else '>'
    return np.dtype({'names': ['sec', 'nsec', 'fid', 'id', 'rtr', 'ext', 'err', 'dlc', 'data'],
                     'formats': [e + 'i4', e + 'u4', (np.uint8, (slen,)), e + 'u4', 'u1', 'u1',
                                 'u1', 'u1', ('u1', (8,))],
                     'offsets': [4, 8, 16, o, o + 4, o + 5, o + 6, o + 7, o + 8],
                     'itemsize': o + 16})


def cdr_frame_arrays(rows: NDArray[np.uint8], log_ns: NDArray[np.int64],
                     use_log: bool) -> tuple[FrameArrays, Optional[int]]:
    """
    Return ``(FrameArrays, bad)`` of Frame messages: ``rows`` is ``N x S`` uint8 (CDR bytes).

    All messages have ``S`` bytes (more than a Frame needs is ignored, as ``unpack_from``
    does). Same fields and time rule as :func:`frame_from_fields`: header stamp, or the log
    time ``log_ns`` (int64) when ``use_log`` or the stamp is zero. ``bad`` is the position of
    the first message that is not a Frame (too short, absurd frame_id length), or None; the
    arrays then hold the messages before it only.
    """
    n, size = rows.shape
    if size < 16:
        return FrameArrays.empty(), (0 if n else None)
    endian = rows[:, 1] & 1
    head = np.ascontiguousarray(rows[:, 12:16])
    slen = np.where(endian == 1, head.view('<u4')[:, 0], head.view('>u4')[:, 0])
    need = 32 + slen + (-(12 + slen) & 3)
    bad_rows = (slen > 65536) | (need > size)
    bad = None
    if bad_rows.any():
        bad = int(np.argmax(bad_rows))
        n = bad
        rows, endian, slen, log_ns = rows[:n], endian[:n], slen[:n], log_ns[:n]
    if not n:
        return FrameArrays.empty(), bad
    key = slen.astype(np.int64) * 2 + endian
    if key.min() == key.max():
        return _cdr_group(rows, log_ns, use_log, int(endian[0]), int(slen[0])), bad
    parts: list[FrameArrays] = []
    order: list[NDArray[np.intp]] = []
    for k in np.unique(key).tolist():
        idx = np.flatnonzero(key == k)
        parts.append(_cdr_group(rows[idx], log_ns[idx], use_log, k & 1, k >> 1))
        order.append(idx)
    merged = FrameArrays.concatenate(parts)
    return merged.take(np.argsort(np.concatenate(order), kind='stable')), bad


def _cdr_group(rows: NDArray[np.uint8], log_ns: NDArray[np.int64], use_log: bool, little: int,
               slen: int) -> FrameArrays:
    """Decode messages that share byte order and frame_id length (one numpy record)."""
    dt = _cdr_dtype(little, slen)
    rec = np.ascontiguousarray(rows[:, :dt.itemsize]).view(dt)[:, 0]
    sec = rec['sec'].astype(np.int64)
    nsec = rec['nsec']
    log = np.asarray(log_ns, dtype=np.int64)
    if use_log:
        stamp = log.astype(np.float64) / 1e9
    else:
        ns = sec * 1_000_000_000 + nsec
        zero = (sec == 0) & (nsec == 0)
        stamp = np.where(zero, log, ns).astype(np.float64) / 1e9
    rtr = rec['rtr'] != 0
    dlc = rec['dlc'].astype(np.int16)
    length = np.where(rtr, 0, np.minimum(dlc, 8)).astype(np.int16)
    data = np.array(rec['data'])  # a copy: the rows may be a read-only buffer
    if length.min() < 8:
        data[np.arange(8) >= length[:, None]] = 0
    fid = rec['fid'].reshape(len(rec), slen)
    if not len(rec) or (fid == fid[0]).all():
        channels: tuple[str, ...] = (channel_name(fid[0].tobytes()),) if len(rec) else ()
        channel = np.zeros(len(rec), np.int16)
    else:
        uniq, inverse = np.unique(fid, axis=0, return_inverse=True)
        channels = tuple(channel_name(u.tobytes()) for u in uniq)
        channel = inverse.reshape(-1).astype(np.int16)
    return FrameArrays(stamp, rec['id'].astype(np.uint32), rec['ext'] != 0, rec['err'] != 0,
                       rtr, dlc, length, data, channel, channels)
