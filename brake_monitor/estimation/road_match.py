# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Where the truck is on a road profile: GNSS map matching with odometry between fixes.

:func:`load_road_profile` reads a CSV or GPX road file (:mod:`brake_monitor.sources.
road_files`) into a :class:`~brake_monitor.physics.road_profile.RoadProfile` with positions.

:class:`RoadMatcher` keeps the truck's chainage on the profile as a one-dimensional Kalman
filter along the road:

- **odometry** (the estimator's integrated speed, ``Estimate.distance_m``, along the road
  surface, turned into chainage with the profile's grade) moves the chainage between fixes and
  through GNSS outages. The filter's state is ``[chainage, odometry scale error k]``: a wheel
  speed that reads 1.2 % high would otherwise leave the chainage ever further ahead of the
  fixes. ``k`` starts with the standard deviation ``odometry_error_fraction``; the chainage
  walks by ``WALK_M2_PER_M`` per metre (slip, a lane change, the profile's own error);
- a **GNSS fix** is projected onto the track's segments (local tangent plane of the profile's
  first point). Continuity: once matched, only segments within the search window around the
  predicted chainage (``search_m`` plus three standard deviations) are candidates, and among
  them the one with the least ``(offset / gnss_sigma)^2 + (along - predicted)^2 / P`` wins, so
  a fix near a parallel branch of the road (a hairpin's other leg, a road back up the valley)
  does not make the chainage jump. A fix more than ``max_offset_m`` from every candidate is
  not on the road: it is refused and counted, odometry goes on. The first fix is matched to
  the nearest point of the whole track;
- without positions in the profile (a CSV of chainage and elevation only) the truck starts at
  the profile's start when matching begins, and odometry alone moves it.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Optional, Union

from brake_monitor.physics.road_profile import RoadProfile
from brake_monitor.sources.road_files import EARTH_RADIUS_M, MAX_ABS_GRADE, read_road_file, \
    StrPath
import numpy as np
from numpy.typing import NDArray


def load_road_profile(path: StrPath, max_abs_grade: float = MAX_ABS_GRADE,
                      default_speed_kmh: float = 60.0) -> RoadProfile:
    """Return the RoadProfile of a ``.csv`` or ``.gpx`` road file (InputError naming the line)."""
    road = read_road_file(path, max_abs_grade)
    info: dict[str, Union[float, str]] = {}
    if road.lat_deg is not None and road.lon_deg is not None:
        info = {'start_lat_deg': float(road.lat_deg[0]), 'start_lon_deg': float(road.lon_deg[0])}
    return RoadProfile(road.name, road.chainage_m, road.elevation_m, source=road.source,
                       description=road.description, default_speed_kmh=default_speed_kmh,
                       lat_deg=road.lat_deg, lon_deg=road.lon_deg, sections=road.sections,
                       **info)  # type: ignore[arg-type]  # floats to float fields


def local_xy_m(lat_deg: Union[float, NDArray[np.float64]], lon_deg: Union[float,
               NDArray[np.float64]], lat0_deg: float,
               lon0_deg: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return (east m, north m) of positions in the tangent plane at (lat0, lon0)."""
    lat = np.asarray(lat_deg, dtype=float)
    lon = np.asarray(lon_deg, dtype=float)
    east = np.radians(lon - lon0_deg) * EARTH_RADIUS_M * math.cos(math.radians(lat0_deg))
    north = np.radians(lat - lat0_deg) * EARTH_RADIUS_M
    return east, north


@dataclass(frozen=True)
class MatchSettings:
    """Map-matching settings (advisor parameters ``lookahead.*``; defaults config/advisor.yaml)."""

    gnss_sigma_m: float
    odometry_error_fraction: float
    max_offset_m: float
    search_m: float


@dataclass(frozen=True)
class Projection:
    """A fix projected onto the track: chainage (m from the start), offset from it (m)."""

    chainage_m: float
    offset_m: float


#: Random walk of the chainage against odometry (m^2 per m travelled): 1 m after 100 m.
WALK_M2_PER_M = 0.01


class RoadMatcher:
    """
    The truck's chainage on ``profile`` (m from its start, horizontal) from odometry and GNSS.

    ``odometry(distance_m)`` with the estimator's cumulative distance, ``fix(lat, lon)`` with
    each GNSS position; ``chainage_m`` (NaN until matched when the profile has positions),
    ``std_m``, ``scale_error`` (the odometry's, fraction), ``matched``; ``fixes_used`` and
    ``fixes_refused`` count.
    """

    def __init__(self, profile: RoadProfile, settings: MatchSettings) -> None:
        self.profile = profile
        self.settings = settings
        self.chainage_m = math.nan
        self.scale_error = 0.0
        # covariance of [chainage, scale error]
        self._p = [[math.inf, 0.0], [0.0, settings.odometry_error_fraction ** 2]]
        self.fixes_used = 0
        self.fixes_refused = 0
        self._odometer: Optional[float] = None
        self._x = profile.distances_m
        self._e: Optional[NDArray[np.float64]] = None
        self._n: Optional[NDArray[np.float64]] = None
        self._lat0 = self._lon0 = 0.0
        if profile.lat_deg is not None and profile.lon_deg is not None:
            self._lat0, self._lon0 = float(profile.lat_deg[0]), float(profile.lon_deg[0])
            self._e, self._n = local_xy_m(profile.lat_deg, profile.lon_deg, self._lat0,
                                          self._lon0)

    @property
    def matched(self) -> bool:
        """Return True once the chainage is known."""
        return math.isfinite(self.chainage_m)

    @property
    def variance_m2(self) -> float:
        """Return the variance of the chainage (m^2; inf until matched)."""
        return self._p[0][0] if self.matched else math.inf

    @property
    def std_m(self) -> float:
        """Return the standard deviation of the chainage (m; inf until matched)."""
        return math.sqrt(self.variance_m2)

    def _start(self, chainage_m: float, variance_m2: float) -> None:
        self.chainage_m, self.scale_error = chainage_m, 0.0
        self._p = [[variance_m2, 0.0], [0.0, self.settings.odometry_error_fraction ** 2]]

    def odometry(self, distance_m: float) -> None:
        """Advance by the distance travelled since the last call (along the road surface)."""
        if not math.isfinite(distance_m):
            return
        previous, self._odometer = self._odometer, float(distance_m)
        if previous is None:
            if self._e is None:  # no positions: the truck starts at the profile's start
                self._start(0.0, 0.0)
            return
        step = self._odometer - previous
        if step <= 0.0 or not self.matched:
            return
        grade = float(self.profile.grade_at(min(self.chainage_m, self.profile.length_m)))
        dx = step / math.hypot(1.0, grade)
        # x' = x + dx (1 - k): a reading k too high covers dx (1 - k) of road
        self.chainage_m += dx * (1.0 - self.scale_error)
        (p00, p01), (_, p11) = self._p
        p00 = p00 - 2.0 * dx * p01 + dx * dx * p11 + WALK_M2_PER_M * dx
        p01 = p01 - dx * p11
        self._p = [[p00, p01], [p01, p11]]

    def project(self, lat_deg: float, lon_deg: float, lo_m: float = -math.inf,
                hi_m: float = math.inf,
                predicted_m: Optional[float] = None) -> Optional[Projection]:
        """
        Return the best projection of a position on the segments within ``[lo_m, hi_m]``.

        Best: least offset, or with ``predicted_m`` the least ``(offset / sigma)^2 +
        (along - predicted)^2 / (variance + sigma^2)``. None without positions or candidates.
        """
        if self._e is None or self._n is None:
            return None
        x = self._x
        i0 = max(int(np.searchsorted(x, lo_m, side='right')) - 1, 0)
        i1 = min(int(np.searchsorted(x, hi_m, side='left')), len(x) - 1)
        if i1 <= i0:
            return None
        e, n = local_xy_m(lat_deg, lon_deg, self._lat0, self._lon0)
        ea, na = self._e[i0:i1], self._n[i0:i1]
        de, dn = self._e[i0 + 1:i1 + 1] - ea, self._n[i0 + 1:i1 + 1] - na
        length2 = np.maximum(de * de + dn * dn, 1e-12)
        u = np.clip(((e - ea) * de + (n - na) * dn) / length2, 0.0, 1.0)
        offset = np.hypot(ea + u * de - e, na + u * dn - n)
        along = x[i0:i1] + u * (x[i0 + 1:i1 + 1] - x[i0:i1])
        if predicted_m is None:
            cost = offset
        else:
            r = self.settings.gnss_sigma_m ** 2
            cost = offset ** 2 / r + (along - predicted_m) ** 2 / (self.variance_m2 + r)
        k = int(np.argmin(cost))
        return Projection(float(along[k]), float(offset[k]))

    def fix(self, lat_deg: float, lon_deg: float) -> bool:
        """Correct the chainage with a GNSS fix; return whether it was used."""
        if self._e is None or not (math.isfinite(lat_deg) and math.isfinite(lon_deg)):
            return False
        s = self.settings
        if self.matched:
            window = s.search_m + 3.0 * self.std_m
            p = self.project(lat_deg, lon_deg, self.chainage_m - window,
                             self.chainage_m + window, self.chainage_m)
        else:
            p = self.project(lat_deg, lon_deg)
        if p is None or p.offset_m > s.max_offset_m:
            self.fixes_refused += 1
            return False
        r = s.gnss_sigma_m ** 2
        if not self.matched:
            self._start(p.chainage_m, r)
        else:
            (p00, p01), (_, p11) = self._p
            innovation = p.chainage_m - self.chainage_m
            k0, k1 = p00 / (p00 + r), p01 / (p00 + r)
            self.chainage_m += k0 * innovation
            self.scale_error += k1 * innovation
            self._p = [[(1 - k0) * p00, (1 - k0) * p01],
                       [(1 - k0) * p01, p11 - k1 * p01]]
        self.fixes_used += 1
        return True
