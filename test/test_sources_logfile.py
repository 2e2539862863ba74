# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""CAN log files: real recordings, python-can round trips, candump console format, bad input."""

import gzip

from brake_monitor.errors import InputError
from brake_monitor.frames import CanFrame
from brake_monitor.sources import open_frame_source
from brake_monitor.sources.logfile import CandumpWriter, detect_format, LogFrameReader
from brake_monitor.sources.logfile import parse_candump_line, write_candump
import can
import pytest

REAL = 'data/j1939_real'
# Frame counts as ../shared/data/j1939_real/README.md states them.
REAL_COUNTS = {'candump.log': 166, 'candump_on_a_Kenworth.log': 103,
               'candump_for_CAN_Case_XL_on_Freightliner.log': 195}


def frames_for(fmt, t0=1_700_000_000.123456):
    """Return frames a format can hold: 29- and 11-bit ids, DLC 0..8, remote if supported."""
    out = []
    for i in range(40):
        ts = t0 + i * 0.010 + (i % 3) * 1e-6
        k = i % 4
        if k == 0:
            out.append(CanFrame(ts, 0x18FEF100 + i, True, bytes(range(i % 9)), i % 9))
        elif k == 1:
            out.append(CanFrame(ts, 0x123 + i, False, bytes([i, 0xFF]), 2))
        elif k == 2 and fmt != 'trc':  # python-can's TRC writer cannot log remote frames
            out.append(CanFrame(ts, 0x18EA00FE, True, b'', 3, False, True))
        else:
            out.append(CanFrame(ts, 0x0CF00400, True, bytes([0xA5] * 8), 8))
    return out


def to_message(frame):
    return can.Message(timestamp=frame.timestamp, arbitration_id=frame.arbitration_id,
                       is_extended_id=frame.is_extended, data=frame.data, dlc=frame.dlc,
                       is_remote_frame=frame.is_remote, is_error_frame=frame.is_error,
                       channel=0)


def assert_frames(got, want, abs_tol=1e-6, rel_tol=1e-6, remote_dlc=True):
    assert len(got) == len(want)
    for g, w in zip(got, want):
        assert g.arbitration_id == w.arbitration_id
        assert g.is_extended == w.is_extended and g.is_remote == w.is_remote
        assert g.is_error == w.is_error
        assert g.data == w.data
        if remote_dlc or not w.is_remote:
            assert g.dlc == w.dlc
        assert g.timestamp == pytest.approx(w.timestamp, abs=abs_tol)
        assert g.timestamp - got[0].timestamp == pytest.approx(
            w.timestamp - want[0].timestamp, abs=rel_tol)


# --- real recordings -------------------------------------------------------------------------

@pytest.mark.parametrize('name', sorted(REAL_COUNTS))
def test_real_candump_files_match_python_can(shared_dir, name):
    """Our candump -l parser agrees frame by frame with python-can's on real recordings."""
    path = shared_dir / REAL / name
    reader = LogFrameReader(path)
    ours = list(reader)
    assert reader.format == 'candump' and reader.malformed == 0
    assert len(ours) == REAL_COUNTS[name]
    theirs = list(can.CanutilsLogReader(path))
    assert len(theirs) == len(ours)
    for a, b in zip(ours, theirs):
        assert (a.timestamp, a.arbitration_id, a.is_extended, a.data, a.channel) == \
            (b.timestamp, b.arbitration_id, b.is_extended_id, bytes(b.data), b.channel)


def test_real_freightliner_mixes_11_and_29_bit(shared_dir):
    frames = list(LogFrameReader(shared_dir / REAL /
                                 'candump_for_CAN_Case_XL_on_Freightliner.log'))
    assert any(not f.is_extended for f in frames) and any(f.is_extended for f in frames)
    assert all(f.arbitration_id <= 0x7FF for f in frames if not f.is_extended)


def test_real_mf4_canedge(shared_dir):
    """README: EEC1 and CCVS from SA 0x47 among others; MF4 via python-can + asammdf."""
    reader = open_frame_source(shared_dir / REAL / 'css_canedge_FCBF0606.MF4')
    frames = list(reader)
    assert reader.format == 'mf4' and len(frames) > 1000
    ids = {f.arbitration_id for f in frames}
    assert 0x18FEF147 in ids  # CCVS1 from SA 0x47
    assert any((i >> 8) & 0x3FFFF == 0xF004 for i in ids)  # EEC1
    stamps = [f.timestamp for f in frames]
    assert stamps[0] > 1.6e9 and stamps == sorted(stamps)


