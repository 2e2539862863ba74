# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Engine braking: Eq. 15 engine speed, Table 6 torque, the 400 kW relation, Eq. 14 force."""

import math

from brake_monitor.physics import engine_brake as eb
import numpy as np
import pytest

# Paper Table 6 as printed: engine speed (r/min) -> T = a ln(P) + b (N m, P in kW).
PAPER_TABLE6 = {
    1100: (-409.2, 1916.8), 1200: (-484.3, 2263.6), 1300: (-570.9, 2673.2),
    1400: (-653.4, 3060.2), 1500: (-733.8, 3435.4), 1600: (-815.8, 3819.4),
    1700: (-898.3, 4206.4), 1800: (-979.6, 4587.0), 1900: (-1060.0, 4965.0),
    2000: (-1144.0, 5355.7), 2100: (-1225.0, 5733.7), 2200: (-1630.0, 7632.8),
}


def paper_linear_400kw(n):
    """Paper text after Table 6: at 400 kW, T = 1.0702 n - 644.49."""
    return 1.0702 * n - 644.49


@pytest.mark.parametrize('power_kw', [190.0, 250.0, 330.0, 400.0])
def test_table6_values_at_rows(power_kw):
    for rpm, (a, b) in PAPER_TABLE6.items():
        if rpm == 2200:
            got = eb.engine_brake_torque_nm(rpm, power_kw, 'as_published')
        else:
            got = eb.engine_brake_torque_nm(rpm, power_kw)
        assert got.torque_nm == pytest.approx(-(a * math.log(power_kw) + b), rel=1e-12)
        assert got.in_fitted_range


def test_interpolated_linearly_between_rows():
    lo = eb.engine_brake_torque_nm(1500.0, 300.0).torque_nm
    hi = eb.engine_brake_torque_nm(1600.0, 300.0).torque_nm
    mid = eb.engine_brake_torque_nm(1525.0, 300.0).torque_nm
    assert mid == pytest.approx(0.75 * lo + 0.25 * hi, rel=1e-12)
    arr = eb.engine_brake_torque_nm(np.array([1500.0, 1525.0, 1600.0]), 300.0)
    np.testing.assert_allclose(arr.torque_nm, [lo, mid, hi])
    assert arr.in_fitted_range.all()


def test_400kw_relation_agrees_with_table6_rows():
    # Rows 1,100-2,100 against the paper's 400 kW relation: measured max deviation 0.41 %.
    rows = [n for n in PAPER_TABLE6 if n <= 2100]
    dev = [eb.engine_brake_torque_nm(n, 400.0).torque_nm / paper_linear_400kw(n) - 1.0
           for n in rows]
    assert max(abs(d) for d in dev) < 0.005
    np.testing.assert_allclose(eb.linear_400kw_torque_nm(np.array(rows, dtype=float)),
                               [paper_linear_400kw(n) for n in rows])


def test_2200_row_decision():
    n = 2200.0
    published = eb.engine_brake_torque_nm(n, 400.0, 'as_published').torque_nm
    chosen = eb.engine_brake_torque_nm(n, 400.0, 'extrapolated').torque_nm
    # As printed, the row is ~25 % above the 400 kW relation; extrapolated it agrees < 0.5 %.
    assert published / paper_linear_400kw(n) - 1.0 > 0.20
    assert abs(chosen / paper_linear_400kw(n) - 1.0) < 0.005
    # Row-to-row slope increments of a(n): the extrapolated row continues the progression
    # (-75 .. -87 per 100 rpm), the printed one jumps by -405.
    _, a_chosen, _ = eb.table6_rows('extrapolated')
    steps = np.diff(a_chosen)
    assert steps[:-1].min() <= steps[-1] <= steps[:-1].max()
    _, a_pub, _ = eb.table6_rows('as_published')
    assert np.diff(a_pub)[-1] < 4 * np.diff(a_pub)[:-1].min()
    # Torque increments at 400 kW stay within the neighbours' range only with the decision.
    rpm = np.array(sorted(PAPER_TABLE6), dtype=float)
    inc = np.diff(eb.engine_brake_torque_nm(rpm, 400.0, 'extrapolated').torque_nm)
    assert np.all(inc > 0) and inc[-1] < 1.2 * inc[:-1].max()
    inc_pub = np.diff(eb.engine_brake_torque_nm(rpm, 400.0, 'as_published').torque_nm)
    assert inc_pub[-1] > 3 * inc_pub[:-1].max()
    # 'omitted' ends the fitted range at 2,100 rpm.
    assert not eb.engine_brake_torque_nm(2150.0, 400.0, 'omitted').in_fitted_range


def test_out_of_range_is_flagged_not_extrapolated():
    low = eb.engine_brake_torque_nm(900.0, 300.0)
    assert not low.in_fitted_range and not low.rpm_in_range
    assert low.torque_nm == eb.engine_brake_torque_nm(1100.0, 300.0).torque_nm
    high = eb.engine_brake_torque_nm(2500.0, 300.0)
    assert not high.in_fitted_range
    assert high.torque_nm == eb.engine_brake_torque_nm(2200.0, 300.0).torque_nm
    weak = eb.engine_brake_torque_nm(1500.0, 150.0)
    assert weak.rpm_in_range and not weak.power_in_range and not weak.in_fitted_range
    arr = eb.engine_brake_torque_nm(np.array([1000.0, 1500.0, 2300.0]), 300.0)
    assert list(arr.in_fitted_range) == [False, True, False]


def test_eq15_engine_speed(config):
    v = config.vehicle
    # Paper Eq. 15: V = 0.377 r n / (i_g i_0), V in km/h.
    for gear, kmh in ((12, 60.0), (10, 40.0), (11, 75.0)):
        n = eb.engine_speed_rpm(kmh / 3.6, gear, v)
        expected = kmh * v.gear_ratio(gear) * v.final_drive_ratio / (
            0.377 * v.tyre_rolling_radius_m)
        assert n == pytest.approx(expected, rel=1e-4)


def test_eq14_force_at_wheels(config):
    v = config.vehicle
    res = eb.engine_brake_force_n(60.0 / 3.6, 12, v)
    assert res.force_n == pytest.approx(res.torque_nm * 1.0 * 4.11 * 0.8 / 0.5377, rel=1e-12)
    assert res.torque_nm == eb.engine_brake_torque_nm(res.engine_speed_rpm, 397.0).torque_nm


def test_force_rises_with_engine_speed(config):
    v = config.vehicle
    # Gear 12 over the fitted range 1,100-2,200 rpm (about 55-108 km/h).
    speeds = np.linspace(56.0, 107.0, 60) / 3.6
    res = eb.engine_brake_force_n(speeds, 12, v)
    assert res.in_fitted_range.all()
    assert np.all(np.diff(res.force_n) > 0)
    # At one vehicle speed a lower gear turns the engine faster and brakes harder.
    forces = [eb.engine_brake_force_n(50.0 / 3.6, g, v).force_n for g in (12, 11, 10)]
    assert forces[0] < forces[1] < forces[2]


def test_force_rises_with_rated_power(config):
    f = [eb.engine_brake_force_n(60.0 / 3.6, 12, config.vehicle, rated_power_kw=p).force_n
         for p in (245.0, 294.0, 343.0, 392.0)]
    assert np.all(np.diff(f) > 0)


def test_gear_the_gearbox_lacks(config):
    from brake_monitor.errors import ConfigError
    with pytest.raises(ConfigError, match="'gear'"):
        eb.engine_brake_force_n(10.0, 13, config.vehicle)
