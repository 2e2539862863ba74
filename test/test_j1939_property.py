# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Property-based tests (hypothesis) of the J1939 decoder and BAM reassembly.

No frame content makes the decoder raise or emit a value outside its SPN's range; BAM
reassembly survives loss, reordering and duplication.
"""

import math

from brake_monitor.frames import CanFrame
from brake_monitor.frames import FrameArrays
from brake_monitor.j1939.config import J1939Config
from brake_monitor.j1939.decoder import J1939Decoder
from brake_monitor.j1939.encoder import J1939Encoder
from brake_monitor.j1939.ingest import J1939Ingest
from brake_monitor.j1939.signals import make_id, PgnDef, Signal, SignalTable, STANDARD_PGNS
from brake_monitor.measurement import measurement_names
from hypothesis import given, HealthCheck, settings, strategies as st

# A configured proprietary group with the code families the standard table lacks.
PROP = PgnDef(0xFF42, 'PROP', 'test', 6, 1.0, 8, (
    Signal(None, 'drum_temperature_c.signed', 0, 12, 0.25, 0.0, -300.0, 500.0, 'degC',
           'SIGNED'),
    Signal(None, 'drum_temperature_c.raw', 12, 20, 0.01, -10.0, -10.0, 1000.0, 'degC', 'NONE'),
    Signal(None, 'drum_temperature_c.j1939', 32, 16, 0.03125, -273.0, -273.0, 1734.96875,
           'degC', 'B'),
    Signal(None, 'drum_temperature_c.full', 48, 16, 1.0, 0.0, 0.0, 65535.0, 'degC', 'NONE'),
), source_address=0x80)
TABLE = SignalTable(STANDARD_PGNS, (PROP,))
SIGNALS = {(d.pgn, s.key): s for d in TABLE.definitions() for s in d.signals}
PGNS = [d.pgn for d in TABLE.definitions()] + [0xEC00, 0xEB00, 0xEA00, 0xFEEE]

known_id = st.builds(lambda pgn, sa, prio, da: make_id(pgn, sa, prio, da),
                     st.sampled_from(PGNS), st.sampled_from([0x00, 0x80, 0x0B, 0x21]) |
                     st.integers(0, 255), st.integers(0, 7), st.integers(0, 255))
any_id = known_id | st.integers(0, (1 << 29) - 1) | st.integers(0, (1 << 64))
frame = st.builds(CanFrame, st.floats(0, 1e9, allow_nan=False), any_id,
                  st.booleans() | st.just(True),
                  st.binary(min_size=0, max_size=8) | st.binary(min_size=9, max_size=64),
                  st.integers(0, 64), st.booleans() | st.just(False),
                  st.booleans() | st.just(False))


def _check(values):
    for v in values:
        s = SIGNALS[(v.pgn, v.spn if v.spn is not None else v.name)]
        assert math.isfinite(v.value) and s.minimum <= v.value <= s.maximum, (v, s)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(frame, max_size=40))
def test_random_frames_never_raise_never_out_of_range(frames):
    one = J1939Decoder(TABLE)
    values = one.decode_all(frames)
    _check(values)
    many = J1939Decoder(TABLE)
    assert many.decode_batch(frames).to_values() == values  # same rules in the batch path
    assert many.stats == one.stats
    st_ = one.stats
    assert st_.frames == len(frames)


def _bam_frames(encoder, pgn, sa, payload_values, t0):
    return encoder.encode(pgn, payload_values, sa, timestamp=t0, packet_interval_s=0.05)


@settings(max_examples=200, deadline=None)
@given(st.data())
def test_bam_loss_reordering_duplication(data):
    enc = J1939Encoder(TABLE)
    sessions = []
    for sa in data.draw(st.lists(st.sampled_from([0x00, 0x0F, 0x10, 0x29]), min_size=1,
                                 max_size=3, unique=True)):
        pgn = data.draw(st.sampled_from([65249, 65251]))
        key = 556 if pgn == 65249 else 544
        value = float(data.draw(st.integers(0, 64255)))
        frames = _bam_frames(enc, pgn, sa, {key: value}, data.draw(st.floats(0, 2)))
        sessions.append((sa, key, value, frames))
    stream = [f for _, _, _, fr in sessions for f in fr]
    ops = data.draw(st.lists(st.tuples(st.sampled_from(['drop', 'swap', 'dup', 'late']),
                                       st.integers(0, 10 ** 6)), max_size=6))
    for op, k in ops:
        if not stream:
            break
        i = k % len(stream)
        if op == 'drop':
            del stream[i]
        elif op == 'swap' and len(stream) > 1:
            j = (i + 1) % len(stream)
            stream[i], stream[j] = stream[j], stream[i]
        elif op == 'dup':
            stream.insert(i, stream[i])
        elif op == 'late':  # a gap longer than T1 (750 ms)
            stream[i:] = [f._replace(timestamp=f.timestamp + 1.0) for f in stream[i:]]
    dec = J1939Decoder(TABLE)
    values = dec.decode_all(stream)
    _check(values)
    sent = {(sa, key): value for sa, key, value, _ in sessions}
    for v in values:  # whatever completes carries exactly what was sent
        assert sent[(v.source_address, v.spn)] == v.value
    if not ops:
        assert len(values) == len(sessions)
    dec.finish()
    tp = dec.stats.transport
    assert tp['announcements'] == (tp['completed'] + tp['timeouts'] + tp['sequence_errors'] +
                                   tp['replaced'] + tp['aborts'] + tp['incomplete'] +
                                   tp['open_sessions'])
    assert tp['completed'] == len(values)  # one value per completed message


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 3), st.binary(min_size=8, max_size=8), st.lists(
    st.binary(min_size=0, max_size=8), max_size=20))
def test_random_tp_traffic_never_raises(sa, cm, dts):
    cm_frame = CanFrame(0.0, make_id(0xEC00, sa, 7, 0xFF), True, bytes([32]) + cm[1:], 8)
    frames = [cm_frame] + [CanFrame(0.01 * (i + 1), make_id(0xEB00, sa, 7, 0xFF), True, d,
                                    len(d)) for i, d in enumerate(dts)]
    dec = J1939Decoder(TABLE)
    _check(dec.decode_all(frames))
    many = J1939Decoder(TABLE)
    many.decode_batch(frames)
    assert many.stats == dec.stats


@settings(max_examples=150, deadline=None)
@given(st.data())
def test_random_values_round_trip_within_resolution(data):
    d = data.draw(st.sampled_from(TABLE.definitions()))
    values = {}
    for s in d.signals:
        if data.draw(st.booleans()):
            values[s.key] = data.draw(st.floats(s.minimum, s.maximum))
        else:
            values[s.key] = None  # not available
    enc = J1939Encoder(TABLE)
    sa = d.source_address if d.source_address is not None else data.draw(st.integers(0, 253))
    frames = enc.encode(d.pgn, values, sa, timestamp=1.0)  # any value in range encodes
    dec = J1939Decoder(TABLE)
    got = {v.spn if v.spn is not None else v.name: v.value for v in dec.decode_all(frames)}
    for s in d.signals:
        if values[s.key] is None:
            assert s.key not in got or s.codes in ('NONE', 'SIGNED')
        else:
            assert abs(got[s.key] - values[s.key]) <= s.resolution / 2 * (1 + 1e-9) + 1e-9


# --- the fast paths give what frame-by-frame decoding gives ---------------------------------

SENDERS = [0x00, 0x17, 0x21, 0x31, 0x80]
NAMES = measurement_names() + [s.name for s in PROP.signals]


@st.composite
def truck_streams(draw):
    """Draw a recording: time-ordered frames of known PGNs from a few senders, any payload."""
    n = draw(st.integers(0, 80))
    t = draw(st.floats(0, 1e6))
    frames = []
    for _ in range(n):
        t += draw(st.sampled_from([0.0, 0.001, 0.01, 0.3, 2.0]))  # gaps beyond the fallback
        kind = draw(st.integers(0, 9))
        if kind == 0:  # anything at all
            frames.append(draw(frame))
            continue
        pgn = draw(st.sampled_from(PGNS))
        sa = draw(st.sampled_from(SENDERS))
        data = draw(st.binary(min_size=8, max_size=8) | st.binary(max_size=8) |
                    st.just(b'\x00' * 8))
        frames.append(CanFrame(t, make_id(pgn, sa, 6), True, data, len(data)))
    return frames


configs = st.builds(
    lambda pref, after, periods: J1939Config(preferred_sources=pref, fallback_after_s=after,
                                             fallback_periods=periods, proprietary=(PROP,)),
    st.dictionaries(st.sampled_from(NAMES), st.sampled_from(SENDERS), max_size=6),
    st.sampled_from([0.0, 0.05, 1.0]), st.sampled_from([0.0, 3.0]))


def _reference(config, frames):
    """Frame by frame, unfused: decoder.decode then mapper.convert (the definition)."""
    ing = J1939Ingest(config)
    out = []
    for f in frames:
        values = ing.decode(f)
        if values:
            out.extend(ing.measure(values))
    return out, ing


def _chunks(frames, cuts):
    bounds = sorted({0, len(frames), *(c % (len(frames) + 1) for c in cuts)})
    return [frames[a:b] for a, b in zip(bounds, bounds[1:])]


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(truck_streams(), configs, st.lists(st.integers(0, 10 ** 6), max_size=4))
def test_fast_paths_equal_frame_by_frame(frames, config, cuts):
    want, ref = _reference(config, frames)
    ref.finish()
    fused = J1939Ingest(config)
    assert [m for f in frames for m in fused.feed(f)] == want  # generated decode + measure
    fused.finish()
    assert fused.stats == ref.stats
    try:
        FrameArrays.from_frames(frames)
    except OverflowError:
        return  # identifiers beyond 63 bits have no arrays (bags carry 32-bit ones)
    columnar = J1939Ingest(config)
    got = []
    for chunk in _chunks(frames, cuts):  # chunks continue one stream (BAM, selection)
        batch = columnar.feed_arrays(FrameArrays.from_frames(chunk))
        got.extend(batch.to_list())
        assert len(batch) == len(batch.to_list()) == sum(batch.counts().values())
    columnar.finish()
    assert got == want
    assert columnar.stats == ref.stats
    decoder = J1939Decoder(TABLE)
    values = [v for c in _chunks(frames, cuts)
              for v in decoder.decode_arrays(FrameArrays.from_frames(c)).to_values()]
    assert values == J1939Decoder(TABLE).decode_all(frames)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(frame, max_size=40))
def test_frame_arrays_round_trip(frames):
    try:
        arrays = FrameArrays.from_frames(frames)
    except OverflowError:
        return
    assert arrays.to_frames() == frames
    assert [arrays.frame(i) for i in range(len(frames))] == frames
    cut = len(frames) // 3
    parts = [arrays.take(slice(0, cut)), arrays.take(slice(cut, None))]
    assert FrameArrays.concatenate(parts).to_frames() == frames


def test_many_source_switches_in_one_column():
    """CCVS1 from SA 0x17 and 0x31 in turns, each silent beyond the fallback: every switch."""
    config = J1939Config(fallback_after_s=0.5, fallback_periods=0.0)
    enc = J1939Encoder()
    frames = []
    t = 0.0
    for burst in range(60):  # more switches than the vectorised selection takes (16)
        sa = (0x17, 0x31)[burst % 2]
        for _ in range(5):
            t += 0.1
            frames += enc.encode(65265, {84: 10.0 + burst}, sa, timestamp=t)
        t += 1.0
    want, ref = _reference(config, frames)
    columnar = J1939Ingest(config)
    assert columnar.feed_arrays(FrameArrays.from_frames(frames)).to_list() == want
    assert columnar.stats == ref.stats
    assert ref.stats.measurements['wheel_speed_mps']['switches'] == 59
