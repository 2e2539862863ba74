# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
J1939 decoder: :class:`~brake_monitor.can_frame.CanFrame` -> :class:`DecodedValue` per SPN.

Rules (J1939-21, J1939-71, ``../shared/j1939/signals.md``):

- the PGN comes from the 29-bit identifier (PDU1: the PS byte is a destination and not part
  of the PGN; PDU2: it is); a definition matches on PGN (and source address for proprietary
  ones), never on the whole identifier, so any priority and sender decode;
- not-available and error codes never become numbers: they are counted per SPN (separately)
  and the SPN is missing; reserved / parameter-specific raw values and values outside the SPN's
  range likewise ("invalid");
- 11-bit frames, error frames and remote frames are skipped and counted;
- a frame too short for an SPN leaves that SPN missing, counts the SPN as truncated and the
  frame as malformed; nothing raises for any frame content;
- RC and EC1 (> 8 bytes) arrive by BAM and are reassembled passively
  (:mod:`brake_monitor.j1939.transport`).

The hot path is bag replay: definitions are compiled once into per-PGN decode plans (tuples of
shifts, masks and raw limits), the identifier is parsed once per distinct identifier and cached,
and a frame costs one ``int.from_bytes`` plus a shift-and-mask per SPN.
"""

from dataclasses import dataclass, field
from typing import NamedTuple

from brake_monitor.j1939.signals import PGN_TP_CM, PGN_TP_DT, pgn_of, SignalTable
from brake_monitor.j1939.transport import BamReassembler, T1_S

_MAX_ROUTES = 1 << 16  # distinct identifiers cached; beyond this, parsed every time

_UNKNOWN, _DECODE, _TP_CM, _TP_DT, _BAD_ID = range(5)


class DecodedValue(NamedTuple):
    """One decoded SPN value in the SPN's J1939 unit (``unit``), from one frame or message."""

    timestamp: float
    pgn: int
    source_address: int
    spn: object  # int, or None for a proprietary signal
    name: str
    value: float
    unit: str


@dataclass
class DecoderStats:
    """
    A snapshot of the decoder's counters.

    Per-SPN dictionaries are keyed by SPN (by name for proprietary signals) and list only
    SPNs with a non-zero count. ``per_pgn`` counts every J1939 frame by PGN (TP.CM/TP.DT
    included) and ``reassembled`` the messages completed by the transport protocol.
    """

    frames: int = 0
    j1939_frames: int = 0
    non_j1939: int = 0
    error_frames: int = 0
    remote_frames: int = 0
    malformed: int = 0
    unknown_pgn: int = 0
    first_timestamp: float = None
    last_timestamp: float = None
    per_pgn: dict = field(default_factory=dict)
    per_source: dict = field(default_factory=dict)
    malformed_per_source: dict = field(default_factory=dict)
    reassembled: dict = field(default_factory=dict)
    spn_not_available: dict = field(default_factory=dict)
    spn_error: dict = field(default_factory=dict)
    spn_invalid: dict = field(default_factory=dict)
    spn_truncated: dict = field(default_factory=dict)
    transport: dict = field(default_factory=dict)

    @property
    def duration_s(self):
        """Return the time between the first and the last frame (0 for fewer than two)."""
        if self.first_timestamp is None:
            return 0.0
        return max(0.0, self.last_timestamp - self.first_timestamp)


def compile_plan(definition):
    """
    Return the decode plan of one definition: a tuple with one entry per signal.

    Entry: ``(shift, mask, end_bit, raw_lo, raw_hi, err_lo, err_hi, na_lo, scale, offset,
    spn, name, unit, counters, sign_bits)``; ``counters`` is ``[not_available, error,
    invalid, truncated]``, updated in place.
    """
    plan = []
    for s in definition.signals:
        _, err_lo, err_hi, na_lo = s.raw_ranges()
        raw_lo, raw_hi = s.raw_limits()
        plan.append((s.start_bit, (1 << s.length) - 1, s.end_bit, raw_lo, raw_hi, err_lo,
                     err_hi, na_lo, s.scale, s.offset, s.spn, s.name, s.unit, [0, 0, 0, 0],
                     s.length if s.codes == 'SIGNED' else 0))
    return tuple(plan)


