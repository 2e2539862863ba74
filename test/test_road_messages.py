# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""road/profile (nav_msgs/Path) and the look-ahead topics (ros_messages/road_messages.py)."""

import math
from pathlib import Path as FilePath

from brake_monitor.errors import InputError
from brake_monitor.estimation.road_match import load_road_profile
from brake_monitor.physics.road_profile import RoadProfile
from brake_monitor.ros_messages import road_messages as rm
import numpy as np
import pytest

ROADS = FilePath(__file__).resolve().parent.parent / 'config' / 'roads'


def test_wgs84_path_round_trip_keeps_chainage_and_positions():
    profile = load_road_profile(ROADS / 'g4218.gpx')
    msg = rm.path_from_profile(profile)
    assert msg.header.frame_id == 'wgs84' and len(msg.poses) == len(profile.distances_m)
    back = rm.profile_from_path(msg)
    np.testing.assert_allclose(back.distances_m, profile.distances_m, atol=1e-6)
    np.testing.assert_allclose(back.elevation_m, profile.elevation_m)
    np.testing.assert_allclose(back.lat_deg, profile.lat_deg)


def test_chainage_path_has_no_positions():
    profile = RoadProfile.from_grades(((3000.0, -0.06), (1000.0, 0.02)), 800.0)
    msg = rm.path_from_profile(profile)
    assert msg.header.frame_id == 'road_profile'
    back = rm.profile_from_path(msg)
    assert not back.has_positions
    np.testing.assert_allclose(back.grades, profile.grades, rtol=1e-12)


@pytest.mark.parametrize('change,message', [
    (lambda m: setattr(m.header, 'frame_id', 'map'), "frame_id 'map'"),
    (lambda m: m.poses.__delitem__(slice(1, None)), 'at least two poses'),
    (lambda m: setattr(m.poses[1].pose.position, 'x', -5.0), 'does not increase'),
    (lambda m: setattr(m.poses[1].pose.position, 'z', 5000.0), 'is steeper than'),
    (lambda m: setattr(m.poses[2].pose.position, 'z', math.nan), 'pose 2 is not finite'),
])
def test_bad_paths_are_one_line(change, message):
    msg = rm.path_from_profile(RoadProfile.constant(3000.0, -0.05))
    msg.poses.append(rm.path_from_profile(RoadProfile.constant(4000.0, -0.05)).poses[-1])
    change(msg)
    with pytest.raises(InputError, match='road/profile: .*' + message.replace('(', r'\(')):
        rm.profile_from_path(msg)


def test_road_ahead_messages(config):
    from brake_monitor.advice.lookahead import RoadAhead
    ahead = RoadAhead(12.5, 'r', 100.0, 3.0, 16.0, None, 4200.0, (150.0, 160.0, 140.0),
                      (151.0, 161.0, 141.0), math.inf, 2.0e6, 200.0, 20.0, 9, 25.0, 10)
    out = dict(rm.road_ahead_messages(ahead, config.drums.names, max_distance_m=1.0e5))
    assert out['advice/distance_to_bottom'].range == 4200.0
    assert math.isinf(out['advice/distance_to_warning'].range)   # REP 117: none in range
    assert math.isinf(out['advice/distance_to_fade'].range)      # beyond max_distance_m
    assert out['advice/bottom_temperature_predicted/drive'].temperature == 160.0
    assert out['advice/distance_to_bottom'].header.stamp.sec == 12
    assert set(out) == set(rm.road_ahead_topics(config.drums.names))
