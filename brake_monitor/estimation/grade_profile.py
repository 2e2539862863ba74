# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
A loaded road profile as a grade measurement (issue 9 part 2).

When a road profile is known (``grade.profile.file``, a CSV/GPX road file read by
:func:`~brake_monitor.estimation.road_match.load_road_profile`, or
:meth:`~brake_monitor.estimation.estimator.Estimator.set_road_profile`), a
:class:`~brake_monitor.estimation.road_match.RoadMatcher` keeps the truck's chainage on it
(GNSS fixes projected on the track, odometry between them and in tunnels; a profile without
positions starts at its start). Every ``grade.profile.period_m`` travelled, while the
chainage std is below ``grade.profile.max_chainage_std_m``, the profile's grade at the
chainage updates the grade state (``H = [0, 1, 0, 0, 0]``, innovation gating) with variance
``grade_std^2 + dg^2``: the profile's own error (a surveyed profile: about 0.1 %) and the
grade change within one chainage std either side (a grade break the truck may or may not have
passed yet).
"""

import math
from typing import Optional

from brake_monitor.estimation.grade import GradeEstimator, GradeFilterParams
from brake_monitor.estimation.road_match import load_road_profile, MatchSettings, RoadMatcher
from brake_monitor.physics.road_profile import RoadProfile

#: Map matching for the grade measurement: a fix's horizontal std (m), the odometry's scale
#: error (fraction; the wheel speed reads a few % off), the largest offset of a fix from the
#: road (m) and the search window along it (m), as the advisor's look-ahead defaults.
MATCH = MatchSettings(gnss_sigma_m=5.0, odometry_error_fraction=0.02, max_offset_m=30.0,
                      search_m=200.0)


class ProfileGrade:
    """The matched profile grade as a measurement of the grade filter (see the module)."""

    def __init__(self, params: GradeFilterParams,
                 profile: Optional[RoadProfile] = None) -> None:
        self.params = params
        self.matcher: Optional[RoadMatcher] = None
        self._next_m = -math.inf
        self._fix_time = -math.inf
        self.counters = {'profile_updates': 0, 'profile_rejected': 0}
        if profile is None and params.profile_file:
            profile = load_road_profile(params.profile_file)
        if profile is not None:
            self.set_profile(profile)

    def set_profile(self, profile: RoadProfile) -> None:
        """Use ``profile`` from now on (matching starts afresh)."""
        self.matcher = RoadMatcher(profile, MATCH)
        self._next_m = -math.inf

    @property
    def chainage_m(self) -> float:
        """Return the matched chainage (m; NaN without a profile or before the match)."""
        return self.matcher.chainage_m if self.matcher is not None else math.nan

    def fix(self, time_s: float, lat_deg: float, lon_deg: float) -> None:
        """Give the matcher a GNSS position (once per fix time)."""
        if self.matcher is not None and time_s > self._fix_time:
            self._fix_time = time_s
            self.matcher.fix(lat_deg, lon_deg)

    def step(self, distance_m: float, grade: GradeEstimator, now: float) -> bool:
        """Advance the matcher to ``distance_m``; update ``grade`` when due; True if applied."""
        m, p = self.matcher, self.params
        if m is None or not p.profile_use:
            return False
        m.odometry(distance_m)
        if not m.matched or distance_m < self._next_m:
            return False
        std = m.std_m
        if not std <= p.profile_max_chainage_std_m:
            return False
        self._next_m = distance_m + p.profile_period_m
        prof = m.profile
        x = min(max(m.chainage_m, 0.0), prof.length_m)
        if m.chainage_m > prof.length_m:  # past the profile's end
            return False
        g = float(prof.grade_at(x))
        dg = max(abs(float(prof.grade_at(min(x + std, prof.length_m))) - g),
                 abs(float(prof.grade_at(max(x - std, 0.0))) - g))
        if grade.update_profile_grade(g, p.profile_grade_std ** 2 + dg * dg, now):
            self.counters['profile_updates'] += 1
            return True
        self.counters['profile_rejected'] += 1
        return False
