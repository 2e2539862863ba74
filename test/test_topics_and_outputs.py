# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Issue 8 (a): topic names, ``--topic`` and ``source.bag_topic``, whole outputs, any path.

Topic names match with or without the leading slash; outputs never stay half-written; paths
that are not UTF-8 print under a strict UTF-8 stdout. Bags are real: a simulated field-test
bag (``brake-monitor simulate``) copied with rosbags under the names ``ros2 bag record``
writes (``/from_can_bus``, ``/test_rig/...``, ``/truth/...``) or under another CAN topic;
logs come from ``simulate --format candump``.
"""

import csv
import os
from pathlib import Path
import shutil
import subprocess
import sys

from brake_monitor import cli
from brake_monitor.errors import InputError
from brake_monitor.settings.files import load_parameters
from brake_monitor.sources import open_frame_source
from brake_monitor.sources.paths import atomic_output, PendingOutput, printable
from brake_monitor.sources.topics import resolve_topic, same_topic, topic_key
from helpers.bag_replay_helpers import ROOT, simulate_bag
import pytest

BRAKE_MONITOR = [sys.executable, '-m', 'brake_monitor.cli']


def renamed_copy(src, dest, rename, storage='mcap', damage_at=None):
    """
    Copy bag ``src`` to ``dest`` with rosbags, every topic renamed by ``rename(topic)``.

    ``damage_at``: the CAN frame of that index is replaced by bytes that are not a Frame.
    """
    from rosbags.rosbag2 import Reader, StoragePlugin, Writer
    plugin = {'mcap': StoragePlugin.MCAP, 'sqlite3': StoragePlugin.SQLITE3}[storage]
    frames = 0
    with Reader(src) as reader, Writer(dest, version=9, storage_plugin=plugin) as writer:
        conns = {c.id: writer.add_connection(rename(c.topic), c.msgtype, msgdef=c.msgdef.data,
                                             rihs01=c.digest)
                 for c in reader.connections}
        for conn, t_ns, raw in reader.messages():
            if conn.topic == 'from_can_bus':
                if frames == damage_at:
                    raw = b'\x00\x01\x00\x00not a frame'
                frames += 1
            writer.write(conns[conn.id], t_ns, raw)
    return Path(dest)


@pytest.fixture(scope='module')
def bags(tmp_path_factory):
    """Return the same 30 s descent as simulated, as ros2 bag record names it, on 'can_rx'."""
    tmp = tmp_path_factory.mktemp('topics')
    plain = simulate_bag(tmp / 'plain', '--duration', '30')
    return {
        'plain': plain,
        'slashed': renamed_copy(plain, tmp / 'slashed', lambda t: '/' + t),
        'can_rx': renamed_copy(plain, tmp / 'can_rx',
                               lambda t: 'can_rx' if t == 'from_can_bus' else t),
    }


def _replay_csv(bag, out, *options):
    status = cli.main(['replay', str(bag), '--csv', str(out), '--quiet', *options])
    assert status == 0
    return out.read_bytes()


def _params(path, topic):
    path.write_text(f'can_ingest:\n  ros__parameters:\n    source:\n      bag_topic: "{topic}"\n')
    return path


def _leftovers(folder):
    """Return the names in ``folder`` that look like a half-written output."""
    return sorted(p.name for p in Path(folder).iterdir() if 'partial' in p.name)


# --- one matching rule ------------------------------------------------------------------------

def test_topic_names_match_with_or_without_the_leading_slash():
    assert topic_key('/from_can_bus') == topic_key('from_can_bus') == 'from_can_bus'
    assert same_topic('/truth/speed', 'truth/speed')
    assert not same_topic('from_can_bus', 'from_can_bus2')
    assert resolve_topic('from_can_bus', ['/a', '/from_can_bus']) == '/from_can_bus'
    assert resolve_topic('/x', ['x', '/x']) == '/x'  # the exact spelling wins
    assert resolve_topic('x', ['/y']) is None


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_can_ingest_bag_source_resolves_the_recorded_name(bags, tmp_path, storage):
    """can_ingest's default source.bag_topic opens a bag that ros2 bag record wrote."""
    bag = renamed_copy(bags['plain'], tmp_path / 'rec', lambda t: '/' + t, storage)
    topic = load_parameters().for_node('can_ingest')['source.bag_topic']
    assert topic == 'from_can_bus'
    source = open_frame_source(bag, bag_options={'topic': topic})
    want = open_frame_source(bags['plain'])
    frames, expected = list(source), list(want)
    assert len(frames) == len(expected) > 5000
    assert frames == expected
    assert source.topic == '/from_can_bus'
    arrays = list(open_frame_source(bag, bag_options={'topic': topic}).read_arrays())
    assert sum(len(a) for a in arrays) == len(expected)


# --- replay, decode, run on the recorded names ------------------------------------------------

