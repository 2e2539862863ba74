# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""``brake-monitor decode``: real recordings, a generated bag, and bad input (exit 1, 1 line)."""

import csv
import io
import subprocess
import sys

from brake_monitor.cli import main
from brake_monitor.j1939.encoder import encode
from brake_monitor.sources.bag import write_bag
from brake_monitor.sources.logfile import write_candump
import pytest

COLUMNS = ['timestamp', 'pgn', 'source_address', 'spn', 'name', 'value', 'unit']
REAL = 'data/j1939_real'
EEC1, CCVS1, AMB = 61444, 65265, 65269


def decode(argv, capsys):
    status = main(['decode', *map(str, argv)])
    out, err = capsys.readouterr()
    return status, out, err


def rows_of(text):
    reader = csv.DictReader(io.StringIO(text))
    assert reader.fieldnames == COLUMNS
    return list(reader)


def values(rows, spn, sa=None):
    return [float(r['value']) for r in rows
            if r['spn'] == str(spn) and (sa is None or r['source_address'] == str(sa))]


# --- real recordings (../shared/data/j1939_real/README.md) -----------------------------------

def test_real_truck_speed_and_engine_speed(shared_dir, capsys, tmp_path):
    """README: truck at ~20.2-20.6 km/h, ~930-951 rpm (candump.log)."""
    out_csv = tmp_path / 'out.csv'
    status, _, err = decode([shared_dir / REAL / 'candump.log', '--csv', out_csv], capsys)
    assert status == 0 and 'values' in err
    rows = rows_of(out_csv.read_text())
    speeds = values(rows, 84)  # SPN 84 wheel-based vehicle speed, km/h
    rpm = values(rows, 190)  # SPN 190 engine speed, rpm
    assert speeds and rpm
    assert all(20.0 <= v <= 20.8 for v in speeds), speeds
    assert all(925 <= v <= 955 for v in rpm), rpm
    assert {r['source_address'] for r in rows if r['spn'] == '190'} <= {'0', '33'}
    assert all(r['unit'] == 'rpm' for r in rows if r['spn'] == '190')


def test_real_parked_and_idle_trucks(shared_dir, capsys):
    """README: Kenworth parked with the engine off (0 rpm); Freightliner idle ~592 rpm, 0 km/h."""
    _, out, _ = decode([shared_dir / REAL / 'candump_on_a_Kenworth.log', '--csv', '-'], capsys)
    assert all(v == 0 for v in values(rows_of(out), 190))
    path = shared_dir / REAL / 'candump_for_CAN_Case_XL_on_Freightliner.log'
    _, out, _ = decode([path, '--csv', '-'], capsys)
    rows = rows_of(out)
    rpm = values(rows, 190)
    assert rpm and all(585 <= v <= 600 for v in rpm), rpm
    assert all(v == 0 for v in values(rows, 84))
    status, summary, _ = decode([path], capsys)
    assert status == 0
    assert 'frames: 195 ' in summary
    assert '11-bit (skipped): 0' not in summary  # mixed 11-bit traffic is reported


def test_real_summary(shared_dir, capsys):
    status, out, _ = decode([shared_dir / REAL / 'candump.log'], capsys)
    assert status == 0
    assert 'frames: 166 ' in out
    line = next(ln for ln in out.splitlines() if ln.split()[:1] == ['65265'])
    assert 'CCVS1' in line and all(sa in line for sa in ('0x00', '0x17', '0x21', '0x31'))
    assert 'source addresses: 0x00' in out
    assert 'missing values:' in out and 'SPN 84 wheel_based_vehicle_speed' in out


def test_real_mf4_pgn_filter(shared_dir, capsys):
    """MF4 from a CANedge: EEC1 and CCVS from SA 0x47 (README); --pgn keeps what is asked."""
    path = shared_dir / REAL / 'css_canedge_FCBF0606.MF4'
    status, out, _ = decode([path, '--pgn', 'CCVS1', '--csv', '-'], capsys)
    rows = rows_of(out)
    assert status == 0 and rows
    assert {r['pgn'] for r in rows} == {str(CCVS1)}
    assert {r['source_address'] for r in rows} == {str(0x47)}
    _, out, _ = decode([path, '--pgn', hex(EEC1), '--pgn', str(CCVS1)], capsys)
    table = [ln.split()[0] for ln in out.splitlines() if ln[:6].strip().isdigit()]
    assert table == [str(EEC1), str(CCVS1)]


