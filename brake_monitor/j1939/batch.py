# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Vectorised J1939 decoding of a whole recording (bag replay, ``brake-monitor decode``).

Same rules and counters as :meth:`J1939Decoder.decode` frame by frame (J1939-21 PGN from the
identifier, match on PGN + source address, J1939-71 not-available / error / range checks,
truncated SPNs counted, 11-bit / error / remote / CAN FD / over-length frames skipped and
counted), applied with numpy
to all frames of a group at once. Input is columnar (:class:`FrameArrays`, what
``BagFrameReader.read_arrays`` yields) or a sequence of CanFrame (packed into arrays first).
Payloads are read as little-endian 64-bit words. Frames the vectorised path does not cover go
through the frame-by-frame code in frame order: TP.CM / TP.DT (BAM reassembly is sequential)
and groups longer than 8 bytes.
"""

from __future__ import annotations

from typing import Any, Iterable, NamedTuple, Optional, Sequence, TYPE_CHECKING

from brake_monitor.frames import CanFrame, FrameArrays
from brake_monitor.j1939.plan import CompiledGroup, decode_generic, DecodedValue, ERR, INVALID
from brake_monitor.j1939.plan import NA, TRUNCATED
from brake_monitor.j1939.signals import PGN_TP_CM, PGN_TP_DT, PgnDef, SignalTable, SpnKey
import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from brake_monitor.j1939.decoder import J1939Decoder

#: Per signal key: ``[group, plan entry, parts]``, parts ``(index, ts, sa, value)`` arrays.
_Columns = dict[SpnKey, list[Any]]

__all__ = ['decode_arrays', 'decode_batch', 'DecodedBatch', 'FrameArrays', 'SignalColumn']


class SignalColumn(NamedTuple):
    """The valid values of one signal in a batch, in frame order (``index`` = frame position)."""

    pgn: int
    spn: Optional[int]
    name: str
    unit: str
    index: NDArray[np.int64]  # type: ignore[assignment]  # shadows tuple.index, as it did
    timestamp: NDArray[np.float64]
    source_address: NDArray[np.int64]
    value: NDArray[np.float64]


class DecodedBatch:
    """
    The result of :func:`decode_batch`: one :class:`SignalColumn` per signal with values.

    ``columns`` maps SPN (name for proprietary signals) to its column, in signal-table order;
    ``n_frames`` is the number of frames decoded; :meth:`to_values` gives the DecodedValues in
    the order frame-by-frame decoding would have produced them.
    """

    def __init__(self, columns: dict[SpnKey, SignalColumn], n_frames: int) -> None:
        self.columns = columns
        self.n_frames = n_frames

    def __len__(self) -> int:
        """Return the number of decoded values."""
        return sum(len(c.value) for c in self.columns.values())

    def to_values(self) -> list[DecodedValue]:
        """Return every value as a DecodedValue, in frame order (signal order within a frame)."""
        items: list[tuple[int, int, DecodedValue]] = []
        for order, c in enumerate(self.columns.values()):
            for i, t, sa, v in zip(c.index.tolist(), c.timestamp.tolist(),
                                   c.source_address.tolist(), c.value.tolist()):
                items.append((i, order, DecodedValue(t, c.pgn, sa, c.spn, c.name, v, c.unit)))
        items.sort(key=lambda x: (x[0], x[1]))
        return [x[2] for x in items]


def _count_into(target: dict[int, int], keys: NDArray[np.integer]) -> None:
    """Add the number of occurrences of each key (small non-negative ints) to ``target``."""
    if keys.size:
        counts = np.bincount(keys)
        for k in np.flatnonzero(counts).tolist():
            target[k] = target.get(k, 0) + int(counts[k])


def _decode_group(g: CompiledGroup, k: NDArray[np.intp], words: NDArray[np.uint64],
                  lens: Optional[NDArray[np.int64]], ts: NDArray[np.float64],
                  sa: NDArray[np.int64], out: _Columns, totals: dict[str, Any]) -> None:
    """Vectorised decode of the frames ``k`` (positions, in frame order) of group ``g``."""
    w = words[k]
    n = k.size
    bits = None if lens is None else lens[k] * 8
    t = ts[k]
    a = sa[k]
    malformed = None
    for e in g.plan:
        raw = (w >> np.uint64(e.shift)) & np.uint64(e.mask) if e.shift else w & np.uint64(e.mask)
        if e.sign_bits:
            raw = raw.view(np.int64) if e.sign_bits == 64 else raw.astype(np.int64)
            if e.sign_bits < 64:
                raw = np.where(raw >= 1 << (e.sign_bits - 1), raw - (1 << e.sign_bits), raw)
        if e.raw_lo > e.raw_hi:
            valid = np.zeros(n, dtype=bool)
        elif e.raw_lo <= (-(1 << (e.sign_bits - 1)) if e.sign_bits else 0):
            valid = raw <= e.raw_hi
        else:
            valid = (raw >= e.raw_lo) & (raw <= e.raw_hi)
        present = None
        if bits is not None:
            present = bits >= e.end_bit
            valid &= present
        n_valid = int(np.count_nonzero(valid))
        if n_valid == n:
            out[e.key][2].append((k, t, a, raw.astype(np.float64) * e.scale + e.offset))
            continue
        rest = ~valid if present is None else present & ~valid
        if not e.sign_bits and e.na_lo <= e.mask:
            na = rest & (raw >= e.na_lo)
            rest &= ~na
            e.counters[NA] += int(np.count_nonzero(na))
        if e.err_lo <= e.err_hi:
            er = rest & (raw >= e.err_lo) & (raw <= e.err_hi)
            rest &= ~er
            e.counters[ERR] += int(np.count_nonzero(er))
        e.counters[INVALID] += int(np.count_nonzero(rest))
        if present is not None:
            missing = ~present
            n_missing = int(np.count_nonzero(missing))
            if n_missing:
                e.counters[TRUNCATED] += n_missing
                malformed = missing if malformed is None else malformed | missing
        if n_valid:
            values = raw[valid].astype(np.float64) * e.scale + e.offset
            out[e.key][2].append((k[valid], t[valid], a[valid], values))
    if malformed is not None:
        _count_into(totals['malformed_per_source'], a[malformed])


def decode_batch(decoder: J1939Decoder, frames: Iterable[CanFrame]) -> DecodedBatch:
    """Decode ``frames`` (a sequence of CanFrame) with ``decoder``; return a DecodedBatch."""
    frames = frames if isinstance(frames, (list, tuple)) else list(frames)
    if not frames:
        return DecodedBatch({}, 0)
    try:
        arrays = FrameArrays.from_frames(frames, keep_channel=False)
    except (OverflowError, TypeError, ValueError, IndexError):
        return _frame_by_frame(decoder, frames)
    return decode_arrays(decoder, arrays, frames)


def decode_arrays(decoder: J1939Decoder, arrays: FrameArrays,
                  frames: Optional[Sequence[CanFrame]] = None) -> DecodedBatch:
    """
    Decode :class:`FrameArrays` with ``decoder``; return a DecodedBatch.

    ``frames``: the same frames as CanFrames when at hand (the sequential part reads them
    instead of rebuilding rows). Consecutive calls continue one stream (BAM sessions and
    counters carry over), as frame-by-frame decoding would.
    """
    n = len(arrays)
    if not n:
        return DecodedBatch({}, 0)
    ts = arrays.timestamp
    ids = arrays.arbitration_id.astype(np.int64)
    ext, err, rem = arrays.is_extended, arrays.is_error, arrays.is_remote
    length = arrays.length
    lens = None if length.min() >= 8 else length.astype(np.int64)  # None: nothing truncated
    words = arrays.payload_words()

    if decoder._first_ts is None:
        decoder._first_ts = float(ts[0])
    decoder._last_ts = float(ts[-1])
    classic = _classic(decoder, arrays)
    j1939 = ext & classic & ~rem
    n_classic = int(np.count_nonzero(classic))
    n_j = int(np.count_nonzero(j1939))
    n_ext_ok = int(np.count_nonzero(ext & classic))
    decoder._error_frames += int(np.count_nonzero(err))
    decoder._non_j1939 += n_classic - n_ext_ok
    decoder._remote += n_ext_ok - n_j
    good_id = ids < (1 << 29)
    if ids.min() < 0:
        good_id &= ids >= 0
    totals = decoder._totals
    j = np.flatnonzero(j1939 & good_id)
    totals['bad_id'] += n_j - j.size
    if j.size == n:
        jid = ids
    else:
        jid = ids[j]
    pf = (jid >> 16) & 0xFF
    pgn = np.where(pf < 240, (jid >> 8) & 0x3FF00, (jid >> 8) & 0x3FFFF)
    sa = jid & 0xFF
    _count_into(totals['per_pgn'], pgn)
    _count_into(totals['per_source'], sa)

    sa_all = ids & 0xFF
    defs, lut = _lookup(decoder)
    gid = lut[pgn]
    tp_id, sa_id = len(defs), len(defs) + 1
    if decoder.table.by_pgn_sa:
        _resolve_source_specific(decoder.table, defs, gid, pgn, sa, sa_id)
    counts = np.bincount(gid + 1, minlength=len(defs) + 3)
    order = np.argsort(gid, kind='stable')  # radix sort of int16: O(n), keeps frame order
    starts = (np.cumsum(counts) - counts).tolist()
    counts = counts.tolist()
    totals['unknown_pgn'] += counts[0]
    out = _columns(decoder)
    sequential: list[NDArray[np.intp]] = []  # positions in j handled frame by frame
    for i in range(len(defs) + 1):
        c = counts[i + 1]
        if not c:
            continue
        pos = order[starts[i + 1]:starts[i + 1] + c]
        if i == tp_id:
            sequential.append(pos)
            continue
        g = decoder._groups[id(defs[i])]
        if g.needed_bytes > 8:
            sequential.append(pos)
        else:
            _decode_group(g, j[pos], words, lens, ts, sa_all, out, totals)
    extra: list[tuple[int, DecodedValue]] = []
    if sequential:
        positions = np.sort(np.concatenate(sequential)).tolist()
        extra = _sequential(decoder, arrays, frames, j, pgn, sa, positions)
    return _assemble(out, extra, n)


def _classic(decoder: J1939Decoder, arrays: FrameArrays) -> NDArray[np.bool_]:
    """
    Return the mask of classic non-error frames; count CAN FD and over-length frames.

    J1939-21 frames are classic CAN of at most 8 bytes: CAN FD frames (``fd_frames``) and
    classic data frames of more than 8 bytes or DLC > 8 (``overlength``) are not decoded.
    """
    classic = ~arrays.is_error
    fd = arrays.is_fd
    wide = arrays.data.shape[1] > 8 or int(arrays.dlc.max()) > 8
    if fd is None and not wide:
        return classic
    if fd is not None:
        fd = fd & classic
        decoder._fd += int(np.count_nonzero(fd))
        classic &= ~fd
    if wide:
        over = classic & ~arrays.is_remote & ((arrays.length > 8) | (arrays.dlc > 8))
        decoder._overlength += int(np.count_nonzero(over))
        classic &= ~over
    return classic


def _columns(decoder: J1939Decoder) -> _Columns:
    """Return ``{key: [group, entry, parts]}`` for every signal, in signal-table order."""
    return {e.key: [g, e, []] for g in decoder._groups.values() for e in g.plan}


def _lookup(decoder: J1939Decoder) -> tuple[list[PgnDef], NDArray[np.int16]]:
    """
    Return ``(defs, lut)``: the definitions and a PGN -> group index table (int16).

    -1 = not in the table; ``len(defs)`` = TP.CM / TP.DT; ``len(defs) + 1`` = a PGN with
    source-specific definitions, resolved per frame by :func:`_resolve_source_specific`.
    """
    cached = getattr(decoder, '_batch_lookup', None)
    if cached is not None:
        return cached
    defs = decoder.table.definitions()
    lut = np.full(1 << 18, -1, dtype=np.int16)
    for i, d in enumerate(defs):
        if d.source_address is None:
            lut[d.pgn] = i
    lut[PGN_TP_CM] = lut[PGN_TP_DT] = len(defs)
    for (p, _) in decoder.table.by_pgn_sa:
        lut[p] = len(defs) + 1
    decoder._batch_lookup = defs, lut
    return defs, lut


def _resolve_source_specific(table: SignalTable, defs: list[PgnDef], gid: NDArray[np.int16],
                             pgn: NDArray[np.int64], sa: NDArray[np.int64],
                             marker: int) -> None:
    """Give frames of PGNs with source-specific definitions their group (PGN + SA)."""
    sub = np.flatnonzero(gid == marker)
    if not sub.size:
        return
    index = {id(d): i for i, d in enumerate(defs)}
    p, s = pgn[sub], sa[sub]
    resolved = np.full(sub.size, -1, dtype=np.int16)
    for pgn_value in np.unique(p, return_counts=True)[0].tolist():  # no numpy.ma import
        m = p == pgn_value
        general = table.by_pgn.get(pgn_value)
        if general is not None:
            resolved[m] = index[id(general)]
        for (dp, ds), d in table.by_pgn_sa.items():
            if dp == pgn_value:
                resolved[m & (s == ds)] = index[id(d)]
    gid[sub] = resolved


def _sequential(decoder: J1939Decoder, arrays: FrameArrays, frames: Optional[Sequence[CanFrame]],
                j: NDArray[np.intp], pgn: NDArray[np.int64], sa: NDArray[np.int64],
                positions: list[int]) -> list[tuple[int, DecodedValue]]:
    """Frame-by-frame part: TP frames (BAM) and long groups; return [(index, value)]."""
    extra: list[tuple[int, DecodedValue]] = []
    transport = decoder.transport
    totals = decoder._totals
    for pos in positions:
        i = int(j[pos])
        if frames is not None:
            f = frames[i]
            ts, cid, data = f.timestamp, f.arbitration_id, f.data
        else:
            ts, cid = float(arrays.timestamp[i]), int(arrays.arbitration_id[i])
            data = arrays.data[i, :arrays.length[i]].tobytes()
        p, s = int(pgn[pos]), int(sa[pos])
        if p == PGN_TP_DT or p == PGN_TP_CM:
            da = (cid >> 8) & 0xFF
            if p == PGN_TP_CM:
                transport.connection(ts, s, da, data)
                continue
            done = transport.data(ts, s, da, data)
            if done is not None:
                for v in decoder._reassembled_message(ts, s, *done):
                    extra.append((i, v))
            continue
        g = decoder.group(p, s)
        route = [0, None, p, s, None, 0, 0xFF, g]
        # positions are frames of known groups (or TP, above): g is never None
        for v in decode_generic(g.plan, ts, p, s, data, route):  # type: ignore[union-attr]
            extra.append((i, v))
        if route[5]:
            totals['malformed_per_source'][s] = totals['malformed_per_source'].get(s, 0) + 1
    return extra


def _frame_by_frame(decoder: J1939Decoder, frames: Sequence[CanFrame]) -> DecodedBatch:
    """Fallback for inputs numpy cannot hold (identifiers beyond 63 bits): decode one by one."""
    extra: list[tuple[int, DecodedValue]] = []
    for i, f in enumerate(frames):
        for v in decoder.decode(f):
            extra.append((i, v))
    return _assemble(_columns(decoder), extra, len(frames))


def _assemble(out: _Columns, extra: list[tuple[int, DecodedValue]],
              n_frames: int) -> DecodedBatch:
    """Concatenate the per-signal pieces (and the frame-by-frame values) into columns."""
    if extra:
        grouped: dict[SpnKey, list[tuple[int, DecodedValue]]] = {}
        for i, dv in extra:
            key = dv.spn if dv.spn is not None else dv.name
            grouped.setdefault(key, []).append((i, dv))
        for key, items in grouped.items():
            out[key][2].append((
                np.array([i for i, _ in items], dtype=np.int64),
                np.array([v.timestamp for _, v in items], dtype=np.float64),
                np.array([v.source_address for _, v in items], dtype=np.int64),
                np.array([v.value for _, v in items], dtype=np.float64)))
    columns: dict[SpnKey, SignalColumn] = {}
    for key, (g, e, parts) in out.items():
        if not parts:
            continue
        if len(parts) == 1:
            idx, t, a, v = parts[0]
        else:
            idx, t, a, v = (np.concatenate([p[c] for p in parts]) for c in range(4))
            order = np.argsort(idx, kind='stable')
            idx, t, a, v = idx[order], t[order], a[order], v[order]
        if idx.size:
            columns[key] = SignalColumn(g.definition.pgn, e.spn, e.name, e.unit, idx, t, a, v)
    return DecodedBatch(columns, n_frames)
