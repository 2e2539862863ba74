# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Lining friction of the independent truth's drums: fade with temperature, a speed dependence.

A drum brake's tyre force is ``chamber force x lever x brake factor x mu / radius``; its gain
therefore follows the lining friction mu, which falls as the lining gets hot (fade) and a
little with sliding speed. The truth's ``_BrakeChamber`` force is its cold gain times
:meth:`LiningFriction.factor`, per drum, so the brake gain the estimator learns (issue 9,
``service_brake.*``) varies over a descent as on a real truck.

Temperature (the fade law), per drum: ``mu / mu_normal = 1`` up to ``fade_start_c``
(150 degC), falling linearly by ``fade_fraction`` (15 %, per drum +- ``fade_spread``) at
``fade_end_c`` (350 degC) and on at the same slope, not below ``floor_fraction``.
Source: SAE J866 (Friction Coefficient Identification for Brake Linings, 2019) codes a lining
by its SAE J661 "normal" friction (mean of 93, 121, 149 and 204 degC on the second fade curve)
and its "hot" friction (fade and recovery points up to ~343 degC) in letters of 0.10 of mu (E
0.25-0.35, F 0.35-0.45); heavy-duty drum linings are typically coded FF or FE, i.e. a hot
friction 0-25 % below the normal one. With ``mu_normal`` = 0.42 the law is an FF lining
(normal 0.42, hot 0.39; 0.357 at 350 degC: -15 %). Day, Braking of Road Vehicles
(Butterworth-Heinemann 2014, ch. 3) describes the same fall of mu above ~200 degC for
resin-bonded linings.

Speed: ``1 - speed_slope_per_mps (v - reference_speed_mps)``, clipped to
``speed_factor_range``: mu falls slightly with sliding speed (Limpert, Brake Design and
Safety, 3rd ed., SAE 2011, ch. 3: some per cent over the speed range of a test).
The ``paper`` truth has no lining law: its gains are constant, as before.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Floats = NDArray[np.float64]


@dataclass(frozen=True)
class LiningFriction:
    """The fade and speed law of the linings (see the module docstring; chosen, cited)."""

    mu_normal: float = 0.42               # SAE J866 code F (0.35-0.45), the cold gain's mu
    fade_start_c: float = 150.0
    fade_end_c: float = 350.0
    fade_fraction: float = 0.15           # mu falls 15 % from 150 to 350 degC (FF lining)
    fade_spread: float = 0.2              # relative sd of each drum's fade (its own lining)
    floor_fraction: float = 0.6
    reference_speed_mps: float = 11.1     # 40 km/h
    speed_slope_per_mps: float = 0.003    # -0.3 % per m/s of speed above the reference
    speed_factor_range: tuple[float, float] = (0.92, 1.04)

    def draw_fade(self, n: int, rng: np.random.Generator) -> Floats:
        """Return each drum's fade fraction at ``fade_end_c`` (>= 0)."""
        return np.maximum(self.fade_fraction * (
            1.0 + self.fade_spread * np.clip(rng.standard_normal(n), -2.5, 2.5)), 0.0)

    def temperature_factor(self, temp_c: Floats, fade: Floats) -> Floats:
        """Return ``mu(T) / mu_normal`` of each drum at ``temp_c`` with its ``fade``."""
        span = self.fade_end_c - self.fade_start_c
        over = np.maximum(np.asarray(temp_c, dtype=float) - self.fade_start_c, 0.0) / span
        return np.maximum(1.0 - fade * over, self.floor_fraction)

    def speed_factor(self, speed_mps: float) -> float:
        """Return ``mu(v) / mu(v_ref)`` at sliding (vehicle) speed ``speed_mps``."""
        lo, hi = self.speed_factor_range
        f = 1.0 - self.speed_slope_per_mps * (abs(speed_mps) - self.reference_speed_mps)
        return min(max(f, lo), hi)

    def factor(self, temp_c: Floats, speed_mps: float, fade: Floats) -> Floats:
        """Return each drum's brake-gain factor ``mu(T, v) / mu_normal`` (cold gain = 1)."""
        return self.temperature_factor(temp_c, fade) * self.speed_factor(speed_mps)
