# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Time stamps a logger may write (issue 8): rejected, reordered, re-based, gaps; all counted.

Real candump logs from ``brake-monitor simulate --format candump``, edited as a faulty logger
would write them, replayed by the real command line: each replays to the end with finite
estimates close to the fault-free replay, the summary counts what was done, and the exit
status is EXIT_DATA_PROBLEMS (3). The StampFilter is also tested on its own.
"""

import csv
import math

from brake_monitor import cli
from brake_monitor.frames import CanFrame, FrameArrays
import pytest

CCVS1 = ' 18FEF1'  # CCVS1 (wheel speed, SPN 84): the estimator's step


def _stamp(line):
    return float(line[1:line.index(')')])


def _restamp(line, stamp):
    return f'({stamp})' + line[line.index(')') + 1:]


@pytest.fixture(scope='module')
def ok_log(tmp_path_factory):
    """Two minutes of the steep descent as a candump log, with the simulator's truth."""
    folder = tmp_path_factory.mktemp('stamps')
    log, truth = folder / 'ok.log', folder / 'truth.csv'
    assert cli.main(['simulate', '--format', 'candump', '--duration', '120', '--out', str(log),
                     '--truth-csv', str(truth), '--quiet']) == 0
    return log, truth


@pytest.fixture(scope='module')
def lines(ok_log):
    return ok_log[0].read_text().splitlines()


@pytest.fixture(scope='module')
def fault_free(ok_log, tmp_path_factory):
    out = tmp_path_factory.mktemp('stamps_ok') / 'ok.csv'
    assert cli.main(['replay', str(ok_log[0]), '--csv', str(out), '--quiet']) == 0
    return _rows(out)


def _rows(path):
    with open(path, newline='') as f:
        return list(csv.DictReader(f))


def _replay(tmp_path, capsys, lines, params=()):
    """Replay ``lines`` as a log; return ``(status, stdout, stderr, CSV rows)``."""
    log, out = tmp_path / 'edited.log', tmp_path / 'edited.csv'
    log.write_text('\n'.join(lines) + '\n')
    capsys.readouterr()
    status = cli.main(['replay', str(log), '--csv', str(out), *params])
    captured = capsys.readouterr()
    return status, captured.out, captured.err, _rows(out)


def _drums(row):
    return [float(row[f'drum_{g}_c']) for g in ('steer', 'drive', 'trailer')]


def _assert_finite_and_close(rows, fault_free, tolerance_k=0.5, missing=0):
    """Every row finite, at most ``missing`` steps fewer, the drums close to fault-free."""
    assert len(fault_free) - missing <= len(rows) <= len(fault_free)
    for row in rows:
        assert all(math.isfinite(x) for x in _drums(row))
        assert math.isfinite(float(row['distance_m']))
    if missing:
        by_time = {r['time_s']: r for r in fault_free}
        fault_free = [by_time[r['time_s']] for r in rows]
    worst = max(abs(a - b) for r, f in zip(rows, fault_free)
                for a, b in zip(_drums(r), _drums(f)))
    assert worst < tolerance_k
    assert float(rows[-1]['distance_m']) == pytest.approx(float(fault_free[-1]['distance_m']),
                                                          abs=1.0)


@pytest.mark.parametrize('bad, kind', [('nan', 'non-finite'), ('inf', 'non-finite'),
                                       ('-inf', 'non-finite'), ('1e300', 'out of range'),
                                       ('-5.0', 'negative'), ('12.5', 'out of range')])
def test_impossible_stamps_are_rejected_and_counted(tmp_path, capsys, lines, fault_free, bad,
                                                    kind):
    edited = list(lines)
    for start in (100, 2000, 5000):  # a CCVS1 frame (the step) and the frame before it
        i = next(i for i in range(start, len(lines)) if CCVS1 in lines[i])
        edited[i] = _restamp(edited[i], bad)
    status, out, err, rows = _replay(tmp_path, capsys, edited)
    assert status == cli.EXIT_DATA_PROBLEMS
    assert 'time stamps: 3 frames rejected' in out
    assert f'{kind} 3' in out
    assert '3 frames dropped for their time stamps' in err
    assert 'Traceback' not in err
    _assert_finite_and_close(rows, fault_free, missing=3)  # at most the three steps rejected


