# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The offline pipeline: frames -> J1939 ingest -> estimator -> advisor, on a simulated bag.

The bag is a simulated descent of the steep 6-8 % profile (``brake-monitor simulate``), with
the simulator's truth and drum thermocouples on their own topics.
"""

import math

from brake_monitor.estimation.estimator import Estimator
from brake_monitor.j1939.config import J1939Config
from brake_monitor.j1939.ingest import J1939Ingest
from brake_monitor.replay.outputs import read_reference
from brake_monitor.replay.pipeline import ReplayPipeline
from brake_monitor.settings.files import load_parameters
from brake_monitor.settings.model import config_from_params
from brake_monitor.sources.bag import BagFrameReader
from brake_monitor.sources.logfile import LogFrameReader, write_candump
from helpers.bag_replay_helpers import simulate_bag, truncated_copy
import pytest


@pytest.fixture(scope='module')
def bag(tmp_path_factory):
    """Two minutes of the steep descent (about 21,000 frames)."""
    return simulate_bag(tmp_path_factory.mktemp('pipeline') / 'steep',
                        '--profile', 'steep_short', '--duration', '120')


class Collect:
    """A sink that keeps everything the pipeline gives it."""

    def __init__(self):
        self.values = []  # Measurements, in the order given
        self.steps = []

    def measurements(self, ms):
        self.values.extend(ms)

    def step(self, step):
        self.steps.append(step)


def _advisor_class():
    try:
        from brake_monitor.advice.advisor import Advisor
    except ImportError:
        return None
    return Advisor


def test_pipeline_chains_the_node_cores_unchanged(bag):
    """Same measurements as J1939Ingest alone, same estimates as Estimator fed by hand."""
    frames = list(BagFrameReader(bag))
    got = Collect()
    summary = ReplayPipeline().run(frames, got)

    pset = load_parameters()
    ingest = J1939Ingest(J1939Config.from_params(pset.for_node('can_ingest')))
    expected_m = ingest.feed_all(frames)
    assert got.values == expected_m
    assert summary.measurements == len(expected_m)

    est_params = pset.for_node('estimator')
    estimator = Estimator(config_from_params(est_params), est_params)
    expected_e = estimator.update_all(expected_m)
    assert [s.estimate for s in got.steps] == expected_e
    assert summary.steps == len(expected_e) > 1000  # one step per CCVS1 speed sample (10 Hz)
    assert summary.frames == len(frames)

    Advisor = _advisor_class()
    if Advisor is not None:
        adv_params = pset.for_node('advisor')
        advisor = Advisor(config_from_params(adv_params), adv_params)
        assert [s.advice for s in got.steps] == [advisor.advise(e) for e in expected_e]


def test_columnar_and_frame_by_frame_replay_agree(bag):
    """run_source reads a bag in columns; the result is the frame-by-frame result."""
    by_frame, columnar = Collect(), Collect()
    s1 = ReplayPipeline().run(BagFrameReader(bag), by_frame)
    s2 = ReplayPipeline().run_source(BagFrameReader(bag), columnar)
    assert columnar.values == by_frame.values
    assert columnar.steps == by_frame.steps
    assert (s2.frames, s2.measurements, s2.steps, s2.first_timestamp, s2.last_timestamp) == \
        (s1.frames, s1.measurements, s1.steps, s1.first_timestamp, s1.last_timestamp)
    assert s2.measurement_counts == s1.measurement_counts


def test_log_replay_in_columns_equals_frame_by_frame(bag, tmp_path):
    """run_source reads every FrameReader in columns: a candump log as well (packed frames)."""
    log = tmp_path / 'steep.log'
    write_candump(log, BagFrameReader(bag))
    by_frame, columnar = Collect(), Collect()
    s1 = ReplayPipeline().run(LogFrameReader(log), by_frame)
    s2 = ReplayPipeline().run_source(LogFrameReader(log), columnar)
    assert columnar.values == by_frame.values and len(by_frame.values) > 10000
    assert columnar.steps == by_frame.steps
    assert (s2.frames, s2.measurements, s2.steps, s2.last_timestamp) == \
        (s1.frames, s1.measurements, s1.steps, s1.last_timestamp)


def test_sink_gets_each_frames_measurements_separately(bag):
    """The columnar path hands the sink one frame's measurements at a time, as can_ingest."""
    calls = []

    class Sink:
        def measurements(self, ms):
            calls.append(ms)

        def step(self, step):
            pass
    ReplayPipeline(estimate=False).run_source(BagFrameReader(bag), Sink())
    frames = list(BagFrameReader(bag))
    ingest = ReplayPipeline(estimate=False).ingest
    expected = [ms for ms in (ingest.feed(f) for f in frames) if ms]
    assert calls == expected


