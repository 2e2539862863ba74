# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Done-when of the look-ahead: the simulated G4218 drive, predicted from the top.

``brake-monitor simulate --profile g4218`` (seed 1; the field-test truth of sim/truck.py, whose
drum model is deliberately not the estimator's) writes the bag and the truth CSV; the offline
replay runs with ``lookahead.road_profile_file: g4218.csv`` (the bundled profile, the same
road and alignment) and GNSS matching. The look-ahead made at the top predicts the drum
temperatures at the bottom of the 48 km descent; the truth there must be within 15 degC
(issue 10), for the hottest group and for each group.
"""

import csv
import math

from brake_monitor.replay.pipeline import ReplayPipeline
from brake_monitor.sources import open_frame_source
from helpers.bag_replay_helpers import simulate_bag
import numpy as np
import pytest


class _Steps:
    def __init__(self):
        self.steps = []

    def measurements(self, measurements):
        pass

    def step(self, step):
        self.steps.append(step)


@pytest.fixture(scope='module')
def g4218_drive(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('g4218')
    bag = simulate_bag(tmp / 'g4218.mcap', '--profile', 'g4218', '--seed', '1',
                       '--truth-csv', str(tmp / 'truth.csv'))
    params = tmp / 'lookahead.yaml'
    params.write_text('advisor:\n  ros__parameters:\n    lookahead:\n'
                      '      road_profile_file: "g4218.csv"\n')
    pipe = ReplayPipeline([params])
    sink = _Steps()
    pipe.run_source(open_frame_source(bag), sink)
    with open(tmp / 'truth.csv') as f:
        truth = list(csv.DictReader(f))
    return pipe, sink.steps, truth


@pytest.mark.slow
def test_bottom_predicted_from_the_top_within_15_c(g4218_drive, config):
    pipe, steps, truth = g4218_drive
    first = next(s.advice.road_ahead for s in steps
                 if s.advice.road_ahead is not None and s.advice.road_ahead.prediction)
    assert first.chainage_m < 100.0                    # made at the top
    assert first.distance_to_bottom_m == pytest.approx(48343.0 - first.chainage_m, abs=50.0)
    chainage = np.array([float(r['chainage_m']) for r in truth])
    k = min(int(np.searchsorted(chainage, first.chainage_m + first.distance_to_bottom_m)),
            len(truth) - 1)
    drums = config.drums
    truth_groups = []
    for group in drums.groups:
        cols = [c for c in truth[k] if c.startswith(f'drum_{group.name}_') and c.endswith('_c')]
        assert cols  # the truth's drums of this group (steer_1, steer_2, ...)
        truth_groups.append(np.mean([float(truth[k][c]) for c in cols]))
    predicted = np.array(first.bottom_temperature_c)
    print('bottom predicted from the top', predicted.round(1), 'truth', np.round(truth_groups, 1))
    assert abs(predicted.max() - max(truth_groups)) < 15.0
    np.testing.assert_array_less(np.abs(predicted - truth_groups), 15.0)


@pytest.mark.slow
def test_matching_follows_the_truth(g4218_drive):
    pipe, steps, truth = g4218_drive
    t = np.array([float(r['time_s']) for r in truth])
    chainage = np.array([float(r['chainage_m']) for r in truth])
    matched = np.array([s.advice.road_ahead.chainage_m for s in steps])
    stamps = np.array([s.timestamp for s in steps])
    err = matched - np.interp(stamps, t, chainage)
    ok = np.isfinite(err)
    assert ok.mean() > 0.99
    assert np.sqrt(np.mean(err[ok] ** 2)) < 40.0       # the logger's clocks and latency
    m = pipe.advisor.lookahead.matcher
    assert m.fixes_used > 2000 and m.fixes_refused == 0
    assert m.scale_error == pytest.approx(0.012, abs=0.004)  # the wheel speed reads 1.2 % high
    assert not math.isnan(steps[-1].advice.road_ahead.chainage_m)
