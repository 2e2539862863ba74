# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
A drive that starts from rest (issue 9): standstill, pull-away in the first gears, the route.

The simulator's truth is run for real (independent truck), its CAN frames are decoded by the
package's J1939 ingest and fed to the estimator; nothing is mocked.
"""

from brake_monitor.estimation.estimator import Estimator
from brake_monitor.j1939.ingest import J1939Ingest
from brake_monitor.settings.files import load_parameters
from brake_monitor.sim.driver import DriverSettings
from brake_monitor.sim.profiles import Block, builtin_profile, synthetic_profile
from brake_monitor.sim.truck import simulate, TruckSettings
from brake_monitor.sim.writer import FieldLogger, LoggerSettings
import numpy as np
import pytest

STANDSTILL_S = 20.0
FROM_REST = DriverSettings(start_from_rest=True, standstill_s=STANDSTILL_S)


def climb():
    """Return a 3 km climb at about +2 % (a 49 t truck holds 50 km/h on it)."""
    return synthetic_profile('climb', (Block('climb', 3000.0, -60.0, 0.004, (400.0, 900.0)),),
                             500.0, seed=3)


@pytest.fixture(scope='module', params=['climb', 'steep_short'])
def drive(request, config):
    """Return a 150 s drive from rest at 50 km/h (uphill, and on a 6-8 % descent)."""
    profile = climb() if request.param == 'climb' else builtin_profile('steep_short')
    return simulate(profile, config, speed_kmh=50.0, driver=FROM_REST, duration_s=150.0,
                    truck=TruckSettings(truth='independent'))


def test_stands_idling_in_neutral_then_pulls_away(drive):
    t = drive.time_s
    still = t < STANDSTILL_S
    assert np.all(drive.speed_mps[still] == 0.0)
    assert np.all(drive.gear[still] == 0) and np.all(drive.clutch[still] == 1.0)
    idle = drive.config.vehicle.engine_idle_rpm
    assert np.allclose(drive.engine_speed_rpm[still], idle)
    assert drive.distance_m[still].max() == 0.0
    moving = t >= STANDSTILL_S + 5.0
    assert drive.speed_mps[moving].min() > 0.5  # it moves off and keeps moving


def test_pull_away_starts_low_and_shifts_up_to_the_target_speed(drive):
    t, v, gear = drive.time_s, drive.speed_mps, drive.gear
    first = gear[(t >= STANDSTILL_S) & (gear > 0)][0]
    assert first == FROM_REST.pull_away_gear
    reached = np.flatnonzero(v >= 50.0 / 3.6 - 0.5)
    assert reached.size, 'never reaches the target speed'
    assert t[reached[0]] < STANDSTILL_S + 100.0
    engaged = gear[(t >= STANDSTILL_S) & (t < t[reached[0]]) & (gear > 0)]
    assert np.all(np.diff(engaged) >= 0)  # only up-shifts while pulling away
    assert engaged.max() >= 8  # from 2nd to a road gear
    # no more than a loaded truck's pull-away: the ramp of 0.5 m/s^2 plus the PI overshoot
    accel = drive.accel_mps2[(t > STANDSTILL_S) & (t < t[reached[0]])]
    assert np.percentile(accel, 95) < 1.5


def test_energy_ledger_closes_from_rest(drive):
    assert abs(drive.energy_residual_j()) < 1e-6 * drive.energy['potential'] + 1e3


def test_recording_from_rest_starts_the_drums_from_the_cold_prior(config):
    """The estimator's cold prior (drum_state.cold_max_speed_mps) applies to such a bag."""
    params = dict(load_parameters().for_node('estimator'), **{'drum.use_thermocouples': False})
    states = {}
    for rest in (True, False):
        r = simulate(climb(), config, speed_kmh=40.0, duration_s=40.0,
                     driver=FROM_REST if rest else None,
                     truck=TruckSettings(truth='independent'))
        ingest, est = J1939Ingest(), Estimator(config, params)
        for f in FieldLogger(r, LoggerSettings()).frames():
            for m in ingest.feed(f):
                est.update(m)
        est.flush()
        states[rest] = est.initial_state
    assert states == {True: 'cold_prior', False: 'warm_prior'}
