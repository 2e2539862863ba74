# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Round trip of every SPN in the signal table: values -> encoder -> frames -> decoder.

Directly and through a candump -l log file written by python-can (CanutilsLogWriter) and read
back by python-can's LogReader. Not-available (all ones) and error codes (J1939-71 Table 1)
come back as missing values, counted per SPN.
"""

import math
import random

from brake_monitor.j1939.config import load_j1939_config
from brake_monitor.j1939.decoder import J1939Decoder
from brake_monitor.j1939.encoder import encode, ERROR, J1939Encoder
from brake_monitor.j1939.signals import pgn_of, SignalTable, STANDARD_PGNS
import can
from helpers.j1939_helpers import message_from_frame, read_log
import pytest

TABLE = SignalTable(STANDARD_PGNS, load_j1939_config().proprietary)
DEFS = TABLE.definitions()
SA = {d.pgn: (d.source_address if d.source_address is not None else 0x00) for d in DEFS}


def _known_values(d, rng):
    """Per signal: the range ends, and values between raw steps (must round to the nearest)."""
    cases = []
    for pick in ('lo', 'hi', 'mid', 'random'):
        values = {}
        for s in d.signals:
            lo, hi = s.raw_limits()
            raw = {'lo': lo, 'hi': hi, 'mid': (lo + hi) // 2,
                   'random': rng.randint(lo, hi)}[pick]
            value = raw * s.scale + s.offset
            if pick == 'random' and lo < raw < hi:
                value += rng.uniform(-0.49, 0.49) * s.scale  # off the raw grid
            values[s.key] = value
        cases.append(values)
    return cases


def _decoded(values_list):
    return {(v.pgn, v.spn if v.spn is not None else v.name): v for v in values_list}


def _check_close(d, sent, got):
    for s in d.signals:
        v = got[(d.pgn, s.key)]
        assert abs(v.value - sent[s.key]) <= s.resolution / 2 + 1e-9 * max(1, abs(v.value)), s
        assert s.minimum <= v.value <= s.maximum
        assert v.unit == s.unit and v.name == s.name and v.source_address == SA[d.pgn]


@pytest.mark.parametrize('d', DEFS, ids=[d.acronym for d in DEFS])
def test_every_spn_round_trips(d):
    rng = random.Random(d.pgn)
    enc = J1939Encoder(TABLE)
    for sent in _known_values(d, rng):
        dec = J1939Decoder(TABLE)
        frames = enc.encode(d.pgn, sent, SA[d.pgn], timestamp=10.0)
        if d.multipacket:
            assert len(frames) == 1 + math.ceil(d.length / 7)  # TP.CM BAM + TP.DT packets
            assert pgn_of(frames[0].arbitration_id)[0] == 0xEC00
        else:
            assert len(frames) == 1 and len(frames[0].data) == 8
        got = _decoded(dec.decode_all(frames))
        assert len(got) == len(d.signals)
        _check_close(d, sent, got)


@pytest.mark.parametrize('d', DEFS, ids=[d.acronym for d in DEFS])
def test_not_available_and_error_come_back_missing(d):
    enc = J1939Encoder(TABLE)
    for s in d.signals:
        dec = J1939Decoder(TABLE)
        frames = enc.encode(d.pgn, {s.key: None}, SA[d.pgn])
        assert s.key not in {v.spn if v.spn is not None else v.name
                             for v in dec.decode_all(frames)}
        if s.codes not in ('NONE', 'SIGNED'):
            assert dec.stats.spn_not_available.get(s.key) == 1
        _, err_lo, err_hi, _ = s.raw_ranges()
        dec = J1939Decoder(TABLE)
        if err_lo > err_hi:  # EBC5 states (10 = reserved), 4-bit modes: no error code
            with pytest.raises(ValueError, match='no error code'):
                enc.encode(d.pgn, {s.key: ERROR}, SA[d.pgn])
            continue
        values = dec.decode_all(enc.encode(d.pgn, {}, SA[d.pgn], errors=[s.key]))
        assert s.key not in {v.spn for v in values}
        st = dec.stats
        assert st.spn_error == {s.key: 1}
        assert st.spn_not_available.get(s.key) is None  # error is counted apart from N/A


def test_short_frame_leaves_later_spns_missing():
    # EEC1 with 4 bytes: SPN 899/512/513 present, SPN 190 (bytes 4-5) truncated
    full = encode(61444, {899: 0, 512: 10.0, 513: 20.0, 190: 1000.0}, 0x00)[0]
    short = full._replace(data=full.data[:4], dlc=4)
    dec = J1939Decoder()
    got = {v.spn: v.value for v in dec.decode(short)}
    assert got == {899: 0.0, 512: 10.0, 513: 20.0}
    st = dec.stats
    assert st.malformed == 1 and st.spn_truncated == {190: 1}
    assert st.malformed_per_source == {0x00: 1}


def test_encoder_rejects_bad_values():
    with pytest.raises(ValueError, match='outside'):
        encode(65265, {84: 300.0})  # SPN 84 tops out at 250.996 km/h
    with pytest.raises(ValueError, match='no signal'):
        encode(65265, {190: 1.0})  # SPN 190 is in EEC1, not CCVS1
    with pytest.raises(ValueError, match='not finite'):
        encode(61444, {'engine_speed': math.nan})


def test_round_trip_through_candump_log(tmp_path):
    """Every group, from several senders and priorities, through a candump -l file."""
    rng = random.Random(7)
    enc = J1939Encoder(TABLE)
    frames, sent = [], []
    t = 1700000000.0
    for i in range(60):
        d = DEFS[i % len(DEFS)]
        values = rng.choice(_known_values(d, rng))
        sa = SA[d.pgn] if d.source_address is not None else rng.choice((0x00, 0x17, 0x21))
        prio = rng.choice((3, 6, 7))
        t += 0.25  # BAM packets 50 ms apart fit between groups
        frames.extend(enc.encode(d.pgn, values, sa, prio, t))
        sent.append((d, sa, values))
    path = tmp_path / 'roundtrip.log'
    with can.Logger(str(path)) as logger:
        assert isinstance(logger, can.CanutilsLogWriter)
        for f in frames:
            logger.on_message_received(message_from_frame(f))
    back = read_log(path)
    assert [(f.arbitration_id, f.data) for f in back] == \
        [(f.arbitration_id, f.data) for f in frames]
    assert all(abs(a.timestamp - b.timestamp) < 1e-5 for a, b in zip(back, frames))
    dec = J1939Decoder(TABLE)
    values = dec.decode_all(back)
    dec.finish()
    assert dec.stats.transport['completed'] == sum(d.multipacket for d, _, _ in sent)
    by_group = {}
    for v in values:
        by_group.setdefault((v.pgn, v.source_address), []).append(v)
    for d, sa, want in sent:
        group = by_group[(d.pgn, sa)]
        got = {(v.pgn, v.spn if v.spn is not None else v.name): v for v in group[:len(want)]}
        del group[:len(want)]
        for s in d.signals:
            assert abs(got[(d.pgn, s.key)].value - want[s.key]) <= s.resolution / 2 + 1e-6
