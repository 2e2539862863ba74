# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Cooling of a standing truck's drums: natural convection and radiation (issue 9).

*The paper's*: Eq. 10, ``h = h0 + h1 V exp(-decay V)``, is a forced-convection fit of a
moving truck; at V = 0 it leaves the constant ``h0`` = 5.224 W/(m^2 K) and no radiation
(the paper model has none). It stays as it is while the truck drives.

*Added here* for the truck at standstill (speed below ``parked_cooling.max_speed_mps``: a
stop in a bag, and the time off a drum state file is propagated over,
:meth:`~brake_monitor.estimation.drums.DrumEstimator.restore`):

- natural convection from a horizontal cylinder of the drum's outer diameter D
  (``parked_cooling.drum_diameter_m``), Churchill & Chu (1975) as Incropera, DeWitt, Bergman &
  Lavine, *Fundamentals of Heat and Mass Transfer*, 6th ed., Eq. 9.34 (Ra_D <= 1e12)::

      Nu_D = {0.60 + 0.387 Ra_D^(1/6) / [1 + (0.559 / Pr)^(9/16)]^(8/27)}^2,
      Ra_D = g beta (T_s - T_inf) D^3 / (nu alpha),  beta = 1 / T_film,  h = Nu_D k / D

  with the air's nu, k and Pr at the film temperature (T_s + T_inf) / 2 from Incropera
  Table A.4 (air at 1 atm, :data:`AIR_TABLE_A4`), linear between its rows;
- radiation eps sigma A_r (T^4 - T_inf^4) (:mod:`~brake_monitor.physics.radiation`,
  ``radiation.emissivity`` 0.7: oxidised cast iron, 0.64-0.78 at 200-600 degC in Hottel's
  table, McAdams *Heat Transmission* 3rd ed. Table of normal total emissivities; A_r =
  ``radiation.area_fraction`` x A), added *only* for a model that has no radiation of its
  own (``paper``, ``gsrs``). ``paper_radiation`` and ``two_node`` already radiate with the same
  two parameters: at standstill only their Eq. 10 h0 A is replaced by the natural convection
  h_nc(T) A -- nothing is counted twice.

The filter applies it as a factor on the model's own standstill loss to the air,
:func:`parked_cooling_scale` = L_parked / L_model (per group, at the step's start temperature,
held over the step as h_r is), so that every model's form (first order, two-node) is kept.
For ``two_node`` the factor scales the losses to the air of both nodes (the hub's natural
convection is of the same kind); the flange conductance is not scaled. ``gsrs`` has no
Eq. 10: its whole standstill loss is replaced.

Its own sigma: ``parked_cooling.std_fraction`` (relative error of the parked cooling rate,
persistent over a stop): the correlation's own scatter (Churchill & Chu: about +-10-20 %),
the wheel and the hub around the drum, the wind of a parking place.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping, Optional

from brake_monitor.physics.radiation import radiative_coefficient_w_per_m2k, ZERO_C_K
from brake_monitor.physics.resistances import FloatOrArray
import numpy as np
from numpy.typing import ArrayLike, NDArray

#: Standard gravity (m/s^2).
G0 = 9.80665
#: Incropera 6th ed. Table A.4, air at 1 atm: T (K), nu (1e-6 m^2/s), k (1e-3 W/(m K)), Pr.
AIR_TABLE_A4 = np.array([
    [250.0, 11.44, 22.3, 0.720],
    [300.0, 15.89, 26.3, 0.707],
    [350.0, 20.92, 30.0, 0.700],
    [400.0, 26.41, 33.8, 0.690],
    [450.0, 32.39, 37.3, 0.686],
    [500.0, 38.79, 40.7, 0.684],
    [550.0, 45.57, 43.9, 0.683],
    [600.0, 52.69, 46.9, 0.685],
    [700.0, 68.10, 52.4, 0.695],
])
#: The parameters (config/calibration.yaml ``parked_cooling:``).
PARKED_KEYS = ('parked_cooling.enabled', 'parked_cooling.max_speed_mps',
               'parked_cooling.drum_diameter_m', 'parked_cooling.std_fraction')


Floats = NDArray[np.float64]


def air_properties(film_k: ArrayLike) -> tuple[Floats, Floats, Floats]:
    """Return (nu m^2/s, k W/(m K), Pr) of air at 1 atm at ``film_k`` (Table A.4, linear)."""
    t = np.clip(np.asarray(film_k, dtype=float), AIR_TABLE_A4[0, 0], AIR_TABLE_A4[-1, 0])
    nu = np.interp(t, AIR_TABLE_A4[:, 0], AIR_TABLE_A4[:, 1]) * 1e-6
    k = np.interp(t, AIR_TABLE_A4[:, 0], AIR_TABLE_A4[:, 2]) * 1e-3
    pr = np.interp(t, AIR_TABLE_A4[:, 0], AIR_TABLE_A4[:, 3])
    return nu, k, pr