def test_one_ccvs1_frame_a_day_late_is_rejected(tmp_path, capsys, lines, fault_free):
    edited = list(lines)
    t0 = _stamp(lines[0])
    i = next(i for i, line in enumerate(lines) if CCVS1 in line and _stamp(line) > t0 + 20)
    edited[i] = _restamp(edited[i], f'{_stamp(lines[i]) + 86400.0:.6f}')
    status, out, err, rows = _replay(tmp_path, capsys, edited)
    assert status == cli.EXIT_DATA_PROBLEMS
    assert 'out of sequence 1)' in out
    assert len(rows) == len(fault_free)  # the output goes on to the end
    _assert_finite_and_close(rows, fault_free)
    assert float(rows[-1]['distance_m']) < 2000.0  # not 1,170 km


def test_clock_step_back_of_an_hour_is_rebased(tmp_path, capsys, lines, fault_free):
    t0 = _stamp(lines[0])
    edited = [_restamp(line, f'{_stamp(line) - 3600.0:.6f}') if _stamp(line) > t0 + 30
              else line for line in lines]
    status, out, err, rows = _replay(tmp_path, capsys, edited)
    assert status == cli.EXIT_DATA_PROBLEMS
    assert 'clock steps back: 1 (re-based by 3600.0 s)' in out
    assert 'clock steps back: later stamps re-based' in err
    # every step is there; re-basing moves the later stamps by at most one frame interval
    _assert_finite_and_close(rows, fault_free, tolerance_k=0.1)
    assert float(rows[-1]['time_s']) == pytest.approx(float(fault_free[-1]['time_s']), abs=0.1)


def test_log_in_reverse_order_is_read_forwards(tmp_path, capsys, lines, fault_free):
    status, out, err, rows = _replay(tmp_path, capsys, lines[::-1])
    assert status == cli.EXIT_DATA_PROBLEMS
    assert 'the file runs backwards in time' in out
    assert 'reversed' in err
    _assert_finite_and_close(rows, fault_free)


def test_frames_out_of_order_within_the_window_are_reordered(tmp_path, capsys, lines,
                                                             fault_free):
    edited = list(lines)
    for i in range(1000, 6000, 500):  # swap neighbours: a few ms out of order
        edited[i], edited[i + 1] = edited[i + 1], edited[i]
    status, out, err, rows = _replay(tmp_path, capsys, edited)
    assert status == 0  # nothing lost
    assert '0 late frames dropped, 10 reordered' in out
    assert err == ''
    _assert_finite_and_close(rows, fault_free, tolerance_k=1e-9)


def test_a_ten_minute_gap_cools_at_standstill_and_adds_no_distance(tmp_path, capsys, ok_log,
                                                                   lines):
    t0 = _stamp(lines[0])
    gap_at, gap_s = t0 + 60.0, 600.0
    edited = [_restamp(line, f'{_stamp(line) + gap_s:.6f}') if _stamp(line) >= gap_at
              else line for line in lines]
    status, out, err, rows = _replay(tmp_path, capsys, edited)
    assert status == cli.EXIT_DATA_PROBLEMS
    assert 'gaps in the speed samples: 1 (600.' in out
    assert 'gaps longer than input_timeout_s' in err
    before = [r for r in rows if float(r['time_s']) < gap_at]
    after = [r for r in rows if float(r['time_s']) >= gap_at + gap_s]
    assert len(before) + len(after) == len(rows)
    # no distance over the gap: the first step after it is one step further at most
    step_m = float(after[1]['distance_m']) - float(after[0]['distance_m'])
    assert float(after[0]['distance_m']) - float(before[-1]['distance_m']) < 2.0 * step_m
    # the drums: close to the truth at the same point of the drive (not heated for 10 min)
    truth = _rows(ok_log[1])
    at = float(after[0]['time_s']) - gap_s
    true = min(truth, key=lambda r: abs(float(r['time_s']) - at))
    for g, estimate in zip(('steer', 'drive', 'trailer'), _drums(after[0])):
        drums = [float(v) for k, v in true.items() if k.startswith(f'drum_{g}_')]
        assert estimate == pytest.approx(sum(drums) / len(drums), abs=10.0)
    # the spread grew over the gap
    assert float(after[0]['drum_drive_std_c']) > float(before[-1]['drum_drive_std_c'])


