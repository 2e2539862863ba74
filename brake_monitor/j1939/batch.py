# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Vectorised J1939 decoding of a whole recording (bag replay, ``brake-monitor decode``).

Same rules and counters as :meth:`J1939Decoder.decode` frame by frame (J1939-21 PGN from the
identifier, match on PGN + source address, J1939-71 not-available / error / range checks,
truncated SPNs counted, 11-bit / error / remote frames skipped and counted), applied with numpy
to all frames of a group at once. Payloads are read as little-endian 64-bit words. Frames the
vectorised path does not cover go through the frame-by-frame code in frame order: TP.CM /
TP.DT (BAM reassembly is sequential) and groups longer than 8 bytes.
"""

from operator import itemgetter
from typing import NamedTuple

from brake_monitor.j1939.plan import decode_generic, DecodedValue, ERR, INVALID, NA
from brake_monitor.j1939.plan import TRUNCATED
from brake_monitor.j1939.signals import PGN_TP_CM, PGN_TP_DT
import numpy as np


class SignalColumn(NamedTuple):
    """The valid values of one signal in a batch, in frame order (``index`` = frame position)."""

    pgn: int
    spn: object
    name: str
    unit: str
    index: np.ndarray
    timestamp: np.ndarray
    source_address: np.ndarray
    value: np.ndarray


class DecodedBatch:
    """
    The result of :func:`decode_batch`: one :class:`SignalColumn` per signal with values.

    ``columns`` maps SPN (name for proprietary signals) to its column; ``n_frames`` is the
    number of frames decoded; :meth:`to_values` gives the DecodedValues in the order
    frame-by-frame decoding would have produced them.
    """

    def __init__(self, columns, n_frames):
        self.columns = columns
        self.n_frames = n_frames

    def __len__(self):
        """Return the number of decoded values."""
        return sum(len(c.value) for c in self.columns.values())

    def to_values(self):
        """Return every value as a DecodedValue, in frame order (signal order within a frame)."""
        items = []
        for order, c in enumerate(self.columns.values()):
            for i, t, sa, v in zip(c.index.tolist(), c.timestamp.tolist(),
                                   c.source_address.tolist(), c.value.tolist()):
                items.append((i, order, DecodedValue(t, c.pgn, sa, c.spn, c.name, v, c.unit)))
        items.sort(key=lambda x: (x[0], x[1]))
        return [x[2] for x in items]


def _count_into(target, keys):
    """Add the number of occurrences of each key (small non-negative ints) to ``target``."""
    if keys.size:
        counts = np.bincount(keys)
        for k in np.flatnonzero(counts).tolist():
            target[k] = target.get(k, 0) + int(counts[k])


def _payload_words(datas, lens):
    """Return the first 8 bytes of every payload as little-endian uint64 (zero-padded)."""
    if lens.size and lens.min() == 8 and lens.max() == 8:
        return np.frombuffer(b''.join(datas), dtype='<u8')
    fixed = [bytes(d[:8]).ljust(8, b'\0') for d in datas]
    return np.frombuffer(b''.join(fixed), dtype='<u8')


def _decode_group(g, k, words, lens, ts, sa, out, totals):
    """Vectorised decode of the frames ``k`` of compiled group ``g``."""
    w = words[k]
    bits = None if lens is None else lens[k] * 8
    t = ts[k]
    a = sa[k]
    malformed = np.zeros(k.size, dtype=bool)
    pgn = g.definition.pgn
    for e in g.plan:
        present = np.ones(k.size, dtype=bool) if bits is None else bits >= e.end_bit
        if e.shift:
            raw = (w >> np.uint64(e.shift)) & np.uint64(e.mask)
        else:
            raw = w & np.uint64(e.mask)
        if e.sign_bits:
            raw = raw.view(np.int64) if e.sign_bits == 64 else raw.astype(np.int64)
            if e.sign_bits < 64:
                raw = np.where(raw >= 1 << (e.sign_bits - 1), raw - (1 << e.sign_bits), raw)
        valid = present & (raw >= e.raw_lo) & (raw <= e.raw_hi) if e.raw_lo <= e.raw_hi \
            else np.zeros(k.size, dtype=bool)
        rest = present & ~valid
        if not e.sign_bits and e.na_lo <= e.mask:
            na = rest & (raw >= e.na_lo)
            rest &= ~na
            e.counters[NA] += int(np.count_nonzero(na))
        if e.err_lo <= e.err_hi:
            er = rest & (raw >= e.err_lo) & (raw <= e.err_hi)
            rest &= ~er
            e.counters[ERR] += int(np.count_nonzero(er))
        e.counters[INVALID] += int(np.count_nonzero(rest))
        missing = ~present
        n_missing = int(np.count_nonzero(missing))
        if n_missing:
            e.counters[TRUNCATED] += n_missing
            malformed |= missing
        values = raw[valid].astype(np.float64) * e.scale + e.offset
        out.setdefault(e.key, [g, e, []])[2].append((k[valid], t[valid], a[valid], values))
    if malformed.any():
        _count_into(totals['malformed_per_source'], a[malformed])
    return pgn


_TS, _ID, _EXT, _DATA, _ERR, _REM = (itemgetter(i) for i in (0, 1, 2, 3, 5, 6))


def _flags(frames, getter, n, default):
    """Return a bool array of one flag, built only when some frame differs from ``default``."""
    differs = not all(map(getter, frames)) if default else any(map(getter, frames))
    if not differs:
        return np.ones(n, dtype=bool) if default else np.zeros(n, dtype=bool)
    return np.fromiter(map(bool, map(getter, frames)), dtype=bool, count=n)


def decode_batch(decoder, frames):
    """Decode ``frames`` (a sequence of CanFrame) with ``decoder``; return a DecodedBatch."""
    frames = frames if isinstance(frames, (list, tuple)) else list(frames)
    n = len(frames)
    if not n:
        return DecodedBatch({}, 0)
    try:
        ts = np.fromiter(map(_TS, frames), dtype=np.float64, count=n)
        ids = np.fromiter(map(_ID, frames), dtype=np.int64, count=n)
        datas = list(map(_DATA, frames))
        ext = _flags(frames, _EXT, n, True)
        err = _flags(frames, _ERR, n, False)
        rem = _flags(frames, _REM, n, False)
        if set(map(len, datas)) == {8}:
            lens = None  # every payload is 8 bytes: nothing is truncated
            words = np.frombuffer(b''.join(datas), dtype='<u8')
        else:
            lens = np.fromiter(map(len, datas), dtype=np.int64, count=n)
            words = _payload_words(datas, lens)
    except (OverflowError, TypeError, ValueError, IndexError):
        return _frame_by_frame(decoder, frames)

    if decoder._first_ts is None:
        decoder._first_ts = float(ts[0])
    decoder._last_ts = float(ts[-1])
    j1939 = ext & ~err & ~rem
    decoder._error_frames += int(np.count_nonzero(err))
    decoder._non_j1939 += int(np.count_nonzero(~err & ~ext))
    decoder._remote += int(np.count_nonzero(~err & ext & rem))
    good_id = (ids >= 0) & (ids < (1 << 29))
    totals = decoder._totals
    totals['bad_id'] += int(np.count_nonzero(j1939 & ~good_id))
    j = np.flatnonzero(j1939 & good_id)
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
    starts = np.cumsum(counts) - counts
    totals['unknown_pgn'] += int(counts[0])
    out = {}
    sequential = []  # positions in j handled frame by frame
    for i in np.flatnonzero(counts[1:]).tolist():
        pos = order[starts[i + 1]:starts[i + 1] + counts[i + 1]]
        if i == tp_id:
            sequential.extend(pos.tolist())
            continue
        g = decoder._groups[id(defs[i])]
        if g.needed_bytes > 8:
            sequential.extend(pos.tolist())
        else:
            _decode_group(g, j[pos], words, lens, ts, sa_all, out, totals)
    extra = []
    if sequential:
        sequential.sort()
        extra = _sequential(decoder, frames, j, pgn, sa, sequential)
    return _assemble(out, extra, n)


def _lookup(decoder):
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


def _resolve_source_specific(table, defs, gid, pgn, sa, marker):
    """Give frames of PGNs with source-specific definitions their group (PGN + SA)."""
    sub = np.flatnonzero(gid == marker)
    if not sub.size:
        return
    index = {id(d): i for i, d in enumerate(defs)}
    p, s = pgn[sub], sa[sub]
    resolved = np.full(sub.size, -1, dtype=np.int16)
    for pgn_value in np.unique(p).tolist():
        m = p == pgn_value
        general = table.by_pgn.get(pgn_value)
        if general is not None:
            resolved[m] = index[id(general)]
        for (dp, ds), d in table.by_pgn_sa.items():
            if dp == pgn_value:
                resolved[m & (s == ds)] = index[id(d)]
    gid[sub] = resolved


def _sequential(decoder, frames, j, pgn, sa, positions):
    """Frame-by-frame part: TP frames (BAM) and long groups; return [(index, value)]."""
    extra = []
    transport = decoder.transport
    totals = decoder._totals
    for pos in positions:
        i = int(j[pos])
        f = frames[i]
        p, s = int(pgn[pos]), int(sa[pos])
        if p == PGN_TP_DT or p == PGN_TP_CM:
            da = (f.arbitration_id >> 8) & 0xFF
            if p == PGN_TP_CM:
                transport.connection(f.timestamp, s, da, f.data)
                continue
            done = transport.data(f.timestamp, s, da, f.data)
            if done is not None:
                for v in decoder._reassembled_message(f.timestamp, s, *done):
                    extra.append((i, v))
            continue
        g = decoder.group(p, s)
        route = [0, None, p, s, None, 0, 0xFF, g]
        for v in decode_generic(g.plan, f.timestamp, p, s, f.data, route):
            extra.append((i, v))
        if route[5]:
            totals['malformed_per_source'][s] = totals['malformed_per_source'].get(s, 0) + 1
    return extra


def _frame_by_frame(decoder, frames):
    """Fallback for inputs numpy cannot hold (identifiers beyond 64 bits): decode one by one."""
    extra = []
    for i, f in enumerate(frames):
        for v in decoder.decode(f):
            extra.append((i, v))
    return _assemble({}, extra, len(frames))


def _assemble(out, extra, n_frames):
    """Concatenate the per-signal pieces (and the frame-by-frame values) into columns."""
    by_key = {}
    for key, (g, e, parts) in out.items():
        by_key[key] = [g.definition.pgn, e.spn, e.name, e.unit, parts]
    if extra:
        grouped = {}
        for i, v in extra:
            key = v.spn if v.spn is not None else v.name
            grouped.setdefault(key, (v, []))[1].append((i, v))
        for key, (v0, items) in grouped.items():
            part = (np.array([i for i, _ in items], dtype=np.int64),
                    np.array([v.timestamp for _, v in items], dtype=np.float64),
                    np.array([v.source_address for _, v in items], dtype=np.int64),
                    np.array([v.value for _, v in items], dtype=np.float64))
            by_key.setdefault(key, [v0.pgn, v0.spn, v0.name, v0.unit, []])[4].append(part)
    columns = {}
    for key, (pgn, spn, name, unit, parts) in by_key.items():
        if len(parts) == 1:
            idx, t, a, v = parts[0]
        else:
            idx, t, a, v = (np.concatenate([p[c] for p in parts]) for c in range(4))
            order = np.argsort(idx, kind='stable')
            idx, t, a, v = idx[order], t[order], a[order], v[order]
        if idx.size:
            columns[key] = SignalColumn(pgn, spn, name, unit, idx, t, a, v)
    return DecodedBatch(columns, n_frames)
