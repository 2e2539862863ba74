# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""The one road-profile type (physics/road_profile.py) built from grade segments."""

import math

from brake_monitor.errors import ConfigError
from brake_monitor.physics.road_profile import RoadProfile
from brake_monitor.settings.model import load_config
import numpy as np
import pytest


def test_from_grades_keeps_road_lengths_and_grades():
    segments = ((2500.0, -0.04), (800.0, 0.02), (3000.0, -0.07))
    p = RoadProfile.from_grades(segments, start_elevation_m=900.0, name='three')
    np.testing.assert_allclose(p.path_lengths_m, [s[0] for s in segments], rtol=1e-12)
    np.testing.assert_allclose(p.grades, [s[1] for s in segments], rtol=1e-12)
    np.testing.assert_allclose(p.path_distances_m, [0.0, 2500.0, 3300.0, 6300.0], rtol=1e-12)
    assert p.path_length_m() == pytest.approx(6300.0, rel=1e-12)
    assert p.length_m < 6300.0  # chainage is horizontal
    drop = sum(length * math.sin(math.atan(-g)) for length, g in segments)
    assert p.drop_m == pytest.approx(drop, rel=1e-12)
    assert p.elevation_m[0] == 900.0 and p.name == 'three' and p.source == 'grades'
    assert [g for _, _, g in p.segments] == [-0.04, 0.02, -0.07]
    assert p.grade_at(p.distances_m[1]) == pytest.approx(0.02)  # an interval starts at its point


def test_constant_profile():
    p = RoadProfile.constant(10000.0, -0.05)
    assert len(p.grades) == 1 and p.grades[0] == pytest.approx(-0.05, rel=1e-12)
    assert p.path_length_m() == pytest.approx(10000.0, rel=1e-12)


@pytest.mark.parametrize('segments', [(), ((-5.0, -0.02),), ((1000.0, -0.02), (0.0, -0.03)),
                                      ((math.inf, -0.02),)])
def test_bad_segments(segments):
    with pytest.raises(ConfigError, match="'profile'"):
        RoadProfile.from_grades(segments)


def test_checked_against_the_road_limit():
    road = load_config().road
    ok = RoadProfile.constant(1000.0, -0.05)
    assert ok.checked(road) is ok
    with pytest.raises(ConfigError, match="'grade'"):
        RoadProfile.constant(1000.0, -0.4).checked(road)
