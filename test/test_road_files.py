# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Road profile files (sources/road_files.py, estimation/road_match.load_road_profile)."""

import math
from pathlib import Path

from brake_monitor.errors import InputError
from brake_monitor.estimation.road_match import load_road_profile
from brake_monitor.sources.road_files import EARTH_RADIUS_M, horizontal_distances_m, \
    read_road_file
import numpy as np
import pytest

ROADS = Path(__file__).resolve().parent.parent / 'config' / 'roads'

GPX = """<?xml version="1.0" encoding="UTF-8"?>
<gpx version="1.1" creator="test" xmlns="http://www.topografix.com/GPX/1/1">
  <trk><name>down</name><trkseg>
    <trkpt lat="30.000000" lon="102.000000"><ele>1000.0</ele></trkpt>
    <trkpt lat="30.000000" lon="102.000000"><ele>1000.0</ele></trkpt>
    <trkpt lat="30.009000" lon="102.000000"><ele>960.0</ele></trkpt>
  </trkseg></trk>
  <trk><name>up</name><trkseg>
    <trkpt lat="30.018000" lon="102.000000"><ele>980.0</ele></trkpt>
  </trkseg></trk>
</gpx>
"""


def test_csv_with_positions_and_sections(tmp_path):
    path = tmp_path / 'road.csv'
    path.write_text('# a comment\nchainage_m,elevation_m,lat,lon,section\n'
                    '0,500,30.0,102.0,top\n100,495,30.0009,102.0,\n200,490,30.0018,102.0,low\n')
    p = load_road_profile(path)
    np.testing.assert_allclose(p.distances_m, [0, 100, 200])
    np.testing.assert_allclose(p.grades, [-0.05, -0.05])
    assert p.has_positions and p.lat_deg[2] == 30.0018 and p.start_lat_deg == 30.0
    assert p.sections == ((0.0, 'top'), (200.0, 'low'))


def test_csv_without_positions(tmp_path):
    path = tmp_path / 'plain.csv'
    path.write_text('chainage_m,elevation_m\n0,500\n1000,470\n')
    p = load_road_profile(path)
    assert not p.has_positions and p.drop_m == 30.0 and p.sections == ()


def test_gpx_chainage_is_the_haversine_distance(tmp_path):
    """0.009 deg of latitude = R pi/180 0.009 = 1000.75 m (IUGG mean radius)."""
    path = tmp_path / 'road.gpx'
    path.write_text(GPX)
    p = load_road_profile(path)
    step = EARTH_RADIUS_M * math.radians(0.009)
    np.testing.assert_allclose(p.distances_m, [0.0, step, 2 * step], rtol=1e-9)
    np.testing.assert_allclose(p.elevation_m, [1000.0, 960.0, 980.0])  # duplicate point dropped
    assert p.sections == ((0.0, 'down'), (pytest.approx(2 * step), 'up'))
    assert p.has_positions and len(p.lat_deg) == 3


def test_haversine_quarter_meridian():
    d = horizontal_distances_m(np.array([0.0, 90.0]), np.array([0.0, 0.0]))
    assert d[1] == pytest.approx(EARTH_RADIUS_M * math.pi / 2, rel=1e-12)


def test_bundled_g4218_is_table1(shared_dir):
    """
    The bundled G4218 profile has paper Table 1's sections.

    Table 1: section 1 ZK81+930 to ZK63+700 (18.23 km, 436.983 m height difference), the
    two sections 11.148 km apart, section 2 ZK52+510 to ZK33+545 (18.97 km, 384.01 m).
    """
    table1 = (shared_dir / 'seed' / '000_cde6c8591bca35a3.txt').read_text()
    for printed in ('ZK81 + 930', 'ZK63 + 700', '436.983', '11.148', 'ZK52 + 510', '384.01'):
        assert printed in table1
    for name in ('g4218.csv', 'g4218.gpx'):
        p = load_road_profile(ROADS / name)
        starts = [x for x, _ in p.sections] + [p.length_m]
        lengths = np.diff(starts)
        # the GPX chainage comes from the positions: within 0.05 % of the CSV's
        np.testing.assert_allclose(lengths, [81930 - 63700, 11148, 52510 - 33545], rtol=5e-4)
        drops = -np.diff(p.elevation_at(np.array(starts)))
        assert drops[0] == pytest.approx(436.983, abs=0.05)
        assert drops[2] == pytest.approx(384.01, abs=0.2)
        assert p.has_positions and 'Table 1' in p.sections[0][1]


BAD_CSV = [
    ('elevation_m\n1\n', "line 1: header has no column 'chainage_m'"),
    ('chainage_m,elevation_m\n0,100\nten,99\n', "line 3: chainage_m 'ten' is not a number"),
    ('chainage_m,elevation_m\n0,100\n50,99\n40,98\n', 'line 4: chainage 40 m does not increase'),
    ('chainage_m,elevation_m\n0,100\n10,90\n', 'line 3: grade -100.0 % from the previous'),
    ('chainage_m,elevation_m,lat\n0,100,30\n10,99,30\n', 'line 1: give both lat and lon'),
    ('chainage_m,elevation_m,lat,lon\n0,100,95,102\n10,99,30,102\n', 'line 2: position (95, '),
    ('chainage_m,elevation_m\n0,100\n', 'at least two points, found 1'),
    ('chainage_m,elevation_m\n0,nan\n10,99\n', "line 2: elevation_m 'nan' is not finite"),
]


BAD_GPX = [
    (GPX.replace('<ele>960.0</ele>', ''), 'line 6: trkpt has no <ele>'),
    (GPX.replace('lat="30.009000" ', ''), 'line 6: trkpt has no lat attribute'),
    (GPX.replace('<ele>960.0</ele>', '<ele>high</ele>'), "line 6: ele 'high' is not a number"),
    (GPX.replace('</trkseg></trk>\n  <trk>', '</trkseg>\n  <trk>'),
     'line 11: not valid XML: mismatched tag'),
    ('<?xml version="1.0"?>\n<!DOCTYPE gpx [<!ENTITY a "aaaaaaaaaa">]>\n<gpx>&a;</gpx>\n',
     "entity declaration 'a' refused"),
    (GPX.replace('<ele>960.0</ele>', '<ele>500.0</ele>'), 'line 6: grade -50.0 %'),
]


@pytest.mark.parametrize('name,text,message', [('bad.csv', *case) for case in BAD_CSV]
                         + [('bad.gpx', *case) for case in BAD_GPX])
def test_bad_file_names_file_and_line(tmp_path, name, text, message):
    """A bad CSV or GPX is one line: file, line, what is wrong."""
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(InputError) as err:
        read_road_file(path)
    assert str(err.value).startswith(str(path)) and message in str(err.value)
    assert '\n' not in str(err.value)


def test_unknown_suffix_and_missing_file(tmp_path):
    with pytest.raises(InputError, match='want .csv or .gpx'):
        read_road_file(tmp_path / 'road.kml')
    with pytest.raises(InputError, match='cannot read road profile'):
        read_road_file(tmp_path / 'none.csv')
    (tmp_path / 'bin.csv').write_bytes(b'chainage_m\x00')
    with pytest.raises(InputError, match='not a text file'):
        read_road_file(tmp_path / 'bin.csv')
