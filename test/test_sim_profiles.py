# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Road profiles: the paper's Table 1 sections, the steep descent, CSV files and their errors."""

import subprocess
import sys

from brake_monitor.errors import InputError
from brake_monitor.sim.profiles import builtin_profile, BUILTIN_PROFILES, get_profile
from brake_monitor.sim.profiles import load_profile_csv, write_profile_csv
import numpy as np
import pytest

# Paper Table 1 (experiment section information).
TABLE1 = {
    'g4218_section1': {'start': 'ZK81+930', 'end': 'ZK63+700', 'slope': -2.06,
                       'length_km': 18.23, 'drop_m': 436.983},
    'g4218_section2': {'start': 'ZK52+510', 'end': 'ZK33+545', 'slope': -2.40,
                       'length_km': 18.97, 'drop_m': 384.01},
}


def pile_m(text):
    """Return the chainage of a Chinese pile number such as ZK81+930 (m)."""
    km, m = text[2:].split('+')
    return int(km) * 1000 + int(m)


@pytest.mark.parametrize('name', sorted(TABLE1))
def test_table1_sections_keep_length_and_drop(name):
    """Paper Table 1: length from the pile numbers (= the printed km) and the height drop."""
    row = TABLE1[name]
    p = builtin_profile(name)
    length = pile_m(row['start']) - pile_m(row['end'])
    assert p.length_m == pytest.approx(length, abs=1e-6)
    assert p.length_m / 1000 == pytest.approx(row['length_km'], abs=0.005)
    assert p.drop_m == pytest.approx(row['drop_m'], abs=1e-6)
    assert p.mean_grade == pytest.approx(-row['drop_m'] / length, rel=1e-9)


def test_table1_average_slopes_are_swapped():
    """Paper Table 1: each row's drop/length gives the *other* row's printed average slope."""
    s1, s2 = TABLE1['g4218_section1'], TABLE1['g4218_section2']
    g1 = 100 * s1['drop_m'] / (s1['length_km'] * 1000)
    g2 = 100 * s2['drop_m'] / (s2['length_km'] * 1000)
    assert abs(g1 - -s2['slope']) < 0.01 and abs(g1 - -s1['slope']) > 0.3
    assert abs(g2 - -s1['slope']) < 0.05 and abs(g2 - -s2['slope']) > 0.3
    # The built-in profiles follow the drop and length, not the printed slope.
    assert builtin_profile('g4218_section1').mean_grade * 100 == pytest.approx(-g1, abs=1e-3)


@pytest.mark.parametrize('name', ['g4218_section1', 'g4218_section2'])
def test_local_grades_vary_around_the_mean(name):
    p = builtin_profile(name)
    design = np.array([g for _, _, g in p.segments])
    lengths = np.array([b - a for a, b, _ in p.segments])
    assert np.all(np.abs(design - p.mean_grade) <= 0.02 + 1e-3)   # +-2 % around the mean
    assert design.std() > 0.005                                   # real variation
    assert np.all(lengths >= 150.0)
    # Vertical curves: the grade changes gradually, never by a whole grade step at once.
    assert np.abs(np.diff(p.grades)).max() < 0.006
    assert np.abs(np.diff(design)).max() > 0.01
    assert np.all(p.grades < 0.0)                                 # a continuous descent


def test_steep_short_is_a_short_steep_descent():
    p = builtin_profile('steep_short')
    assert 3000.0 <= p.length_m <= 5000.0
    assert np.all((p.grades <= -0.06 + 1e-9) & (p.grades >= -0.08 - 1e-9))


def test_full_g4218_joins_both_sections():
    full = builtin_profile('g4218')
    s1, s2 = builtin_profile('g4218_section1'), builtin_profile('g4218_section2')
    assert full.length_m == pytest.approx(s1.length_m + 11148.0 + s2.length_m)
    inside = s1.distances_m[(s1.distances_m > 500) & (s1.distances_m < s1.length_m - 500)]
    assert np.allclose(full.elevation_at(inside), s1.elevation_at(inside), atol=1e-6)
    off = s1.length_m + 11148.0
    assert full.elevation_at(off + 5000.0) - full.elevation_at(off + 10000.0) == pytest.approx(
        s2.elevation_at(5000.0) - s2.elevation_at(10000.0), abs=1e-3)  # 10 m sampling


