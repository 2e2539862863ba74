# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
CDR encoding of ``can_msgs/msg/Frame`` by hand with :mod:`struct` (the bag hot path).

Layout (XCDR1, 4-byte encapsulation header ``00 01 00 00`` little / ``00 00 00 00`` big
endian), offsets relative to the payload after that header: int32 sec, uint32 nanosec,
uint32 len(frame_id)+1, frame_id bytes with NUL, pad to 4, uint32 id, bool is_rtr,
bool is_extended, bool is_error, uint8 dlc, uint8[8] data. A whole message is one
``Struct.unpack_from`` once the frame_id length is known; the Struct is cached per length.
"""

import struct

from brake_monitor.can_frame import CanFrame

DEFAULT_FRAME_ID = 'can'

LE_U32 = struct.Struct('<I')
BE_U32 = struct.Struct('>I')
_FRAME_IDS = {}  # frame_id bytes (with NUL) -> str: each distinct frame_id is decoded once
_PACKERS = {}  # frame_id -> (Struct, frame_id bytes) for encoding
_LAYOUTS = {}  # (little endian, len(frame_id) + 1) -> Struct of the message after its header
new_frame = tuple.__new__  # CanFrame without its Python-level __new__ (hot path)


def layout(little, slen):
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


def channel_name(fid):
    """Return the frame_id text of the NUL-terminated bytes ``fid`` (cached)."""
    name = _FRAME_IDS.get(fid)
    if name is None:
        text = bytes(fid).rstrip(b'\0').decode('utf-8', 'replace')
        name = _FRAME_IDS.setdefault(bytes(fid), text)
    return name


def frame_from_fields(fields, log_time_ns):
    """Return the CanFrame of the unpacked fields; a zero header stamp takes the log time."""
    sec, nsec, _, fid, cid, rtr, ext, err, dlc, data = fields
    stamp = (sec * 1_000_000_000 + nsec) / 1e9 if (sec or nsec) else log_time_ns / 1e9
    if rtr:
        data = b''
    elif dlc < 8:
        data = data[:dlc]
    return new_frame(CanFrame, (stamp, cid, ext != 0, data, dlc, err != 0, rtr != 0,
                                channel_name(fid)))


def decode_frame_cdr(raw, log_time_ns=0):
    """
    Return the CanFrame held in the CDR bytes ``raw`` of one can_msgs/msg/Frame.

    The timestamp is the header stamp (receive time); a zero stamp falls back to the bag log
    time ``log_time_ns``. Raises struct.error / ValueError for bytes that are not a Frame.
    """
    little = raw[1] & 1
    slen = (LE_U32 if little else BE_U32).unpack_from(raw, 12)[0]
    return frame_from_fields(layout(little, slen).unpack_from(raw, 4), log_time_ns)


def _packer(frame_id):
    """Return (Struct, frame_id bytes with NUL) packing a whole Frame message (cached)."""
    found = _PACKERS.get(frame_id)
    if found is None:
        fid = frame_id.encode() + b'\0'
        found = (struct.Struct(f'<4siII{len(fid)}s{-(12 + len(fid)) & 3}xI4B8s'), fid)
        _PACKERS[frame_id] = found
    return found


def encode_frame_cdr(frame, frame_id=DEFAULT_FRAME_ID):
    """Return the CDR bytes of ``frame`` as a can_msgs/msg/Frame stamped with its timestamp."""
    packer, fid = _packer(frame_id)
    sec, nsec = divmod(round(frame.timestamp * 1e9), 1_000_000_000)
    data = frame.data
    dlc = frame.dlc if frame.dlc is not None else len(data)
    return packer.pack(b'\x00\x01\x00\x00', sec, nsec, len(fid), fid,
                       frame.arbitration_id & 0xFFFFFFFF, frame.is_remote, frame.is_extended,
                       frame.is_error, dlc & 0xFF, bytes(data[:8]))