class J1939Decoder:
    """
    Decode CanFrames into DecodedValues; counts everything it skips (see :attr:`stats`).

    ``table`` is a :class:`~brake_monitor.j1939.signals.SignalTable` (default: the standard
    table); ``bam_timeout_s`` is the BAM inter-packet timeout (J1939-21 T1, 750 ms).
    """

    def __init__(self, table=None, bam_timeout_s=T1_S):
        self.table = table if table is not None else SignalTable()
        self.transport = BamReassembler(bam_timeout_s)
        self._plans = {}
        for d in self.table.definitions():
            self._plans[id(d)] = (d, compile_plan(d))
        self._routes = {}
        self._uncached = {}  # can_id -> [count, malformed] once the cache is full
        self._non_j1939 = 0
        self._error_frames = 0
        self._remote = 0
        self._first_ts = None
        self._last_ts = None
        self._reassembled = {}
        self._reassembled_route = {}

    def _plan_for(self, pgn, sa):
        d = self.table.lookup(pgn, sa)
        return None if d is None else self._plans[id(d)][1]

    def _route(self, can_id):
        """Parse an identifier once: ``[count, plan, pgn, sa, kind, malformed, da]``."""
        if can_id >> 29 or can_id < 0:
            route = [0, None, None, None, _BAD_ID, 0, None]
        else:
            pgn, sa, da, _ = pgn_of(can_id)
            plan = self._plan_for(pgn, sa)
            kind = _DECODE if plan is not None else (
                _TP_CM if pgn == PGN_TP_CM else _TP_DT if pgn == PGN_TP_DT else _UNKNOWN)
            route = [0, plan, pgn, sa, kind, 0, da]
        if len(self._routes) < _MAX_ROUTES:
            self._routes[can_id] = route
        else:
            held = self._uncached.setdefault(can_id, [0, 0])
            route[0], route[5] = held[0], held[1]
            route.append(held)
        return route

    def decode(self, frame):
        """Return the valid values in ``frame`` (empty for skipped or unknown frames)."""
        ts = frame.timestamp
        if self._first_ts is None:
            self._first_ts = ts
        self._last_ts = ts
        if frame.is_error:
            self._error_frames += 1
            return []
        if not frame.is_extended:
            self._non_j1939 += 1
            return []
        if frame.is_remote:
            self._remote += 1
            return []
        route = self._routes.get(frame.arbitration_id)
        if route is None:
            route = self._route(frame.arbitration_id)
            if len(route) > 7:  # cache full: keep the count in the overflow table
                route[7][0] += 1
        route[0] += 1
        plan = route[1]
        if plan is not None:
            return self._run(plan, ts, route[2], route[3], frame.data, route)
        kind = route[4]
        if kind == _TP_DT:
            done = self.transport.data(ts, route[3], route[6], frame.data)
            if done is not None:
                return self._reassembled_message(ts, route[3], done[0], done[1])
        elif kind == _TP_CM:
            self.transport.connection(ts, route[3], route[6], frame.data)
        return []

    def _reassembled_message(self, ts, sa, pgn, payload):
        self._reassembled[pgn] = self._reassembled.get(pgn, 0) + 1
        plan = self._plan_for(pgn, sa)
        if plan is None:
            return []
        key = (pgn, sa)
        route = self._reassembled_route.get(key)
        if route is None:
            route = self._reassembled_route[key] = [0, plan, pgn, sa, _DECODE, 0, 0xFF]
        return self._run(plan, ts, pgn, sa, payload, route)

    @staticmethod
    def _run(plan, ts, pgn, sa, data, route):
        n_bits = len(data) << 3
        v = int.from_bytes(data, 'little')
        out = []
        truncated = False
        for (shift, mask, end, rlo, rhi, elo, ehi, nalo, scale, offset, spn, name, unit, cnt,
             sbits) in plan:
            if end > n_bits:
                cnt[3] += 1
                truncated = True
                continue
            raw = (v >> shift) & mask
            if sbits and raw >> (sbits - 1):
                raw -= 1 << sbits
            if rlo <= raw <= rhi:
                out.append(DecodedValue(ts, pgn, sa, spn, name, raw * scale + offset, unit))
            elif raw >= nalo:
                cnt[0] += 1
            elif elo <= raw <= ehi:
                cnt[1] += 1
            else:
                cnt[2] += 1
        if truncated:
            route[5] += 1
            if len(route) > 7:
                route[7][1] += 1
        return out

    def decode_all(self, frames):
        """Decode an iterable of frames; return every value, in order."""
        out = []
        decode = self.decode
        for f in frames:
            out.extend(decode(f))
        return out

    def finish(self):
        """End of input: count BAM sessions still open as incomplete."""
        self.transport.finish()

    @property
    def stats(self):
        """Return a :class:`DecoderStats` snapshot."""
        st = DecoderStats(non_j1939=self._non_j1939, error_frames=self._error_frames,
                          remote_frames=self._remote, first_timestamp=self._first_ts,
                          last_timestamp=self._last_ts, reassembled=dict(self._reassembled),
                          transport=dict(self.transport.stats))
        st.transport['open_sessions'] = self.transport.open_sessions
        routes = [(cid, r) for cid, r in self._routes.items()]
        for cid, held in self._uncached.items():
            routes.append((cid, [held[0], None, None, None, None, held[1], None]))
        for cid, r in routes:
            if r[2] is None:
                pgn, sa, _, _ = pgn_of(cid & 0x1FFFFFFF)
                if cid >> 29 or cid < 0:
                    st.non_j1939 += r[0]
                    continue
                plan = self._plan_for(pgn, sa)
            else:
                pgn, sa, plan = r[2], r[3], r[1]
            count = r[0]
            if not count:
                continue
            st.j1939_frames += count
            st.per_pgn[pgn] = st.per_pgn.get(pgn, 0) + count
            st.per_source[sa] = st.per_source.get(sa, 0) + count
            if plan is None and pgn not in (PGN_TP_CM, PGN_TP_DT):
                st.unknown_pgn += count
            if r[5]:
                st.malformed += r[5]
                st.malformed_per_source[sa] = st.malformed_per_source.get(sa, 0) + r[5]
        for r in self._reassembled_route.values():
            if r[5]:
                st.malformed += r[5]
                st.malformed_per_source[r[3]] = st.malformed_per_source.get(r[3], 0) + r[5]
        st.malformed += self.transport.stats['malformed']
        st.frames = st.j1939_frames + st.non_j1939 + st.error_frames + st.remote_frames
        for _, plan in self._plans.values():
            for entry in plan:
                key = entry[10] if entry[10] is not None else entry[11]
                for target, n in zip((st.spn_not_available, st.spn_error, st.spn_invalid,
                                      st.spn_truncated), entry[13]):
                    if n:
                        target[key] = target.get(key, 0) + n
        return st
