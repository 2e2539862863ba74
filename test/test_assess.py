# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""The road designer's assessment (analysis/assessment.py, brake-monitor assess)."""

import csv
from pathlib import Path

from brake_monitor import cli
from brake_monitor.analysis import assessment as asm
from brake_monitor.analysis import critical_length as cl
from brake_monitor.estimation.road_match import load_road_profile
from brake_monitor.physics.road_profile import RoadProfile
import numpy as np
import pytest

ROADS = Path(__file__).resolve().parent.parent / 'config' / 'roads'


@pytest.fixture(scope='module')
def g4218():
    return load_road_profile(ROADS / 'g4218.csv')


@pytest.fixture(scope='module')
def weakest_on_g4218(g4218, config):
    truck = asm.paper_trucks(config)[0]
    return asm.assess_truck(truck, g4218, 60.0, 200.0, config.drums.fade_temperature_c)


def test_paper_trucks_are_5_to_8_kw_per_t_at_49_t(config):
    """Paper, Table 9 and the critical-length study: 5-8 kW/t trucks at 49 t."""
    trucks = asm.paper_trucks(config)
    assert [t.rated_power_kw for t in trucks] == [245.0, 294.0, 343.0, 392.0]
    assert all(t.mass_kg == 49000.0 for t in trucks)
    assert [t.power_to_weight_kw_per_t for t in trucks] == [5.0, 6.0, 7.0, 8.0]


def test_g4218_sections_are_table1(weakest_on_g4218):
    """Paper Table 1: 18.23 km / 436.983 m and 18.97 km / 384.01 m, 11.148 km between them."""
    secs = [s.section for s in weakest_on_g4218.sections]
    assert [round(s.end_m - s.start_m) for s in secs] == [18230, 11148, 18965]
    assert secs[0].drop_m == pytest.approx(436.983, abs=0.05)
    assert secs[2].drop_m == pytest.approx(384.01, abs=0.2)
    # mean slopes from length and height (Table 1's slope column is swapped; sim/profiles.py)
    assert secs[0].mean_grade == pytest.approx(-0.02397, abs=2e-5)
    assert secs[2].mean_grade == pytest.approx(-0.02025, abs=5e-5)
    # JTG D20 as the paper quotes it: below 2.5 % the slope length is not limited
    assert not any(s.jtg_d20_length_limited for s in secs)


def test_critical_length_per_section_uses_table8(weakest_on_g4218, config):
    """
    Paper Table 8 gives the speeds of the critical length.

    Design speed: slope-bottom / minimum speed: 120: 80/60, 100: 75/55, 80: 70/50,
    60: 55/40 km/h. The section's L is Eq. 16-18 at its mean slope between those speeds.
    """
    assert cl.TABLE8 == {120: (80.0, 60.0, 20.0), 100: (75.0, 55.0, 20.0),
                         80: (70.0, 50.0, 20.0), 60: (55.0, 40.0, 15.0)}
    truck = cl.Truck.from_config(config, 245.0, mass_kg=49000.0)
    for s in weakest_on_g4218.sections:
        for design in cl.TABLE8:
            assert s.critical_length_m[design] == cl.critical_length_m(
                truck, s.section.mean_grade, design)
    sec1 = weakest_on_g4218.sections[0]
    assert sec1.critical_length_m[80] is None       # a steady state below 70 km/h first
    assert sec1.critical_length_m[60] == pytest.approx(1107.0, abs=20.0)  # 40 -> 55 km/h
    assert sec1.exceeds_critical(80) is None


def test_eq19_column_is_the_papers_table9(weakest_on_g4218):
    """
    The Eq. 19 column is the paper's Table 9 surface.

    Table 9's 5 kW/t row (P01 = 17.5105, P11 = -137.8414): between Table 8's 50 and 70 km/h,
    f(x, 70) - f(x, 50) = 20 (P01 + P11 x).
    """
    sec1 = weakest_on_g4218.sections[0]
    x = -sec1.section.mean_grade
    assert sec1.eq19_length_m[80] == pytest.approx(20.0 * (17.5105 - 137.8414 * x), rel=1e-9)
    assert sec1.eq19_length_m[80] == pytest.approx(284.0, abs=1.0)


def test_both_models_and_the_signs_on_g4218(weakest_on_g4218, config):
    r = weakest_on_g4218
    assert r.gear == asm.best_gear(r.truck, 60.0 / 3.6)
    assert r.paper_c.shape == r.gsrs_c.shape and r.paper_c.shape[1] == len(config.drums.names)
    assert 20.0 < r.peak_gsrs_c < r.peak_paper_c < 200.0
    assert r.reaches_m('paper', 200.0) is None and r.reaches_m('gsrs', 260.0) is None
    for s in r.sections:
        assert s.safe_speed_kmh is not None and s.safe_gear is not None
        assert s.gsrs_weight_specific_speed_kmh <= config.vehicle.max_speed_kmh