# -- the StampFilter on its own --------------------------------------------------------------

def _arrays(stamps):
    return FrameArrays.from_frames([CanFrame(t, 0x18FEF100 + i % 200, True, bytes(8))
                                    for i, t in enumerate(stamps)])


def _filtered(stamps, chunk=None, **kwargs):
    from brake_monitor.sources.stamps import StampFilter
    f = StampFilter(**kwargs)
    chunks = [_arrays(stamps)] if chunk is None else \
        [_arrays(stamps[i:i + chunk]) for i in range(0, len(stamps), chunk)]
    out = FrameArrays.concatenate(list(f.apply(chunks)))
    return out.timestamp.tolist(), f.stats


@pytest.mark.parametrize('chunk', [None, 7])
def test_filter_keeps_ordered_stamps_and_their_rows(chunk):
    stamps = [100.0 + 0.01 * i for i in range(100)]
    out, st = _filtered(stamps, chunk)
    assert out == stamps
    assert not st.problems and st.reordered == 0


@pytest.mark.parametrize('chunk', [None, 7])
def test_filter_late_frame_beyond_window_is_dropped(chunk):
    stamps = [100.0 + 0.1 * i for i in range(100)]
    stamps.insert(60, 100.0)  # 6 s late, window 2 s
    stamps.insert(30, 102.5)  # 0.5 s late: reordered
    out, st = _filtered(stamps, chunk, window_s=2.0)
    assert out == sorted(out) and len(out) == 101
    assert st.late == 1 and st.reordered == 1


@pytest.mark.parametrize('chunk', [None, 7])
def test_filter_forward_jump_confirmed_is_kept_as_gap(chunk):
    stamps = [100.0 + 0.1 * i for i in range(50)] + [1000.0 + 0.1 * i for i in range(50)]
    out, st = _filtered(stamps, chunk, confirm_frames=20)
    assert out == stamps
    assert st.jumps_forward == 1 and st.rejected == 0


def test_filter_epoch_log_rejects_stamps_before_1990():
    stamps = [1.7e9 + 0.1 * i for i in range(50)]
    stamps[10] = 5.0
    out, st = _filtered(stamps)
    assert len(out) == 49 and st.out_of_range == 1


def test_bag_with_a_day_late_frame_and_a_clock_step_back(tmp_path, capsys, ok_log,
                                                         fault_free):
    """
    The same checks on a real bag (rosbags): header stamps a day late and an hour back.

    The bag's log time (the recorder's clock) stays in order, as ``ros2 bag record`` writes
    it; the header stamps (the CAN driver's receive time, which replay uses) are faulty.
    """
    from brake_monitor.sources import open_frame_source
    from brake_monitor.sources.bag import BagFrameWriter, encode_frame_cdr
    with open_frame_source(ok_log[0]) as source:
        frames = list(source)
    t0 = frames[0].timestamp
    late = next(i for i, f in enumerate(frames)
                if f.arbitration_id & 0x3FFFF00 == 0x0FEF100 and f.timestamp > t0 + 20)
    bag = tmp_path / 'faulty.mcap'
    with BagFrameWriter(bag) as writer:
        for i, f in enumerate(frames):
            stamp = f.timestamp + 86400.0 if i == late else \
                f.timestamp - 3600.0 if f.timestamp > t0 + 30 else f.timestamp
            writer.write_raw(writer.topic, encode_frame_cdr(f._replace(timestamp=stamp)),
                             int(round(f.timestamp * 1e9)))
    out = tmp_path / 'bag.csv'
    capsys.readouterr()
    status = cli.main(['replay', str(bag), '--csv', str(out)])
    captured = capsys.readouterr()
    assert status == cli.EXIT_DATA_PROBLEMS
    assert 'out of sequence 1)' in captured.out
    assert 'clock steps back: 1 (re-based by 3600.0 s)' in captured.out
    _assert_finite_and_close(_rows(out), fault_free, tolerance_k=0.1)