def test_steps_come_in_time_order_one_per_speed_sample(bag):
    got = Collect()
    ReplayPipeline().run_source(BagFrameReader(bag), got)
    times = [s.timestamp for s in got.steps]
    assert times == sorted(times) and len(set(times)) == len(times)
    speed_times = [m.timestamp for m in got.values if m.name == 'wheel_speed_mps']
    assert times == speed_times
    distance = [s.estimate.distance_m for s in got.steps]
    assert all(b >= a for a, b in zip(distance, distance[1:]))


def test_parameter_files_reach_each_core(bag, tmp_path):
    """The pipeline reads the can_ingest and estimator sections as the nodes do."""
    params = tmp_path / 'replay.yaml'
    params.write_text(
        'can_ingest:\n  ros__parameters:\n    j1939:\n      proprietary:\n'
        '        enabled: false\n'
        'estimator:\n  ros__parameters:\n    speed_measurement: "nav_speed_mps"\n')
    got = Collect()
    summary = ReplayPipeline([params]).run(BagFrameReader(bag), got)
    names = {m.name for m in got.values}
    assert not any(n.startswith('drum_temperature_c.') for n in names)  # PGN not configured
    nav = [m.timestamp for m in got.values if m.name == 'nav_speed_mps']
    assert [s.timestamp for s in got.steps] == nav  # VDS SPN 517, 1 Hz: 10x fewer steps
    assert summary.steps == len(nav) < summary.measurement_counts['wheel_speed_mps'] / 5


def test_replay_follows_the_simulated_truth(bag):
    """Speed, grade and drum temperatures agree with the truth the simulator recorded."""
    got = Collect()
    ReplayPipeline().run(BagFrameReader(bag), got)
    ref = read_reference(bag)
    assert {'truth_speed_mps', 'truth_grade', 'truth_drum_drive_c'} <= set(ref.names)
    late = [s for s in got.steps if s.timestamp - got.steps[0].timestamp > 30.0]
    speed_err = [abs(s.estimate.speed_mps / ref.at('truth_speed_mps', s.timestamp) - 1.0)
                 for s in late]
    assert max(speed_err) < 0.03  # the simulated wheel-speed sensor reads 1.2 % high
    grade_err = sorted(abs(s.estimate.grade - ref.at('truth_grade', s.timestamp))
                       for s in late)
    assert grade_err[len(grade_err) // 2] < 0.01  # median error below 1 % grade
    last = got.steps[-1]
    for group in last.estimate.group_names:
        est, std = last.estimate.temperature_of(group)
        truth = ref.at(f'truth_drum_{group}_c', last.timestamp)
        assert math.isfinite(est) and std > 0.0
        assert truth > 60.0  # two minutes on 6-8 %: the drums are hot
        assert abs(est - truth) < max(4.0 * std, 0.1 * (truth - 18.0)), group


def test_truncated_bag_replays_up_to_the_damage_with_warnings(bag, tmp_path):
    broken = truncated_copy(bag, tmp_path / 'cut')
    reader = BagFrameReader(broken)
    summary = ReplayPipeline().run(reader)
    assert summary.steps > 0 and summary.frames == reader.frames_read
    assert reader.warnings and all(str(broken) in w and '\n' not in w
                                   for w in reader.warnings)
