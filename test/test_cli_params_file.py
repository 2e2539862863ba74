# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""``--params-file FILE`` (the ROS spelling, as the README gives it) is ``--params FILE``."""

import subprocess
import sys

from brake_monitor import cli
from brake_monitor.j1939.config import load_j1939_config
from brake_monitor.j1939.encoder import encode
from brake_monitor.sources.logfile import write_candump
import pytest


def _subparsers():
    parser = cli.build_parser()
    (sub,) = [a for a in parser._actions if a.__class__.__name__ == '_SubParsersAction']
    return sub.choices


def test_every_command_with_params_accepts_params_file():
    commands = _subparsers()
    with_params = [name for name, p in commands.items()
                   if any('--params' in a.option_strings for a in p._actions)]
    assert set(with_params) >= {'decode', 'replay', 'run', 'simulate', 'critical-length'}
    for name in with_params:
        (action,) = [a for a in commands[name]._actions if '--params' in a.option_strings]
        assert '--params-file' in action.option_strings, name
        assert action.dest == 'params', name


@pytest.mark.parametrize('argv', [['run'], ['critical-length'], ['decode', 'x.log'],
                                  ['replay', 'x.mcap'], ['simulate', '--out', 'x.mcap']])
def test_params_file_and_params_accumulate_in_order(argv):
    args = cli.build_parser().parse_args(argv + ['--params-file', 'a.yaml', '--params', 'b.yaml',
                                                 '--params-file', 'c.yaml'])
    assert args.params == ['a.yaml', 'b.yaml', 'c.yaml']


def test_decode_params_file_takes_effect(tmp_path):
    """A j1939 file given as --params-file switches the proprietary drum PGN off, as --params."""
    table = load_j1939_config(()).table()
    frames = []
    for i in range(10):
        frames += encode(0xFF10, {'drum_temperature_c.drive': 100.0 + i},
                         source_address=0x80, timestamp=1_700_000_000.0 + i, table=table)
    log = tmp_path / 'drums.log'
    write_candump(log, frames)
    off = tmp_path / 'off.yaml'
    off.write_text('can_ingest:\n  ros__parameters:\n    j1939:\n'
                   '      proprietary:\n        enabled: false\n')
    cmd = [sys.executable, '-m', 'brake_monitor.cli', 'decode', str(log), '--csv', '-']
    on = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    assert on.count('drum_temperature_c.drive') == 10
    for option in ('--params-file', '--params'):
        out = subprocess.run(cmd + [option, str(off)], capture_output=True, text=True,
                             check=True).stdout
        assert out.splitlines() == ['timestamp,pgn,source_address,spn,name,value,unit']


def test_params_file_that_does_not_exist_is_one_line(tmp_path):
    missing = tmp_path / 'missing.yaml'
    proc = subprocess.run([sys.executable, '-m', 'brake_monitor.cli', 'critical-length',
                           '--params-file', str(missing)], capture_output=True, text=True)
    assert proc.returncode == 1
    assert len(proc.stderr.splitlines()) == 1 and str(missing) in proc.stderr
    assert 'Traceback' not in proc.stderr