def test_reader_iter_checked_yields_checked_frames_in_time_order(tmp_path, lines):
    """A reader's ``iter_checked``: the frames of its checked columns, counted on the reader."""
    from brake_monitor.sources import open_frame_source
    edited = list(lines[:500])
    edited[10] = _restamp(edited[10], 'nan')
    edited[20], edited[21] = edited[21], edited[20]
    log = tmp_path / 'few.log'
    log.write_text('\n'.join(edited) + '\n')
    with open_frame_source(log) as source:
        frames = list(source.iter_checked())
        assert source.stamps.non_finite == 1 and source.stamps.reordered == 1
    stamps = [f.timestamp for f in frames]
    assert len(frames) == 499 and stamps == sorted(stamps)


def test_a_log_of_only_impossible_stamps_fails_in_one_line(tmp_path, capsys, lines):
    log = tmp_path / 'year_2255.log'
    log.write_text('\n'.join(_restamp(line, f'{9e9 + i:.6f}') for i, line in
                             enumerate(lines[:50])) + '\n')
    capsys.readouterr()
    assert cli.main(['replay', str(log), '--csv', str(tmp_path / 'x.csv')]) == 1
    err = capsys.readouterr().err
    assert err.count('\n') == 1
    assert 'no CAN frames to replay (50 dropped for their time stamps)' in err
    assert not (tmp_path / 'x.csv').exists()


def test_a_gap_while_the_truck_kept_braking_widens_the_drum_spread_to_cover_it(
        tmp_path, capsys, ok_log, lines):
    # the logger lost 60 s of a braked descent (lines missing, the truck went on): the
    # estimate cools at standstill, but what happened is unknown, so 2 sigma must reach the
    # truth, which kept heating (DrumEstimator.end_gap: the held-inputs bound)
    t0 = _stamp(lines[0])
    lost = (t0 + 40.0, t0 + 100.0)
    edited = [line for line in lines if not lost[0] <= _stamp(line) < lost[1]]
    # the paper truth's ERC1 carries the whole engine brake, friction included (issue 9): no
    # friction model beside it, or the held service force before the gap is too small
    params = tmp_path / 'paper_truth_engine.yaml'
    params.write_text('estimator:\n  ros__parameters:\n    engine_torque:\n'
                      '      friction_nm: [0.0, 0.0, 0.0]\n')
    status, out, err, rows = _replay(tmp_path, capsys, edited, ('--params', str(params)))
    assert status == cli.EXIT_DATA_PROBLEMS
    after = next(r for r in rows if float(r['time_s']) >= lost[1])
    truth = _rows(ok_log[1])
    true = min(truth, key=lambda r: abs(float(r['time_s']) - float(after['time_s'])))
    for g in ('steer', 'drive', 'trailer'):
        drums = [float(v) for k, v in true.items() if k.startswith(f'drum_{g}_')]
        true_c = sum(drums) / len(drums)
        estimate, std = float(after[f'drum_{g}_c']), float(after[f'drum_{g}_std_c'])
        assert true_c > estimate  # it kept heating; the estimate cooled at standstill
        assert abs(true_c - estimate) <= 2.0 * std, (g, true_c, estimate, std)


def test_a_log_without_the_speed_signal_says_it_made_no_step(tmp_path, capsys, lines):
    # a truck whose logger lacks CCVS1 (the Kenworth recording in ../shared): no estimate can
    # be made; that is a data problem, said on stderr, not a silent empty CSV with exit 0
    status, out, err, rows = _replay(tmp_path, capsys, [ln for ln in lines if CCVS1 not in ln])
    assert status == cli.EXIT_DATA_PROBLEMS
    assert rows == []
    assert 'no output step: no wheel_speed_mps in the input' in err
