# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Vehicle mass: the gross combination weight CVW when plausible, else estimated online.

The mass is the state ``r = m / m_prior`` of the grade filter (:mod:`brake_monitor.estimation.
grade`): its prior is ``vehicle.mass_kg`` with ``drum.mass_std_fraction``; the force balance
(:mod:`brake_monitor.estimation.grade_force_balance`) refines it in driving phases with
excitation (Vahidi et al. 2005; Fathy et al. 2008: only suitable phases); CVW SPN 1760, an EBS
estimate, is a direct measurement with ``grade.mass_cvw_std_fraction`` when it lies in
``grade.mass_cvw_range`` x ``vehicle.mass_kg``. A CVW value equal (within its std) to the one
applied last is not applied again: its error persists, repeating it would not average it out.
:func:`mass_source` says which of the three the estimate is.
"""

import math
from typing import Optional

from brake_monitor.estimation.grade import GradeEstimator, GradeFilterParams

#: Where the mass estimate comes from (index = numeric code in the Estimate).
MASS_SOURCES = ('prior', 'cvw', 'estimated')
#: The force balance has "estimated" the mass once its std is below this part of the prior's.
ESTIMATED_STD_RATIO = 0.7


def mass_source(grade: GradeEstimator) -> str:
    """Return ``cvw``, ``estimated`` (force balance) or ``prior`` (still the configured mass)."""
    if grade.mass_measured:
        return 'cvw'
    prior_std = grade.mass_prior_std_fraction * grade.mass_prior_kg
    if grade.mass_std_kg < ESTIMATED_STD_RATIO * prior_std:
        return 'estimated'
    return 'prior'


def mass_source_label(code: float) -> str:
    """Return the label of a numeric mass-source code ('' when unknown)."""
    if code != code or not 0 <= code < len(MASS_SOURCES):
        return ''
    return MASS_SOURCES[int(code)]


class CvwMass:
    """Decide which CVW (SPN 1760) weights update the mass state; count the others."""

    def __init__(self, params: GradeFilterParams, vehicle_mass_kg: float) -> None:
        self.params = params
        self.vehicle_mass_kg = vehicle_mass_kg
        self._applied: Optional[float] = None
        self.counters = {'cvw_applied': 0, 'cvw_repeated': 0, 'cvw_implausible': 0}

    def plausible(self, weight_kg: float) -> bool:
        """Return True when ``weight_kg`` lies in ``grade.mass_cvw_range`` x vehicle.mass_kg."""
        lo, hi = self.params.mass_cvw_range
        return (math.isfinite(weight_kg)
                and lo * self.vehicle_mass_kg <= weight_kg <= hi * self.vehicle_mass_kg)

    def apply(self, weight_kg: float, grade: GradeEstimator) -> bool:
        """Apply a CVW weight to ``grade``'s mass state if plausible and new; True if applied."""
        p = self.params
        if not p.use_cvw:
            return False
        if not self.plausible(weight_kg):
            self.counters['cvw_implausible'] += 1
            return False
        std = p.mass_cvw_std_fraction * weight_kg
        if self._applied is not None and abs(weight_kg - self._applied) <= std:
            self.counters['cvw_repeated'] += 1
            return False
        if not grade.update_mass(weight_kg, std):
            self.counters['cvw_implausible'] += 1
            return False
        self._applied = weight_kg
        self.counters['cvw_applied'] += 1
        return True
