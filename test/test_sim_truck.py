# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""The truth truck and its driver: speed holding, gears, drum temperatures, energy balance."""

from brake_monitor.errors import InputError
from brake_monitor.physics.engine_brake import engine_brake_torque_nm
from brake_monitor.physics.resistances import G
from brake_monitor.physics.road_profile import RoadProfile
from brake_monitor.sim.driver import Ambient, DriverSettings
from brake_monitor.sim.profiles import builtin_profile, BUILTIN_PROFILES
from brake_monitor.sim.truck import simulate, TruckSettings
import numpy as np
import pytest


@pytest.fixture(scope='module')
def runs(config):
    """One simulated descent per built-in profile (default seed and speed)."""
    return {name: simulate(builtin_profile(name), config) for name in BUILTIN_PROFILES}


@pytest.fixture(scope='module')
def steep(runs):
    return runs['steep_short']


@pytest.mark.parametrize('name', sorted(BUILTIN_PROFILES))
def test_driver_holds_target_speed(runs, name):
    r = runs[name]
    target = r.driver_settings.target_speed_kmh
    v = r.speed_mps * 3.6
    settled = r.time_s > 20.0
    err = v[settled] - target
    assert r.chainage_m[-1] > r.profile.length_m - 5.0   # reached the end of the road
    assert np.abs(err).max() < 5.0                          # km/h
    assert np.mean(np.abs(err) < 2.5) > 0.97
    assert abs(err.mean()) < 1.0


def test_gear_keeps_engine_in_engine_brake_range(runs, config):
    vehicle = config.vehicle
    for name, r in runs.items():
        engaged = r.gear > 0
        rpm = r.engine_speed_rpm[engaged]
        assert rpm.max() <= vehicle.engine_max_rpm, name
        assert np.median(rpm) >= 1100.0, name                 # Table 6 rows start at 1,100
    # On the steep descent the engine brake alone cannot hold 40 km/h: a low gear and the
    # service brakes work together (paper: i > i0, the heating process of Eq. 11).
    steep = runs['steep_short']
    assert steep.gear[steep.gear > 0].max() <= 10
    assert np.mean(steep.brake_pressure_kpa > steep.truck_settings.brake_threshold_kpa) > 0.9


def test_driver_shifts_with_hysteresis_on_the_long_sections(runs):
    r = runs['g4218_section1']
    starts = np.flatnonzero(np.diff(r.clutch) > 0) * r.dt_s
    assert len(starts) >= 2                                # grade changes ask for gears
    assert np.diff(starts).min() >= r.driver_settings.min_shift_interval_s - 1e-6
    during = r.clutch > 0
    assert np.all(r.engine_brake_torque_nm[during] == 0.0)  # clutch open: no engine brake
    assert np.all(r.gear[during] == 0)


def test_drums_heat_up_on_the_steep_descent_and_stay_bounded(steep):
    temps = steep.drum_temp_c
    rise = temps[-1] - temps[0]
    assert np.all(rise > 100.0)
    assert np.all(np.diff(temps.mean(axis=1)) > -0.05)    # monotone while braking
    # Bounded: below the steady state the largest heat input could reach.
    d = steep.drums
    q_max = steep.drum_heat_w.max(axis=0)
    v = steep.speed_mps.min()
    amb = steep.ambient_c.max()
    t_eq = amb + q_max / (d.convection_h(v) * d.conv_area_m2)
    assert np.all(temps.max(axis=0) < t_eq)
    assert temps.max() < 400.0 and np.all(np.isfinite(temps))


def test_drums_cool_on_a_flat_road_and_never_below_ambient(config, tmp_path):
    flat = RoadProfile('flat', np.array([0.0, 10000.0]), np.array([500.0, 500.0]), 'test')
    r = simulate(flat, config, speed_kmh=60.0,
                 truck=TruckSettings(initial_drum_rise_k=250.0))
    temps = r.drum_temp_c
    assert np.all(np.diff(temps, axis=0) <= 1e-9)
    assert np.all(temps[-1] > r.ambient_c[-1])
    assert np.all(temps[-1] < temps[0] - 50.0)
    assert r.energy['drum_radiation'] > 0.0


def test_each_drum_has_its_own_parameters(steep, config):
    d = steep.drums
    assert d.count == sum(g.count for g in config.drums.groups) == 12
    assert len(set(d.names)) == d.count
    bf = d.brake_factor
    assert np.all(np.abs(bf - 1.0) <= 0.10) and bf.std() > 0.03      # +-10 % spread
    assert len(set(np.round(d.mass_kg, 6))) == d.count
    assert np.all((d.emissivity >= 0.6) & (d.emissivity <= 0.8))
    # Differ from the estimator's defaults (config/vehicle.yaml, calibration.yaml).
    for j, group in enumerate(d.group):
        g = next(x for x in config.drums.groups if x.name == group)
        assert abs(d.mass_kg[j] / g.mass_kg - 1.0) > 0.02
        assert abs(d.conv_area_m2[j] / g.outer_area_m2 - 1.0) > 0.05
        assert d.specific_heat_j_per_kg_k != g.specific_heat_j_per_kg_k
    assert np.all(d.heat_fraction != config.thermal.heat_fraction)
    # ... and the temperatures spread: same group, same pressure, different drums.
    final = steep.drum_temp_c[-1]
    for group in set(d.group):
        members = [final[j] for j in range(d.count) if d.group[j] == group]
        assert max(members) - min(members) > (5.0 if len(members) >= 4 else 1.0), group


