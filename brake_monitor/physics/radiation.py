# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The paper's drum model with a radiation loss (``thermal_model: paper_radiation``, issue 9).

Eq. 7-11 with the Stefan-Boltzmann law added to the convection of Eq. 9::

    m_d c_d dT/dt = eta P - h(V) A (T - T_inf) - eps sigma A_r (T^4 - T_inf^4)

(temperatures in K inside the T^4 term; sigma = 5.670374419e-8 W/(m^2 K^4), CODATA 2018, exact
since the 2019 SI). ``eps`` is ``radiation.emissivity`` (oxidised cast iron 0.6-0.8), the
radiating area ``A_r = radiation.area_fraction * A`` (the part of the drum's outer surface that
sees the open air rather than the wheel and the hub).

The DrumThermalModel interface is first order and linear, dT/dt = a (T_ss - T). The radiation
loss is written exactly as a radiative conductance in that form::

    eps sigma A_r (T^4 - T_inf^4) = h_r(T) A_r (T - T_inf),
    h_r(T) = eps sigma (T^2 + T_inf^2)(T + T_inf)

and ``h_r`` is evaluated at the temperature the step starts from (``temp_c``; the ambient when
it is not given: the small-signal ``4 eps sigma T_inf^3``) and held over the step, as the
other inputs are. Over the 0.1-1 s steps of the filter and of ``calibrate`` the change of h_r
within a step is below 1 %. The filter's Jacobian uses the same secant conductance (the
tangent ``4 eps sigma T^3`` is at most 4/(1 + ...) larger): a slightly slower decay of
a temperature error than the tangent, i.e. a conservative covariance.
"""

from __future__ import annotations

from typing import Optional, TYPE_CHECKING, Union

from brake_monitor.errors import ConfigError
from brake_monitor.physics.drum_model import _as_groups, DrumSelection, PaperDrumModel, \
    scalar_or_array
from brake_monitor.physics.resistances import FloatOrArray
import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:
    from brake_monitor.settings.model import Config, Drums, ThermalCalibration

#: Stefan-Boltzmann constant (W/(m^2 K^4)), CODATA 2018 (exact in the 2019 SI).
STEFAN_BOLTZMANN = 5.670374419e-8
#: 0 deg C in K.
ZERO_C_K = 273.15


def radiative_coefficient_w_per_m2k(temp_c: ArrayLike, ambient_c: ArrayLike,
                                    emissivity: ArrayLike) -> FloatOrArray:
    """Return h_r = eps sigma (T^2 + T_inf^2)(T + T_inf) (W/(m^2 K)), temperatures in K."""
    t = np.asarray(temp_c, dtype=float) + ZERO_C_K
    ta = np.asarray(ambient_c, dtype=float) + ZERO_C_K
    return scalar_or_array(np.asarray(emissivity, dtype=float) * STEFAN_BOLTZMANN
                           * (t * t + ta * ta) * (t + ta))


def radiated_power_w(temp_c: ArrayLike, ambient_c: ArrayLike, emissivity: ArrayLike,
                     area_m2: ArrayLike) -> FloatOrArray:
    """Return the Stefan-Boltzmann loss eps sigma A_r (T^4 - T_inf^4) of a surface (W)."""
    t = np.asarray(temp_c, dtype=float) + ZERO_C_K
    ta = np.asarray(ambient_c, dtype=float) + ZERO_C_K
    return scalar_or_array(np.asarray(emissivity, dtype=float) * STEFAN_BOLTZMANN
                           * np.asarray(area_m2, dtype=float) * (t ** 4 - ta ** 4))


class RadiationDrumModel(PaperDrumModel):
    """
    Eq. 7-11 plus radiation: m c dT/dt = eta P - h A (T - T_inf) - eps sigma A_r (T^4 - T_inf^4).

    ``calibration``: a Config (``thermal``, ``drums`` and ``radiation.*`` of its params);
    ``emissivity``/``area_fraction`` override those (calibrate's trial values).
    """

    #: The coefficients depend on the drum temperature (``temp_c`` of rate_coefficients).
    temperature_dependent = True

    def __init__(self, calibration: Union[Config, ThermalCalibration],
                 drums: Optional[Drums] = None, emissivity: Optional[float] = None,
                 area_fraction: Optional[float] = None) -> None:
        super().__init__(calibration, drums)
        params = getattr(calibration, 'params', {}) or {}
        eps = params.get('radiation.emissivity') if emissivity is None else emissivity
        frac = params.get('radiation.area_fraction') if area_fraction is None else area_fraction
        if eps is None or frac is None:
            raise ConfigError('radiation', 'paper_radiation needs radiation.emissivity and '
                              'radiation.area_fraction (config/calibration.yaml)')
        self.emissivity = float(eps)
        self.area_fraction = float(frac)

    def radiating_area_m2(self, group: DrumSelection = None) -> FloatOrArray:
        """Return A_r = area_fraction * A of one drum (m^2)."""
        _, _, area = _as_groups(group, self.drums)
        return scalar_or_array(self.area_fraction * np.asarray(area, dtype=float))

    def radiative_conductance_w_per_k(self, temp_c: Optional[ArrayLike], ambient_c: ArrayLike,
                                      group: DrumSelection = None) -> FloatOrArray:
        """Return h_r(T) A_r of one drum (W/K) at ``temp_c`` (None: at the ambient)."""
        at = ambient_c if temp_c is None else temp_c
        return scalar_or_array(radiative_coefficient_w_per_m2k(at, ambient_c, self.emissivity)
                               * self.radiating_area_m2(group))

    def radiated_power_w(self, temp_c: ArrayLike, ambient_c: ArrayLike,
                         group: DrumSelection = None) -> FloatOrArray:
        """Return the radiation loss of one drum at ``temp_c`` (W)."""
        return radiated_power_w(temp_c, ambient_c, self.emissivity, self.radiating_area_m2(group))

    def total_conductance_w_per_k(self, speed_mps: ArrayLike, ambient_c: ArrayLike,
                                  group: DrumSelection = None,
                                  temp_c: Optional[ArrayLike] = None) -> FloatOrArray:
        """Return h A + h_r A_r of one drum (W/K): convection (Eq. 10) and radiation."""
        return scalar_or_array(self.conductance_w_per_k(speed_mps, group)
                               + self.radiative_conductance_w_per_k(temp_c, ambient_c, group))

    # -- the first-order form's hooks: a subclass (two_node) changes L and C, not the form ----
    def first_order_conductance_w_per_k(self, speed_mps: ArrayLike, ambient_c: ArrayLike,
                                        group: DrumSelection = None,
                                        temp_c: Optional[ArrayLike] = None) -> FloatOrArray:
        """Return L of the first-order form a = L / C, T_ss = T_inf + eta P / L: h A + h_r A_r."""
        return self.total_conductance_w_per_k(speed_mps, ambient_c, group, temp_c)

    def first_order_capacity_j_per_k(self, temp_c: Optional[ArrayLike] = None,
                                     group: DrumSelection = None) -> FloatOrArray:
        """Return C of the first-order form (J/K): m c of Eq. 8, whatever ``temp_c``."""
        return self.heat_capacity_j_per_k(group)

    def rate_coefficients(self, brake_power_w: ArrayLike, speed_mps: ArrayLike,
                          ambient_c: ArrayLike, group: DrumSelection = None,
                          temp_c: Optional[ArrayLike] = None
                          ) -> tuple[FloatOrArray, FloatOrArray]:
        """Return ``(a, T_ss)`` of Eq. 11: a = L / C, T_ss = T_inf + eta P / L (the two hooks)."""
        conductance = np.asarray(self.first_order_conductance_w_per_k(speed_mps, ambient_c,
                                                                      group, temp_c))
        a = conductance / np.asarray(self.first_order_capacity_j_per_k(temp_c, group))
        t_ss = (np.asarray(ambient_c, dtype=float)
                + self.heat_fraction * np.asarray(brake_power_w, dtype=float) / conductance)
        return scalar_or_array(a), scalar_or_array(t_ss)

    def power_gain_k_per_w(self, speed_mps: ArrayLike, group: DrumSelection = None,
                           ambient_c: ArrayLike = 20.0,
                           temp_c: Optional[ArrayLike] = None) -> FloatOrArray:
        """Return dT_ss/dP = eta / L (K/W) at ``temp_c`` (None: the ambient)."""
        return scalar_or_array(self.heat_fraction / np.asarray(
            self.first_order_conductance_w_per_k(speed_mps, ambient_c, group, temp_c)))

    def temperature_rate(self, temp_c: ArrayLike, brake_power_w: ArrayLike,
                         speed_mps: ArrayLike, ambient_c: ArrayLike,
                         group: DrumSelection = None) -> FloatOrArray:
        """Return dT/dt (K/s) = (eta P - h A (T - T_inf) - eps sigma A_r (T^4 - T_inf^4)) / m c."""
        t = np.asarray(temp_c, dtype=float)
        cap = np.asarray(self.heat_capacity_j_per_k(group))
        loss = (np.asarray(self.conductance_w_per_k(speed_mps, group))
                * (t - np.asarray(ambient_c, dtype=float))
                + np.asarray(self.radiated_power_w(t, ambient_c, group)))
        return scalar_or_array((self.heat_fraction * np.asarray(brake_power_w, dtype=float)
                                - loss) / cap)

    def step(self, temp_c: ArrayLike, brake_power_w: ArrayLike, speed_mps: ArrayLike,
             ambient_c: ArrayLike, dt_s: ArrayLike,
             group: DrumSelection = None) -> FloatOrArray:
        """Return the temperature after ``dt_s``: Eq. 11 form with h_r at the start of the step."""
        f, u = self.transition(brake_power_w, speed_mps, ambient_c, dt_s, group, temp_c)
        return scalar_or_array(np.asarray(f) * np.asarray(temp_c, dtype=float) + u)

    def transition(self, brake_power_w: ArrayLike, speed_mps: ArrayLike, ambient_c: ArrayLike,
                   dt_s: ArrayLike, group: DrumSelection = None,
                   temp_c: Optional[ArrayLike] = None) -> tuple[FloatOrArray, FloatOrArray]:
        """Return ``(F, u)`` of a step, h_r at ``temp_c`` (None: the ambient) held over it."""
        a, t_ss = self.rate_coefficients(brake_power_w, speed_mps, ambient_c, group, temp_c)
        f = np.exp(-np.asarray(a) * np.asarray(dt_s, dtype=float))
        return scalar_or_array(f), scalar_or_array((1.0 - f) * np.asarray(t_ss))
