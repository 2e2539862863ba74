# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Look-ahead along a known road: drum temperatures ahead, limits, safe gear and speed, bottom.

When a road profile is loaded (parameter ``lookahead.road_profile_file`` or the advisor node's
``road/profile`` topic), :class:`LookAhead` places the truck on it
(:class:`~brake_monitor.estimation.road_match.RoadMatcher`: GNSS fixes, odometry between
them) and predicts along the road ahead at a constant speed and gear, with the advisor's own
thermal model and energy balance (:meth:`~brake_monitor.advice.advisor.Advisor.
service_force_ahead_n`, one code path with the current-grade advice):

- the road ahead is cut into steps of ``lookahead.step_m``; on each the service brakes take
  what the resistances (Eq. 3-5), the engine brake of the gear (Table 6, Eq. 14-15: the
  driver uses it wherever it is needed, as the paper's critical-grade model i0 assumes) and
  the retarder's present force leave of the grade force (Eq. 2, 6, 13 at a = 0);
- each drum group follows the exact constant-input step of its model (Eq. 11),
  ``T_{k+1} = T_ss,k + (T_k - T_ss,k) exp(-a dt)``: it cools where the road is flat or climbs
  (``T_ss`` = ambient there); ambient follows the ISA lapse rate (6.5 K/km, ISO 2533) from the
  present ambient at the present elevation;
- the **bottom of the descent** is the lowest point ahead before the road climbs more than
  ``lookahead.bottom_rise_m`` above it (or the end of the profile);
- the distances at which the hottest group reaches the advisor's ``warning_temperature_c`` and
  ``drums.fade_temperature_c`` (linear between steps; ``inf``: not before the end of the
  profile);
- the **safe speed and gear**: the highest speed on a ``lookahead.speed_step_kmh`` grid from
  ``lookahead.min_speed_kmh`` to ``vehicle.max_speed_kmh`` and, at it, the gear (engine speed
  in [idle, max]) with the lowest peak, that keep the hottest group below the warning (and,
  separately, the fade) limit all the way to the bottom of the descent. None when no speed on
  the grid does.

The whole prediction is recomputed every ``lookahead.period_s`` of estimate time (and when the
profile changes); between updates the last :class:`RoadAhead` is reported, its distances
measured from where it was made.
"""

from dataclasses import dataclass, field
import math
from pathlib import Path
from typing import Optional, Sequence, TYPE_CHECKING

from brake_monitor.errors import ParameterSource
from brake_monitor.estimation.road_match import load_road_profile, MatchSettings, RoadMatcher
from brake_monitor.physics.road_profile import RoadProfile
from brake_monitor.settings.typed import ParameterGroup
import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:  # annotations only
    from brake_monitor.advice.advisor import Advisor
    from brake_monitor.estimation.estimator import Estimate
    from brake_monitor.measurement import Measurement

#: ISA temperature lapse rate in the troposphere (K/m; ISO 2533).
ISA_LAPSE_K_PER_M = 0.0065
#: Largest exponent of one chunk of the closed-form recurrence (exp(50) ~ 5e21: no overflow).
_MAX_EXPONENT = 50.0
#: A GNSS latitude and longitude belong to one fix when stamped this close (s).
_FIX_PAIR_S = 0.05


@dataclass(frozen=True)
class LookAheadSettings(ParameterGroup):
    """
    Parameters ``lookahead.*`` of node ``advisor`` (defaults: config/advisor.yaml).

    ``road_profile_file`` '' means no profile (the current-grade advice only).
    """

    NODE = 'advisor'
    PREFIX = 'lookahead.'

    road_profile_file: str
    step_m: float
    period_s: float
    bottom_rise_m: float
    min_speed_kmh: float
    speed_step_kmh: float
    gnss_sigma_m: float
    odometry_error_fraction: float
    max_offset_m: float
    search_m: float

    def match_settings(self) -> MatchSettings:
        """Return the map-matching part."""
        return MatchSettings(self.gnss_sigma_m, self.odometry_error_fraction,
                             self.max_offset_m, self.search_m)


@dataclass(frozen=True)
class Prediction:
    """
    Drum temperatures along the road ahead at one constant speed and gear.

    ``distance_m`` from the start of the prediction (horizontal, n + 1 points),
    ``temperature_c`` (n + 1, groups), ``bottom_index`` the point of the bottom of the descent.
    """

    speed_mps: float
    gear: Optional[int]
    distance_m: NDArray[np.float64]
    temperature_c: NDArray[np.float64]
    bottom_index: int

    @property
    def hottest_c(self) -> NDArray[np.float64]:
        """Return the hottest group's temperature at each point."""
        return np.max(self.temperature_c, axis=1)

    @property
    def distance_to_bottom_m(self) -> float:
        """Return the distance to the bottom of the descent (m)."""
        return float(self.distance_m[self.bottom_index])

    def peak_to_bottom_c(self) -> NDArray[np.float64]:
        """Return each group's highest temperature from here to the bottom."""
        return np.max(self.temperature_c[:self.bottom_index + 1], axis=0)

    def distance_to_reach_m(self, limit_c: float) -> float:
        """Return where the hottest group first reaches ``limit_c`` (m, linear; inf: never)."""
        hot = self.hottest_c
        above = np.nonzero(hot >= limit_c)[0]
        if above.size == 0:
            return math.inf
        k = int(above[0])
        if k == 0:
            return 0.0
        t0, t1 = hot[k - 1], hot[k]
        x0, x1 = self.distance_m[k - 1], self.distance_m[k]
        return float(x0 + (x1 - x0) * (limit_c - t0) / (t1 - t0))


@dataclass(frozen=True)
class RoadAhead:
    """
    What the look-ahead says at one estimate (SI; per-group tuples in group order).

    ``chainage_m`` is the truck's place on the profile (NaN: not matched yet, then every other
    field is NaN/None); the distances are from there. ``*_safe_speed_mps`` / ``*_safe_gear``:
    the highest speed and its gear that stay below the warning / fade limit to the bottom.
    """

    timestamp: float
    profile_name: str
    chainage_m: float
    chainage_std_m: float
    speed_mps: float
    gear: Optional[int]
    distance_to_bottom_m: float
    bottom_temperature_c: tuple[float, ...]
    peak_temperature_c: tuple[float, ...]
    distance_to_warning_m: float
    distance_to_fade_m: float
    warning_temperature_c: float
    warning_safe_speed_mps: float
    warning_safe_gear: Optional[int]
    fade_safe_speed_mps: float
    fade_safe_gear: Optional[int]
    prediction: Optional[Prediction] = field(default=None, repr=False)

    def row(self) -> dict[str, float]:
        """Return the replay CSV columns of the look-ahead (SI, units in the names)."""
        return {'road_chainage_m': self.chainage_m,
                'distance_to_bottom_m': self.distance_to_bottom_m,
                'bottom_hottest_predicted_c': max(self.bottom_temperature_c, default=math.nan),
                'distance_to_warning_m': self.distance_to_warning_m,
                'distance_to_fade_m': self.distance_to_fade_m,
                'road_safe_speed_mps': self.warning_safe_speed_mps,
                'road_safe_gear': self.warning_safe_gear or 0}


def resolve_profile_path(text: str) -> Path:
    """Return the path of a road file: as given, else in the package's ``config/roads/``."""
    path = Path(text)
    if path.exists() or path.is_absolute():
        return path
    from brake_monitor.settings.files import default_config_dir
    bundled = default_config_dir() / 'roads' / text
    return bundled if bundled.exists() else path


def bottom_index(elevation_m: NDArray[np.float64], rise_m: float) -> int:
    """
    Return the index of the bottom of the descent in ``elevation_m`` (from index 0 on).

    The lowest point before the road first climbs more than ``rise_m`` above the lowest point
    so far; the lowest point of all when it never does.
    """
    low = np.minimum.accumulate(elevation_m)
    climbed = np.nonzero(elevation_m - low > rise_m)[0]
    end = int(climbed[0]) if climbed.size else len(elevation_m)
    return int(np.argmin(elevation_m[:end]))


def exact_steps(t0: NDArray[np.float64], steady: NDArray[np.float64],
                phi: NDArray[np.float64]) -> NDArray[np.float64]:
    """
    Return ``T`` (n + 1, groups) of ``T_{k+1} = phi T_k + (1 - phi) S_k`` from ``T_0 = t0``.

    ``steady`` is (n, groups), ``phi`` (groups,) constant per group (Eq. 11's exact step at
    constant speed). Closed form ``T_k = phi^k (T_0 + sum_j (1 - phi) S_j phi^-(j+1))``,
    evaluated in chunks so that ``phi^-k`` stays finite.
    """
    n, groups = steady.shape
    out = np.empty((n + 1, groups))
    out[0] = t0
    rate = -np.log(np.clip(phi, 1e-300, 1.0))
    chunk = max(1, int(_MAX_EXPONENT / max(float(np.max(rate)), 1e-12)))
    start = 0
    while start < n:
        stop = min(start + chunk, n)
        k = np.arange(1, stop - start + 1)[:, None]
        decay = np.exp(-rate[None, :] * k)                    # phi^k
        terms = (1.0 - phi)[None, :] * steady[start:stop] / decay  # S_j phi^-(j+1)
        out[start + 1:stop + 1] = decay * (out[start] + np.cumsum(terms, axis=0))
        start = stop
    return out


class LookAhead:
    """
    The advisor's look-ahead on one road profile (see the module docstring).

    ``observe(measurement)`` takes GNSS fixes (``latitude_deg`` / ``longitude_deg``);
    ``update(estimate)`` returns the :class:`RoadAhead` (recomputed every ``period_s``).
    """

    def __init__(self, advisor: 'Advisor', profile: RoadProfile,
                 settings: LookAheadSettings) -> None:
        self.advisor = advisor
        self.profile = profile.checked(advisor.config.road)
        self.settings = settings
        self.matcher = RoadMatcher(self.profile, settings.match_settings())
        self.last: Optional[RoadAhead] = None
        self._lat: Optional[tuple[float, float]] = None
        self._lon: Optional[tuple[float, float]] = None

    @classmethod
    def from_file(cls, advisor: 'Advisor', path: str,
                  settings: LookAheadSettings) -> 'LookAhead':
        """Build on the road file ``path`` (bundled names such as ``g4218.csv`` too)."""
        profile = load_road_profile(resolve_profile_path(path),
                                    advisor.config.road.max_abs_grade)
        return cls(advisor, profile, settings)

    def observe(self, m: 'Measurement') -> None:
        """Take a GNSS latitude or longitude; a pair stamped together is one fix."""
        if m.name == 'latitude_deg':
            self._lat = (m.timestamp, m.value)
        elif m.name == 'longitude_deg':
            self._lon = (m.timestamp, m.value)
        else:
            return
        if self._lat is not None and self._lon is not None and \
                abs(self._lat[0] - self._lon[0]) <= _FIX_PAIR_S:
            self.matcher.fix(self._lat[1], self._lon[1])
            self._lat = self._lon = None

    def fix(self, lat_deg: float, lon_deg: float) -> bool:
        """Take one GNSS position (the node's NavSatFix); return whether it was used."""
        return self.matcher.fix(lat_deg, lon_deg)

    def update(self, estimate: 'Estimate') -> Optional[RoadAhead]:
        """Advance the matcher by odometry; return the (possibly recomputed) RoadAhead."""
        self.matcher.odometry(estimate.distance_m)
        last = self.last
        if last is None or estimate.timestamp - last.timestamp >= self.settings.period_s or \
                estimate.timestamp < last.timestamp:
            self.last = self.assess(estimate)
        return self.last

    def assess(self, estimate: 'Estimate', speed_mps: Optional[float] = None,
               gear: Optional[int] = None) -> RoadAhead:
        """
        Return the RoadAhead from the matched chainage at ``speed_mps`` and ``gear``.

        Defaults: the present speed, and the gear as driven (None: on each step the gear whose
        engine brake carries most without slowing the truck; Advisor.service_force_ahead_n).
        """
        e = estimate
        warning = self.advisor.settings.warning_temperature_c
        chainage = self.matcher.chainage_m
        n = len(e.group_names)
        nan_groups = (math.nan,) * n
        fade = self.advisor.drums.fade_temperature_c
        if not math.isfinite(chainage) or chainage >= self.profile.length_m:
            return RoadAhead(e.timestamp, self.profile.name, chainage, self.matcher.std_m,
                             math.nan, None, math.nan, nan_groups, nan_groups, math.nan,
                             math.nan, warning, math.nan, None, math.nan, None)
        v = e.speed_mps if speed_mps is None else speed_mps
        g = gear
        v = max(v, self.advisor.settings.min_speed_mps)
        pred = self.predict(e, max(chainage, 0.0), v, g)
        warn_v, warn_g = self.safe_speed(e, chainage, warning)
        fade_v, fade_g = self.safe_speed(e, chainage, fade)
        k = pred.bottom_index
        return RoadAhead(
            e.timestamp, self.profile.name, chainage, self.matcher.std_m, v, g,
            pred.distance_to_bottom_m, tuple(float(t) for t in pred.temperature_c[k]),
            tuple(float(t) for t in pred.peak_to_bottom_c()),
            pred.distance_to_reach_m(warning), pred.distance_to_reach_m(fade),
            warning, warn_v, warn_g, fade_v, fade_g, pred)

    def _road_ahead(self, start_m: float) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                                   NDArray[np.float64]]:
        """Return (distance from start m, elevation m at the points, grade of each step)."""
        length = self.profile.length_m - start_m
        limit = self.advisor.settings.max_distance_m
        length = min(length, limit)
        n = max(1, int(math.ceil(length / self.settings.step_m)))
        d = np.linspace(0.0, length, n + 1)
        x = start_m + d
        grades = np.asarray(self.profile.grade_at(0.5 * (x[1:] + x[:-1])), dtype=float)
        return d, np.asarray(self.profile.elevation_at(x), dtype=float), grades

    def predict(self, estimate: 'Estimate', start_m: float, speed_mps: float,
                gear: Optional[int]) -> Prediction:
        """Return the Prediction from chainage ``start_m`` at constant speed and gear."""
        d, z, grades = self._road_ahead(start_m)
        return self._predict(estimate, d, z, grades, speed_mps, gear,
                             bottom_index(z, self.settings.bottom_rise_m))

    def _predict(self, e: 'Estimate', d: NDArray[np.float64], z: NDArray[np.float64],
                 grades: NDArray[np.float64], speed_mps: float, gear: Optional[int],
                 bottom: int) -> Prediction:
        adv = self.advisor
        service = adv.service_force_ahead_n(e, grades, speed_mps, gear)
        a, gain = adv._coefficients(speed_mps, e.ambient_c)
        ambient = e.ambient_c + ISA_LAPSE_K_PER_M * (z[0] - 0.5 * (z[1:] + z[:-1]))
        steady = ambient[:, None] + np.asarray(gain)[None, :] * (service * speed_mps)[:, None]
        dt = float(d[1] - d[0]) / speed_mps
        phi = np.exp(-np.asarray(a, dtype=float) * dt)
        temps = exact_steps(np.asarray(e.drum_temperature_c, dtype=float), steady, phi)
        return Prediction(speed_mps, gear, d, temps, bottom)

    def safe_speed(self, estimate: 'Estimate', chainage_m: float,
                   limit_c: float) -> tuple[float, Optional[int]]:
        """Return (speed m/s, gear): the highest on the grid below ``limit_c`` to the bottom."""
        s, veh = self.settings, self.advisor.vehicle
        d, z, grades = self._road_ahead(max(chainage_m, 0.0))
        bottom = bottom_index(z, s.bottom_rise_m)
        d, z, grades = d[:bottom + 1], z[:bottom + 1], grades[:bottom]
        if bottom == 0:
            return math.nan, None
        top = veh.max_speed_kmh
        speeds = np.arange(s.min_speed_kmh, top + 1e-9, s.speed_step_kmh)[::-1]
        for kmh in speeds:
            v = float(kmh) / 3.6
            best: Optional[tuple[float, int]] = None
            for gear in self.gears_in_range(v):
                peak = float(np.max(self._predict(estimate, d, z, grades, v, gear,
                                                  bottom).temperature_c))
                if peak < limit_c and (best is None or peak < best[0]):
                    best = (peak, gear)
            if best is not None:
                return v, best[1]
        return math.nan, None

    def gears_in_range(self, speed_mps: float) -> Sequence[int]:
        """Return the gears whose engine speed (Eq. 15) lies in [idle, max] at ``speed_mps``."""
        return self.advisor.gears_in_range(speed_mps)


def lookahead_settings(params: dict, source: ParameterSource = None) -> \
        Optional[LookAheadSettings]:
    """Return the ``lookahead.*`` settings of ``params`` (None when the group is absent)."""
    if not any(name.startswith('lookahead.') for name in params):
        return None
    return LookAheadSettings.from_params(params, source)
