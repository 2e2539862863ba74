# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The independent truth's road loads: its own rolling-resistance and aerodynamic-drag laws.

Not the package's Eq. 3-5 (:mod:`brake_monitor.physics.resistances`):

- rolling: ``f = (c0 + c2 V^2) (1 + k_cold exp(-t / tau))`` (V in km/h), the quadratic speed
  term of truck-tyre drum tests (SAE J2452 form) and tyres that start below their running
  temperature; ``F_roll = f m g cos(theta)``;
- air: ``F_air = 1/2 rho C_d(psi) A v_air^2`` in the truck's axis, with the wind: the air speed
  ``v_air`` is the vector sum of the truck's speed and a wind (mean speed, seeded direction,
  Gauss-Markov gusts) blowing over the road's bearing, and the drag coefficient rises with the
  yaw angle ``psi`` of the air flow, ``C_d(psi) = C_d0 (1 + k_yaw psi^2)`` (tractor-semitrailers:
  +20-40 % at 10 deg yaw).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Optional

import numpy as np


@dataclass(frozen=True)
class RoadLoadLaw:
    """Road-load law of the independent truth (chosen; typical of a modern truck on new tyres)."""

    rolling_c0: float = 0.0058
    rolling_c2_per_kmh2: float = 4.0e-7
    cold_tyre_extra: float = 0.06
    tyre_warmup_tau_s: float = 900.0
    drag_area_factor: float = 1.0        # x vehicle.drag_coefficient x vehicle.frontal_area_m2
    yaw_drag_per_rad2: float = 6.0
    wind_speed_mps: float = 3.0
    wind_from_deg: Optional[float] = None  # None: drawn from the seed
    gust_sigma_mps: float = 1.0
    gust_tau_s: float = 20.0


class Wind:
    """A mean wind from a fixed direction plus Gauss-Markov gusts, stepped with the truck."""

    def __init__(self, law: RoadLoadLaw, rng: np.random.Generator) -> None:
        self.law = law
        self.rng = rng
        self.from_rad = math.radians(law.wind_from_deg if law.wind_from_deg is not None
                                     else float(rng.uniform(0.0, 360.0)))
        self.gust = law.gust_sigma_mps * float(rng.standard_normal())

    def step(self, dt_s: float) -> float:
        """Advance the gusts by ``dt_s``; return the wind speed now (m/s, >= 0)."""
        law = self.law
        if law.gust_sigma_mps > 0.0:
            a = math.exp(-dt_s / law.gust_tau_s)
            self.gust = a * self.gust + law.gust_sigma_mps * math.sqrt(1.0 - a * a) * float(
                self.rng.standard_normal())
        return max(law.wind_speed_mps + self.gust, 0.0)

    def components(self, speed_mps: float, bearing_rad: float) -> tuple[float, float]:
        """Return (head wind, cross wind) of wind speed ``speed_mps`` on ``bearing_rad`` (m/s)."""
        rel = bearing_rad - self.from_rad  # wind from straight ahead: rel = 0, head wind
        return speed_mps * math.cos(rel), speed_mps * math.sin(rel)


def rolling_coefficient(law: RoadLoadLaw, speed_mps: float, t_s: float) -> float:
    """Return the rolling-resistance coefficient f (quadratic in km/h, warm-up factor)."""
    v_kmh = abs(speed_mps) * 3.6
    warm = 1.0 + law.cold_tyre_extra * math.exp(-t_s / law.tyre_warmup_tau_s)
    return (law.rolling_c0 + law.rolling_c2_per_kmh2 * v_kmh * v_kmh) * warm


def air_force_n(law: RoadLoadLaw, drag_area_m2: float, air_density: float, speed_mps: float,
                head_wind_mps: float, cross_wind_mps: float) -> tuple[float, float]:
    """
    Return (air force along the truck N, yaw angle rad) with the wind.

    ``u = v + head wind`` along the truck, ``w = cross wind`` across it; ``psi = atan2(w, u)``,
    ``F = 1/2 rho C_d A (1 + k psi^2) (u^2 + w^2)`` along the truck's axis, against ``u``
    (C_d(psi) is the body-axis coefficient of yaw-sweep wind-tunnel tests).
    """
    u = speed_mps + head_wind_mps
    w = cross_wind_mps
    if u == 0.0 and w == 0.0:
        return 0.0, 0.0
    psi = math.atan2(abs(w), abs(u))
    cd_a = drag_area_m2 * law.drag_area_factor * (1.0 + law.yaw_drag_per_rad2 * psi * psi)
    force = 0.5 * air_density * cd_a * (u * u + w * w)
    return math.copysign(force, u), psi