def test_replay_of_slashed_bag_has_frames_thermocouples_and_truth(bags, tmp_path):
    got = _replay_csv(bags['slashed'], tmp_path / 'slashed.csv')
    want = _replay_csv(bags['plain'], tmp_path / 'plain.csv')
    assert got == want
    header = got.decode().splitlines()[0].split(',')
    assert sum(h.startswith('thermocouple_') for h in header) == 12
    assert 'truth_drum_steer_c' in header and 'truth_speed_mps' in header
    # the user may spell the topic either way too
    assert _replay_csv(bags['plain'], tmp_path / 'b.csv', '--topic', '/from_can_bus') == want


def test_decode_of_slashed_bag(bags, tmp_path, capsys):
    for name in ('slashed', 'plain'):
        assert cli.main(['decode', str(bags[name]), '--csv', str(tmp_path / f'{name}.csv')]) == 0
    capsys.readouterr()
    want = (tmp_path / 'plain.csv').read_bytes()
    assert (tmp_path / 'slashed.csv').read_bytes() == want and len(want) > 100000
    assert cli.main(['decode', str(bags['slashed']), '--topic', '/from_can_bus']) == 0
    assert 'frames: 5' in capsys.readouterr().out


def test_run_bag_of_slashed_bag(bags, tmp_path, capsys):
    assert cli.main(['run', '--bag', str(bags['slashed']), '-o', str(tmp_path / 'out')]) == 0
    out = capsys.readouterr().out
    assert 'thermocouples (CSV columns' in out
    want = _replay_csv(bags['plain'], tmp_path / 'plain.csv')
    assert (tmp_path / 'out' / 'replay.csv').read_bytes() == want


# --- --topic and source.bag_topic -------------------------------------------------------------

def test_run_takes_topic(bags, tmp_path, capsys):
    want = _replay_csv(bags['plain'], tmp_path / 'plain.csv')
    assert cli.main(['run', '--bag', str(bags['can_rx']), '-o', str(tmp_path / 'a')]) == 1
    assert "no topic 'from_can_bus'" in capsys.readouterr().err
    assert cli.main(['run', '--bag', str(bags['can_rx']), '-o', str(tmp_path / 'b'),
                     '--topic', 'can_rx']) == 0
    assert (tmp_path / 'b' / 'replay.csv').read_bytes() == want


@pytest.mark.parametrize('command', ['replay', 'run', 'decode'])
def test_params_bag_topic_honoured_and_topic_overrides(command, bags, tmp_path, capsys):
    right = _params(tmp_path / 'right.yaml', '/can_rx')
    wrong = _params(tmp_path / 'wrong.yaml', 'nowhere')

    def call(*options):
        if command == 'run':
            args = ['run', '--bag', str(bags['can_rx']), '-o', str(tmp_path / 'out')]
        else:
            args = [command, str(bags['can_rx']), '--csv', str(tmp_path / 'out.csv')]
        return cli.main(args + list(options))
    assert call('--params', str(right)) == 0
    assert call('--params', str(wrong)) == 1
    assert "no topic 'nowhere'" in capsys.readouterr().err
    assert call('--params', str(wrong), '--topic', 'can_rx') == 0  # the option wins


# --- no half-written outputs ------------------------------------------------------------------

def test_failing_decode_leaves_no_csv_and_keeps_an_older_one(bags, tmp_path, capsys):
    # a message that is not a Frame fails the decode (a truncated bag is read up to the cut)
    cut = renamed_copy(bags['plain'], tmp_path / 'cut', lambda t: t, damage_at=4000)
    out = tmp_path / 'out' / 'decoded.csv'
    out.parent.mkdir()
    assert cli.main(['decode', str(cut), '--csv', str(out)]) == 1
    assert 'unreadable at frame 4001' in capsys.readouterr().err
    assert not out.exists() and _leftovers(out.parent) == []
    out.write_text('an earlier decode\n')
    assert cli.main(['decode', str(cut), '--csv', str(out)]) == 1
    assert out.read_text() == 'an earlier decode\n' and _leftovers(out.parent) == []


@pytest.mark.parametrize('mcap', ['r.mcap', 'r_bag'])
def test_replay_failing_midway_leaves_no_output_and_keeps_an_older_one(mcap, bags, tmp_path,
                                                                       capsys):
    """Frame 4,000 of the bag is damaged: the replay has written 3,999 frames' worth."""
    bad = renamed_copy(bags['plain'], tmp_path / 'bad', lambda t: t, damage_at=4000)
    out = tmp_path / 'out'
    out.mkdir()
    (out / 'old.csv').write_text('an earlier replay\n')
    status = cli.main(['replay', str(bad), '--csv', str(out / 'old.csv'), '--out',
                       str(out / mcap), '--plot', str(out / 'r.png')])
    assert status == 1 and 'unreadable at frame 4001' in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ['old.csv']
    assert (out / 'old.csv').read_text() == 'an earlier replay\n'


