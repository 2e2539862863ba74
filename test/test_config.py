# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Typed parameters: Table 2 defaults, calibration groups, and bad parameter files."""

import re
import subprocess
import sys

from brake_monitor.errors import ConfigError
from brake_monitor.settings.files import default_config_dir
from brake_monitor.settings.model import load_config
import pytest
import yaml

PAPER = 'seed/000_cde6c8591bca35a3.txt'
TABLE2_GEARS = (14.941, 11.611, 8.986, 6.987, 5.514, 4.318, 3.460, 2.689, 2.081, 1.618, 1.277,
                1.000)


def write_params(tmp_path, tree, name='bad.yaml'):
    path = tmp_path / name
    path.write_text(yaml.safe_dump({'/**': {'ros__parameters': tree}}))
    return path


def vehicle_tree():
    doc = yaml.safe_load((default_config_dir() / 'vehicle.yaml').read_text())
    return doc['/**']['ros__parameters']


def test_table2_vehicle_defaults():
    # Paper Table 2 (HOWO T7 ZZ4257W324HE1B, MC13.54-50, HW25712XSTCL), 49 t full load.
    v = load_config().vehicle
    assert v.mass_kg == 49000.0
    assert v.rated_power_kw == 397.0
    assert v.max_torque_nm == 2500.0
    assert v.max_speed_kmh == 101.0
    assert v.gear_ratios == TABLE2_GEARS
    assert v.final_drive_ratio == 4.11
    assert v.driveline_efficiency == 0.8
    assert v.tyre_rolling_radius_m == 0.5377


def test_table2_against_paper_text(shared_dir):
    text = (shared_dir / PAPER).read_text()
    gears = re.search(r'Transmission ratio of each gear\t([0-9./]+)', text).group(1)
    assert tuple(float(g) for g in gears.split('/')) == TABLE2_GEARS
    assert re.search(r'Main transmission ratio\t4\.11', text)
    assert re.search(r'Efficiency of transmission\t0\.8', text)
    assert re.search(r'Tire rolling radius \(mm\)\t537\.7', text)
    assert re.search(r'Rated power \(kW\)\t397', text)
    assert 'full-load mass limited to 49 tons' in text


def test_calibration_groups_typed():
    c = load_config()
    assert c.thermal.heat_fraction == 0.95
    assert c.engine_brake.table6_2200_row == 'extrapolated'
    assert c.gsrs.k1_scale == 1.5
    assert c.critical_length.powers_kw == (245.0, 294.0, 343.0, 392.0)
    assert c.critical_length.grades_percent == tuple(float(g) for g in range(1, 13))


def expect_error(path, parameter):
    with pytest.raises(ConfigError) as err:
        load_config([path])
    msg = str(err.value)
    assert '\n' not in msg
    assert f"'{parameter}'" in msg and str(path) in msg, msg
    return msg


def test_negative_mass(tmp_path):
    tree = vehicle_tree()
    tree['vehicle']['mass_kg'] = -49000.0
    assert 'below the minimum' in expect_error(write_params(tmp_path, tree), 'vehicle.mass_kg')


def test_gear_the_gearbox_lacks(tmp_path):
    path = write_params(tmp_path, {'critical_length': {'gear': 13}})
    assert '1..12' in expect_error(path, 'critical_length.gear')
    # A six-speed gearbox file with the default gear 11 selected.
    tree = vehicle_tree()
    tree['vehicle']['gear_ratios'] = [6.0, 4.0, 2.5, 1.6, 1.2, 1.0]
    tree['critical_length'] = {'gear': 11}
    expect_error(write_params(tmp_path, tree, 'six.yaml'), 'critical_length.gear')


def test_grade_outside_30_percent(tmp_path):
    path = write_params(tmp_path, {'critical_length': {'grades_percent': [4.0, 35.0]}})
    assert 'above the maximum 30' in expect_error(path, 'critical_length.grades_percent[1]')
    path = write_params(tmp_path, {'road': {'max_abs_grade': 0.4}}, 'road.yaml')
    expect_error(path, 'road.max_abs_grade')