def rayleigh_number(temp_c: ArrayLike, ambient_c: ArrayLike, diameter_m: float) -> FloatOrArray:
    """Return Ra_D = g beta |T_s - T_inf| D^3 / (nu alpha), beta = 1 / T_film (Incropera 9.25)."""
    ts = np.asarray(temp_c, dtype=float) + ZERO_C_K
    ta = np.asarray(ambient_c, dtype=float) + ZERO_C_K
    film = 0.5 * (ts + ta)
    nu, _, pr = air_properties(film)
    alpha = nu / pr
    ra = G0 * np.abs(ts - ta) / film * diameter_m ** 3 / (nu * alpha)
    return float(ra) if np.ndim(ra) == 0 else ra


def natural_convection_w_per_m2k(temp_c: ArrayLike, ambient_c: ArrayLike,
                                 diameter_m: float) -> FloatOrArray:
    """Return h of a horizontal cylinder in still air (W/(m^2 K)), Churchill & Chu, Eq. 9.34."""
    ts = np.asarray(temp_c, dtype=float) + ZERO_C_K
    ta = np.asarray(ambient_c, dtype=float) + ZERO_C_K
    _, k, pr = air_properties(0.5 * (ts + ta))
    ra = np.asarray(rayleigh_number(temp_c, ambient_c, diameter_m))
    nu_d = (0.60 + 0.387 * ra ** (1.0 / 6.0)
            / (1.0 + (0.559 / pr) ** (9.0 / 16.0)) ** (8.0 / 27.0)) ** 2
    h = nu_d * k / diameter_m
    return float(h) if np.ndim(h) == 0 else h


@dataclass(frozen=True)
class ParkedCooling:
    """The parked-cooling settings (``parked_cooling.*``) and the radiation it may add."""

    enabled: bool = True
    max_speed_mps: float = 0.3
    drum_diameter_m: float = 0.45
    std_fraction: float = 0.25
    emissivity: float = 0.7
    area_fraction: float = 0.6

    @classmethod
    def from_params(cls, params: Optional[Mapping[str, Any]]) -> 'ParkedCooling':
        """Return the settings of a Config's params (absent keys: off, the class defaults)."""
        p = params or {}
        if p.get(PARKED_KEYS[0]) is None:
            return cls(enabled=False)
        return cls(enabled=bool(p[PARKED_KEYS[0]]), max_speed_mps=float(p[PARKED_KEYS[1]]),
                   drum_diameter_m=float(p[PARKED_KEYS[2]]),
                   std_fraction=float(p[PARKED_KEYS[3]]),
                   emissivity=float(p.get('radiation.emissivity', cls.emissivity)),
                   area_fraction=float(p.get('radiation.area_fraction', cls.area_fraction)))

    def applies(self, speed_mps: float) -> bool:
        """Return True when the truck stands (parked cooling replaces Eq. 10's h0)."""
        return self.enabled and abs(speed_mps) <= self.max_speed_mps

    def loss_w_per_k(self, temp_c: ArrayLike, ambient_c: float, area_m2: ArrayLike,
                     with_radiation: bool) -> NDArray[np.float64]:
        """Return the parked drum's loss to the air, (h_nc + [h_r A_r / A]) A (W/K)."""
        area = np.asarray(area_m2, dtype=float)
        h = np.asarray(natural_convection_w_per_m2k(temp_c, ambient_c, self.drum_diameter_m))
        loss = h * area
        if with_radiation:
            loss = loss + np.asarray(radiative_coefficient_w_per_m2k(
                temp_c, ambient_c, self.emissivity)) * self.area_fraction * area
        return np.asarray(loss, dtype=float)


def parked_cooling_scale(model: Any, parked: ParkedCooling, temps_c: ArrayLike,
                         ambient_c: float) -> NDArray[np.float64]:
    """
    Return L_parked / L_model per group of ``model``'s drums at standstill and ``temps_c``.

    L_model: the model's own standstill loss to the air (Eq. 10's h0 A, plus its radiation
    h_r A_r for paper_radiation / two_node); L_parked: the same with h0 A replaced by the
    natural convection h_nc(T) A, plus radiation only where the model has none.
    """
    temps = np.clip(np.nan_to_num(np.asarray(temps_c, dtype=float), nan=ambient_c),
                    -60.0, 1500.0)
    groups = model.drums.groups
    area = np.array([g.outer_area_m2 for g in groups])
    has_radiation = hasattr(model, 'radiative_conductance_w_per_k')
    if hasattr(model, 'conductance_w_per_k'):  # the Eq. 10 family
        convection = np.asarray(model.conductance_w_per_k(0.0), dtype=float) * np.ones_like(area)
        radiation = (np.asarray(model.radiative_conductance_w_per_k(temps, ambient_c),
                                dtype=float) if has_radiation else np.zeros_like(area))
    else:  # gsrs: its whole standstill loss is "convection"
        cap = np.array([g.heat_capacity_j_per_k for g in groups])
        a0, _ = model.rate_coefficients(np.zeros(len(groups)), 0.0, ambient_c)
        convection = np.asarray(a0, dtype=float) * cap
        radiation = np.zeros_like(area)
    own = convection + radiation
    parked_loss = parked.loss_w_per_k(temps, ambient_c, area, not has_radiation) + radiation
    return np.asarray(np.where(own > 0.0, parked_loss / np.where(own > 0.0, own, 1.0), 1.0),
                      dtype=float)
