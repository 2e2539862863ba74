# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The truck's real gearbox, learned from the engaged gear and engine speed over wheel speed.

Eq. 14-15 need the overall ratio ``i = i_g i_0`` of each gear: engine speed
``n = 60 v i / (2 pi r)`` and force at the wheels ``F = T i eta_T / r``. The configured
gearbox (``vehicle.gear_ratios``, ``vehicle.final_drive_ratio``, Table 2 by default) may not
be the truck's. Each Estimate with a known gear (ETC2 current gear, SPN 523, or the gear the
estimator matched from ETC2's actual ratio, SPN 526) at speed gives one sample of the
overall ratio ``i = (2 pi n_e / 60) / (v / r)`` from engine speed (EEC1, SPN 190) and wheel
speed (CCVS1, SPN 84); r is ``vehicle.tyre_rolling_radius_m``. Per gear the ratio is the
median of the last :data:`WINDOW` samples, refreshed every :data:`REFRESH` (shifts with the
clutch open, wheel slip and stale engine speeds are outliers a median ignores).

A gear counts as learned after ``gearbox.min_samples`` samples. The gearbox *disagrees*
when a learned ratio differs from the configured one by more than ``gearbox.tolerance_fraction``
(relative), or when a gear is engaged that the configured gearbox does not have. The advisor
then advises from the observed ratios (gears never engaged have no known ratio and are not
advised) and diagnostics report WARN with the observed ratios.
"""

from collections import deque
from dataclasses import dataclass
import math
from typing import Optional, TYPE_CHECKING

if TYPE_CHECKING:  # annotations only
    from brake_monitor.estimation.estimator import Estimate
    from brake_monitor.settings.model import Vehicle

#: Samples per gear the median runs over (10 s of a 10 Hz wheel speed).
WINDOW = 101
#: The median of a gear is recomputed every this many of its samples (1 s at 10 Hz).
REFRESH = 10


@dataclass(frozen=True)
class GearRatio:
    """One gear: configured and observed overall ratio ``i_g i_0`` (NaN: not known)."""

    gear: int
    configured: float
    observed: float
    samples: int

    @property
    def deviation(self) -> float:
        """Return the observed ratio relative to the configured one, minus 1 (NaN if unknown)."""
        if not (math.isfinite(self.configured) and math.isfinite(self.observed)):
            return math.nan
        return self.observed / self.configured - 1.0


class GearboxLearner:
    """
    Learn the overall ratio of each engaged gear from Estimates (see the module docstring).

    ``update(estimate)`` per Estimate; :meth:`ratios_in_use` is what the advisor advises from:
    the configured overall ratios, or the observed ones once the gearbox disagrees.
    """

    def __init__(self, vehicle: 'Vehicle', tolerance_fraction: float, min_samples: int,
                 min_speed_mps: float) -> None:
        self.vehicle = vehicle
        self.tolerance_fraction = tolerance_fraction
        self.min_samples = min_samples
        self.min_speed_mps = min_speed_mps
        self.configured = {g: vehicle.gear_ratio(g) * vehicle.final_drive_ratio
                           for g in range(1, vehicle.gear_count + 1)}
        self._samples: dict[int, deque[float]] = {}
        self._counts: dict[int, int] = {}
        self._median: dict[int, float] = {}
        self._state: Optional[tuple[dict[int, float], list[GearRatio], list[GearRatio]]] = None
        self._min_rpm = 0.5 * vehicle.engine_idle_rpm
        self._max_rpm = 1.5 * vehicle.engine_max_rpm

    def sample_ratio(self, estimate: 'Estimate') -> Optional[float]:
        """Return the overall ratio this Estimate shows (SPN 190 over SPN 84), or None."""
        e = estimate
        rpm, v = e.engine_speed_rpm, e.speed_mps
        if e.gear is None or not math.isfinite(rpm) or not math.isfinite(v) or \
                v < self.min_speed_mps or not self._min_rpm <= rpm <= self._max_rpm:
            return None
        wheel_rad_s = v / self.vehicle.tyre_rolling_radius_m
        return rpm * 2.0 * math.pi / 60.0 / wheel_rad_s

    def update(self, estimate: 'Estimate') -> None:
        """Add the Estimate's sample (if it has one) to its gear's window."""
        ratio = self.sample_ratio(estimate)
        if ratio is None:
            return
        gear = int(estimate.gear)  # type: ignore[arg-type]  # not None: sample_ratio checked
        window = self._samples.get(gear)
        if window is None:
            window = self._samples[gear] = deque(maxlen=WINDOW)
        window.append(ratio)
        count = self._counts[gear] = self._counts.get(gear, 0) + 1
        if count % REFRESH == 0 or count == self.min_samples:
            self._median.pop(gear, None)  # the median moves slowly: refresh it now and then
            self._state = None

    def observed(self) -> dict[int, float]:
        """Return ``{gear: observed overall ratio}`` of the learned gears."""
        return dict(self._learned()[0])

    def gears(self) -> list[GearRatio]:
        """Return every configured or learned gear with its configured and observed ratio."""
        return list(self._learned()[1])

    def mismatches(self) -> list[GearRatio]:
        """Return the learned gears that disagree with the configured gearbox."""
        return list(self._learned()[2])

    @property
    def disagrees(self) -> bool:
        """Return True when a learned gear disagrees with the configured gearbox."""
        return bool(self._learned()[2])

    def _learned(self) -> tuple[dict[int, float], list[GearRatio], list[GearRatio]]:
        """Return ``(observed, gears, mismatches)``, cached until a median is refreshed."""
        if self._state is not None:
            return self._state
        observed = {}
        for gear, window in sorted(self._samples.items()):
            if self._counts[gear] < self.min_samples:
                continue
            m = self._median.get(gear)
            if m is None:
                ordered = sorted(window)
                n = len(ordered)
                m = ordered[n // 2] if n % 2 else 0.5 * (ordered[n // 2 - 1] + ordered[n // 2])
                self._median[gear] = m
            observed[gear] = m
        numbers = sorted(set(self.configured) | set(observed))
        gears = [GearRatio(g, self.configured.get(g, math.nan), observed.get(g, math.nan),
                           self._counts.get(g, 0)) for g in numbers]
        mismatches = [g for g in gears if math.isfinite(g.observed) and (
            not math.isfinite(g.configured) or abs(g.deviation) > self.tolerance_fraction)]
        self._state = (observed, gears, mismatches)
        return self._state

    def ratios_in_use(self) -> dict[int, float]:
        """Return ``{gear: overall ratio}`` to advise from: configured, or observed on mismatch."""
        return self.observed() if self.disagrees else dict(self.configured)

    def describe(self) -> str:
        """Return the observed ratios for a diagnostic message, e.g. ``'3: 40.1 (cfg 36.9)'``."""
        parts = []
        for g in self.gears():
            if not math.isfinite(g.observed):
                continue
            cfg = f'{g.configured:.2f}' if math.isfinite(g.configured) else 'none'
            parts.append(f'{g.gear}: {g.observed:.2f} (configured {cfg})')
        return ', '.join(parts)
