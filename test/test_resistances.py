# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Resistances: grade force, rolling resistance (paper Eq. 3-4), air drag (Eq. 5), air density."""

import math

from brake_monitor.errors import ConfigError
from brake_monitor.physics import resistances as r
import numpy as np
import pytest


def test_grade_force_sign_and_value(config):
    m = 49000.0
    down = r.grade_force(m, -0.05, config.road)
    assert down < 0  # gravity pushes the truck down a descent
    assert down == pytest.approx(-m * 9.80665 * math.sin(math.atan(0.05)), rel=1e-12)
    assert r.grade_force(m, 0.05, config.road) == pytest.approx(-down)
    assert r.grade_force(m, 0.0) == 0.0


def test_rolling_resistance_eq4_and_eq3(config):
    # Paper Eq. 4: f = 0.0076 + 0.000056 V, V in km/h; config/road.yaml holds those numbers.
    assert config.road.rolling_resistance_c0 == 0.0076
    assert config.road.rolling_resistance_c1_per_kmh == 0.000056
    f = r.rolling_resistance_coefficient(60.0 / 3.6, config.road)
    assert f == pytest.approx(0.0076 + 0.000056 * 60.0, rel=1e-12)
    # Eq. 3: F_f = f m g cos(theta)
    force = r.rolling_force(49000.0, 60.0 / 3.6, -0.08, config.road)
    assert force == pytest.approx(f * 49000.0 * 9.80665 * math.cos(math.atan(0.08)), rel=1e-12)


def test_air_density_ideal_gas_and_fallback(config):
    # Dry air at 15 deg C and 101.325 kPa: 1.225 kg/m^3 (ISA sea level).
    assert r.air_density(15.0, 101.325) == pytest.approx(1.225, abs=5e-4)
    # Colder, denser; lower pressure, thinner.
    assert r.air_density(-10.0, 101.325) > r.air_density(30.0, 101.325)
    assert r.air_density(20.0, 80.0) < r.air_density(20.0, 101.325)
    # Missing values come from road.* defaults (20 deg C, 101.325 kPa).
    expected = 101325.0 / (287.05 * 293.15)
    assert r.air_density(road=config.road) == pytest.approx(expected, rel=1e-12)
    assert r.air_density(float('nan'), None, config.road) == pytest.approx(expected, rel=1e-12)
    assert r.air_density(0.0, None, config.road) == pytest.approx(
        101325.0 / (287.05 * 273.15), rel=1e-12)
    with pytest.raises(ConfigError):
        r.air_density(None, 100.0)


def test_air_drag_eq5(config):
    v = config.vehicle
    rho = 1.2
    f1 = r.air_drag_force(20.0, v, rho)
    assert f1 == pytest.approx(0.5 * v.drag_coefficient * v.frontal_area_m2 * rho * 400.0)
    assert r.air_drag_force(40.0, v, rho) == pytest.approx(4.0 * f1)
    np.testing.assert_allclose(r.air_drag_force(np.array([20.0, 40.0]), v, rho),
                               [f1, 4.0 * f1])


@pytest.mark.parametrize('grade', [0.31, -0.35, float('nan')])
def test_grade_outside_limit_refused(config, grade):
    with pytest.raises(ConfigError) as err:
        r.grade_force(49000.0, grade, config.road)
    assert "parameter 'grade'" in str(err.value)
    with pytest.raises(ConfigError):
        r.rolling_force(49000.0, 10.0, np.array([0.0, grade]), config.road)


def test_grade_limit_follows_road_parameter(config):
    from dataclasses import replace
    road = replace(config.road, max_abs_grade=0.10)
    assert r.check_grade(-0.10, road) == -0.10
    with pytest.raises(ConfigError, match='road.max_abs_grade'):
        r.check_grade(-0.12, road)


def test_checked_grade_is_a_float_for_any_scalar(config):
    # Plain floats take a path without numpy (the 10 Hz estimator); all scalars end as float.
    for grade in (-0.05, np.float64(-0.05), 0, np.array(-0.05)):
        checked = r.check_grade(grade, config.road)
        assert type(checked) is float and checked == float(grade)
    assert r.check_grade(config.road.max_abs_grade, config.road) == config.road.max_abs_grade