# --- generated bag: known values in, the same values out -------------------------------------

def generated_frames():
    """10 s of EEC1 at 10 Hz, CCVS1 at 10 Hz from SA 0x00 and 5 Hz from SA 0x17, AMB at 1 Hz."""
    frames = []
    t0 = 1_700_000_000.0
    for i in range(100):
        t = t0 + i * 0.1
        rpm = None if i == 7 else 600 + i * 10.125  # one not-available
        frames += encode(EEC1, {190: rpm}, source_address=0x00, timestamp=t)
        frames += encode(CCVS1, {84: 0.5 * i}, source_address=0x00, timestamp=t + 0.01,
                         errors=(84,) if i == 9 else ())
        if i % 2 == 0:
            frames += encode(CCVS1, {84: 0.5 * i}, source_address=0x17, timestamp=t + 0.02)
        if i % 10 == 0:
            frames += encode(AMB, {171: 21.5}, source_address=0x00, timestamp=t + 0.03)
    return frames


@pytest.mark.parametrize('storage', ['sqlite3', 'mcap'])
def test_generated_bag_csv(tmp_path, capsys, storage):
    bag = tmp_path / 'drive'
    write_bag(bag, generated_frames(), storage=storage)
    status, out, _ = decode([bag, '--csv', '-'], capsys)
    assert status == 0
    rows = rows_of(out)
    rpm = values(rows, 190, sa=0)
    want = [600 + i * 10.125 for i in range(100) if i != 7]
    assert rpm == pytest.approx(want, abs=0.125 / 2)  # SPN 190 resolution 0.125 rpm
    speed = values(rows, 84, sa=0)
    assert speed == pytest.approx([0.5 * i for i in range(100) if i != 9], abs=1 / 512)
    assert len(values(rows, 84, sa=0x17)) == 50
    assert values(rows, 171) == [21.5] * 10
    first = next(r for r in rows if r['spn'] == '190')
    assert float(first['timestamp']) == pytest.approx(1_700_000_000.0, abs=1e-6)
    assert first['pgn'] == str(EEC1) and first['name'] == 'engine_speed'


def test_generated_bag_summary(tmp_path, capsys):
    bag = tmp_path / 'drive.mcap_bag'
    write_bag(bag, generated_frames(), storage='mcap')
    status, out, _ = decode([bag], capsys)
    assert status == 0
    n = 100 + 100 + 50 + 10
    assert f'frames: {n} in 9.910 s' in out  # last frame: CCVS1 at 9.91 s
    rates = {ln.split()[0]: (int(ln.split()[3]), float(ln.split()[4]))
             for ln in out.splitlines() if ln[:6].strip().isdigit()}
    assert rates[str(EEC1)] == (100, pytest.approx(100 / 9.91, abs=0.01))
    assert rates[str(CCVS1)][0] == 150 and rates[str(AMB)][0] == 10
    assert 'source addresses: 0x00 (210), 0x17 (50)' in out
    assert 'SPN 190 engine_speed: 1 (not available 1)' in out
    assert 'SPN 84 wheel_based_vehicle_speed: 1 (error 1)' in out


def test_console_log_with_damaged_line(tmp_path, capsys):
    path = tmp_path / 'capture.log'
    write_candump(path, generated_frames()[:50], console=True)
    lines = path.read_text().splitlines()
    lines[5] = lines[5][:30]
    path.write_text('\n'.join(lines) + '\n')
    status, out, err = decode([path], capsys)
    assert status == 0 and 'log lines malformed and skipped: 1 (first: line 6:' in out
    status, _, err = decode([path, '--strict'], capsys)
    assert status == 1 and 'capture.log:6: malformed' in err


