# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Passive reassembly of J1939-21 broadcast multi-packet messages (BAM); never transmits.

A sender announces a message of 9..1785 bytes with TP.CM (PGN 0xEC00, control byte 32 = BAM,
destination global) carrying size, packet count and the packeted PGN, then sends TP.DT frames
(PGN 0xEB00) with sequence numbers 1..N and 7 data bytes each. One session per source address.
A listener has nothing to answer: a wrong sequence number, a gap longer than T1 (750 ms,
J1939-21 5.12.3) or a new announcement before the last packet discards the session, counted.
Connection-mode (RTS/CTS) transfers are addressed to one node and are only counted here.

:func:`bam_transfer_frames` builds the frames of a BAM transfer (for the encoder and the
simulator's VI message); nothing here sends them.
"""

from typing import Any, Callable, Optional

from brake_monitor.frames import CanFrame
from brake_monitor.j1939.signals import GLOBAL_ADDRESS, make_id, PGN_TP_CM, PGN_TP_DT

BAM = 32
RTS = 16
CTS = 17
END_OF_MSG_ACK = 19
ABORT = 255
MAX_SIZE = 1785
T1_S = 0.75
TP_PRIORITY = 7  # J1939-21 default priority of TP.CM / TP.DT

#: Called with ``(timestamp, source address, PGN, payload)`` for every completed message.
MessageListener = Callable[[float, int, int, bytes], None]

COUNTERS = ('announcements', 'completed', 'timeouts', 'sequence_errors', 'replaced',
            'aborts', 'incomplete', 'orphan_packets', 'invalid_announcements',
            'connection_mode', 'malformed')


class BamReassembler:
    """
    Per-source-address BAM sessions; feed TP.CM and TP.DT frames, get whole messages back.

    ``stats`` counts: announcements, completed, timeouts, sequence_errors, replaced (a new
    announcement before the previous message was complete), aborts (a connection abort from
    the sender for the PGN in transfer), incomplete (sessions still open at :meth:`finish`),
    orphan_packets (TP.DT without a session), invalid_announcements, connection_mode (RTS/CTS
    traffic, not reassembled), malformed (TP frames shorter than 8 bytes). Every announced
    session ends exactly once: announcements = completed + timeouts + sequence_errors +
    replaced + aborts + incomplete + open sessions.
    """

    def __init__(self, timeout_s: float = T1_S) -> None:
        self.timeout_s = float(timeout_s)
        # sa -> [pgn, size, packets, next_seq, bytearray, last_ts]
        self._sessions: dict[int, list[Any]] = {}
        self.stats = dict.fromkeys(COUNTERS, 0)
        #: Announced sessions that ended without a message, per packeted PGN (any reason).
        self.failed_per_pgn: dict[int, int] = {}
        #: Callables given every completed message (e.g. the vehicle identification record).
        self.listeners: list[MessageListener] = []

    def connection(self, timestamp: float, source_address: int, destination: int,
                   data: bytes) -> None:
        """Handle one TP.CM frame."""
        st = self.stats
        if len(data) < 8:
            st['malformed'] += 1
            return
        self._expire(timestamp)
        control = data[0]
        if control == BAM:
            size = data[1] | (data[2] << 8)
            packets = data[3]
            pgn = data[5] | (data[6] << 8) | (data[7] << 16)
            if source_address in self._sessions:
                st['replaced'] += 1
                self._failed(self._sessions.pop(source_address))
            if (destination != 0xFF or not 9 <= size <= MAX_SIZE or packets != (size + 6) // 7
                    or pgn > 0x3FFFF):
                st['invalid_announcements'] += 1
                return
            st['announcements'] += 1
            self._sessions[source_address] = [pgn, size, packets, 1, bytearray(), timestamp]
        elif control == ABORT:
            s = self._sessions.get(source_address)
            if s is not None and s[0] == data[5] | (data[6] << 8) | (data[7] << 16):
                del self._sessions[source_address]
                st['aborts'] += 1
                self._failed(s)
            else:
                st['connection_mode'] += 1
        else:
            st['connection_mode'] += 1

    def data(self, timestamp: float, source_address: int, destination: int,
             data: bytes) -> Optional[tuple[int, bytes]]:
        """Handle one TP.DT frame; return ``(pgn, payload)`` when a message is complete."""
        st = self.stats
        if destination != 0xFF:
            st['connection_mode'] += 1
            return None
        if len(data) < 8:
            st['malformed'] += 1
            return None
        s = self._sessions.get(source_address)
        if s is None:
            st['orphan_packets'] += 1
            return None
        if timestamp - s[5] > self.timeout_s:
            st['timeouts'] += 1
            del self._sessions[source_address]
            st['orphan_packets'] += 1
            self._failed(s)
            return None
        if data[0] != s[3]:
            st['sequence_errors'] += 1
            del self._sessions[source_address]
            self._failed(s)
            return None
        s[4] += data[1:8]
        s[5] = timestamp
        if s[3] == s[2]:
            del self._sessions[source_address]
            st['completed'] += 1
            payload = bytes(s[4][:s[1]])
            for listener in self.listeners:
                listener(timestamp, source_address, s[0], payload)
            return s[0], payload
        s[3] += 1
        return None

    def _expire(self, now: float) -> None:
        if not self._sessions:
            return
        for sa in [sa for sa, s in self._sessions.items() if now - s[5] > self.timeout_s]:
            self._failed(self._sessions.pop(sa))
            self.stats['timeouts'] += 1

    def _failed(self, session: list[Any]) -> None:
        """Count a session that ended without its message under its packeted PGN."""
        pgn = session[0]
        self.failed_per_pgn[pgn] = self.failed_per_pgn.get(pgn, 0) + 1

    @property
    def open_sessions(self) -> int:
        """Return the number of sessions waiting for packets."""
        return len(self._sessions)

    def finish(self) -> None:
        """Count sessions still open (end of a recording) as incomplete and drop them."""
        self.stats['incomplete'] += len(self._sessions)
        for s in self._sessions.values():
            self._failed(s)
        self._sessions.clear()


def bam_transfer_frames(pgn: int, payload: bytes, source_address: int, timestamp: float = 0.0,
                        packet_interval_s: float = 0.05,
                        channel: Optional[str] = None) -> list[CanFrame]:
    """
    Return the frames of a BAM transfer of ``payload`` (9..1785 bytes) of ``pgn``.

    J1939-21 5.10.3.5 / 5.10.4: TP.CM_BAM (control byte 32, total size LSB/MSB, packet count,
    0xFF, packeted PGN LSB first) to the global address, then TP.DT packets with sequence
    numbers 1..N and 7 data bytes each, the last one filled with 0xFF, ``packet_interval_s``
    apart (J1939-21 asks 50..200 ms).
    """
    packets = (len(payload) + 6) // 7
    cm = bytes((BAM, len(payload) & 0xFF, len(payload) >> 8, packets, 0xFF, pgn & 0xFF,
                (pgn >> 8) & 0xFF, pgn >> 16))
    frames = [CanFrame(timestamp, make_id(PGN_TP_CM, source_address, TP_PRIORITY,
                                          GLOBAL_ADDRESS), True, cm, 8, channel=channel)]
    dt_id = make_id(PGN_TP_DT, source_address, TP_PRIORITY, GLOBAL_ADDRESS)
    for i in range(packets):
        chunk = payload[7 * i:7 * i + 7]
        frames.append(CanFrame(timestamp + (i + 1) * packet_interval_s, dt_id, True,
                               bytes((i + 1,)) + chunk + b'\xff' * (7 - len(chunk)), 8,
                               channel=channel))
    return frames
