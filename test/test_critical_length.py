# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Critical slope length (paper Eq. 16-19, Tables 8-9) and ``brake-monitor critical-length``."""

import csv
import dataclasses
import math
import re
import subprocess
import sys

from brake_monitor.analysis import critical_length as cl
from brake_monitor.errors import ConfigError
import numpy as np
import pytest

PAPER = 'seed/000_cde6c8591bca35a3.txt'


@pytest.fixture(scope='module')
def analyses(config):
    return [cl.analyse_truck(config, p) for p in config.critical_length.powers_kw]


def cli(*args):
    return subprocess.run([sys.executable, '-m', 'brake_monitor.cli', *args],
                          capture_output=True, text=True, timeout=120)


def test_distance_integral_against_closed_form():
    # a(v) = A - B v^2  ->  x = -ln((A - B v^2) / (A - B v1^2)) / (2 B)   (Eq. 17)
    big_a, big_b, v1 = 0.8, 0.8 / 35.0 ** 2, 10.0
    speeds = np.array([12.0, 20.0, 30.0, 34.0])
    x = cl.distance_curve_m(lambda v: big_a - big_b * v * v, v1, speeds)
    exact = -np.log((big_a - big_b * speeds ** 2) / (big_a - big_b * v1 ** 2)) / (2 * big_b)
    np.testing.assert_allclose(x, exact, rtol=1e-5)
    # Beyond the steady state (35 m/s) the speed is never reached.
    assert np.isnan(cl.distance_curve_m(lambda v: big_a - big_b * v * v, v1, [36.0])[0])


def test_net_force_is_eq16(config):
    from brake_monitor.physics.engine_brake import engine_brake_force_n
    from brake_monitor.physics.resistances import air_density
    truck = cl.Truck.from_config(config, 294.0)
    v, grade = 60.0 / 3.6, -0.05
    theta = math.atan(0.05)
    f = 0.0076 + 0.000056 * 60.0
    m = truck.mass_kg
    f_w = 0.5 * config.vehicle.drag_coefficient * config.vehicle.frontal_area_m2 * \
        air_density(road=config.road) * v * v
    f_eb = engine_brake_force_n(v, truck.gear, config.vehicle, rated_power_kw=294.0).force_n
    expected = m * 9.80665 * (math.sin(theta) - f * math.cos(theta)) - f_w - f_eb
    assert float(cl.net_force_n(truck, grade, v)[0]) == pytest.approx(expected, rel=1e-12)


def test_steady_state_speed(config):
    truck = cl.Truck.from_config(config, 245.0)
    v_ss = cl.steady_state_speed_mps(truck, -0.02, 40.0 / 3.6)
    assert v_ss is not None and v_ss > 40.0 / 3.6
    assert abs(float(cl.net_force_n(truck, -0.02, v_ss)[0])) < 1.0
    # Steep grade: the net force never vanishes below 200 km/h.
    assert cl.steady_state_speed_mps(truck, -0.10, 40.0 / 3.6) is None


def test_critical_length_falls_with_grade_rises_with_power(config, analyses):
    inf = float('inf')
    for design in cl.TABLE8:
        for a in analyses:
            lengths = [inf if x is None else x for x in a.critical_length_m[design]]
            finite = [x for x in lengths if x < inf]
            assert len(finite) >= 8
            assert all(b <= c for b, c in zip(lengths[1:], lengths[:-1]))  # falls with grade
            assert all(b < c for b, c in zip(finite[1:], finite[:-1]))
        for i in range(len(analyses[0].slopes)):
            by_power = [inf if a.critical_length_m[design][i] is None
                        else a.critical_length_m[design][i] for a in analyses]
            assert all(b <= c for b, c in zip(by_power, by_power[1:]))  # rises with power
            finite = [x for x in by_power if x < inf]
            assert all(b < c for b, c in zip(finite, finite[1:]))