# --- round trips through python-can writers --------------------------------------------------

@pytest.mark.parametrize('suffix', ['.log', '.asc', '.blf', '.trc', '.csv', '.mf4', '.db',
                                    '.log.gz', '.asc.gz', '.trc.gz', '.csv.gz'])
def test_python_can_writer_round_trip(tmp_path, suffix):
    fmt = suffix.split('.')[1]
    want = frames_for(fmt)
    path = tmp_path / f'frames{suffix}'
    with can.Logger(path) as writer:
        for f in want:
            writer.on_message_received(to_message(f))
    reader = LogFrameReader(path)
    got = list(reader)
    # python-can's ASC writer stores the start time to the millisecond (relative times in us);
    # its candump writer drops a remote frame's DLC.
    abs_tol = 1e-3 if fmt == 'asc' else 1e-6
    assert_frames(got, want, abs_tol=abs_tol, remote_dlc=fmt != 'log')
    assert reader.format == ('candump' if fmt == 'log' else fmt)


@pytest.mark.parametrize('suffix', ['.log', '.log.gz', '.txt'])
def test_our_candump_writer_read_by_python_can_and_us(tmp_path, suffix):
    want = frames_for('log') + [CanFrame(1_700_000_001.5, 0x40, True, bytes(8), 8, True)]
    path = tmp_path / f'out{suffix}'
    assert write_candump(path, want, channel='can1') == len(want)
    assert_frames(list(LogFrameReader(path)), want)
    opener = gzip.open if suffix.endswith('.gz') else open
    with opener(path, 'rt') as f:
        # python-can marks only bus errors (class 0x80) as error frames; skip the bus-off
        theirs = [m for m in can.CanutilsLogReader(f) if m.timestamp != 1_700_000_001.5]
    assert_frames([CanFrame(m.timestamp, m.arbitration_id, m.is_extended_id, bytes(m.data),
                            m.dlc, False, m.is_remote_frame) for m in theirs],
                  [f for f in want if not f.is_error])


def test_candump_error_frames_keep_their_class():
    frame = parse_candump_line('(1.000000) can0 20000040#0000000000000000')
    assert frame.is_error and frame.arbitration_id == 0x40  # bus-off
    frame = parse_candump_line('(1.5) can0 20000004#0010000000000000')
    assert frame.is_error and frame.arbitration_id == 0x04 and frame.data[1] == 0x10


def test_candump_fd_remote_and_direction_columns():
    fd = parse_candump_line('(2.0) can0 18FEF100##1' + '11' * 12)
    assert fd.data == b'\x11' * 12 and fd.dlc == 12
    rtr = parse_candump_line('(2.0) can0 18EA00FE#R3 R')
    assert rtr.is_remote and rtr.dlc == 3 and rtr.data == b''


# --- candump console format ------------------------------------------------------------------

@pytest.mark.parametrize('stamp', ['absolute', 'delta', 'zero', None])
def test_console_format_round_trip(tmp_path, stamp):
    want = frames_for('log') + [CanFrame(1_700_000_001.5, 0x40, True, bytes(8), 8, True)]
    path = tmp_path / 'console.log'
    with CandumpWriter(path, console=True, stamp=stamp) as writer:
        writer.write_frames(want)
    reader = LogFrameReader(path)
    got = list(reader)
    assert reader.format == 'candump-console' and reader.malformed == 0
    if stamp is None:
        assert not reader.timed and all(f.timestamp == 0.0 for f in got)
        got = [g._replace(timestamp=w.timestamp) for g, w in zip(got, want)]
    elif stamp != 'absolute':  # relative stamps: times since the first frame come back
        got = [g._replace(timestamp=g.timestamp + want[0].timestamp) for g in got]
    assert_frames(got, want, abs_tol=2e-6, rel_tol=2e-6)


CONSOLE_SAMPLE = """\
 (2019-03-28 17:32:18.000001)  can0  18FEF200   [8]  18 01 94 01 85 02 FF FF
 (2019-03-28 17:32:18.000569)  can0  RX - -  1CFE9201   [8]  FF 24 C6 FF FF FF FF FF
 (2019-03-28 17:32:18.007083)  can0  0CF00400   [8]  F1 D0 CD 5A 1D 00 FF CD   '...Z....'
 (2019-03-28 17:32:18.008000)  can0  20000040   [8]  00 00 00 00 00 00 00 00   ERRORFRAME
\tbus-off
 (2019-03-28 17:32:18.009000)  can0       123   [3]  01 02 03
 (2019-03-28 17:32:18.010000)  can0  18EA00FE   [3]  remote request
"""


