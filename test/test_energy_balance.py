# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Energy bookkeeping of a simulated descent (paper Eq. 1, 13) closes to numerical precision."""

from brake_monitor.analysis.energy import potential_energy_j, simulate_descent
from brake_monitor.errors import ConfigError
from brake_monitor.physics.drum_model import service_brake_power_w
from brake_monitor.physics.gsrs import GsrsDrumModel
from brake_monitor.physics.road_profile import RoadProfile
from brake_monitor.sim.profiles import builtin_profile
import numpy as np
import pytest


def check_closes(d, profile=None):
    led = d.ledger
    assert led.relative_error() < 1e-9
    if profile is not None and not d.stopped:
        assert led.potential_released_j == pytest.approx(
            potential_energy_j(d.mass_kg, profile), rel=1e-9)
    if led.drum_stored_j is not None:
        heat = led.drum_stored_j + led.drum_convected_j + led.lining_j
        assert heat == pytest.approx(led.service_brake_j, rel=1e-9)
    # Kinetic change from the speeds alone.
    assert led.kinetic_change_j == pytest.approx(
        0.5 * d.mass_kg * (d.speed_end_mps[-1] ** 2 - d.speed_mps[0] ** 2))


def test_constant_grade_descent(config):
    profile = RoadProfile.constant(8000.0, -0.06)
    d = simulate_descent(config, profile, 60.0 / 3.6, 12, initial_temp_c=30.0, ambient_c=15.0)
    check_closes(d, profile)
    led = d.ledger
    assert led.drum_stored_j > 0 and led.drum_convected_j > 0 and led.engine_brake_j > 0
    assert led.lining_j == pytest.approx(0.05 * led.service_brake_j)  # Eq. 11's 0.95
    assert led.kinetic_change_j == pytest.approx(0.0, abs=1e-6)
    assert d.drum_temp_c[-1].min() > 150.0
    # Stored heat is what the drum temperatures say (Eq. 8: n c m dT).
    stored = sum(g.count * g.heat_capacity_j_per_k * (d.drum_temp_c[-1, i] - 30.0)
                 for i, g in enumerate(config.drums.groups))
    assert stored == pytest.approx(led.drum_stored_j, rel=1e-12)


def test_profile_with_climb_speed_change_and_traction(config):
    profile = RoadProfile.from_grades(((2500.0, -0.04), (1500.0, -0.005), (3000.0, -0.07),
                                       (800.0, 0.02), (1200.0, -0.03)))
    d = simulate_descent(config, profile, 70.0 / 3.6, 11, initial_speed_mps=40.0 / 3.6,
                         dt_s=0.7, initial_temp_c=80.0)
    check_closes(d, profile)
    assert d.ledger.traction_j > 0  # the climb needs the engine
    assert d.distance_m[-1] + d.ds_m[-1] == pytest.approx(profile.path_length_m(), rel=1e-12)


def test_full_engine_brake_slows_on_gentle_grade(config):
    profile = RoadProfile.constant(3000.0, -0.01)
    d = simulate_descent(config, profile, 60.0 / 3.6, 10, engine_brake_mode='full',
                         allow_traction=False)
    check_closes(d)
    assert d.ledger.kinetic_change_j < 0
    assert d.ledger.service_brake_j == 0.0
    assert d.drum_temp_c[-1] == pytest.approx(d.drum_temp_c[0])  # no heating below i0


def test_service_power_matches_energy_balance_function(config):
    speed = 60.0 / 3.6
    d = simulate_descent(config, RoadProfile.constant(2000.0, -0.05), speed, 12)
    i = len(d.dt_s) // 2
    p = service_brake_power_w(config.vehicle, config.road, speed, 0.0, -0.05,
                              d.engine_brake_force_n[i])
    total = d.service_brake_force_n[i] * d.mean_speed_mps[i]
    assert total == pytest.approx(p, rel=1e-9)


def test_gsrs_model_runs_same_descent(config):
    profile = RoadProfile.constant(5000.0, -0.05)
    d = simulate_descent(config, profile, 50.0 / 3.6, 11, thermal_model=GsrsDrumModel(config))
    assert d.ledger.drum_stored_j is None  # GSRS has no heat capacity to book
    check_closes(d, profile)
    assert d.drum_temp_c[-1].min() > d.drum_temp_c[0].max()


def test_bad_inputs(config):
    with pytest.raises(ConfigError, match="'grade'"):
        simulate_descent(config, RoadProfile.constant(1000.0, -0.4), 15.0, 12)
    with pytest.raises(ConfigError, match="'gear'"):
        simulate_descent(config, -0.05, 15.0, 14)
    with pytest.raises(ConfigError, match="'profile'"):
        simulate_descent(config, RoadProfile.from_grades(((-5.0, -0.02),)), 15.0, 12)


def test_ledger_rows_printable(config):
    d = simulate_descent(config, -0.05, 15.0, 12)
    rows = dict(d.ledger.rows())
    assert rows['potential_released'] > 0 and abs(rows['residual']) < 1e-6
    assert np.isfinite([v for v in rows.values() if v is not None]).all()


def test_ledger_closes_on_a_simulator_profile(config):
    # The simulator's built-in profiles are the same RoadProfile type.
    profile = builtin_profile('steep_short')
    d = simulate_descent(config, profile, 40.0 / 3.6, 9, initial_temp_c=40.0)
    check_closes(d, profile)
    assert len(d.dt_s) >= len(profile.grades)  # every step ends at or before an interval end
    assert d.distance_m[-1] + d.ds_m[-1] == pytest.approx(profile.path_length_m(), rel=1e-12)
    np.testing.assert_array_equal(np.unique(d.grade), np.unique(profile.grades))