def test_replay_failing_at_the_plot_leaves_nothing(tmp_path, capsys):
    """Frames but no output step: the plot fails, and the CSV and MCAP go with it."""
    log = tmp_path / 'ok.log'
    assert cli.main(['simulate', '--format', 'candump', '--duration', '5', '--out', str(log),
                     '--quiet']) == 0
    short = tmp_path / 'short.log'
    # engine frames only (EEC1): no wheel speed, so no estimator step
    short.write_text(''.join(ln for ln in log.read_text().splitlines(True) if ' 0CF004' in ln))
    out = tmp_path / 'out'
    out.mkdir()
    status = cli.main(['replay', str(short), '--csv', str(out / 'r.csv'), '--out',
                       str(out / 'r.mcap'), '--plot', str(out / 'r.png')])
    assert status == 1 and 'nothing to plot' in capsys.readouterr().err
    assert list(out.iterdir()) == []


def test_plot_of_unknown_format_is_one_line_and_leaves_nothing(bags, tmp_path, capsys):
    status = cli.main(['replay', str(bags['plain']), '--csv', str(tmp_path / 'r.csv'),
                       '--plot', str(tmp_path / 'r.xyz')])
    assert status == 1
    err = capsys.readouterr().err
    assert err.count('\n') == 1 and 'r.xyz: cannot write plot' in err
    assert list(tmp_path.iterdir()) == []


def test_atomic_output_renames_on_success_and_deletes_on_failure(tmp_path):
    target = tmp_path / 'table.csv'
    target.write_text('old')
    with pytest.raises(RuntimeError):
        with atomic_output(target) as temp:
            assert temp.parent == tmp_path and temp.suffix == '.csv' and temp != target
            temp.write_text('half')
            raise RuntimeError('the run failed')
    assert target.read_text() == 'old' and [p.name for p in tmp_path.iterdir()] == ['table.csv']
    with atomic_output(target) as temp:
        temp.write_text('new')
    assert target.read_text() == 'new' and [p.name for p in tmp_path.iterdir()] == ['table.csv']
    with pytest.raises(InputError, match='exists already'):
        PendingOutput(target, overwrite=False)
    assert PendingOutput(os.devnull).temp == Path(os.devnull)  # not a file: written directly
    with pytest.raises(InputError, match='is a folder'):
        PendingOutput(tmp_path)


def test_atomic_output_through_a_symbolic_link_keeps_the_link(tmp_path):
    real = tmp_path / 'real.csv'
    real.write_text('old')
    link = tmp_path / 'link.csv'
    link.symlink_to(real)
    with atomic_output(link) as temp:
        temp.write_text('new')
    assert link.is_symlink() and real.read_text() == 'new'


# --- paths that are not UTF-8 -----------------------------------------------------------------

def test_printable_shows_undecodable_bytes_as_escapes():
    name = os.fsdecode(b'/tmp/f\xffhrt.log')
    assert printable(name) == '/tmp/f\\xffhrt.log'
    assert printable(b'/tmp/f\xffhrt.log') == '/tmp/f\\xffhrt.log'
    assert printable('/tmp/München.log') == '/tmp/München.log'
    printable(name).encode('utf-8')  # strict UTF-8 takes it


def test_non_utf8_paths_under_strict_utf8_stdout(tmp_path):
    folder = os.fsencode(tmp_path)
    log = folder + b'/dr\xffve.log'
    proc = subprocess.run(BRAKE_MONITOR + [b'simulate', b'--format', b'candump', b'--duration',
                                           b'20', b'--out', log], capture_output=True,
                          timeout=120, cwd=ROOT, env={**os.environ,
                                                      'PYTHONIOENCODING': 'utf-8:strict'})
    assert proc.returncode == 0, proc.stderr
    assert b'dr\\xffve.log: ' in proc.stdout
    runs = {
        'replay': [b'replay', log, b'--csv', folder + b'/r\xff.csv'],
        'run': [b'run', b'--bag', log, b'-o', folder + b'/o\xff'],
        'decode': [b'decode', log, b'--csv', folder + b'/d\xff.csv'],
        'decode summary': [b'decode', log],
    }
    for name, args in runs.items():
        proc = subprocess.run(BRAKE_MONITOR + args, capture_output=True, timeout=120, cwd=ROOT,
                              env={**os.environ, 'PYTHONIOENCODING': 'utf-8:strict'})
        assert proc.returncode == 0, (name, proc.stderr)
        assert b'Traceback' not in proc.stderr, name
        assert b'\\xff' in proc.stdout + proc.stderr, name
    with open(folder + b'/r\xff.csv', newline='') as f:
        assert len(list(csv.reader(f))) > 150
    missing = folder + b'/gone\xff.log'
    proc = subprocess.run(BRAKE_MONITOR + [b'replay', missing], capture_output=True,
                          timeout=120, cwd=ROOT,
                          env={**os.environ, 'PYTHONIOENCODING': 'utf-8:strict'})
    assert proc.returncode == 1 and b'Traceback' not in proc.stderr
    assert proc.stderr.count(b'\n') == 1 and b'gone\\xff.log' in proc.stderr
    shutil.rmtree(folder + b'/o\xff')
