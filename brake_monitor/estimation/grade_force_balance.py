# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Windows of service-brake-free driving for the force-balance grade measurement (issue 9).

The longitudinal balance (../shared/models/grade_and_mass.md, paper Eq. 2-5 and 14)::

    delta m dv/dt = F_drive - F_engine_brake - F_retarder - F_service - F_roll - F_air
                    - m g sin(theta)

is useless while the service brakes act (their force is unknown). A window is used only where
``F_service = 0`` is known: every brake switch received says off (CCVS SPN 597, EBC1 SPN 1121,
EBC5 SPN 2919), the pedal (SPN 521) reads 0 or is absent, the clutch (SPN 598) is closed, the
gear is known and was not changed within ``grade.force_balance.settle_s``, the speed is at
least ``min_speed_mps``, the engine torque is known (fuel cut: the engine-brake composition of
:mod:`brake_monitor.physics.engine_torque`; fuel on: EEC1 SPN 513), and the brake switches
are not distrusted by the estimator. Over a window of ``period_s`` the acceleration is the
speed difference (an unbiased derivative, no lag against the averaged forces), the forces are
averaged over the same steps, and the variance comes from the input sigmas: torque and
retarder (persistent, not averaged down), resistances, and the acceleration from the speed
noise ``sqrt(2) sigma_v / T``. The grade filter (:meth:`~brake_monitor.estimation.grade.
GradeEstimator.update_force_balance`) applies it with the mass state.

With the pedal applied (issue 9, :mod:`brake_monitor.estimation.service_brake`) a step is
usable too when the pedal's force is known up to the brake law (``pedal_known``: the pedal
received and pushed out, the switches trusted, clutch closed, no shift): its
``pedal_force_n`` (the prior gain K0 x the lagged pedal) and ``pedal_offset_n`` (K0) are
averaged like the other forces, and the
window's variance gets the pedal law's white part ``pedal_var_n2``; the grade filter applies
``kappa`` to it. ``counters['brake_windows']`` counts the windows with the pedal applied.
"""

import math
from typing import NamedTuple, Optional

from brake_monitor.estimation.grade import GradeFilterParams


class BalanceStep(NamedTuple):
    """One estimator step's force-balance inputs (SI)."""

    time_s: float
    speed_mps: float
    wheel_force_n: float  # drive - engine braking - retarder, at the wheels
    wheel_force_var_n2: float  # their variance from the torque sigmas
    air_force_n: float
    rolling_coefficient: float  # f(v), Eq. 4
    resistance_var_n2: float
    service_free: bool  # the service-brake force is known to be zero
    gear: Optional[int]
    pedal_known: bool = False  # the force is K0 (kappa u - omega) (service_brake.py)
    pedal_force_n: float = 0.0  # K0 u (N): u the lagged pedal, pushed out
    pedal_offset_n: float = 0.0  # K0 (N) when pushed out, else 0
    pedal_var_n2: float = 0.0  # the pedal law's white error and quantisation (N^2)


class ForceBalanceSample(NamedTuple):
    """One window: what :meth:`GradeEstimator.update_force_balance` takes."""

    time_s: float
    wheel_minus_air_n: float
    accel_mps2: float
    rolling_coefficient: float
    variance_n2: float
    pedal_force_n: float = 0.0  # mean K0 u over the window (0: no service braking)
    pedal_offset_n: float = 0.0  # mean K0 I (I: pushed out)


class ForceBalanceWindow:
    """Collect :class:`BalanceStep` s into :class:`ForceBalanceSample` s (see the module)."""

    def __init__(self, params: GradeFilterParams) -> None:
        self.params = params
        self._steps: list[BalanceStep] = []
        self._blocked_until = -math.inf
        self._gear: Optional[int] = None
        self.counters = {'windows': 0, 'blocked_steps': 0, 'brake_windows': 0}

    def reset(self, until_s: float = -math.inf) -> None:
        """Drop the window in progress; no new window starts before ``until_s``."""
        self._steps = []
        self._blocked_until = max(self._blocked_until, until_s)

    def _usable(self, step: BalanceStep) -> bool:
        p = self.params
        return ((step.service_free or step.pedal_known) and step.gear is not None
                and step.speed_mps >= p.force_balance_min_speed_mps
                and math.isfinite(step.wheel_force_n) and math.isfinite(step.air_force_n))

    def push(self, step: BalanceStep, mass_kg: float) -> Optional[ForceBalanceSample]:
        """Add one step; return the sample of a window it completes (else None)."""
        p = self.params
        if not p.use_force_balance:
            return None
        if not self._usable(step) or step.gear != self._gear:
            self._gear = step.gear
            self.counters['blocked_steps'] += 1
            self.reset(step.time_s + p.force_balance_settle_s)
            return None
        if step.time_s < self._blocked_until:
            return None
        steps = self._steps
        if steps and step.time_s <= steps[-1].time_s:
            return None
        steps.append(step)
        duration = step.time_s - steps[0].time_s
        if duration < p.force_balance_period_s - 1e-6:
            return None
        sample = self._sample(steps, duration, mass_kg)
        self._steps = [step]  # the next window starts where this one ended
        if sample is None:
            return None
        self.counters['windows'] += 1
        if sample.pedal_force_n > 0.0:
            self.counters['brake_windows'] += 1
        return sample

    def _sample(self, steps: list[BalanceStep], duration: float,
                mass_kg: float) -> Optional[ForceBalanceSample]:
        p = self.params
        accel = (steps[-1].speed_mps - steps[0].speed_mps) / duration
        if abs(accel) > p.force_balance_max_accel_mps2:
            return None
        used = steps[1:]  # forces over (start, end]: held over each step
        n = len(used)
        force = sum(s.wheel_force_n for s in used) / n
        air = sum(s.air_force_n for s in used) / n
        f = sum(s.rolling_coefficient for s in used) / n
        # torque errors persist over the window (not averaged down); resistances alike
        var = (sum(s.wheel_force_var_n2 for s in used) / n
               + sum(s.resistance_var_n2 for s in used) / n
               + (p.rotating_mass_factor * mass_kg * math.sqrt(2.0)
                  * p.force_balance_speed_std_mps / duration) ** 2)
        pedal = sum(s.pedal_force_n for s in used) / n
        offset = sum(s.pedal_offset_n for s in used) / n
        var += sum(s.pedal_var_n2 for s in used) / n
        return ForceBalanceSample(steps[-1].time_s, force - air, accel, f, var, pedal, offset)
