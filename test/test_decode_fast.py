# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Issue 11, ``decode`` as a whole process: lazy command imports, libyaml, numpy-built CSV text.

The speed itself is measured by ``benchmarks/bench_decode_vs_cantools.py``; these tests hold
what makes it fast to the same results as the slow paths.
"""

import importlib
import subprocess
import sys

from brake_monitor import cli
from brake_monitor.commands import decode
from brake_monitor.j1939.batch import DecodedBatch, SignalColumn
from brake_monitor.settings import files
from brake_monitor.sources.logfile import _stamps
import numpy as np
import pytest
import yaml


def test_light_help_table_matches_the_modules():
    for name, text in cli.HELP.items():
        if name not in cli.COMMANDS:  # a command of another branch, before its merge
            continue
        module = importlib.import_module(f'brake_monitor.commands.{cli.COMMANDS[name]}')
        assert module.HELP == text, name


def test_light_help_leaves_out_commands_not_installed(monkeypatch):
    monkeypatch.setitem(cli.COMMANDS, 'no-such', 'no_such_command')
    monkeypatch.setitem(cli.HELP, 'no-such', 'Not here.')
    parser = cli.build_parser(['decode', 'x.log'])
    (sub,) = [a for a in parser._actions if a.__class__.__name__ == '_SubParsersAction']
    assert 'no-such' not in sub.choices and 'decode' in sub.choices


def test_help_lists_every_command_with_its_help(capsys):
    with pytest.raises(SystemExit) as exit_info:
        cli.main(['--help'])
    assert exit_info.value.code == 0
    out = capsys.readouterr().out
    for name in cli.COMMANDS:
        assert name in out
    assert cli.HELP['decode'] in ' '.join(out.split())  # argparse wraps the lines


def test_a_command_missing_from_the_help_table_is_imported_for_its_help(monkeypatch):
    monkeypatch.delitem(cli.HELP, 'simulate')
    parser = cli.build_parser(['decode', 'x.log'])
    (sub,) = [a for a in parser._actions if a.__class__.__name__ == '_SubParsersAction']
    assert sub.choices['simulate'].description.startswith('Simulate')


def test_decode_imports_neither_analysis_nor_sim_nor_plotting(tmp_path):
    log = tmp_path / 'one.log'
    log.write_text('(1700000000.000000) can0 0CF00400#F07D7D0000000000\n')
    probe = ('import sys, runpy; sys.argv = ["brake-monitor", "decode", sys.argv[1]]\n'
             'from brake_monitor import cli\n'
             'status = cli.main(sys.argv[1:])\n'
             'bad = sorted(m for m in sys.modules if m.split(".")[0] in '
             '("matplotlib", "tqdm", "scipy", "rosbags", "can", "cantools") or '
             'm.startswith(("brake_monitor.analysis", "brake_monitor.sim", '
             '"brake_monitor.physics", "numpy.ma.")) or m == "numpy.ma")\n'
             'print("HEAVY", bad)\n')
    out = subprocess.run([sys.executable, '-c', probe, str(log)], capture_output=True,
                         text=True, check=True).stdout
    assert 'HEAVY []' in out, out


def test_c_yaml_loader_reads_the_default_config_as_safe_loader_does():
    if not getattr(yaml, '__with_libyaml__', False):
        pytest.skip('PyYAML built without libyaml: SafeLoader is the loader')
    assert files.YAML_LOADER is yaml.CSafeLoader
    for path in files.default_config_files():
        text = path.read_text()
        assert yaml.load(text, Loader=yaml.CSafeLoader) == yaml.safe_load(text), path


def test_yaml_error_names_the_line_with_the_c_loader(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('/**:\n  ros__parameters:\n    vehicle: [1,\n')
    with pytest.raises(files.ConfigError, match='not valid YAML at line'):
        files.read_parameter_file(bad)


@pytest.mark.parametrize('stamps', [
    [0.0, 0.5, 1e-6, 0.0000005, 0.0000015, 0.9999995, 0.9999996, 9.9999999, 123.4565],
    [1_700_000_000.000_500, 1_700_000_000.999_999_7, 1_553_794_338.000_001],
    [-1.25, -0.0000004, 1e15, 3.7e18, 12345678901234.567],
])
def test_stamp_matrix_is_percent_6f(stamps):
    mat = decode.stamp_matrix(np.array(stamps))
    got = [bytes(row[row != 0]).decode() for row in mat]
    assert got == ['%.6f' % t for t in stamps]


def test_stamp_matrix_random_is_percent_6f():
    rng = np.random.default_rng(11)
    ts = np.sort(np.concatenate([1.7e9 + rng.random(20000) * 100, rng.random(5000) * 10,
                                 np.round(rng.random(2000) * 1e3, 7)]))
    mat = decode.stamp_matrix(ts)
    got = bytes(np.c_[mat, np.full(len(ts), 10, np.uint8)][
        np.c_[mat, np.full(len(ts), 10, np.uint8)] != 0]).decode().split('\n')[:-1]
    assert got == ['%.6f' % t for t in ts.tolist()]


def test_candump_stamps_convert_as_float_does():
    rng = np.random.default_rng(3)
    for whole, decimals in ((10, 6), (1, 6), (16, 0), (12, 9), (17, 6), (9, 9), (3, 2), (8, 0),
                            (1, 0), (18, 0), (2, 7)):
        texts = [f'{a:0{whole}d}' + ('.' + f'{b:0{decimals}d}' if decimals else '')
                 for a, b in zip(rng.integers(0, 10 ** min(whole, 18), 3000).tolist(),
                                 rng.integers(0, 10 ** max(decimals, 1), 3000).tolist())]
        digits = np.frombuffer(''.join(texts).encode(), np.uint8).reshape(len(texts), -1)
        got = _stamps(digits, whole if decimals else None)
        assert got.tolist() == [float(t) for t in texts], (whole, decimals)


def _column(pgn, spn, name, unit, index, ts, sa, values):
    return SignalColumn(pgn, spn, name, unit, np.array(index, np.int64),
                        np.array(ts, np.float64), np.array(sa, np.int64),
                        np.array(values, np.float64))


@pytest.mark.parametrize('arrow, kept', [(True, None), (False, None), (True, 300), (True, 100)])
def test_csv_rows_bytes_equal_csv_text_across_batches(arrow, kept, monkeypatch):
    # arrow False: the bytes.join encoder used when pyarrow is not installed; kept: the
    # per-signal value cache starting again (ValueTexts.MAX_KEPT) between and within batches
    if kept is not None:
        monkeypatch.setattr(decode.ValueTexts, 'MAX_KEPT', kept)
    rng = np.random.default_rng(7)
    encoder = decode.CsvRows(arrow=arrow)
    assert (encoder._pa is not None) == arrow
    for batch_no in range(3):
        n = 500
        ts = 1_700_000_000 + batch_no * 10 + np.arange(n) * 0.0005
        cols = {
            190: _column(61444, 190, 'engine_speed', 'rpm', np.arange(0, n, 2),
                         ts[0::2], rng.choice([0, 0x21], n // 2),
                         rng.integers(0, 64255, n // 2) * 0.125),
            84: _column(65265, 84, 'wheel_based_vehicle_speed', 'km/h', np.arange(0, n, 2),
                        ts[0::2], rng.choice([0, 0x17], n // 2),
                        np.r_[-0.0, 0.0, 1e-7, 1e13, rng.random(n // 2 - 4) * 250]),
            'p': _column(65280, None, 'odd, "quoted" name', 'ünit', np.arange(1, n, 2),
                         ts[1::2], np.full(n // 2, 300), rng.integers(-5, 5, n // 2)),
        }
        batch = DecodedBatch(cols, n)
        text, rows = decode.csv_text(batch)
        data, rows2 = encoder.encode(batch)
        assert rows2 == rows == 3 * n // 2
        assert bytes(data).decode('utf-8') == text
        sub = decode.CsvRows({61444}, arrow=arrow)
        assert bytes(sub.encode(batch)[0]).decode() == decode.csv_text(batch, {61444})[0]


@pytest.mark.parametrize('slots, kept', [(4, 1 << 16), (1 << 16, 1 << 16), (16, 50)])
def test_value_texts_give_each_value_its_own_text(slots, kept, monkeypatch):
    # slots 4: nearly every look-up collides in the hash table and goes to the sorted keys;
    # kept 50: the cache starts again within a batch
    monkeypatch.setattr(decode.ValueTexts, 'MAX_SLOTS', slots)
    monkeypatch.setattr(decode.ValueTexts, 'MAX_KEPT', kept)
    rng = np.random.default_rng(5)
    texts = decode.ValueTexts('°C')
    for _ in range(4):
        values = np.r_[-0.0, 0.0, rng.integers(-40, 40, 300) * 0.03125, rng.random(30) * 1e9]
        rng.shuffle(values)
        got = [texts.texts[i] for i in texts.index(values).tolist()]
        assert got == [(format(v, '.12g') + ',°C\n').encode() for v in values.tolist()]


def test_group_functions_are_generated_on_first_call(monkeypatch):
    # the generated per-group functions (j1939/plan.py) are most of a decoder's start-up:
    # none before a frame of the group arrives, then one, kept in the frame's route
    from brake_monitor.frames import CanFrame
    from brake_monitor.j1939 import plan
    from brake_monitor.j1939.decoder import J1939Decoder
    made = []
    real_function = plan._function
    monkeypatch.setattr(plan, '_function', lambda name, *a: made.append(name) or
                        real_function(name, *a))
    decoder = J1939Decoder()
    assert made == []
    frame = CanFrame(1.0, 0x0CF00400, True, bytes.fromhex('F07D7D0000000000'), 8)
    first = decoder.decode(frame)
    second = decoder.decode(frame._replace(timestamp=2.0))
    assert made == ['fast']
    (route,) = decoder._routes.values()
    assert route[1].__code__.co_filename == '<j1939 plan EEC1>'
    assert [v.value for v in first] == [v.value for v in second] and first
    assert all(v.pgn == 61444 for v in first)


@pytest.mark.parametrize('arrow', [True, False])
def test_csv_rows_with_time_stamps_of_different_widths(arrow):
    # seconds of 1 to 16 digits and negative stamps in one batch: the stamp texts are cut
    # out of a NUL-padded matrix (decode._stamp_texts), not read at one width
    ts = np.array([-1.5, 0.0, 0.25, 9.999_999_7, 10.5, 1_700_000_000.000_5, 3.7e15])
    n = len(ts)
    batch = DecodedBatch({190: _column(61444, 190, 'engine_speed', 'rpm', np.arange(n), ts,
                                       np.zeros(n), np.arange(n) * 0.125)}, n)
    data, rows = decode.CsvRows(arrow=arrow).encode(batch)
    assert rows == n and bytes(data).decode() == decode.csv_text(batch)[0]
    assert bytes(data).decode().splitlines()[0] == '-1.500000,61444,0,190,engine_speed,0,rpm'
