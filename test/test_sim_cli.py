# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""``brake-monitor simulate`` and the bundled bag (bags/README.md) it regenerates."""

import csv
from pathlib import Path
import shlex
import subprocess
import sys

from brake_monitor import cli
from brake_monitor.sources.bag import read_bag
import can
import pytest
from rosbags.highlevel import AnyReader

ROOT = Path(__file__).resolve().parent.parent
BUNDLED = ROOT / 'bags' / 'steep_short'


def readme_command():
    """Return the arguments of the documented command that regenerates the bundled bag."""
    for line in (ROOT / 'bags' / 'README.md').read_text().splitlines():
        if line.startswith('brake-monitor simulate') and 'bags/steep_short' in line:
            return shlex.split(line)[1:]
    raise AssertionError('bags/README.md has no command for bags/steep_short')


def test_bundled_bag_is_small_and_complete():
    files = list(BUNDLED.iterdir())
    assert (BUNDLED / 'metadata.yaml') in files
    assert sum(f.stat().st_size for f in files) < 4_000_000
    with AnyReader([BUNDLED]) as reader:
        topics = {c.topic: c.msgtype for c in reader.connections}
    assert topics['from_can_bus'] == 'can_msgs/msg/Frame'
    assert topics['truth/drum_temperature/trailer_6'] == 'sensor_msgs/msg/Temperature'
    assert topics['test_rig/drum_temperature/steer_1'] == 'sensor_msgs/msg/Temperature'


def test_bundled_bag_is_what_the_documented_command_makes(tmp_path):
    args = readme_command()
    out = args.index('--out')
    args[out + 1] = str(tmp_path / 'again')
    assert cli.main([*args, '--quiet']) == 0
    fresh = list(read_bag(tmp_path / 'again'))
    bundled = list(read_bag(BUNDLED))
    assert len(fresh) == len(bundled)
    assert all(a.arbitration_id == b.arbitration_id and a.data == b.data
               and abs(a.timestamp - b.timestamp) < 1e-6 for a, b in zip(fresh, bundled))


def run_cli(*args):
    return subprocess.run([sys.executable, '-m', 'brake_monitor.cli', 'simulate', *args],
                          capture_output=True, text=True, timeout=300, cwd=ROOT)


def test_cli_candump_and_truth_csv(tmp_path):
    log, truth = tmp_path / 'drive.log', tmp_path / 'truth.csv'
    proc = run_cli('--profile', 'g4218_section2', '--duration', '15', '--format', 'candump',
                   '--out', str(log), '--truth-csv', str(truth), '--seed', '3')
    assert proc.returncode == 0, proc.stderr
    summary = proc.stdout.strip().splitlines()
    assert len(summary) == 1 and 'g4218_section2' in summary[0] and 'frames' in summary[0]
    messages = list(can.LogReader(str(log)))
    assert len(messages) > 15 * 150
    assert str(len(messages)) in summary[0]
    rows = list(csv.DictReader(truth.open()))
    assert rows and {'time_s', 'speed_mps', 'grade', 'drum_trailer_6_c'} <= set(rows[0])
    assert float(rows[-1]['speed_mps']) == pytest.approx(60 / 3.6, abs=1.5)


@pytest.mark.parametrize('args,words', [
    (['--speed', '250'], "'--speed'"),
    (['--start-time', 'yesterday'], "'--start-time'"),
    (['--eec1-period', '0.5'], "'--eec1-period'"),
    (['--vehicle', 'no_such_vehicle.yaml'], 'no_such_vehicle.yaml'),
])
def test_cli_bad_options_are_one_line_errors(tmp_path, args, words):
    proc = run_cli('--out', str(tmp_path / 'bag'), *args)
    assert proc.returncode == 1
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and words in lines[0] and 'Traceback' not in proc.stderr
    assert not (tmp_path / 'bag').exists()


def test_cli_out_ending_in_mcap_is_one_mcap_file(tmp_path):
    out = tmp_path / 'descent.mcap'
    proc = run_cli('--out', str(out), '--duration', '5')
    assert proc.returncode == 0, proc.stderr
    assert out.is_file() and sorted(p.name for p in tmp_path.iterdir()) == ['descent.mcap']
    assert sum(1 for _ in read_bag(out)) > 5 * 150
    proc = run_cli('--out', str(tmp_path / 'x.mcap'), '--duration', '5', '--storage', 'sqlite3')
    assert proc.returncode == 1 and 'needs storage mcap' in proc.stderr


def test_cli_never_overwrites(tmp_path):
    (tmp_path / 'bag').mkdir()
    proc = run_cli('--out', str(tmp_path / 'bag'), '--duration', '5')
    assert proc.returncode == 1 and 'exists already' in proc.stderr


def test_cli_vehicle_yaml(tmp_path):
    """A vehicle file is a ROS params YAML read by load_config (here: a 40 t combination)."""
    text = (ROOT / 'config' / 'vehicle.yaml').read_text()
    assert 'mass_kg: 49000.0' in text
    vehicle = tmp_path / 'truck_40t.yaml'
    vehicle.write_text(text.replace('mass_kg: 49000.0', 'mass_kg: 40000.0'))
    out = tmp_path / 'bag'
    assert cli.main(['simulate', '--vehicle', str(vehicle), '--duration', '12', '--quiet',
                     '--ideal-sensors', '--out', str(out)]) == 0
    from brake_monitor.j1939.ingest import J1939Ingest
    ingest = J1939Ingest()
    weights = [m.value for f in read_bag(out) for m in ingest.feed(f)
               if m.name == 'gross_combination_weight_kg']
    assert weights and all(w == 40000.0 for w in weights)
