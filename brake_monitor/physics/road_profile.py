# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The road profile: horizontal chainage and elevation at points, constant grade between them.

One type for every descent in the package: the field-test simulator
(:mod:`brake_monitor.sim`, built-in and CSV profiles), the energy-ledger descent
(:mod:`brake_monitor.analysis.energy`) and GSRS (:mod:`brake_monitor.physics.gsrs`).
:meth:`RoadProfile.from_grades` builds one from ``((length_m along the road, grade), ...)``.

Grade is signed rise over run (dz/dx, tan of the road angle of Eq. 3-4): a descent is negative
(docs/architecture.md).
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Any, Optional, Sequence, TYPE_CHECKING

from brake_monitor.errors import ConfigError
from brake_monitor.physics.resistances import check_grade, FloatOrArray
import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    from brake_monitor.settings.model import Road


@dataclass(frozen=True)
class RoadProfile:
    """
    A road as horizontal chainage (m, increasing) and elevation (m) at points.

    Between points the grade is constant.

    ``start_lat_deg``, ``start_lon_deg`` and ``start_bearing_deg`` place the road on the map for
    the simulated GNSS; ``tunnels_m`` lists ``(start, end)`` distances from the start where
    GNSS has no fix (None: the simulator draws them from its seed).
    """

    name: str
    chainage_m: NDArray[np.float64]
    elevation_m: NDArray[np.float64]
    source: str
    description: str = ''
    default_speed_kmh: float = 60.0
    start_lat_deg: float = 30.0
    start_lon_deg: float = 102.5
    start_bearing_deg: float = 90.0
    tunnels_m: Optional[tuple[tuple[float, float], ...]] = None
    # (start_m, end_m, grade) design grades
    segments: tuple[tuple[float, float, float], ...] = field(default=(), repr=False)
    # WGS 84 position (deg) of every point, for map matching (None: not known)
    lat_deg: Optional[NDArray[np.float64]] = field(default=None, repr=False)
    lon_deg: Optional[NDArray[np.float64]] = field(default=None, repr=False)
    # (start chainage m, name) of named grade sections, e.g. Table 1's two G4218 sections
    sections: tuple[tuple[float, str], ...] = field(default=(), repr=False)
    if TYPE_CHECKING:  # set by __post_init__; not dataclass fields at run time
        _grades: NDArray[np.float64] = field(init=False)
        _x: NDArray[np.float64] = field(init=False)

    def __post_init__(self) -> None:
        """Compute the grade of each interval once."""
        x = np.asarray(self.chainage_m, dtype=float)
        z = np.asarray(self.elevation_m, dtype=float)
        object.__setattr__(self, 'chainage_m', x)
        object.__setattr__(self, 'elevation_m', z)
        object.__setattr__(self, '_grades', np.diff(z) / np.diff(x))
        object.__setattr__(self, '_x', x - x[0])
        self._set_positions()

    def _set_positions(self) -> None:
        """Check lat/lon: both or neither, one per point (ConfigError('profile'))."""
        if (self.lat_deg is None) != (self.lon_deg is None):
            raise ConfigError('profile', 'give both lat_deg and lon_deg or neither')
        if self.lat_deg is None or self.lon_deg is None:
            return
        lat = np.asarray(self.lat_deg, dtype=float)
        lon = np.asarray(self.lon_deg, dtype=float)
        if lat.shape != self.chainage_m.shape or lon.shape != self.chainage_m.shape:
            raise ConfigError('profile', f'{lat.size} positions for {self.chainage_m.size} '
                              'points')
        object.__setattr__(self, 'lat_deg', lat)
        object.__setattr__(self, 'lon_deg', lon)

    @property
    def has_positions(self) -> bool:
        """Return True when every point has a WGS 84 position (map matching possible)."""
        return self.lat_deg is not None

    @classmethod
    def from_grades(cls, segments: Sequence[tuple[float, float]],
                    start_elevation_m: float = 0.0, name: str = 'grades',
                    **info: Any) -> 'RoadProfile':
        """
        Return a profile of constant-grade intervals ``((length_m, grade), ...)``.

        Lengths are along the road surface (the slope length of GSRS and Eq. 16-18): an
        interval of length L at grade g spans L cos(atan g) of chainage and g times that of
        height. ConfigError('profile') for no intervals or a length that is not positive.
        """
        if not segments:
            raise ConfigError('profile', 'has no segments')
        x, z = [0.0], [float(start_elevation_m)]
        for length, grade in segments:
            length, grade = float(length), float(grade)
            if not length > 0 or math.isinf(length):
                raise ConfigError('profile', f'segment length {length} m must be positive')
            dx = length / math.hypot(1.0, grade)
            x.append(x[-1] + dx)
            z.append(z[-1] + grade * dx)
        design = tuple((x[k], x[k + 1], float(g)) for k, (_, g) in enumerate(segments))
        info.setdefault('source', 'grades')
        return cls(name, np.array(x), np.array(z), segments=design, **info)

    @classmethod
    def constant(cls, length_m: float, grade: float, **info: Any) -> 'RoadProfile':
        """Return a one-interval profile: ``length_m`` along the road at ``grade``."""
        return cls.from_grades(((length_m, grade),), **info)

    def checked(self, road: Optional[Road] = None) -> 'RoadProfile':
        """Return self after checking every grade against ``road.max_abs_grade`` (ConfigError)."""
        check_grade(self._grades, road)
        return self

    @property
    def length_m(self) -> float:
        """Return the horizontal length (m)."""
        return float(self.chainage_m[-1] - self.chainage_m[0])

    @property
    def drop_m(self) -> float:
        """Return the height lost from start to end (m; positive for a descent)."""
        return float(self.elevation_m[0] - self.elevation_m[-1])

    @property
    def mean_grade(self) -> float:
        """Return the average grade (elevation change over length; negative downhill)."""
        return -self.drop_m / self.length_m

    @property
    def grades(self) -> NDArray[np.float64]:
        """Return the grade of each interval between points."""
        return self._grades

    @property
    def distances_m(self) -> NDArray[np.float64]:
        """Return the chainage of each point measured from the start (m)."""
        return self._x

    @property
    def path_lengths_m(self) -> NDArray[np.float64]:
        """Return the length of each interval along the road surface (m)."""
        return np.hypot(np.diff(self._x), np.diff(self.elevation_m))

    @property
    def path_distances_m(self) -> NDArray[np.float64]:
        """Return the distance of each point from the start along the road surface (m)."""
        return np.concatenate(([0.0], np.cumsum(self.path_lengths_m)))

    def elevation_at(self, distance_m: FloatOrArray) -> FloatOrArray:
        """Return the elevation (m) at horizontal distance(s) from the start (clamped)."""
        return np.interp(distance_m, self._x, self.elevation_m)

    def grade_at(self, distance_m: ArrayLike) -> FloatOrArray:
        """Return the grade of the interval holding each distance from the start (clamped)."""
        i = np.searchsorted(self._x, distance_m, side='right') - 1
        i = np.clip(i, 0, len(self._grades) - 1)
        g = self._grades[i]
        return float(g) if np.ndim(g) == 0 else g

    def path_length_m(self) -> float:
        """Return the length along the road surface (m), slightly more than the chainage."""
        return float(np.sum(np.hypot(np.diff(self._x), np.diff(self.elevation_m))))

    def between(self, start_m: float, end_m: float, name: Optional[str] = None) -> 'RoadProfile':
        """
        Return the part from ``start_m`` to ``end_m`` (horizontal, from the start; clamped).

        Elevations at the cuts are interpolated; positions too when the profile has them.
        ConfigError('profile') for a part shorter than 1 mm.
        """
        x = self._x
        lo, hi = max(float(start_m), 0.0), min(float(end_m), float(x[-1]))
        if not hi - lo > 1e-3:
            raise ConfigError('profile', f'part {start_m:g}-{end_m:g} m is empty')
        inside = (x > lo) & (x < hi)
        xs = np.concatenate(([lo], x[inside], [hi]))
        info: dict[str, Any] = {}
        if self.lat_deg is not None and self.lon_deg is not None:
            info = {'lat_deg': np.interp(xs, x, self.lat_deg),
                    'lon_deg': np.interp(xs, x, self.lon_deg)}
        return RoadProfile(name or self.name, xs - lo, np.interp(xs, x, self.elevation_m),
                           source=self.source, description=self.description,
                           default_speed_kmh=self.default_speed_kmh, **info)