def test_steep_grade_reaches_the_limits(config):
    """4 km at 7 %: the 5 kW/t truck at 60 km/h passes the warning and the fade limits."""
    profile = RoadProfile.from_grades(((4000.0, -0.07),), 900.0, name='steep')
    truck = asm.paper_trucks(config)[0]
    r = asm.assess_truck(truck, profile, 60.0, 200.0, 260.0)
    warn, fade = r.reaches_m('paper', 200.0), r.reaches_m('paper', 260.0)
    assert warn is not None and fade is not None and 0.0 < warn < fade < 4000.0
    hot = np.max(r.paper_c, axis=1)
    assert np.interp(warn, r.distance_m, hot) == pytest.approx(200.0, abs=1.0)
    s = r.sections[0]
    assert s.section.jtg_d20_length_limited
    assert s.exceeds_critical(80) is True
    assert s.safe_speed_kmh is not None and s.safe_speed_kmh < 60.0
    # the sign's speed keeps the paper model below the warning limit through the section
    entry = r.paper_c[0]
    check = asm.simulate_descent(config, profile, s.safe_speed_kmh / 3.6, s.safe_gear,
                                 initial_temp_c=entry, mass_kg=truck.mass_kg,
                                 rated_power_kw=truck.rated_power_kw)
    assert np.max(check.drum_temp_c) < 200.0


def _road_csv(tmp_path):
    path = tmp_path / 'road.csv'
    path.write_text('chainage_m,elevation_m,section\n0,900,top\n1500,810,\n3000,720,lower\n'
                    '4000,650,\n')
    return path


def test_cli_writes_table_csv_trace_and_plot(tmp_path, capsys):
    road = _road_csv(tmp_path)
    out = tmp_path / 'out.csv'
    trace = tmp_path / 'trace.csv'
    png = tmp_path / 'out.png'
    assert cli.main(['assess', '--profile', str(road), '--speed', '50', '--csv', str(out),
                     '--trace-csv', str(trace), '--plot', str(png)]) == 0
    text = capsys.readouterr().out
    for name in ('5 kW/t', '8 kW/t', 'peak paper', 'peak GSRS', 'top:', 'lower:', 'gear'):
        assert name in text
    rows = list(csv.DictReader(out.open()))
    assert len(rows) == 4 * 2 and rows[0]['section'] == 'top'
    assert {'critical_length_m_design_80_kmh', 'sign_max_speed_kmh', 'peak_gsrs_c'} <= set(rows[0])
    trace_rows = list(csv.DictReader(trace.open()))
    assert {'paper_steer_c', 'gsrs_trailer_c'} <= set(trace_rows[0])
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_cli_one_truck_per_params_file(tmp_path, capsys):
    road = _road_csv(tmp_path)
    light = tmp_path / 'light.yaml'  # a whole vehicle file (vehicle.* is a complete group)
    text = (ROADS.parent / 'vehicle.yaml').read_text()
    assert text.count('mass_kg: 49000.0') == 1
    light.write_text(text.replace('mass_kg: 49000.0', 'mass_kg: 30000.0'))
    assert cli.main(['assess', '--profile', str(road), '--params', str(light)]) == 0
    text = capsys.readouterr().out
    assert 'light' in text and '5 kW/t' not in text


@pytest.mark.parametrize('args,message', [
    (['--profile', 'nowhere.csv'], 'cannot read road profile'),
    (['--speed', '-5'], '--speed'),
    (['--warning-c', '300'], '--warning-c'),
    (['--params', 'missing.yaml'], '--params'),
])
def test_cli_refuses_with_one_line(tmp_path, capsys, args, message):
    argv = ['assess', '--profile', str(_road_csv(tmp_path))] + args
    assert cli.main(argv) == 1
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1 and err.startswith('brake-monitor')


@pytest.mark.slow
def test_cli_on_the_bundled_g4218(capsys):
    """The README example: per truck the peak with both models, per section L."""
    assert cli.main(['assess', '--profile', 'g4218.csv']) == 0
    text = capsys.readouterr().out
    assert text.count('section 1: ZK81+930 to ZK63+700') == 1
    for truck in ('5 kW/t', '6 kW/t', '7 kW/t', '8 kW/t'):
        assert text.count(truck) == 1 + 3   # the summary row and one per section
