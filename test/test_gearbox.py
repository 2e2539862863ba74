# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The truck's real gearbox (advice/gearbox.py) learned from a log of a truck with another one.

The log is a real candump ``-l`` file the simulator writes for a truck whose gearbox is a ZF
TraXon 12TX-type 12-speed (ratios 16.688 ... 1.000, final drive 3.36) instead of Table 2's
HW25712XSTCL (14.941 ... 1.000, final drive 4.11); it is replayed with the default (Table 2)
configuration, as a user with the wrong vehicle file would.
"""

import dataclasses
import math

from brake_monitor.advice.advisor import Advisor
from brake_monitor.advice.gearbox import GearboxLearner
from brake_monitor.replay.pipeline import ReplayPipeline
from brake_monitor.sim.writer import LoggerSettings
from brake_monitor.sources.logfile import LogFrameReader
from helpers.advice_helpers import estimate
from helpers.bag_replay_helpers import ROOT, simulate_bag
import pytest
import yaml

ZF_RATIOS = (16.688, 12.924, 9.926, 7.688, 5.895, 4.565, 3.655, 2.831, 2.174, 1.684, 1.291,
             1.000)
ZF_FINAL_DRIVE = 3.36


def _learner(config, **kw):
    s = {'tolerance_fraction': 0.05, 'min_samples': 5, 'min_speed_mps': 3.0}
    s.update(kw)
    return GearboxLearner(config.vehicle, **s)


def _estimate_in(config, gear, overall_ratio, speed=15.0, **kw):
    """Return an Estimate in ``gear`` whose engine speed shows ``overall_ratio`` (SPN 190/84)."""
    rpm = overall_ratio * speed / config.vehicle.tyre_rolling_radius_m * 60.0 / (2 * math.pi)
    return estimate(config, speed=speed, gear=gear, engine_speed_rpm=rpm, **kw)


def test_the_configured_gearbox_agrees_with_itself(config):
    learner = _learner(config)
    veh = config.vehicle
    for gear in (8, 9, 10):
        for _ in range(6):
            learner.update(_estimate_in(config, gear, veh.gear_ratio(gear)
                                        * veh.final_drive_ratio, speed=12.0))
    assert sorted(learner.observed()) == [8, 9, 10]
    assert not learner.disagrees
    assert learner.ratios_in_use() == learner.configured


def test_ratio_is_engine_speed_over_wheel_speed(config):
    """Overall ratio (2 pi n / 60) / (v / r): 1,500 rpm at 20 m/s on r = 0.5377 m is 4.2226."""
    learner = _learner(config)
    e = estimate(config, speed=20.0, gear=12, engine_speed_rpm=1500.0)
    assert learner.sample_ratio(e) == pytest.approx(1500 * 2 * math.pi / 60 / (20 / 0.5377))
    assert learner.sample_ratio(dataclasses.replace(e, gear=None)) is None
    assert learner.sample_ratio(dataclasses.replace(e, speed_mps=1.0)) is None  # too slow
    assert learner.sample_ratio(dataclasses.replace(e, engine_speed_rpm=math.nan)) is None


def test_the_median_ignores_a_shift_with_the_clutch_open(config):
    learner = _learner(config)
    ratio = ZF_RATIOS[8] * ZF_FINAL_DRIVE
    for i in range(30):
        slip = 0.6 if i in (10, 11, 12) else 1.0  # clutch open: engine falls towards idle
        learner.update(_estimate_in(config, 9, ratio * slip))
    assert learner.observed()[9] == pytest.approx(ratio, rel=1e-9)


def test_a_gearbox_beyond_the_tolerance_disagrees(config):
    learner = _learner(config)
    veh = config.vehicle
    cfg = veh.gear_ratio(9) * veh.final_drive_ratio
    for _ in range(5):
        learner.update(_estimate_in(config, 9, cfg * 1.04))  # within 5 %
    assert not learner.disagrees
    learner = _learner(config)
    for _ in range(5):
        learner.update(_estimate_in(config, 9, cfg * 1.06))
    assert learner.disagrees and learner.ratios_in_use() == {9: pytest.approx(cfg * 1.06)}
    assert '9: ' in learner.describe() and f'(configured {cfg:.2f})' in learner.describe()


@pytest.fixture(scope='module')
def zf_log(tmp_path_factory):
    """Write a candump log of a 2 min steep_short descent of the ZF-gearbox truck."""
    tmp = tmp_path_factory.mktemp('zf')
    doc = yaml.safe_load((ROOT / 'config' / 'vehicle.yaml').read_text())
    vehicle = doc['/**']['ros__parameters']['vehicle']
    vehicle.update(name='truck with a ZF TraXon 12TX-type gearbox (test)',
                   gear_ratios=list(ZF_RATIOS), final_drive_ratio=ZF_FINAL_DRIVE)
    vehicle_file = tmp / 'zf_vehicle.yaml'
    vehicle_file.write_text(yaml.safe_dump({'/**': {'ros__parameters': {'vehicle': vehicle}}}))
    log = tmp / 'zf_descent.log'
    simulate_bag(log, '--vehicle', str(vehicle_file), '--profile', 'steep_short',
                 '--duration', '120', '--format', 'candump')
    return log


def test_a_log_of_a_truck_with_another_gearbox(zf_log, config):
    """Replayed with Table 2's gearbox: WARN with the observed ratios; advice from those."""
    steps = []

    class Keep:
        def measurements(self, ms):
            pass

        def step(self, step):
            steps.append(step)

    pipeline = ReplayPipeline()
    pipeline.run_source(LogFrameReader(zf_log), Keep())
    last = steps[-1].advice
    assert last.gearbox_disagrees
    observed = dict(last.observed_gear_ratios)
    assert observed  # the gears the driver used on the descent
    # The ZF gearbox's overall ratios as the truck's sensors show them: the simulated CCVS1
    # wheel speed reads 1.2 % high (LoggerSettings.wheel_speed_error, worn tyres), so engine
    # over wheel speed is 1.2 % low -- the ratio that turns the reported speed into rpm.
    scale = 1.0 + LoggerSettings().wheel_speed_error
    for gear, ratio in observed.items():
        assert ratio == pytest.approx(ZF_RATIOS[gear - 1] * ZF_FINAL_DRIVE / scale,
                                      rel=0.003), gear
    assert last.status_level >= 1 and 'gearbox differs' in last.status_message
    assert f'{min(observed)}: ' in last.status_message
    # The recommendation is among the gears seen, and its engine speed (with the truck's own
    # ratios) is the one the advice reports, inside the engine's range.
    veh = config.vehicle
    assert last.recommended_gear in observed
    true_rpm = (ZF_RATIOS[last.recommended_gear - 1] * ZF_FINAL_DRIVE / scale
                * steps[-1].estimate.speed_mps / veh.tyre_rolling_radius_m * 60 / (2 * math.pi))
    assert last.recommended_engine_speed_rpm == pytest.approx(true_rpm, rel=0.01)
    assert veh.engine_idle_rpm <= true_rpm <= veh.engine_max_rpm


def test_the_advisor_uses_the_observed_ratios_for_engine_braking(config):
    """Once the gearbox disagrees, Eq. 14-15 use the observed ratio of the engaged gear."""
    advisor = Advisor(config)
    ratio = ZF_RATIOS[8] * ZF_FINAL_DRIVE
    for i in range(40):
        advice = advisor.advise(_estimate_in(config, 9, ratio, timestamp=100.0 + 0.1 * i))
    assert advice.gearbox_disagrees and advice.observed_gear_ratios == (
        (9, pytest.approx(ratio)),)
    force, rpm = advisor.engine_brake_force(15.0, 9)
    assert rpm == pytest.approx(ratio * 15.0 / config.vehicle.tyre_rolling_radius_m * 60
                                / (2 * math.pi))
    assert advisor.engine_brake_force(15.0, 10) == (0.0, pytest.approx(math.nan, nan_ok=True))
    assert advice.recommended_gear in (9, None)