def test_profiles_are_seeded():
    a, b = builtin_profile('g4218_section1', 3), builtin_profile('g4218_section1', 3)
    c = builtin_profile('g4218_section1', 4)
    assert np.array_equal(a.elevation_m, b.elevation_m)
    assert not np.allclose(a.elevation_m, c.elevation_m)
    assert c.drop_m == pytest.approx(a.drop_m, abs=1e-6)


def test_csv_round_trip(tmp_path):
    p = builtin_profile('steep_short')
    path = tmp_path / 'steep.csv'
    write_profile_csv(p, path)
    q = get_profile(path)
    assert q.name == 'steep' and q.source == str(path)
    assert np.allclose(q.elevation_m, p.elevation_m, atol=1e-4)
    assert q.length_m == pytest.approx(p.length_m, abs=1e-3)


def test_csv_with_comments_and_extra_columns(tmp_path):
    path = tmp_path / 'road.csv'
    path.write_text('# surveyed 2024\nstation,chainage_m,elevation_m\nA,0,1000\nB,500,'
                    '980\n\nC,1500,930\n')
    p = load_profile_csv(path)
    assert list(p.chainage_m) == [0.0, 500.0, 1500.0]
    assert p.grade_at(100.0) == pytest.approx(-0.04)
    assert p.grade_at(900.0) == pytest.approx(-0.05)


BAD_CSV = [
    ('chainage_m,elevation_m\n0,100\n10,abc\n', 'line 3', 'not a number'),
    ('distance,elevation_m\n0,100\n10,99\n', 'line 1', "no column 'chainage_m'"),
    ('chainage_m,elevation_m\n0,100\n10,99\n10,98\n', 'line 4', 'does not increase'),
    ('chainage_m,elevation_m\n0,100\n100,50\n', 'line 3', 'steeper'),
    ('chainage_m,elevation_m\n0,100\n', None, 'at least two points'),
    ('chainage_m,elevation_m\n0,100\n5\n', 'line 3', 'columns'),
    ('chainage_m,elevation_m\n0,100\n10,nan\n', 'line 3', 'not finite'),
    ('', None, 'empty road profile'),
]


@pytest.mark.parametrize('text,where,what', BAD_CSV)
def test_bad_csv_is_one_line_error(tmp_path, text, where, what):
    path = tmp_path / 'bad.csv'
    path.write_text(text)
    with pytest.raises(InputError) as err:
        load_profile_csv(path)
    msg = str(err.value)
    assert '\n' not in msg and str(path) in msg and what in msg
    if where:
        assert where in msg


def test_csv_is_read_by_the_road_file_reader(tmp_path):
    """The simulator's CSV is read by sources.road_files (one reader): its checks apply."""
    path = tmp_path / 'road.csv'
    path.write_text('chainage_m,elevation_m,lat,lon\n0,100,30,102\n10,99,95,102\n')
    with pytest.raises(InputError, match=r'line 3: position \(95, 102\)'):
        load_profile_csv(path)
    path.write_text('chainage_m,elevation_m,lat\n0,100,30\n10,99,30\n')
    with pytest.raises(InputError, match='line 1: give both lat and lon'):
        load_profile_csv(path)
    path.write_bytes('\ufeffchainage_m,elevation_m\n0,100\n10,99\n'.encode())
    assert list(load_profile_csv(path).chainage_m) == [0.0, 10.0]


def test_unreadable_files(tmp_path):
    with pytest.raises(InputError, match='cannot read'):
        load_profile_csv(tmp_path / 'missing.csv')
    binary = tmp_path / 'binary.csv'
    binary.write_bytes(b'\xff\xfe\x00\x81' * 10)
    with pytest.raises(InputError, match='not a text file'):
        load_profile_csv(binary)
    with pytest.raises(InputError, match='unknown profile'):
        get_profile('no_such_profile')
    assert set(BUILTIN_PROFILES) >= {'g4218_section1', 'g4218_section2', 'steep_short'}


def test_cli_unreadable_profile_exits_nonzero_with_one_line(tmp_path):
    bad = tmp_path / 'profile.csv'
    bad.write_text('chainage_m,elevation_m\n0,1000\n250,990\n200,980\n')
    proc = subprocess.run([sys.executable, '-m', 'brake_monitor.cli', 'simulate', '--profile',
                           str(bad), '--out', str(tmp_path / 'bag')],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert str(bad) in lines[0] and 'line 4' in lines[0] and 'Traceback' not in proc.stderr
    assert not (tmp_path / 'bag').exists()
