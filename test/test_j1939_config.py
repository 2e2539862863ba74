# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
J1939 configuration: proprietary PGNs from YAML, preferred sources and fallback, bad input.

Also the BAM session rules of J1939-21 (one session per sender, sequence numbers 1..N,
T1 = 750 ms) and the SI conversions of the measurement layer (docs/architecture.md).
"""

import math
from pathlib import Path

from brake_monitor.errors import ConfigError
from brake_monitor.frames import CanFrame
from brake_monitor.j1939.config import J1939Config, load_j1939_config
from brake_monitor.j1939.decoder import J1939Decoder
from brake_monitor.j1939.encoder import encode, J1939Encoder
from brake_monitor.j1939.ingest import J1939Ingest
from brake_monitor.j1939.signals import make_id
from brake_monitor.measurement import measurement_names
import pytest

PROP_YAML = """
can_ingest:
  ros__parameters:
    j1939:
      proprietary:
        enabled: true
        measurements: ["drum_temperature_c.axle1_left", "drum_temperature_c.axle1_right",
                       "drum_temperature_c.trailer"]
        units: ["degC", "degC", "degC"]
        pgn: [65400, 65400, 65401]
        source_address: [161, 161, 161]
        start_bit: [0, 16, 8]
        length_bits: [16, 16, 12]
        scale: [0.1, 0.1, 0.5]
        offset: [-40.0, -40.0, 0.0]
        minimum: [-40.0, -40.0, -100.0]
        maximum: [1200.0, 1200.0, 900.0]
        encoding: ["j1939", "j1939", "signed"]
"""


def _ingest(tmp_path, text):
    path = tmp_path / 'j1939_test.yaml'
    path.write_text(text)
    return J1939Ingest(load_j1939_config([path])), path


def test_proprietary_pgn_from_configuration(tmp_path):
    ing, _ = _ingest(tmp_path, PROP_YAML)
    enc = J1939Encoder(ing.table)
    frames = enc.encode(65400, {'drum_temperature_c.axle1_left': 250.0,
                                'drum_temperature_c.axle1_right': None}, 161, timestamp=5.0)
    frames += enc.encode(65401, {'drum_temperature_c.trailer': -12.5}, 161, timestamp=5.1)
    assert frames[0].arbitration_id == 0x18FF78A1  # Proprietary B, PF 0xFF, SA 0xA1
    assert frames[0].data[:2] == (2900).to_bytes(2, 'little')  # (250 + 40) / 0.1
    ms = ing.feed_all(frames)
    assert [(m.name, m.value, m.source_address) for m in ms] == [
        ('drum_temperature_c.axle1_left', 250.0, 161), ('drum_temperature_c.trailer', -12.5, 161)]
    assert ing.stats.spn_not_available == {'drum_temperature_c.axle1_right': 1}
    # the same PGN from another sender is not this module's and is not decoded
    other = CanFrame(6.0, make_id(65400, 0x22), True, frames[0].data, 8)
    assert ing.feed(other) == [] and ing.stats.unknown_pgn == 1


def test_default_config_has_drum_module():
    cfg = load_j1939_config()
    names = [s.name for d in cfg.proprietary for s in d.signals]
    assert names == ['drum_temperature_c.steer', 'drum_temperature_c.drive',
                     'drum_temperature_c.trailer']
    assert all(d.pgn >> 8 == 0xFF for d in cfg.proprietary)  # Proprietary B


@pytest.mark.parametrize('change, parameter', [
    ('pgn: [65400, 65400, 65401]', 'j1939.proprietary.pgn[0]', ),
    ('length_bits: [16, 16, 12]', 'j1939.proprietary.length_bits[0]'),
    ('start_bit: [0, 16, 8]', 'j1939.proprietary.measurements'),
    ('units: ["degC", "degC", "degC"]', 'j1939.proprietary.units'),
])
def test_bad_proprietary_config_is_one_line_error(tmp_path, change, parameter):
    bad = {'pgn: [65400, 65400, 65401]': 'pgn: [61444, 65400, 65401]',  # a standard PGN
           'length_bits: [16, 16, 12]': 'length_bits: [12, 16, 12]',  # j1939 codes need 16
           'start_bit: [0, 16, 8]': 'start_bit: [0, 8, 8]',  # overlapping signals
           'units: ["degC", "degC", "degC"]': 'units: ["degC", "degC"]'}[change]
    text = PROP_YAML.replace(change, bad)
    with pytest.raises(ConfigError) as err:
        _ingest(tmp_path, text)
    msg = str(err.value)
    assert parameter in msg and 'j1939_test.yaml' in msg and '\n' not in msg


def test_unknown_preferred_measurement_is_refused(tmp_path):
    text = """
