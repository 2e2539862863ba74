# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
J1939 decoder: :class:`~brake_monitor.frames.CanFrame` -> :class:`DecodedValue` per SPN.

Rules (J1939-21, J1939-71, ``../shared/j1939/signals.md``):

- the PGN comes from the 29-bit identifier (PDU1: the PS byte is a destination and not part
  of the PGN; PDU2: it is); a definition matches on PGN (and source address for proprietary
  ones), never on the whole identifier, so any priority and sender decode;
- not-available and error codes never become numbers: they are counted per SPN (separately)
  and the SPN is missing; reserved / parameter-specific raw values and values outside the SPN's
  range likewise ("invalid");
- 11-bit frames, error frames and remote frames are skipped and counted; so are CAN FD
  frames and classic frames of more than 8 bytes or a DLC above 8 (J1939-21 frames are
  classic CAN of at most 8 data bytes), each in its own counter;
- a frame too short for an SPN leaves that SPN missing, counts the SPN as truncated and the
  frame as malformed; nothing raises for any frame content;
- RC and EC1 (> 8 bytes) arrive by BAM and are reassembled passively
  (:mod:`brake_monitor.j1939.transport`).

The hot path is bag replay: definitions are compiled once into per-PGN decode plans (tuples of
shifts, masks and raw limits) and generated functions (:mod:`brake_monitor.j1939.plan`), the
identifier is parsed once per distinct identifier and cached, and a frame costs one
``struct`` unpack plus a shift-and-mask and a range test per SPN.
:meth:`J1939Decoder.decode_arrays` decodes columnar frames (``BagFrameReader.read_arrays``)
with numpy, a parameter group at a time: the fastest path (``benchmarks/bench_decoder.py``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Mapping, Optional, TYPE_CHECKING, TypeVar

from brake_monitor.j1939.plan import compile_group, compile_measure, CompiledGroup
from brake_monitor.j1939.plan import ConvertFn, decode_generic, DecodedValue, MeasureFn, Route
from brake_monitor.j1939.plan import SwitchFn, Target
from brake_monitor.j1939.signals import pgn_of, PGN_TP_CM, PGN_TP_DT, PgnDef, SignalTable
from brake_monitor.j1939.signals import SpnKey
from brake_monitor.j1939.transport import BamReassembler, T1_S
from brake_monitor.measurement import Measurement

if TYPE_CHECKING:
    from brake_monitor.frames import CanFrame, FrameArrays
    from brake_monitor.j1939.batch import DecodedBatch
    import numpy as np
    from numpy.typing import NDArray

__all__ = ['DecodedValue', 'DecoderStats', 'J1939Decoder']

_MAX_ROUTES = 1 << 16  # distinct identifiers cached; then the counts are folded and it restarts

_UNKNOWN, _DECODE, _TP_CM, _TP_DT, _BAD_ID = range(5)

_K = TypeVar('_K')
_V = TypeVar('_V')


@dataclass
class DecoderStats:
    """
    A snapshot of the decoder's counters.

    Per-SPN dictionaries are keyed by SPN (by name for proprietary signals) and list only
    SPNs with a non-zero count. ``per_pgn`` counts every J1939 frame by PGN (TP.CM/TP.DT
    included), ``per_source`` by source address, ``reassembled`` the messages completed by
    the transport protocol; ``unknown_pgn`` counts J1939 frames of PGNs not in the table.
    ``malformed`` counts frames (and reassembled messages) too short for an SPN, plus TP
    frames shorter than 8 bytes. ``fd_frames`` counts CAN FD frames, ``overlength`` classic
    data frames of more than 8 bytes (or DLC > 8); neither is decoded.
    """

    frames: int = 0
    j1939_frames: int = 0
    non_j1939: int = 0
    error_frames: int = 0
    remote_frames: int = 0
    fd_frames: int = 0
    overlength: int = 0
    malformed: int = 0
    unknown_pgn: int = 0
    first_timestamp: Optional[float] = None
    last_timestamp: Optional[float] = None
    per_pgn: dict[int, int] = field(default_factory=dict)
    per_source: dict[int, int] = field(default_factory=dict)
    malformed_per_source: dict[int, int] = field(default_factory=dict)
    reassembled: dict[int, int] = field(default_factory=dict)
    spn_not_available: dict[SpnKey, int] = field(default_factory=dict)
    spn_error: dict[SpnKey, int] = field(default_factory=dict)
    spn_invalid: dict[SpnKey, int] = field(default_factory=dict)
    spn_truncated: dict[SpnKey, int] = field(default_factory=dict)
    transport: dict[str, int] = field(default_factory=dict)
    # measurement name -> {'source', 'emitted', 'dropped', 'switches'} (J1939Ingest.stats)
    measurements: dict[str, dict[str, int]] = field(default_factory=dict)

    @property
    def duration_s(self) -> float:
        """Return the time between the first and the last frame (0 for fewer than two)."""
        if self.first_timestamp is None or self.last_timestamp is None:
            return 0.0
        return max(0.0, self.last_timestamp - self.first_timestamp)


def _add(target: dict[_K, int], key: _K, n: int) -> None:
    if n:
        target[key] = target.get(key, 0) + n


class J1939Decoder:
    """
    Decode CanFrames into DecodedValues; counts everything it skips (see :attr:`stats`).

    ``table`` is a :class:`~brake_monitor.j1939.signals.SignalTable` (default: the standard
    table); ``bam_timeout_s`` is the BAM inter-packet timeout (J1939-21 T1, 750 ms).
    :meth:`decode` handles one frame; :meth:`decode_batch` a whole recording at once (numpy,
    same rules, same counters).
    """

    #: ``(definitions, PGN -> group index)`` of the batch decoder, set on first use
    #: (:func:`brake_monitor.j1939.batch._lookup`).
    _batch_lookup: tuple[list[PgnDef], NDArray[np.int16]]

    def __init__(self, table: Optional[SignalTable] = None, bam_timeout_s: float = T1_S) -> None:
        self.table = table if table is not None else SignalTable()
        self.transport = BamReassembler(bam_timeout_s)
        self._groups = {id(d): compile_group(d) for d in self.table.definitions()}
        # id(definition) -> fused decode + measure function (attached)
        self._measure: dict[int, MeasureFn] = {}
        self._convert: Optional[ConvertFn] = None
        # can_id -> [count, fast, pgn, sa, kind, malformed, da, group, measure]
        self._routes: dict[int, Route] = {}
        # per_pgn, per_source, malformed_per_source: {key: count}; unknown_pgn, bad_id: counts
        self._totals: dict[str, Any] = {'per_pgn': {}, 'per_source': {},
                                        'malformed_per_source': {}, 'unknown_pgn': 0,
                                        'bad_id': 0}
        self._non_j1939 = 0
        self._error_frames = 0
        self._remote = 0
        self._fd = 0
        self._overlength = 0
        self._first_ts: Optional[float] = None
        self._last_ts: Optional[float] = None
        self._reassembled: dict[int, int] = {}
        self._reassembled_routes: dict[tuple[int, int], Route] = {}

    def group(self, pgn: int, sa: int) -> Optional[CompiledGroup]:
        """Return the :class:`~brake_monitor.j1939.plan.CompiledGroup` for PGN + SA, or None."""
        d = self.table.lookup(pgn, sa)
        return None if d is None else self._groups[id(d)]

    def groups(self) -> list[CompiledGroup]:
        """Return every compiled group."""
        return list(self._groups.values())

    def attach_measurements(self, targets: Mapping[str, Target], measurement: type[Measurement],
                            switch: SwitchFn, convert: ConvertFn) -> None:
        """
        Compile the fused decode + measure path used by :meth:`decode_measure`.

        ``targets``: signal name -> ``(measurement name, factor, state)`` of a
        :class:`~brake_monitor.j1939.ingest.MeasurementMapper`, ``switch`` its source
        switch rule, ``convert`` its ``convert`` (for values that take the general path).
        """
        self._measure = {key: compile_measure(g, targets, measurement, switch, convert)
                         for key, g in self._groups.items()}
        self._convert = convert
        for route in self._routes.values():
            g = route[7]
            route[8] = self._measure[id(g.definition)] if g is not None else None

    def _route(self, can_id: int) -> Route:
        """Parse an identifier once: ``[count, fast, pgn, sa, kind, malformed, da, group, m]``."""
        if self._first_ts is None:
            self._first_ts = self._last_ts
        if len(self._routes) >= _MAX_ROUTES:
            self._fold_routes(self._totals)
            self._routes.clear()
        if can_id >> 29 or can_id < 0:
            route: Route = [0, None, None, None, _BAD_ID, 0, None, None, None]
        else:
            pgn, sa, da, _ = pgn_of(can_id)
            g = self.group(pgn, sa)
            kind = _DECODE if g is not None else (
                _TP_CM if pgn == PGN_TP_CM else _TP_DT if pgn == PGN_TP_DT else _UNKNOWN)
            route = [0, g.fast if g else None, pgn, sa, kind, 0, da, g,
                     self._measure.get(id(g.definition)) if g else None]
        self._routes[can_id] = route
        return route

    # Not a method (no self): builds the methods decode / decode_measure at class creation.
    def _decoding(name: str, slot: int,  # type: ignore[misc]  # noqa: N805
                  general: Callable[[J1939Decoder, Route, float, bytes], list[_V]],
                  doc: str) -> Callable[[J1939Decoder, CanFrame], list[_V]]:
        """Return a per-frame method that calls route[``slot``] (the generated function)."""
        def run(self: J1939Decoder, frame: CanFrame) -> list[_V]:
            ts = frame.timestamp
            self._last_ts = ts
            if frame.is_extended and not frame.is_error and not frame.is_remote and \
                    not frame.is_fd and len(frame.data) <= 8 and (frame.dlc or 0) <= 8:
                route = self._routes.get(frame.arbitration_id)
                if route is None:
                    route = self._route(frame.arbitration_id)
                route[0] += 1
                fn = route[slot]
                if fn is not None:
                    return fn(ts, route[3], frame.data, route)
                return general(self, route, ts, frame.data)
            self._skipped(frame)
            return []
        run.__name__ = name
        run.__qualname__ = f'J1939Decoder.{name}'
        run.__doc__ = doc
        return run

    def _transport_measure(self, route: Route, ts: float, data: bytes) -> list[Measurement]:
        """Handle a J1939 frame of no decoded group; return its Measurements (BAM)."""
        values: list[Any] = self._transport_frame(route, ts, data)  # [] passes as is
        # decode_measure runs after attach_measurements only, so _convert is set
        return self._convert(values) if values else values  # type: ignore[misc]

    def _transport_frame(self, route: Route, ts: float, data: bytes) -> list[DecodedValue]:
        """Handle a J1939 frame of no decoded group: TP.CM / TP.DT go to BAM reassembly."""
        kind = route[4]
        if kind == _TP_DT:
            done = self.transport.data(ts, route[3], route[6], data)
            if done is not None:
                return self._reassembled_message(ts, route[3], *done)
        elif kind == _TP_CM:
            self.transport.connection(ts, route[3], route[6], data)
        return []

    def _skipped(self, frame: CanFrame) -> None:
        """Count a frame that is not J1939 data: error, CAN FD, over-length, 11-bit, remote."""
        if self._first_ts is None:
            self._first_ts = frame.timestamp
        if frame.is_error:
            self._error_frames += 1
        elif frame.is_fd:
            self._fd += 1
        elif not frame.is_remote and (len(frame.data) > 8 or (frame.dlc or 0) > 8):
            self._overlength += 1
        elif not frame.is_extended:
            self._non_j1939 += 1
        else:
            self._remote += 1

    decode = _decoding('decode', 1, _transport_frame, """
        Return the valid values in ``frame`` (empty for skipped or unknown frames).

        ``frame``: a :class:`~brake_monitor.frames.CanFrame`; the values are
        :class:`DecodedValue` s in signal-table order.
        """)
    decode_measure = _decoding('decode_measure', 8, _transport_measure, """
        Return the Measurements in ``frame`` (:meth:`attach_measurements` first).

        The same as ``convert(decode(frame))``, values, counters and source selection alike,
        without the DecodedValues in between (the fused functions of the groups).
        """)
    del _decoding

    def _reassembled_message(self, ts: float, sa: int, pgn: int,
                             payload: bytes) -> list[DecodedValue]:
        """Decode a message completed by BAM; it has its own route (counts, malformed)."""
        self._reassembled[pgn] = self._reassembled.get(pgn, 0) + 1
        g = self.group(pgn, sa)
        if g is None:
            return []
        route = self._reassembled_routes.get((pgn, sa))
        if route is None:
            route = self._reassembled_routes[(pgn, sa)] = [0, g.fast, pgn, sa, _DECODE, 0,
                                                           0xFF, g, None]
        route[0] += 1
        return decode_generic(g.plan, ts, pgn, sa, payload, route)

    def decode_all(self, frames: Iterable[CanFrame]) -> list[DecodedValue]:
        """Decode an iterable of frames one by one; return every value, in order."""
        out: list[DecodedValue] = []
        decode = self.decode
        for f in frames:
            out.extend(decode(f))
        return out

    def decode_batch(self, frames: Iterable[CanFrame]) -> DecodedBatch:
        """
        Decode a sequence of frames at once (numpy); return a :class:`~.batch.DecodedBatch`.

        Same rules and counters as :meth:`decode` frame by frame; for bag replay and the CLI.
        """
        from brake_monitor.j1939.batch import decode_batch
        return decode_batch(self, frames)

    def decode_arrays(self, arrays: FrameArrays) -> DecodedBatch:
        """
        Decode columnar frames at once; return a :class:`~.batch.DecodedBatch`.

        ``arrays``: :class:`~brake_monitor.frames.FrameArrays` (what
        ``BagFrameReader.read_arrays`` yields). The fastest path: no CanFrame objects. Same
        rules and counters as :meth:`decode`; consecutive chunks continue one stream.
        """
        from brake_monitor.j1939.batch import decode_arrays
        return decode_arrays(self, arrays)

    def finish(self) -> None:
        """End of input: count BAM sessions still open as incomplete."""
        self.transport.finish()

    def _fold_routes(self, totals: dict[str, Any]) -> None:
        """Add the per-identifier counts of the route cache to ``totals``."""
        for cid, r in self._routes.items():
            count = r[0]
            if not count:
                continue
            if r[4] == _BAD_ID:
                totals['bad_id'] += count
                continue
            pgn, sa = r[2], r[3]
            _add(totals['per_pgn'], pgn, count)
            _add(totals['per_source'], sa, count)
            if r[4] == _UNKNOWN:
                totals['unknown_pgn'] += count
            _add(totals['malformed_per_source'], sa, r[5])

    @property
    def stats(self) -> DecoderStats:
        """Return a :class:`DecoderStats` snapshot."""
        totals: dict[str, Any] = {k: (dict(v) if isinstance(v, dict) else v)
                                  for k, v in self._totals.items()}
        self._fold_routes(totals)
        st = DecoderStats(non_j1939=self._non_j1939 + totals['bad_id'],
                          error_frames=self._error_frames, remote_frames=self._remote,
                          fd_frames=self._fd, overlength=self._overlength,
                          first_timestamp=self._first_ts, last_timestamp=self._last_ts,
                          reassembled=dict(self._reassembled),
                          transport=dict(self.transport.stats), per_pgn=totals['per_pgn'],
                          per_source=totals['per_source'], unknown_pgn=totals['unknown_pgn'],
                          malformed_per_source=totals['malformed_per_source'])
        st.transport['open_sessions'] = self.transport.open_sessions
        st.j1939_frames = sum(st.per_pgn.values())
        for r in self._reassembled_routes.values():
            _add(st.malformed_per_source, r[3], r[5])
        st.malformed = sum(st.malformed_per_source.values()) + self.transport.stats['malformed']
        st.frames = (st.j1939_frames + st.non_j1939 + st.error_frames + st.remote_frames
                     + st.fd_frames + st.overlength)
        for g in self._groups.values():
            for e in g.plan:
                for target, n in zip((st.spn_not_available, st.spn_error, st.spn_invalid,
                                      st.spn_truncated), e.counters):
                    _add(target, e.key, n)
        return st
