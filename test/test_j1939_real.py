# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Real J1939 recordings (../shared/data/j1939_real, third-party trucks) decode as their README says.

Expected speeds and engine speeds are those stated in ../shared/data/j1939_real/README.md.
"""

import math
import re

from brake_monitor.j1939.decoder import J1939Decoder
from brake_monitor.j1939.ingest import J1939Ingest
from helpers.j1939_helpers import read_log
import pytest

RPM = 60.0 / (2 * math.pi)
RECORDINGS = ['candump.log', 'candump_on_a_Kenworth.log',
              'candump_for_CAN_Case_XL_on_Freightliner.log', 'css_canedge_FCBF0606.MF4']


def _values(values, spn, sa=None):
    return [v for v in values if v.spn == spn and (sa is None or v.source_address == sa)]


@pytest.fixture
def real(shared_dir):
    return shared_dir / 'data' / 'j1939_real'


def test_candump_moving_truck(real):
    # README: "truck at ~20.2-20.6 km/h, ~930-951 rpm; EEC1 from SA 0x00 and 0x21, CCVS from
    # SA 0x00/0x17/0x21/0x31, EBC1, ERC1 (SA 0x0F engine retarder), AMB, VDHR"
    frames = read_log(real / 'candump.log')
    assert len(frames) == 166
    dec = J1939Decoder()
    values = dec.decode_all(frames)
    speeds = [v.value for v in _values(values, 84)]
    assert speeds and all(20.1 <= s <= 20.7 for s in speeds)
    assert max(speeds) - min(speeds) >= 0.2  # the speed changes over the 0.2 s
    rpm = [v.value for v in _values(values, 190, sa=0x00)]
    assert len(rpm) >= 20 and all(929.0 <= r <= 952.0 for r in rpm)
    # SA 0x21 sends EEC1 too, all bytes 0xFF: not available, never a number, counted per SPN
    eec1_21 = [f for f in frames if f.arbitration_id == 0x0CF00421]
    assert eec1_21 and all(f.data == b'\xff' * 8 for f in eec1_21)
    assert {v.source_address for v in _values(values, 190)} == {0x00}
    ccvs = {f.arbitration_id & 0xFF for f in frames if (f.arbitration_id >> 8) & 0x3FFFF == 65265}
    assert ccvs == {0x00, 0x17, 0x21, 0x31}  # same PGN from four senders ...
    ccvs_ids = {f.arbitration_id for f in frames if (f.arbitration_id >> 8) & 0x3FFFF == 65265}
    assert {i >> 26 for i in ccvs_ids} == {5, 6}  # ... at two priorities, all decoded as CCVS
    st = dec.stats
    assert st.per_pgn[65265] == sum(1 for f in frames if (f.arbitration_id >> 8) & 0x3FFFF
                                    == 65265)
    assert _values(values, 520, sa=0x0F), 'ERC1 of the engine retarder'
    assert _values(values, 171) and _values(values, 108) and _values(values, 917)
    assert st.spn_not_available[190] == len(eec1_21)
    assert st.non_j1939 == 0 and st.malformed == 0 and st.frames == 166


def test_candump_measurements_prefer_engine(real):
    ing = J1939Ingest()
    ms = ing.feed_all(read_log(real / 'candump.log'))
    eng = [m for m in ms if m.name == 'engine_speed_rad_s']
    assert eng and {m.source_address for m in eng} == {0x00}  # SA 0x21 also sends EEC1
    assert all(929.0 <= m.value * RPM <= 952.0 for m in eng)
    speed = [m for m in ms if m.name == 'wheel_speed_mps']
    assert speed and {m.source_address for m in speed} == {0x00}
    assert all(20.1 / 3.6 <= m.value <= 20.7 / 3.6 for m in speed)
    amb = [m for m in ms if m.name == 'barometric_pressure_pa']
    assert amb and all(50e3 < m.value < 110e3 for m in amb)  # Pa, not kPa


def test_kenworth_parked_engine_off(real):
    # README: "parked, engine off (0 rpm)"
    values = J1939Decoder().decode_all(read_log(real / 'candump_on_a_Kenworth.log'))
    rpm = _values(values, 190)
    assert rpm and all(v.value == 0.0 for v in rpm)


def test_freightliner_idle_with_11_bit_traffic(real):
    # README: "idle ~592 rpm, 0 km/h; 11-bit non-J1939 traffic mixed in"
    path = real / 'candump_for_CAN_Case_XL_on_Freightliner.log'
    ids = re.findall(r'\s(\w+)#', path.read_text())
    n_11bit = sum(1 for i in ids if len(i) == 3)
    frames = read_log(path)
    dec = J1939Decoder()
    values = dec.decode_all(frames)
    rpm = [v.value for v in _values(values, 190, sa=0x00)]
    assert rpm and all(590.0 <= r <= 595.0 for r in rpm)
    assert all(v.value == 0.0 for v in _values(values, 84))
    st = dec.stats
    assert n_11bit > 100 and st.non_j1939 == n_11bit
    assert st.j1939_frames == len(frames) - n_11bit
    assert all(v.pgn > 0x7FF for v in values)  # nothing decoded from an 11-bit frame


def test_mf4_canedge(real):
    # README: "EEC1 and CCVS (SA 0x47)"; in the file EEC1 comes from SA 0x00, CCVS1 from
    # SA 0x47 (0x18FEF147), and EC1 arrives by BAM (TP.CM 0x1CECFF00 / TP.DT 0x1CEBFF00).
    pytest.importorskip('asammdf')
    frames = read_log(real / 'css_canedge_FCBF0606.MF4')
    ing = J1939Ingest()
    ms = ing.feed_all(frames)
    ing.finish()
    speed = [m for m in ms if m.name == 'wheel_speed_mps']
    assert speed and {m.source_address for m in speed} == {0x47}  # fallback: SA 0x00 silent
    eng = [m for m in ms if m.name == 'engine_speed_rad_s']
    assert len(eng) == sum(1 for f in frames if (f.arbitration_id >> 8) & 0x3FFFF == 61444)
    st = ing.stats
    tp = st.transport
    assert tp['announcements'] > 0 and tp['completed'] == tp['announcements']
    assert tp['sequence_errors'] == tp['timeouts'] == tp['incomplete'] == 0
    assert st.reassembled[65251] > 0
    ref = [m for m in ms if m.name == 'engine_reference_torque_nm']
    assert ref and all(200.0 <= m.value <= 4000.0 for m in ref)  # a plausible engine


@pytest.mark.parametrize('name', RECORDINGS)
def test_batch_equals_frame_by_frame(real, name):
    if name.endswith('.MF4'):
        pytest.importorskip('asammdf')
    frames = read_log(real / name)
    one, many = J1939Decoder(), J1939Decoder()
    assert one.decode_all(frames) == many.decode_batch(frames).to_values()
    assert one.stats == many.stats


@pytest.mark.parametrize('name', RECORDINGS)
def test_fast_ingest_paths_equal_frame_by_frame(real, name):
    """Fused feed and columnar feed_arrays (in chunks that cut BAM sessions) = decode + map."""
    from brake_monitor.frames import FrameArrays, iter_frame_arrays
    if name.endswith('.MF4'):
        pytest.importorskip('asammdf')
    frames = read_log(real / name)
    ref, fused, columnar = J1939Ingest(), J1939Ingest(), J1939Ingest()
    want = [m for f in frames for m in ref.measure(ref.decode(f))]
    assert want  # the recordings carry measurements
    assert [m for f in frames for m in fused.feed(f)] == want
    got = [m for a in iter_frame_arrays(frames, 7) for m in columnar.feed_arrays(a)]
    assert got == want
    for ing in (ref, fused, columnar):
        ing.finish()
    assert fused.stats == ref.stats and columnar.stats == ref.stats
    one = J1939Decoder()
    assert one.decode_arrays(FrameArrays.from_frames(frames)).to_values() == \
        J1939Decoder().decode_all(frames)
    batch = J1939Ingest().feed_arrays(FrameArrays.from_frames(frames))  # columnar views
    for name in {m.name for m in want}:
        ts, value, sa = batch.column(name)
        mine = [m for m in want if m.name == name]
        assert (ts.tolist(), value.tolist(), sa.tolist()) == \
            ([m.timestamp for m in mine], [m.value for m in mine],
             [m.source_address for m in mine])
        assert batch.counts()[name] == len(mine)