def test_heat_loss_is_mostly_convection_with_some_radiation(steep):
    """Paper (Theoretical Model): radiation 5-10 % of the dissipation, convection > 80 %."""
    e = steep.energy
    losses = e['drum_convection'] + e['drum_radiation']
    assert e['drum_convection'] / losses > 0.8
    assert 0.03 < e['drum_radiation'] / losses < 0.2


@pytest.mark.parametrize('name', ['steep_short', 'g4218_section2'])
def test_energy_balance_closes(runs, name):
    """Eq. 1-8: potential = rolling + air + engine brake + brake heat + kinetic change."""
    r = runs[name]
    e = r.energy
    assert e['potential'] == pytest.approx(r.mass_kg * G * r.profile.drop_m, rel=1e-3)
    assert e['potential'] == pytest.approx(e['potential_profile'], rel=1e-4)
    sinks = e['rolling'] + e['air'] + e['engine_brake'] + e['retarder'] + \
        e['service_brake'] + e['kinetic_change']
    assert e['potential'] + e['drive'] == pytest.approx(sinks, rel=1e-9)
    assert abs(r.energy_residual_j()) < 1e-6 * e['potential']
    # Brake heat: into the drums and linings; the drums store it or lose it to the air.
    assert e['service_brake'] == pytest.approx(e['drum_heat_in'] + e['lining_heat'], rel=1e-9)
    assert abs(r.drum_energy_residual_j()) < 1e-3 * e['drum_heat_in']
    for key in ('rolling', 'air', 'engine_brake', 'service_brake'):
        assert e[key] > 0.0


def test_engine_brake_is_table6(steep, config):
    """Paper Table 6 at 397 kW inside 1,100-2,200 rpm, Eq. 14 to the wheels."""
    engaged = (steep.gear > 0) & (steep.engine_speed_rpm >= 1100.0)
    rpm = steep.engine_speed_rpm[engaged]
    expect = engine_brake_torque_nm(rpm, config.vehicle.rated_power_kw,
                                    config.engine_brake).torque_nm
    assert np.allclose(steep.engine_brake_torque_nm[engaged], expect, rtol=2e-3)


def test_retarder_takes_load_off_the_service_brakes(config):
    p = builtin_profile('steep_short')
    plain = simulate(p, config, duration_s=120.0)
    fitted = simulate(p, config, duration_s=120.0,
                      truck=TruckSettings(retarder_max_torque_nm=1500.0))
    assert fitted.energy['retarder'] > 0.2 * fitted.energy['potential']
    assert fitted.energy['service_brake'] < 0.5 * plain.energy['service_brake']
    assert fitted.drum_temp_c[-1].mean() < plain.drum_temp_c[-1].mean()


def test_ambient_follows_altitude(steep):
    a = steep.ambient
    assert isinstance(a, Ambient)
    drop = steep.elevation_m[0] - steep.elevation_m[-1]
    assert steep.ambient_c[-1] - steep.ambient_c[0] == pytest.approx(0.0065 * drop, rel=1e-3)
    assert steep.pressure_kpa[-1] > steep.pressure_kpa[0]


def test_runs_are_reproducible(config):
    p = builtin_profile('steep_short')
    a = simulate(p, config, seed=5, duration_s=60.0)
    b = simulate(p, config, seed=5, duration_s=60.0)
    c = simulate(p, config, seed=6, duration_s=60.0)
    assert np.array_equal(a.drum_temp_c, b.drum_temp_c)
    assert not np.array_equal(a.drums.brake_factor, c.drums.brake_factor)
    custom = simulate(p, config, speed_kmh=35.0, duration_s=60.0,
                      driver=DriverSettings(speed_wander_kmh=0.0))
    assert custom.target_speed_mps[-1] == pytest.approx(35.0 / 3.6)


def test_a_climb_is_driven_in_low_gears_or_refused(config):
    climb = RoadProfile('climb', np.array([0.0, 2000.0]), np.array([500.0, 620.0]), 'climb.csv')
    r = simulate(climb, config, speed_kmh=60.0)
    assert r.chainage_m[-1] > 1995.0 and r.gear[r.gear > 0].min() < 10    # downshifted
    wall = RoadProfile('wall', np.array([0.0, 1000.0]), np.array([500.0, 650.0]), 'wall.csv')
    with pytest.raises(InputError, match='wall.csv: the truck stalls'):
        simulate(wall, config)