def test_missing_key(tmp_path):
    tree = vehicle_tree()
    del tree['vehicle']['tyre_rolling_radius_m']
    assert 'missing' in expect_error(write_params(tmp_path, tree),
                                     'vehicle.tyre_rolling_radius_m')


def test_misspelt_key(tmp_path):
    path = write_params(tmp_path, {'thermal': {'heat_fractoin': 0.9}})
    assert "did you mean 'thermal.heat_fraction'" in expect_error(path, 'thermal.heat_fractoin')


def test_node_parameter_under_wildcard_reaches_the_node_and_its_own_section_wins(tmp_path):
    """As ROS: ``/**`` gives a node parameter to every node that declares it."""
    from brake_monitor.settings.files import read_parameter_file
    path = tmp_path / 'p.yaml'
    path.write_text(yaml.safe_dump({
        '/**': {'ros__parameters': {'drum_state': {'warm_prior_offset_c': 15.0,
                                                   'warm_prior_std_c': 45.0}}},
        'estimator': {'ros__parameters': {'drum_state': {'warm_prior_std_c': 30.0}}}}))
    sections = read_parameter_file(path)
    assert sections['estimator']['drum_state.warm_prior_offset_c'] == 15.0
    assert sections['estimator']['drum_state.warm_prior_std_c'] == 30.0
    assert 'drum_state.warm_prior_offset_c' not in sections.get('/**', {})
    bad = write_params(tmp_path, {'drum_state': {'warm_prior_offset_c': 'hot'}}, 'b.yaml')
    expect_error(bad, 'drum_state.warm_prior_offset_c')
    typo = write_params(tmp_path, {'drum_state': {'warm_prior_offst_c': 1.0}}, 't.yaml')
    assert "did you mean 'drum_state.warm_prior_offset_c'" in expect_error(
        typo, 'drum_state.warm_prior_offst_c')


def test_bad_choice_and_type(tmp_path):
    path = write_params(tmp_path, {'engine_brake': {'table6_2200_row': 'ignore'}})
    expect_error(path, 'engine_brake.table6_2200_row')
    path = write_params(tmp_path, {'thermal': {'heat_fraction': 1}}, 'int.yaml')
    assert 'write 1.0' in expect_error(path, 'thermal.heat_fraction')
    path = write_params(tmp_path, {'critical_length': {'design_speed_kmh': 90}}, 'd.yaml')
    assert 'Table 8' in expect_error(path, 'critical_length.design_speed_kmh')


def test_cli_bad_params_one_line_exit_1(tmp_path):
    tree = vehicle_tree()
    tree['vehicle']['mass_kg'] = -1.0
    path = write_params(tmp_path, tree)
    res = subprocess.run([sys.executable, '-m', 'brake_monitor.cli', 'critical-length',
                          '--params', str(path)], capture_output=True, text=True, timeout=60)
    assert res.returncode == 1
    assert res.stdout == '' and 'Traceback' not in res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and 'vehicle.mass_kg' in lines[0] and str(path) in lines[0]
    res = subprocess.run([sys.executable, '-m', 'brake_monitor.cli', 'critical-length',
                          '--params', str(tmp_path / 'absent.yaml')],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 1 and 'absent.yaml' in res.stderr and 'Traceback' not in res.stderr


def test_every_parameter_has_type_description_and_numeric_range():
    """Design rule: every parameter declared with type, description and (numbers) a range."""
    from brake_monitor.settings.schema import SCHEMA
    numeric = ('double', 'integer', 'double_array', 'integer_array')
    for (node, name), spec in SCHEMA.items():
        assert spec.description.strip(), name
        if spec.ros_type in numeric:
            assert spec.minimum is not None and spec.maximum is not None, (node, name)
            assert spec.minimum <= spec.maximum, (node, name)
