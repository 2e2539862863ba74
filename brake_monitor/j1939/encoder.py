# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
J1939 encoder: values -> :class:`~brake_monitor.frames.CanFrame` s, from the same signal table.

For tests and the simulator (the monitor itself never transmits). A value is written as
``round((value - offset) / scale)``; ``None`` writes the not-available code (all ones,
J1939-71), :data:`ERROR` the error indicator; signals not given and unused bits are all ones.
Groups longer than 8 bytes (RC, EC1) come out as a TP.CM BAM announcement followed by TP.DT
packets (J1939-21), ``packet_interval_s`` apart (J1939-21 asks 50..200 ms).
"""

import math
from typing import Any, Iterable, Mapping, Optional, Union

from brake_monitor.frames import CanFrame
from brake_monitor.j1939.signals import make_id, PgnDef, Signal, SignalTable, SpnKey
from brake_monitor.j1939.transport import bam_transfer_frames


class _ErrorCode:
    """Sentinel: write the SPN's error indicator."""

    def __repr__(self) -> str:
        return 'ERROR'


ERROR = _ErrorCode()

#: What a signal can be given: a value in the SPN's unit, None (not available) or ERROR.
EncodeValue = Union[float, None, _ErrorCode]
#: ``{SPN (int) or signal name (str): value}``; keys typed Any because a Mapping's key type is
#: invariant (a dict[int, float] is no Mapping[int | str, ...]).
EncodeValues = Mapping[Any, EncodeValue]
# one signal: (signal, raw limits, raw ranges)
_Entry = tuple[Signal, tuple[int, int], tuple[int, int, int, int]]


class J1939Encoder:
    """Encode values of one parameter group into frames (see :meth:`encode`)."""

    def __init__(self, table: Optional[SignalTable] = None) -> None:
        self.table = table if table is not None else SignalTable()
        self._cache: dict[tuple[int, Optional[int]], tuple[PgnDef, dict[SpnKey, _Entry]]] = {}

    def _compiled(self, pgn: int,
                  source_address: Optional[int]) -> tuple[PgnDef, dict[SpnKey, _Entry]]:
        key = (pgn, source_address)
        c = self._cache.get(key)
        if c is None:
            d = self.table.find(pgn, source_address)
            by_key: dict[SpnKey, _Entry] = {}
            for s in d.signals:
                entry = (s, s.raw_limits(), s.raw_ranges())
                by_key[s.key] = entry
                by_key[s.name] = entry
            c = self._cache[key] = (d, by_key)
        return c

    def payload(self, pgn: int, values: EncodeValues, source_address: Optional[int] = None,
                errors: Iterable[SpnKey] = ()) -> bytes:
        """
        Return the payload bytes of ``pgn`` with ``values`` ({SPN or name: value or None}).

        Keys in ``errors`` get the error indicator whatever their value. Raises ValueError for
        an unknown key, a non-finite value or one outside the SPN's range.
        """
        d, by_key = self._compiled(pgn, source_address)
        v = (1 << (8 * d.length)) - 1
        todo: dict[SpnKey, EncodeValue] = dict(values)
        for k in errors:
            todo[k] = ERROR
        for k, value in todo.items():
            entry = by_key.get(k)
            if entry is None:
                raise ValueError(f'{d.acronym} (PGN {pgn}) has no signal {k!r}')
            s, (raw_lo, raw_hi), (_, err_lo, err_hi, na_lo) = entry
            mask = (1 << s.length) - 1
            if value is None:
                raw = mask
            elif isinstance(value, _ErrorCode):  # ERROR, its only instance (mypy narrows this)
                if err_lo > err_hi:
                    raise ValueError(f'{s.name} (SPN {s.spn}) has no error code')
                raw = err_lo
            else:
                value = float(value)
                if not math.isfinite(value):
                    raise ValueError(f'{s.name}: value {value} is not finite')
                raw = round((value - s.offset) / s.scale)
                if not raw_lo <= raw <= raw_hi:
                    raise ValueError(f'{s.name} (SPN {s.spn}): {value} {s.unit} is outside '
                                     f'{s.minimum}..{s.maximum}')
                raw &= mask
            v = (v & ~(mask << s.start_bit)) | (raw << s.start_bit)
        return v.to_bytes(d.length, 'little')

    def encode(self, pgn: int, values: EncodeValues, source_address: int = 0,
               priority: Optional[int] = None, timestamp: float = 0.0,
               errors: Iterable[SpnKey] = (), packet_interval_s: float = 0.05,
               channel: Optional[str] = None) -> list[CanFrame]:
        """
        Return the frames carrying ``values`` of ``pgn`` sent by ``source_address``.

        ``values``: {SPN or signal name: value in the SPN's unit, None (not available) or
        :data:`ERROR`}. ``priority`` defaults to the group's (J1939-71). One frame for groups
        of up to 8 bytes; TP.CM BAM + TP.DT frames for longer ones.
        """
        d, _ = self._compiled(pgn, source_address)
        data = self.payload(pgn, values, source_address, errors)
        prio = d.priority if priority is None else priority
        if not d.multipacket:
            return [CanFrame(timestamp, make_id(d.pgn, source_address, prio), True, data,
                             len(data), channel=channel)]
        return bam_transfer_frames(d.pgn, data, source_address, timestamp, packet_interval_s,
                                   channel)


_DEFAULT: Optional[J1939Encoder] = None


def encode(pgn: int, values: EncodeValues, source_address: int = 0,
           priority: Optional[int] = None, timestamp: float = 0.0,
           errors: Iterable[SpnKey] = (), packet_interval_s: float = 0.05,
           table: Optional[SignalTable] = None) -> list[CanFrame]:
    """Encode with the standard table (or ``table``); see :meth:`J1939Encoder.encode`."""
    global _DEFAULT
    if table is not None:
        enc = J1939Encoder(table)
    else:
        if _DEFAULT is None:
            _DEFAULT = J1939Encoder()
        enc = _DEFAULT
    return enc.encode(pgn, values, source_address, priority, timestamp, errors,
                      packet_interval_s)