def test_console_variants_of_candump(tmp_path):
    """Date stamps (-t A), RX/TX columns (-x), ASCII (-a), error text (-e), 11-bit, RTR."""
    path = tmp_path / 'capture.txt'
    path.write_text(CONSOLE_SAMPLE)
    reader = LogFrameReader(path)
    frames = list(reader)
    assert reader.format == 'candump-console' and reader.malformed == 0
    assert [f.arbitration_id for f in frames] == [0x18FEF200, 0x1CFE9201, 0x0CF00400, 0x40,
                                                  0x123, 0x18EA00FE]
    assert frames[2].data == bytes.fromhex('F1D0CD5A1D00FFCD')
    assert frames[3].is_error and not frames[4].is_extended and frames[5].is_remote
    assert frames[1].timestamp - frames[0].timestamp == pytest.approx(568e-6, abs=1e-6)


def test_console_delta_stamps_are_summed(tmp_path):
    path = tmp_path / 'delta.log'
    path.write_text('(000.000000)  can0  18FEF100   [2]  01 02\n'
                    '(000.010000)  can0  18FEF100   [2]  01 02\n'
                    '(000.005000)  can0  18FEF100   [2]  01 02\n')
    assert [round(f.timestamp, 6) for f in LogFrameReader(path)] == [0.0, 0.01, 0.015]
    assert [round(f.timestamp, 6) for f in LogFrameReader(path, console_time='absolute')] \
        == [0.0, 0.01, 0.005]


# --- malformed and unknown input -------------------------------------------------------------

def test_malformed_lines_counted_and_skipped(tmp_path, shared_dir):
    lines = (shared_dir / REAL / 'candump.log').read_text().splitlines()
    lines[10] = '(1553794338.0) can0 18FEF1#00112233'  # 6-digit ID
    lines[20] = '(1553794338.0) can0 18FEF100#0011223'  # odd hex digits
    lines[30] = 'garbage'
    path = tmp_path / 'damaged.log'
    path.write_text('\n'.join(lines) + '\n')
    reader = LogFrameReader(path)
    assert len(list(reader)) == 166 - 3
    assert reader.malformed == 3
    assert [n for n, _ in reader.malformed_examples] == [11, 21, 31]
    with pytest.raises(InputError, match=r'damaged.log:11: malformed candump line'):
        list(LogFrameReader(path, strict=True))


@pytest.mark.parametrize('content, suffix, message', [
    ('', '.log', 'not a CAN log'),
    ('hello world\nthis is text\n', '.txt', 'not a CAN log'),
    ('(1.0) can0 123#00\n', '.xyz', 'unknown log format'),
    (b'\x00\x01garbage-not-blf' * 10, '.blf', 'cannot open as blf|unreadable blf'),
    ('timestamp,arbitration_id,extended,remote,error,dlc,data\n1.0,zz,1,0,0,1,AA\n', '.csv',
     'unreadable csv at frame 1'),
])
def test_bad_files_give_one_line_errors(tmp_path, content, suffix, message):
    path = tmp_path / f'bad{suffix}'
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content)
    with pytest.raises(InputError, match=message) as err:
        list(open_frame_source(path))
    assert str(path) in str(err.value) and '\n' not in str(err.value)


def test_all_lines_malformed_is_fatal(tmp_path):
    path = tmp_path / 'bad.log'
    path.write_text('(1.0) can0 18FEF100#0\n' * 3)
    with pytest.raises(InputError, match=r'no valid candump line \(3 malformed; line 1:'):
        list(LogFrameReader(path))


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(InputError, match='no such file'):
        open_frame_source(tmp_path / 'nothing.log')
    with pytest.raises(InputError, match='is a directory'):
        LogFrameReader(tmp_path)


def test_sniffing_ignores_suffix_for_text_logs(tmp_path):
    frames = frames_for('log')
    write_candump(tmp_path / 'a.txt', frames)
    write_candump(tmp_path / 'b.log', frames, console=True)
    write_candump(tmp_path / 'c', frames)
    assert detect_format(tmp_path / 'a.txt') == 'candump'
    assert detect_format(tmp_path / 'b.log') == 'candump-console'
    assert detect_format(tmp_path / 'c') == 'candump'
