# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Vehicle Identification (VI, PGN 65260): the VIN (SPN 237) as text, per source address.

The VIN is a string, not a number: it has no place in the float :class:`Measurement` stream,
the estimator never uses it, and it is sent a few times per drive at most. So it gets its own
channel: :class:`VehicleIdentification` listens to the BAM reassembler
(:attr:`~brake_monitor.j1939.transport.BamReassembler.listeners`) and keeps a per-source record
that :class:`~brake_monitor.j1939.ingest.J1939Ingest` exposes as ``ingest.identification``
(replay's summary and the fleet row read it there).

SPN 237 (J1939-71): ASCII, variable length, delimited by '*'. :func:`decode_vin` takes the
bytes before the first '*' (the whole payload when a sender leaves the '*' off), drops padding
(NUL, 0xFF, spaces) at the end and accepts printable ASCII only; a 17-character ISO 3779 VIN is
usual but not required (J1939 allows up to 200 bytes). Rejected payloads are counted
(``invalid``), and so are VI transfers the reassembler discarded (``failed_transfers``: wrong
sequence number, T1 timeout, abort, replaced, unfinished at the end of the recording).
"""

from dataclasses import dataclass, field
from typing import Optional

from brake_monitor.frames import CanFrame
from brake_monitor.j1939.signals import make_id, PGN_VI, TEXT_DELIMITER, VI_PRIORITY
from brake_monitor.j1939.signals import VIN_MAX_BYTES
from brake_monitor.j1939.transport import bam_transfer_frames, BamReassembler, MAX_SIZE

_PADDING = b'\x00\xff '


def decode_vin(payload: bytes) -> Optional[str]:
    """Return the VIN (SPN 237) of a VI payload, or None when it is no printable ASCII text."""
    text = payload.split(TEXT_DELIMITER, 1)[0].rstrip(_PADDING)
    if not text or len(text) > VIN_MAX_BYTES or any(not 0x20 <= b <= 0x7E for b in text):
        return None
    return text.decode('ascii').strip()


def vi_payload(vin: str) -> bytes:
    """Return the VI payload of ``vin``: its ASCII bytes and the '*' delimiter (SPN 237)."""
    data = vin.encode('ascii')
    if not data or len(data) > VIN_MAX_BYTES or TEXT_DELIMITER in data \
            or any(not 0x20 <= b <= 0x7E for b in data):
        raise ValueError(f'VIN {vin!r}: 1..{VIN_MAX_BYTES} printable ASCII characters, no "*"')
    return data + TEXT_DELIMITER


def bam_frames(pgn: int, payload: bytes, source_address: int, timestamp: float = 0.0,
               packet_interval_s: float = 0.05, channel: Optional[str] = None,
               priority: int = VI_PRIORITY) -> list[CanFrame]:
    """
    Return the frames sending ``payload`` of ``pgn``: one frame up to 8 bytes, else BAM.

    The BAM frames are :func:`~brake_monitor.j1939.transport.bam_transfer_frames` (J1939-21
    5.10.3.5 / 5.10.4); a payload over 1785 bytes is a ValueError.
    """
    if len(payload) <= 8:
        return [CanFrame(timestamp, make_id(pgn, source_address, priority), True, payload,
                         len(payload), channel=channel)]
    if len(payload) > MAX_SIZE:
        raise ValueError(f'PGN {pgn}: {len(payload)} bytes, BAM carries at most {MAX_SIZE}')
    return bam_transfer_frames(pgn, payload, source_address, timestamp, packet_interval_s,
                               channel)


def vi_frames(vin: str, source_address: int = 0x00, timestamp: float = 0.0,
              packet_interval_s: float = 0.05) -> list[CanFrame]:
    """Return the frames of a VI message carrying ``vin`` (BAM for any VIN over 7 chars)."""
    return bam_frames(PGN_VI, vi_payload(vin), source_address, timestamp, packet_interval_s)


@dataclass
class SourceVin:
    """What one source address said about the VIN."""

    vin: str
    first_timestamp: float
    last_timestamp: float
    messages: int = 1


@dataclass
class VehicleIdentification:
    """
    The VINs the bus carried, per source address, with counts (see the module docstring).

    ``messages``: VI messages received; ``invalid``: of them not a VIN; ``changed``: a source
    sent a VIN other than its previous one (the record keeps the latest).
    """

    sources: dict[int, SourceVin] = field(default_factory=dict)
    messages: int = 0
    invalid: int = 0
    changed: int = 0
    transport: Optional[BamReassembler] = None

    def attach(self, transport: BamReassembler) -> None:
        """Listen to the completed messages of ``transport`` (and read its VI failures)."""
        self.transport = transport
        transport.listeners.append(self.message)

    def message(self, timestamp: float, source_address: int, pgn: int, payload: bytes) -> None:
        """Take one completed message; VI payloads update the source's record."""
        if pgn != PGN_VI:
            return
        self.messages += 1
        vin = decode_vin(payload)
        if vin is None:
            self.invalid += 1
            return
        known = self.sources.get(source_address)
        if known is None or known.vin != vin:
            if known is not None:
                self.changed += 1
            self.sources[source_address] = SourceVin(vin, timestamp, timestamp)
            return
        known.last_timestamp = timestamp
        known.messages += 1

    @property
    def failed_transfers(self) -> int:
        """Return the VI transfers the reassembler discarded (corrupt, partial, aborted)."""
        if self.transport is None:
            return 0
        return self.transport.failed_per_pgn.get(PGN_VI, 0)

    @property
    def vin(self) -> str:
        """
        Return the vehicle's VIN ('' when none was seen).

        The VIN sent in most messages; on a tie, the one first seen. A truck answers from one
        controller (usually the engine, SA 0); several VINs are reported by :attr:`vins`.
        """
        if not self.sources:
            return ''
        counts: dict[str, tuple[int, float]] = {}
        for s in self.sources.values():
            n, first = counts.get(s.vin, (0, s.first_timestamp))
            counts[s.vin] = (n + s.messages, min(first, s.first_timestamp))
        return min(counts, key=lambda v: (-counts[v][0], counts[v][1]))

    @property
    def vins(self) -> dict[int, str]:
        """Return ``{source address: VIN}``."""
        return {sa: s.vin for sa, s in sorted(self.sources.items())}

    def source_of(self, vin: str) -> Optional[int]:
        """Return the first source address that sent ``vin`` (None if none did)."""
        for sa, s in sorted(self.sources.items()):
            if s.vin == vin:
                return sa
        return None

    def summary_line(self) -> str:
        """Return one line for replay's summary ('' when there was no VI traffic at all)."""
        if not (self.messages or self.failed_transfers):
            return ''
        vin = self.vin
        sa = self.source_of(vin) if vin else None
        head = (f'vehicle identification (PGN 65260): VIN {vin} from SA {sa:#04x}'
                if vin else 'vehicle identification (PGN 65260): no valid VIN')
        others = sorted(set(self.vins.values()) - {vin})
        extra = [f'{self.messages} message(s)']
        if others:
            extra.append(f'other VIN(s) {", ".join(others)}')
        if self.invalid:
            extra.append(f'{self.invalid} not a VIN')
        if self.failed_transfers:
            extra.append(f'{self.failed_transfers} transfer(s) lost')
        return f'{head} ({", ".join(extra)})'