def test_eq19_fit_recovers_known_surface():
    rng = np.random.default_rng(1)
    x = rng.uniform(0.01, 0.12, 200)
    y = rng.uniform(40.0, 80.0, 200)
    truth = np.array(cl.TABLE9[5][:5])
    fit = cl.fit_eq19(x, y, cl.eq19(truth, x, y))
    np.testing.assert_allclose(fit.coefficients, truth, rtol=1e-8)
    assert fit.r2 == pytest.approx(1.0) and fit.rmse_m < 1e-8
    noisy = cl.fit_eq19(x, y, cl.eq19(truth, x, y) + rng.normal(0.0, 50.0, 200))
    assert 40.0 < noisy.rmse_m < 60.0 and noisy.r2 < 1.0


def test_analysis_fit_and_comparison(analyses):
    for a in analyses:
        assert a.points.shape[1] == 3 and a.fit.points == len(a.points)
        pred = a.fit.predict(a.points[:, 0], a.points[:, 1])
        resid = a.points[:, 2] - pred
        assert a.fit.rmse_m == pytest.approx(float(np.sqrt(np.mean(resid ** 2))))
        ss_tot = np.sum((a.points[:, 2] - a.points[:, 2].mean()) ** 2)
        assert a.fit.r2 == pytest.approx(1.0 - np.sum(resid ** 2) / ss_tot)
        cmp = cl.compare_with_table9(a)
        assert cmp is not None and cmp['rms_m'] > 0


def test_tables_8_and_9_as_printed(shared_dir):
    text = (shared_dir / PAPER).read_text()
    rows = {}
    for line in text.splitlines():
        m = re.match(r'([5-8]) kW/t\t(.*)$', line)
        if m:
            cells = [c.replace('$', '').replace(' ', '') for c in m.group(2).split('\t')]
            rows[int(m.group(1))] = tuple(float(c) for c in cells)
    assert set(rows) == set(cl.TABLE9)
    for k, row in rows.items():
        assert row == pytest.approx(cl.TABLE9[k], rel=1e-12)
    design = re.search(r'Design speed \(km/h\)\t(.*)', text).group(1).split('\t')
    bottom = re.search(r'Average velocity of slope bottom\t(.*)', text).group(1).split('\t')
    minimum = re.search(r'Minimum allowable speed\t(.*)', text).group(1).split('\t')
    change = re.search(r'Velocity change value\t(.*)', text).group(1).split('\t')
    for d, b, lo, c in zip(design, bottom, minimum, change):
        assert cl.TABLE8[int(d)] == (float(b), float(lo), float(c))


def test_cli_table_csv_plot(tmp_path):
    table, plot, points = tmp_path / 't.csv', tmp_path / 'f10.png', tmp_path / 'p.csv'
    res = cli('critical-length', '--csv', str(table), '--plot', str(plot), '--points-csv',
              str(points))
    assert res.returncode == 0, res.stderr
    assert 'T.9' in res.stdout and 'Table 9 surface vs our distances' in res.stdout
    with open(table) as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 4 * 12
    assert {r['rated_power_kw'] for r in rows} == {'245', '294', '343', '392'}
    assert plot.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    with open(points) as f:
        assert len(list(csv.DictReader(f))) > 100


def test_cli_subset_and_bad_grade(tmp_path):
    res = cli('critical-length', '--powers-kw', '300', '--grades-percent', '4', '8')
    assert res.returncode == 0, res.stderr
    assert '300 kW' in res.stdout
    bad = cli('critical-length', '--grades-percent', '35')
    assert bad.returncode == 1
    assert 'Traceback' not in bad.stderr and len(bad.stderr.strip().splitlines()) == 1
    assert "'grade'" in bad.stderr and '30' in bad.stderr
    gear = cli('critical-length', '--gear', '13')
    assert gear.returncode == 1 and "'gear'" in gear.stderr and 'Traceback' not in gear.stderr


def test_a_config_without_the_critical_length_group_is_refused_in_one_line(config):
    bare = dataclasses.replace(config, critical_length=None)
    with pytest.raises(ConfigError, match="parameter 'critical_length': not set"):
        cl.analyse_truck(bare, 300.0)
