# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Accuracy of the drum temperature and grade estimates against a bag's references.

The reference of a drum group is its truth (the simulator's ``truth/drum_temperature/<group>``,
the group mean) or the mean of its thermocouples (test rig); the estimate, stamped per output
step, is interpolated at the reference's times. Scores: mean absolute, RMS and maximum error
(K) and the share of reference samples within +- 2 sigma of the estimate (coverage; a
consistent filter covers about 95 %). Grade: RMS of estimate minus truth (fraction).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Optional

import numpy as np
from numpy.typing import NDArray

Floats = NDArray[np.float64]
Series = tuple[Floats, Floats]


@dataclass(frozen=True)
class DrumScore:
    """Errors of one group's estimate against its reference (K) and its +- 2 sigma coverage."""

    mae: float
    rmse: float
    max_abs: float
    coverage: float  # share of reference samples with |error| <= 2 sigma
    samples: int
    reference_peak_c: float


def group_mean(series: list[Series]) -> Optional[Series]:
    """
    Return the mean of several thermocouples of one group as one series.

    On the times of the sensor with the most readings; a sensor counts only within its own
    time span (no extrapolation). None for no readings.
    """
    series = [s for s in series if len(s[0])]
    if not series:
        return None
    times = max(series, key=lambda s: len(s[0]))[0]
    total = np.zeros(len(times))
    count = np.zeros(len(times))
    for t, v in series:
        inside = (times >= t[0]) & (times <= t[-1])
        total[inside] += np.interp(times[inside], t, v)
        count[inside] += 1
    ok = count > 0
    return times[ok], total[ok] / count[ok]


def drum_score(step_time_s: Floats, estimate_c: Floats, std_c: Floats,
               reference: Series, from_s: float = -math.inf) -> DrumScore:
    """
    Return the DrumScore of one group: estimate (at the steps) at the reference's times.

    Only reference samples within the steps and at or after ``from_s`` count.
    """
    times, values = reference
    inside = (times >= max(step_time_s[0], from_s)) & (times <= step_time_s[-1])
    times, values = times[inside], values[inside]
    if not len(times):
        return DrumScore(math.nan, math.nan, math.nan, math.nan, 0, math.nan)
    est = np.interp(times, step_time_s, estimate_c)
    std = np.interp(times, step_time_s, std_c)
    err = est - values
    return DrumScore(float(np.mean(np.abs(err))), float(np.sqrt(np.mean(err * err))),
                     float(np.max(np.abs(err))), float(np.mean(np.abs(err) <= 2.0 * std)),
                     len(err), float(np.max(values)))


def grade_rms(step_time_s: Floats, grade: Floats, truth: Series) -> float:
    """Return the RMS of the grade estimate minus the truth (fraction), at the truth's times."""
    times, values = truth
    inside = (times >= step_time_s[0]) & (times <= step_time_s[-1])
    if not inside.any():
        return math.nan
    est = np.interp(times[inside], step_time_s, grade)
    return float(np.sqrt(np.mean((est - values[inside]) ** 2)))