def test_proprietary_drum_temperatures_from_configuration(tmp_path, capsys):
    """The drum-temperature PGN of config/j1939.yaml decodes by name; --params can drop it."""
    from brake_monitor.j1939.config import load_j1939_config
    table = load_j1939_config(()).table()
    frames = []
    for i in range(20):
        frames += encode(0xFF10, {'drum_temperature_c.drive': 100.0 + i,
                                  'drum_temperature_c.steer': None},
                         source_address=0x80, timestamp=1_700_000_000.0 + i, table=table)
    bag = tmp_path / 'drums'
    write_bag(bag, frames, storage='sqlite3')
    _, out, _ = decode([bag, '--csv', '-'], capsys)
    rows = rows_of(out)
    drive = [r for r in rows if r['name'] == 'drum_temperature_c.drive']
    assert [float(r['value']) for r in drive] == [100.0 + i for i in range(20)]
    assert {r['spn'] for r in drive} == {''} and {r['pgn'] for r in drive} == {'65296'}
    assert not [r for r in rows if r['name'] == 'drum_temperature_c.steer']  # not available
    off = tmp_path / 'off.yaml'
    off.write_text('can_ingest:\n  ros__parameters:\n    j1939:\n'
                   '      proprietary:\n        enabled: false\n')
    _, out, _ = decode([bag, '--params', off, '--csv', '-'], capsys)
    assert rows_of(out) == []


# --- bad input: exit 1, one line on stderr, no traceback -------------------------------------

def bad_inputs(tmp_path):
    garbage = tmp_path / 'garbage.log'
    garbage.write_text('this is not a CAN log\n')
    unknown = tmp_path / 'frames.xyz'
    unknown.write_text('(1.0) can0 123#00\n')
    empty = tmp_path / 'empty.log'
    empty.write_text('')
    other_topic = tmp_path / 'other_topic'
    write_bag(other_topic, generated_frames()[:5], topic='can_rx')
    truncated = tmp_path / 'truncated'
    write_bag(truncated, generated_frames(), storage='mcap')
    (mcap_file,) = truncated.glob('*.mcap')
    with open(mcap_file, 'r+b') as f:
        f.truncate(mcap_file.stat().st_size // 2)
    return [
        ([tmp_path / 'missing.log'], 'no such file'),
        ([garbage], 'not a CAN log'),
        ([unknown], 'unknown log format'),
        ([empty], 'not a CAN log'),
        ([other_topic], "no topic 'from_can_bus'"),
        ([garbage.parent / 'missing.log', '--pgn', 'EEC1'], 'no such file'),
        ([other_topic, '--topic', 'can_rx', '--pgn', 'NOPE'], "parameter '--pgn'"),
        ([other_topic, '--topic', 'can_rx', '--csv', tmp_path / 'no' / 'dir.csv'],
         'cannot write CSV'),
    ]


def test_truncated_bag_is_decoded_up_to_the_damage(tmp_path, capsys):
    truncated = tmp_path / 'truncated'
    write_bag(truncated, generated_frames(), storage='mcap')
    (mcap_file,) = truncated.glob('*.mcap')
    with open(mcap_file, 'r+b') as f:
        f.truncate(mcap_file.stat().st_size // 2)
    status, out, err = decode([truncated], capsys)
    assert status == 3  # completed with data problems
    lines = err.strip().splitlines()
    assert lines and all(ln.startswith(f'brake-monitor decode: warning: {truncated}: ')
                         for ln in lines)
    assert 'truncated' in err and 'damaged input: ' in out


def test_bad_inputs_exit_1_with_one_line(tmp_path, capsys):
    for argv, message in bad_inputs(tmp_path):
        status, out, err = decode(argv, capsys)
        assert status == 1, argv
        assert err.count('\n') == 1 and message in err, (argv, err)
        assert err.startswith('brake-monitor decode: error: ')


def test_console_script_without_traceback(tmp_path):
    """The real entry point, as a process: exit status 1 and no traceback."""
    garbage = tmp_path / 'garbage.txt'
    garbage.write_bytes(b'\x00\xff' * 100)
    proc = subprocess.run([sys.executable, '-m', 'brake_monitor.cli', 'decode', str(garbage)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1
    assert 'Traceback' not in proc.stderr and proc.stderr.count('\n') == 1
    assert str(garbage) in proc.stderr
