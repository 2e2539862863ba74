# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
``brake-monitor fleet``: discovery, mapping, the drive row against ``replay``, the table, Dask.

The drives are simulated by ``brake-monitor simulate`` (bags and a candump log, what a user
records); the corrupt bag is the first 300 bytes of a real one. Tests that start a Dask
``LocalCluster`` (real worker processes over TCP on localhost) are marked slow.
"""

import math
import os
from pathlib import Path
import shutil

from brake_monitor import cli
from brake_monitor.commands.replay import replay_to_outputs
from brake_monitor.errors import ConfigError, InputError
from brake_monitor.fleet.discovery import discover, drive_of
from brake_monitor.fleet.drive import FAILED, replay_drive
from brake_monitor.fleet.mapping import load_mapping
from brake_monitor.fleet.summary import DriveSummary
from brake_monitor.fleet.table import FleetTable, read_rows
from helpers.bag_replay_helpers import ROOT, simulate_bag
import pytest

GROUPS = ('steer', 'drive', 'trailer')


@pytest.fixture(scope='module')
def drives(tmp_path_factory):
    """
    Return a fleet folder: truck_a (two bags), truck_b (a bag, a candump log), a corrupt bag.

    truck_b is another truck: 40 t instead of 49 t and drums that fade at 240 degC, given to
    it by the mapping file ``trucks.yaml`` beside the folder.
    """
    root = tmp_path_factory.mktemp('fleet')
    fleet = root / 'fleet'
    for truck in ('truck_a', 'truck_b'):
        (fleet / truck).mkdir(parents=True)
    simulate_bag(fleet / 'truck_a' / 'd1', '--seed', '2', '--duration', '60')
    simulate_bag(fleet / 'truck_a' / 'd2', '--seed', '3', '--duration', '90')
    simulate_bag(fleet / 'truck_b' / 'd3', '--seed', '4', '--duration', '75')
    status = cli.main(['simulate', '--seed', '5', '--duration', '60', '--format', 'candump',
                       '--out', str(fleet / 'truck_b' / 'd4.log'), '--quiet'])
    assert status == 0
    good = (fleet / 'truck_a' / 'd1' / 'd1.mcap').read_bytes()
    (fleet / 'truck_b' / 'corrupt.mcap').write_bytes(good[:300])
    vehicle = (ROOT / 'config' / 'vehicle.yaml').read_text()
    assert 'mass_kg: 49000.0' in vehicle and 'fade_temperature_c: 260.0' in vehicle
    (root / 'truck_b.yaml').write_text(vehicle.replace('mass_kg: 49000.0', 'mass_kg: 40000.0')
                                       .replace('fade_temperature_c: 260.0',
                                                'fade_temperature_c: 240.0'))
    (root / 'trucks.yaml').write_text(
        "truck_pattern: '/(?P<truck>truck_[a-z])/'\n"
        'trucks:\n'
        "  - match: '*/truck_b/*'\n"
        '    truck: B-40t\n'
        '    params: [truck_b.yaml]\n')
    return root


def _default_warning_c(fade_c):
    """
    Return the default warning limit: the advisor's warning_temperature_c, else fade - 50 K.

    The advisor's parameter comes with issue 10 (config/advisor.yaml: 200 degC); before it the
    fleet warns 50 K below the truck's fade temperature.
    """
    from brake_monitor.settings.files import load_parameters
    advisor = load_parameters().for_node('advisor')
    if 'warning_temperature_c' in advisor:
        assert advisor['warning_temperature_c'] == 200.0  # config/advisor.yaml
        return 200.0
    return fade_c - 50.0


def _replayed(path, params=()):
    """Return ``(summary, rows)`` of one ``brake-monitor replay`` of ``path``."""
    summary, _, rows = replay_to_outputs(path, params, keep_rows=True)
    return summary, rows


def _check_row_against_replay(row, summary, rows):
    """Every figure of a fleet row recomputed from the rows of a single replay."""
    assert row['frames'] == summary.frames
    assert row['steps'] == len(rows) == summary.steps
    assert row['duration_s'] == pytest.approx(summary.duration_s, abs=1e-9)
    assert row['start_time_s'] == summary.first_timestamp
    assert row['distance_m'] == rows[-1]['distance_m']
    for g in GROUPS:
        temps = [r[f'drum_{g}_c'] for r in rows]
        i = max(range(len(temps)), key=temps.__getitem__)
        assert row[f'peak_{g}_c'] == temps[i]
        assert row[f'peak_{g}_distance_m'] == rows[i]['distance_m']
        assert row[f'peak_{g}_time_s'] == pytest.approx(rows[i]['time_s'], abs=1e-6)
    assert row['peak_temperature_c'] == max(row[f'peak_{g}_c'] for g in GROUPS)
    safe = [r['safe_distance_m'] for r in rows if not math.isnan(r['safe_distance_m'])]
    assert row['min_safe_distance_m'] == min(safe)
    warn = row['warning_c']
    above = sum(b['distance_m'] - a['distance_m'] for a, b in zip(rows, rows[1:])
                if max(b[f'drum_{g}_c'] for g in GROUPS) >= warn)
    assert row['above_warning_m'] == pytest.approx(above, abs=1e-6)
    descent = sum(-b['grade'] * (b['distance_m'] - a['distance_m']) for a, b in
                  zip(rows, rows[1:]) if b['grade'] < 0)
    assert row['descent_m'] == pytest.approx(descent, rel=1e-9)
    assert row['implausible_values'] == summary.implausible
    assert row['gaps'] == summary.gaps


# -- discovery and mapping --------------------------------------------------------------------

def test_discovery_finds_bags_and_logs_in_folders_and_globs(drives):
    fleet = drives / 'fleet'
    found = [Path(d.path).name for d in discover([fleet])]
    assert found == ['d1', 'd2', 'corrupt.mcap', 'd3', 'd4.log']
    # a glob, a bag folder named twice: each drive once
    found = discover([str(fleet / 'truck_a' / '*'), fleet / 'truck_a' / 'd1'])
    assert [Path(d.path).name for d in found] == ['d1', 'd2']
    # the key follows the file: size of the bag folder's files, newest modification time
    d1 = drive_of(fleet / 'truck_a' / 'd1')
    assert d1.size_bytes == sum(p.stat().st_size for p in (fleet / 'truck_a' / 'd1').iterdir())


def test_discovery_refuses_nothing_and_a_missing_path(tmp_path):
    with pytest.raises(InputError, match='no INPUT given'):
        discover([])
    with pytest.raises(InputError, match='nowhere: no such file'):
        discover([str(tmp_path / 'nowhere')])
    (tmp_path / 'notes.txt').write_text('x')
    (tmp_path / '.hidden.mcap').write_text('x')
    with pytest.raises(InputError, match='no drives found'):
        discover([tmp_path])
    with pytest.raises(InputError, match='no drives found'):
        discover([str(tmp_path / '*.mcap')])


def test_mapping_gives_truck_and_params(drives):
    m = load_mapping(drives / 'trucks.yaml', [ROOT / 'config' / 'road.yaml'])
    b = str(drives / 'fleet' / 'truck_b' / 'd3')
    a = str(drives / 'fleet' / 'truck_a' / 'd1')
    assert m.truck_for(b) == 'B-40t'  # the rule's name
    assert m.truck_for(a) == 'truck_a'  # truck_pattern
    assert m.params_for(b) == (str(ROOT / 'config' / 'road.yaml'),
                               str(drives / 'truck_b.yaml'))
    assert m.params_for(a) == (str(ROOT / 'config' / 'road.yaml'),)
    assert load_mapping(None).truck_for(a) == 'truck_a'  # the folder


@pytest.mark.parametrize('text, match', [
    ('trucks: [{match: "*", parms: [x.yaml]}]', r"trucks\[0\].parms': unknown key"),
    ('trucks: [{match: "*", params: [missing.yaml]}]', 'missing.yaml: no such parameter'),
    ('trucks: [{params: []}]', r"trucks\[0\].match'"),
    ("truck_pattern: '('\n", "'truck_pattern': not a regular expression"),
    ('[1, 2]', "'trucks'"),
])
def test_a_bad_mapping_file_is_one_line_naming_file_and_key(tmp_path, text, match):
    path = tmp_path / 'map.yaml'
    path.write_text(text)
    with pytest.raises(ConfigError, match=match) as err:
        load_mapping(path)
    assert str(path) in str(err.value) and '\n' not in str(err.value)


def test_cli_no_inputs_is_one_line_and_exit_1(tmp_path, capsys):
    assert cli.main(['fleet', '--out', str(tmp_path / 'out')]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ['brake-monitor fleet: error: no INPUT given: name bags, CAN logs, folders '
                   'of them or glob patterns']
    assert cli.main(['fleet', str(tmp_path / '*.mcap'), '--out', str(tmp_path / 'o')]) == 1
    assert 'no drives found' in capsys.readouterr().err


# -- one drive: the same numbers as brake-monitor replay ----------------------------------------

def test_drive_row_equals_a_single_replay(drives):
    path = drives / 'fleet' / 'truck_a' / 'd1'
    row = replay_drive(drive_of(path), truck='A')
    assert row['status'] == 'ok' and row['error'] == '' and row['truck_id'] == 'A'
    summary, rows = _replayed(path)
    _check_row_against_replay(row, summary, rows)
    # the place of the peak: the bag's GNSS fix, within the simulated road's area
    assert 29.0 < row['peak_steer_lat_deg'] < 31.0 and 102.0 < row['peak_steer_lon_deg'] < 104.0
    assert row['warning_c'] == _default_warning_c(260.0)  # fade 260 degC (vehicle.yaml)


def test_drive_row_of_a_can_log_with_other_params(drives):
    path = drives / 'fleet' / 'truck_b' / 'd4.log'
    params = (str(drives / 'truck_b.yaml'),)
    row = replay_drive(drive_of(path), params)
    summary, rows = _replayed(path, params)
    _check_row_against_replay(row, summary, rows)
    assert row['warning_c'] == _default_warning_c(240.0)  # the truck's own fade temperature
    # (a 60 s drive: its drum peak is the warm prior's start, issue 9; the advice differs)
    assert row['min_safe_distance_m'] != replay_drive(drive_of(path))['min_safe_distance_m']


def test_a_corrupt_drive_is_a_failed_row_not_an_exception(drives):
    path = drives / 'fleet' / 'truck_b' / 'corrupt.mcap'
    row = replay_drive(drive_of(path))
    assert row['status'] == FAILED
    assert row['error'].startswith(str(path)) and '\n' not in row['error']
    with pytest.raises(InputError):  # replay refuses the same bag
        _replayed(path)


def test_the_per_drive_csv_is_the_replay_csv(drives, tmp_path):
    path = drives / 'fleet' / 'truck_a' / 'd1'
    row = replay_drive(drive_of(path), csv_path=str(tmp_path / 'fleet.csv'))
    replay_to_outputs(path, csv_path=tmp_path / 'replay.csv')
    assert row['csv_path'] == str(tmp_path / 'fleet.csv')
    assert (tmp_path / 'fleet.csv').read_bytes() == (tmp_path / 'replay.csv').read_bytes()


# -- the running figures ------------------------------------------------------------------------

def test_gear_advice_followed_within_the_follow_time():
    s = DriveSummary(200.0)
    s._gear(0.0, 9, 8)  # advice 8 while in 9: an episode
    s._gear(10.0, 9, 8)
    s._gear(20.0, 8, 8)  # followed after 20 s
    s._gear(30.0, 8, 7)  # new advice
    s._gear(70.0, 7, 7)  # engaged 40 s later: too late
    s._gear(80.0, 7, 6)
    s._gear(85.0, 7, 7)  # advice withdrawn: not followed
    assert (s.gear_advice_given, s.gear_advice_followed) == (3, 1)
    assert s.row()['gear_advice_followed_share'] == pytest.approx(1 / 3)


# -- the table ------------------------------------------------------------------------------------

def _row(path, status='ok', **extra):
    return {'source_path': str(path), 'size_bytes': 1, 'mtime_ns': 2, 'truck_id': 't',
            'status': status, 'error': '', **extra}


def test_table_parts_merge_resume_and_column_union(tmp_path):
    t = FleetTable(tmp_path)
    t.add(_row('/a', peak_steer_c=100.0, min_safe_distance_m=math.inf))
    t.add(_row('/b', FAILED, error='/b: broken'))
    # a part is on disk at once: a killed run keeps the finished drives
    assert len(list((tmp_path / '.drives.parts').glob('part-*.parquet'))) == 2
    t.merge()
    assert not list((tmp_path / '.drives.parts').iterdir())
    rows = read_rows(tmp_path / 'drives.parquet')
    assert [r['source_path'] for r in rows] == ['/a', '/b']
    assert rows[0]['min_safe_distance_m'] == math.inf and 'peak_steer_c' not in rows[1]
    assert (tmp_path / 'drives.csv').read_text().splitlines()[0].startswith(
        '"source_path","truck_id","status","error"')
    # a later run of another truck (other drum groups) left a part behind, unmerged
    t2 = FleetTable(tmp_path, resume=True)
    t2.add(_row('/c', peak_axle3_c=80.0))
    del t2
    t3 = FleetTable(tmp_path, resume=True)
    assert t3.done(('/a', 1, 2)) and t3.done(('/c', 1, 2))
    assert not t3.done(('/b', 1, 2))  # a failed drive is tried again
    assert not t3.done(('/a', 1, 3))  # the file changed
    t3.merge()
    rows = read_rows(tmp_path / 'drives.parquet')
    assert [r['source_path'] for r in rows] == ['/a', '/b', '/c']
    assert rows[2]['peak_axle3_c'] == 80.0
    # without --resume a new table starts
    FleetTable(tmp_path).merge()
    assert not list((tmp_path / '.drives.parts').iterdir())


def test_a_damaged_table_is_one_line(tmp_path):
    (tmp_path / 'drives.parquet').write_bytes(b'PAR1 not really')
    with pytest.raises(InputError, match='drives.parquet: not a readable drives table'):
        FleetTable(tmp_path, resume=True)


# -- on a Dask LocalCluster ---------------------------------------------------------------------

@pytest.mark.slow
def test_fleet_on_a_two_worker_cluster_equals_single_replays(drives, tmp_path, capsys):
    out = tmp_path / 'out'
    status = cli.main(['fleet', str(drives / 'fleet'), '--out', str(out), '--workers', '2',
                       '--mapping', str(drives / 'trucks.yaml'), '--progress', 'never'])
    captured = capsys.readouterr()
    assert status == 3  # one drive failed
    assert 'drives: 5 (4 replayed, 1 failed, 0 already in the table)' in captured.out
    assert 'on 2 worker(s)' in captured.out
    assert 'failed: ' + str(drives / 'fleet' / 'truck_b' / 'corrupt.mcap') in captured.err
    rows = {Path(r['source_path']).name: r for r in read_rows(out / 'drives.parquet')}
    assert sorted(rows) == ['corrupt.mcap', 'd1', 'd2', 'd3', 'd4.log']
    assert rows['corrupt.mcap']['status'] == FAILED
    assert len({r['worker_pid'] for r in rows.values()}) == 2  # both workers worked
    b_params = (str(drives / 'truck_b.yaml'),)
    for name, folder, truck, params in (('d1', 'truck_a', 'truck_a', ()),
                                        ('d2', 'truck_a', 'truck_a', ()),
                                        ('d3', 'truck_b', 'B-40t', b_params),
                                        ('d4.log', 'truck_b', 'B-40t', b_params)):
        row = rows[name]
        assert row['status'] == 'ok' and row['truck_id'] == truck, row
        summary, replay_rows = _replayed(drives / 'fleet' / folder / name, params)
        _check_row_against_replay(row, summary, replay_rows)
    csv = (out / 'drives.csv').read_text().splitlines()
    assert len(csv) == 6 and csv[0].startswith('"source_path","truck_id"')
    png = (out / 'fleet.png').read_bytes()
    assert png[:8] == b'\x89PNG\r\n\x1a\n' and len(png) > 20000


@pytest.mark.slow
def test_fleet_resume_and_interrupted_run(drives, tmp_path, capsys):
    from brake_monitor.fleet.dask_runner import run_fleet
    out = tmp_path / 'out'
    fleet = drives / 'fleet'
    found = discover([fleet / 'truck_a', fleet / 'truck_b' / 'd3'])
    mapping = load_mapping(drives / 'trucks.yaml')
    seen = []

    def stop_after_first(row):
        seen.append(row)
        raise KeyboardInterrupt  # what Ctrl-C raises in the main thread

    with pytest.raises(KeyboardInterrupt):
        run_fleet(found, mapping, out, workers=1, on_row=stop_after_first, plot=False)
    partial = read_rows(out / 'drives.parquet')  # a valid table of the finished drive
    assert [r['source_path'] for r in partial] == [seen[0]['source_path']]
    result = run_fleet(found, mapping, out, workers=1, resume=True, plot=False)
    assert (result.skipped, result.replayed, result.failed) == (1, 2, 0)
    assert len(read_rows(out / 'drives.parquet')) == 3
    # a drive whose file changed is replayed again, the others skipped
    d1 = fleet / 'truck_a' / 'd1' / 'd1.mcap'
    os.utime(d1, ns=(d1.stat().st_atime_ns, d1.stat().st_mtime_ns + 1_000_000_000))
    found = discover([fleet / 'truck_a', fleet / 'truck_b' / 'd3'])
    result = run_fleet(found, mapping, out, workers=1, resume=True, plot=False)
    assert (result.skipped, result.replayed) == (2, 1)
    assert len(read_rows(out / 'drives.parquet')) == 3
    # everything done: no cluster is started at all
    status = cli.main(['fleet', str(fleet / 'truck_a'), str(fleet / 'truck_b' / 'd3'),
                       '--out', str(out), '--resume', '--mapping', str(drives / 'trucks.yaml')])
    assert status == 0
    assert '(0 replayed, 0 failed, 3 already in the table)' in capsys.readouterr().out
    shutil.rmtree(out)