can_ingest:
  ros__parameters:
    j1939:
      preferred_source:
        measurements: ["engine_speed_rpm"]
        addresses: [0]
"""
    with pytest.raises(ConfigError, match="'engine_speed_rpm' is not a measurement name"):
        _ingest(tmp_path, text)


def _eec1(t, sa, rpm):
    return encode(61444, {190: rpm}, sa, timestamp=t)[0]


def test_preferred_source_and_fallback():
    cfg = J1939Config(preferred_sources={'engine_speed_rad_s': 0x00}, fallback_after_s=1.0,
                      fallback_periods=3.0)
    ing = J1939Ingest(cfg)
    got = []
    for t, sa, rpm in [(0.00, 0x21, 900.0),   # first heard: used until the engine speaks
                       (0.01, 0x00, 1000.0),  # preferred source takes over at once
                       (0.02, 0x21, 900.0),   # dropped
                       (0.50, 0x00, 1000.0),
                       (1.40, 0x21, 900.0),   # engine silent 0.9 s < 1.0 s: still dropped
                       (1.60, 0x21, 900.0),   # silent 1.1 s: fall back to SA 0x21
                       (1.70, 0x21, 900.0),
                       (1.80, 0x00, 1000.0)]:  # engine back: preferred again
        got += [(m.timestamp, m.source_address) for m in ing.feed(_eec1(t, sa, rpm))]
    assert got == [(0.0, 0x21), (0.01, 0x00), (0.5, 0x00), (1.6, 0x21), (1.7, 0x21),
                   (1.8, 0x00)]
    st = ing.stats.measurements['engine_speed_rad_s']
    assert st == {'source': 0x00, 'emitted': 6, 'dropped': 2, 'switches': 3}


def test_non_preferred_sources_are_sticky():
    # no preference for wheel speed: the first sender keeps it while it delivers (CCVS from
    # SA 0x17 and 0x31 on one truck would otherwise interleave)
    ing = J1939Ingest(J1939Config())
    frames = [encode(65265, {84: v}, sa, timestamp=t)[0]
              for t, sa, v in [(0.0, 0x17, 50.0), (0.05, 0x31, 51.0), (0.1, 0x17, 50.0)]]
    assert [m.source_address for m in ing.feed_all(frames)] == [0x17, 0x17]


def test_si_conversions():
    ing = J1939Ingest(J1939Config())
    frames = (encode(65265, {84: 90.0, 597: 1}, 0) + encode(61444, {190: 1200.0, 513: 50.0}, 0)
              + encode(65256, {583: -3.0, 165: 180.0}, 0x1C)
              + encode(65269, {108: 101.0, 171: 20.0}, 0)
              + encode(65267, {584: 48.1234567, 585: 11.5}, 0x1C))
    ms = {m.name: m.value for m in ing.feed_all(frames)}
    assert ms['wheel_speed_mps'] == pytest.approx(25.0)  # 90 km/h
    assert ms['engine_speed_rad_s'] == pytest.approx(1200.0 * 2 * math.pi / 60)
    assert ms['actual_engine_torque_fraction'] == pytest.approx(0.5)
    assert ms['brake_switch'] == 1.0
    assert ms['pitch_rad'] == pytest.approx(math.radians(-3.0))
    assert ms['compass_bearing_rad'] == pytest.approx(math.pi)
    assert ms['barometric_pressure_pa'] == pytest.approx(101000.0)
    assert ms['ambient_temperature_c'] == pytest.approx(20.0)
    assert ms['latitude_deg'] == pytest.approx(48.1234567, abs=1e-7)  # degrees stay degrees
    assert set(ms) <= set(measurement_names())


# Names added by issue 9 (EEC3, SPN 514 / 2978) whose docs/architecture.md line the docs owner
# adds at merge time (branch h9est's report has the text); remove this set then.


def test_measurement_names_are_the_contract():
    text = (Path(__file__).resolve().parents[1] / 'docs' / 'architecture.md').read_text()
    contract = text[text.index('## Measurements'):]
    for name in measurement_names():
        assert f'`{name}`' in contract, name


def _tp(t, sa, pgn, data):
    return CanFrame(t, make_id(pgn, sa, 7, 0xFF), True, bytes(data), len(data))


def test_bam_rules():
    rc = encode(65249, {556: 3000.0}, 0x0F, timestamp=0.0)  # 19 bytes: CM + 3 DT
    assert rc[0].data[:4] == bytes([32, 19, 0, 3]) and rc[0].data[5:] == bytes([0xE1, 0xFE, 0])
    dec = J1939Decoder()
    assert [v.value for v in dec.decode_all(rc)] == [3000.0]
    # sequence error: packets 1, 3
    dec = J1939Decoder()
    assert dec.decode_all([rc[0], rc[1], rc[3]]) == []
    assert dec.stats.transport['sequence_errors'] == 1
    # T1 timeout between packets (J1939-21: 750 ms)
    dec = J1939Decoder()
    late = [rc[0], rc[1], rc[2]._replace(timestamp=0.9), rc[3]._replace(timestamp=0.95)]
    assert dec.decode_all(late) == []
    assert dec.stats.transport['timeouts'] == 1 and dec.stats.transport['orphan_packets'] == 2
    # a new announcement from the same sender replaces the old session; others are separate
    other = encode(65249, {556: 1000.0}, 0x10, timestamp=0.0)
    dec = J1939Decoder()
    out = dec.decode_all([rc[0], other[0], rc[1], other[1], rc[0], rc[1], other[2], rc[2],
                          other[3], rc[3]])
    assert sorted((v.source_address, v.value) for v in out) == [(0x0F, 3000.0), (0x10, 1000.0)]
    assert dec.stats.transport['replaced'] == 1
    # incomplete at the end of the input, and an abort from the sender
    dec = J1939Decoder()
    dec.decode_all(rc[:2])
    dec.decode(_tp(0.2, 0x0F, 0xEC00, [255, 1, 0xFF, 0xFF, 0xFF, 0xE1, 0xFE, 0]))
    dec.decode_all([rc[0], rc[1]])
    dec.finish()
    tp = dec.stats.transport
    assert tp['aborts'] == 1 and tp['incomplete'] == 1 and tp['announcements'] == 2
    # connection mode (RTS to SA 0x03) is not reassembled by a listener, only counted
    dec = J1939Decoder()
    dec.decode(CanFrame(0.0, make_id(0xEC00, 0x0F, 7, 0x03), True,
                        bytes([16, 19, 0, 3, 3, 0xE1, 0xFE, 0]), 8))
    assert dec.stats.transport['connection_mode'] == 1


def test_skipped_frames_are_counted():
    dec = J1939Decoder()
    frames = [CanFrame(0.0, 0x123, False, b'\x01\x02', 2),  # 11-bit
              CanFrame(0.1, 0x0CF00400, True, b'', 0, is_error=True),
              CanFrame(0.2, 0x0CF00400, True, b'', 0, is_remote=True),
              CanFrame(0.3, 0x18FEEE00, True, b'\xff' * 8, 8)]  # ET1: not in the table
    assert dec.decode_all(frames) == []
    st = dec.stats
    assert (st.non_j1939, st.error_frames, st.remote_frames, st.unknown_pgn, st.frames) == \
        (1, 1, 1, 1, 4)
    assert st.per_pgn == {0xFEEE: 1} and st.per_source == {0x00: 1}
