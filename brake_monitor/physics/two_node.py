# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
A drum and its hub/wheel as two thermal nodes (``thermal_model: two_node``, issue 9).

The paper's drum (Eq. 7-11) with radiation (:mod:`~brake_monitor.physics.radiation`) and a
second node, the hub and wheel the drum is bolted to, per drum::

    C_d(T_d) dT_d/dt = eta P - h(V) A (T_d - T_inf) - eps sigma A_r (T_d^4 - T_inf^4)
                       - G (T_d - T_h)
    C_h      dT_h/dt = G (T_d - T_h) - k_h h(V) A (T_h - T_inf)

``h(V)`` is Eq. 10, ``A`` the drum's outer area (``drums.outer_area_m2``), ``G`` the flange
conductance (``two_node.conductance_w_per_k``), ``k_h`` the hub's convection factor on the
drum's h A (``two_node.hub_convection_factor``), ``C_h`` the hub/wheel heat capacity
(``two_node.hub_heat_capacity_j_per_k``); the drum's specific heat rises with temperature,
``c(T) = c_20 (1 + k (T - 20))`` (``two_node.heat_capacity_slope_per_k``; the hub's is held
constant: it stays below 150 deg C). With G = 0 and k = 0 the drum node is exactly
:class:`~brake_monitor.physics.radiation.RadiationDrumModel`, with eps = 0 too the paper's.

Discretisation: in rise coordinates ``x = (T_d - T_inf, T_h - T_inf)`` the step is the linear
system ``x' = M x + b`` with the radiative conductance h_r(T_d) A_r (secant, as in radiation.py)
and c(T_d) at the step's start temperature, held over the step like every other input. Its
exact solution is ``x1 = x_ss + expm(M dt) (x0 - x_ss)``: the 2 x 2 matrix exponential in
closed form (:func:`expm2`, real eigenvalues: a thermal network is symmetrisable), the steady
state ``theta_d = eta P / (K + G H / (G + H))``, ``theta_h = G theta_d / (G + H)``
(K = h A + h_r A_r, H = k_h h A) -- no inversion, the total loss K > 0 with Eq. 10's h0.

Through the first-order interface (DrumThermalModel.rate_coefficients, power_gain_k_per_w: the
advisor's predictions) the hub is the steady series path: the drum loses K + G H / (G + H),
its own capacity sets the rate. The filter (estimation/drums.py) and calibrate use the two
nodes (:meth:`TwoNodeDrumModel.transition_nodes`).
"""

from __future__ import annotations

from typing import Optional, TYPE_CHECKING, Union

from brake_monitor.errors import ConfigError
from brake_monitor.physics.drum_model import DrumSelection, scalar_or_array
from brake_monitor.physics.radiation import RadiationDrumModel
from brake_monitor.physics.resistances import FloatOrArray
import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    from brake_monitor.settings.model import Config, Drums, ThermalCalibration

Floats = NDArray[np.float64]

#: The two-node parameters (per drums.groups, except the slope) in Config.params.
TWO_NODE_KEYS = ('two_node.hub_heat_capacity_j_per_k', 'two_node.conductance_w_per_k',
                 'two_node.hub_convection_factor', 'two_node.heat_capacity_slope_per_k')
#: The drum's c(T) factor is kept within these (a clipped temperature cannot make it <= 0).
_CAPACITY_FACTOR_RANGE = (0.5, 2.0)


def expm2(m11: ArrayLike, m12: ArrayLike, m21: ArrayLike, m22: ArrayLike
          ) -> tuple[Floats, Floats, Floats, Floats]:
    """
    Return the entries (e11, e12, e21, e22) of expm([[m11, m12], [m21, m22]]), elementwise.

    Closed form for real eigenvalues l = m +- s (m = trace / 2, s^2 = ((m11 - m22) / 2)^2 +
    m12 m21 >= 0, which holds when m12 m21 >= 0 as in a thermal network):
    ``expm = (e^l1 + e^l2) / 2 I + (e^l1 - e^l2) / (2 s) (M - m I)``.
    """
    a, b, c, d = (np.asarray(v, dtype=float) for v in (m11, m12, m21, m22))
    m = 0.5 * (a + d)
    half = 0.5 * (a - d)
    s = np.sqrt(np.maximum(half * half + b * c, 0.0))
    e1 = np.exp(m + s)
    e2 = np.exp(m - s)
    cosh = 0.5 * (e1 + e2)
    small = s < 1e-9
    sinhc = np.where(small, np.exp(m), (e1 - e2) / (2.0 * np.where(small, 1.0, s)))
    return cosh + sinhc * half, sinhc * b, sinhc * c, cosh - sinhc * half


def series_conductance_w_per_k(g: ArrayLike, h: ArrayLike) -> Floats:
    """Return G H / (G + H), the flange G and the hub's loss H in series (W/K; 0 if both 0)."""
    g, h = (np.asarray(v, dtype=float) for v in (g, h))
    return np.where(g + h > 0.0, g * h / np.where(g + h > 0.0, g + h, 1.0), 0.0)


class TwoNodeDrumModel(RadiationDrumModel):
    """
    Drum + hub/wheel per drum: Eq. 7-11, radiation, flange conduction G, hub convection.

    ``calibration``: a Config (``thermal``, ``drums``, ``radiation.*`` and ``two_node.*`` of its
    params). Keyword overrides: calibrate's trial values (per group tuples).
    """

    #: The filter carries a hub state per group (estimation/drums.py).
    hub_node = True

    def __init__(self, calibration: Union[Config, ThermalCalibration],
                 drums: Optional[Drums] = None, emissivity: Optional[float] = None,
                 area_fraction: Optional[float] = None) -> None:
        super().__init__(calibration, drums, emissivity, area_fraction)
        params = getattr(calibration, 'params', {}) or {}
        missing = [k for k in TWO_NODE_KEYS if params.get(k) is None]
        if missing:
            raise ConfigError(missing[0], 'two_node needs it (config/calibration.yaml)')
        self.hub_heat_capacity = np.asarray(params[TWO_NODE_KEYS[0]], dtype=float)
        self.conductance = np.asarray(params[TWO_NODE_KEYS[1]], dtype=float)
        self.hub_convection_factor = np.asarray(params[TWO_NODE_KEYS[2]], dtype=float)
        self.capacity_slope_per_k = float(params[TWO_NODE_KEYS[3]])
        n = len(self.drums.groups) if self.drums is not None else len(self.conductance)
        for key, values in zip(TWO_NODE_KEYS[:3], (self.hub_heat_capacity, self.conductance,
                                                   self.hub_convection_factor)):
            if values.shape != (n,):
                raise ConfigError(key, f'has {values.size} items but drums.groups has {n}')

    # -- per drum parameters ---------------------------------------------------------------
    def _per_group(self, values: Floats, group: DrumSelection) -> FloatOrArray:
        """Return the group values of a two-node parameter for ``group`` (matched by name)."""
        if group is None or self.drums is None:
            return scalar_or_array(values)
        names = self.drums.names
        if hasattr(group, 'groups'):  # a Drums
            group = group.groups
        if hasattr(group, 'name'):  # one DrumGroup
            return float(values[names.index(group.name)])
        return np.array([values[names.index(g.name)] for g in group])

    def flange_conductance_w_per_k(self, group: DrumSelection = None) -> FloatOrArray:
        """Return G, the drum-to-hub conductance of one drum (W/K)."""
        return self._per_group(self.conductance, group)

    def hub_heat_capacity_j_per_k(self, group: DrumSelection = None) -> FloatOrArray:
        """Return C_h, the heat capacity of one hub and wheel (J/K)."""
        return self._per_group(self.hub_heat_capacity, group)

    def hub_loss_w_per_k(self, speed_mps: ArrayLike, group: DrumSelection = None
                         ) -> FloatOrArray:
        """Return H = k_h h(V) A, the hub's convective conductance to the air (W/K)."""
        return scalar_or_array(np.asarray(self._per_group(self.hub_convection_factor, group))
                               * np.asarray(self.conductance_w_per_k(speed_mps, group)))

    def drum_heat_capacity_at(self, temp_c: Optional[ArrayLike],
                              group: DrumSelection = None) -> FloatOrArray:
        """Return C_d(T) = m c_20 (1 + k (T - 20)) of one drum (J/K); None: at 20 deg C."""
        cap = np.asarray(self.heat_capacity_j_per_k(group), dtype=float)
        if temp_c is None or self.capacity_slope_per_k == 0.0:
            return scalar_or_array(cap)
        factor = 1.0 + self.capacity_slope_per_k * (np.asarray(temp_c, dtype=float) - 20.0)
        return scalar_or_array(cap * np.clip(factor, *_CAPACITY_FACTOR_RANGE))

    # -- the two-node step -----------------------------------------------------------------
    def system(self, speed_mps: ArrayLike, ambient_c: ArrayLike, group: DrumSelection = None,
               temp_c: Optional[ArrayLike] = None
               ) -> tuple[Floats, Floats, Floats, Floats, Floats, Floats, Floats]:
        """
        Return ``(M11, M12, M21, M22, K, G, H)`` of x' = M x + b in rise coordinates (1/s).

        ``K = h A + h_r(T_d) A_r`` (W/K), ``G`` flange, ``H`` hub convection; C_d at ``temp_c``.
        """
        k_loss = np.asarray(self.total_conductance_w_per_k(speed_mps, ambient_c, group, temp_c))
        g = np.asarray(self.flange_conductance_w_per_k(group), dtype=float)
        h = np.asarray(self.hub_loss_w_per_k(speed_mps, group), dtype=float)
        c_d = np.asarray(self.drum_heat_capacity_at(temp_c, group), dtype=float)
        c_h = np.asarray(self.hub_heat_capacity_j_per_k(group), dtype=float)
        return (-(k_loss + g) / c_d, g / c_d, g / c_h, -(g + h) / c_h,
                k_loss, g * np.ones_like(k_loss), h * np.ones_like(k_loss))

    def transition_nodes(self, brake_power_w: ArrayLike, speed_mps: ArrayLike,
                         ambient_c: ArrayLike, dt_s: ArrayLike, group: DrumSelection = None,
                         temp_c: Optional[ArrayLike] = None, cooling_scale: ArrayLike = 1.0
                         ) -> tuple[Floats, Floats, Floats, Floats, Floats, Floats, Floats,
                                    Floats]:
        """
        Return ``(F11, F12, F21, F22, u_d, u_h, w_d, w_h)`` of a step (exact, inputs held).

        [T_d, T_h]_1 = F [T_d, T_h]_0 + u; ``w`` = du/dP, the input's gain per watt of friction
        power at the drum (the filter's Jacobian). ``cooling_scale`` multiplies the losses to
        the air (K and H, not G): the filter's cooling-rate error state (1 + eps).
        """
        m11, m12, m21, m22, k_loss, g, h = self.system(speed_mps, ambient_c, group, temp_c)
        scale = np.asarray(cooling_scale, dtype=float)
        if not np.all(scale == 1.0):
            cap_d = np.asarray(self.drum_heat_capacity_at(temp_c, group), dtype=float)
            cap_h = np.asarray(self.hub_heat_capacity_j_per_k(group), dtype=float)
            k_loss = k_loss * scale
            h = h * scale
            m11 = -(k_loss + g) / cap_d
            m22 = -(g + h) / cap_h
        dt = np.asarray(dt_s, dtype=float)
        f11, f12, f21, f22 = expm2(m11 * dt, m12 * dt, m21 * dt, m22 * dt)
        per_d, per_h = self.steady_rise_k(1.0, k_loss, g, h)  # per watt
        w_d = (1.0 - f11) * per_d - f12 * per_h
        w_h = (1.0 - f22) * per_h - f21 * per_d
        power = np.asarray(brake_power_w, dtype=float)
        amb = np.asarray(ambient_c, dtype=float)
        # x1 = x_ss + F (x0 - x_ss) in rise coordinates, written for absolute temperatures
        u_d = w_d * power + amb * (1.0 - f11 - f12)
        u_h = w_h * power + amb * (1.0 - f21 - f22)
        return f11, f12, f21, f22, u_d, u_h, w_d, w_h

    def steady_rise_k(self, brake_power_w: ArrayLike, k_loss: ArrayLike, g: ArrayLike,
                      h: ArrayLike) -> tuple[Floats, Floats]:
        """Return the steady rises (drum, hub) above ambient (K) under a constant power."""
        k_loss, g, h = (np.asarray(v, dtype=float) for v in (k_loss, g, h))
        ss_d = (self.heat_fraction * np.asarray(brake_power_w, dtype=float)
                / (k_loss + series_conductance_w_per_k(g, h)))
        ss_h = np.where(g + h > 0.0, g * ss_d / np.where(g + h > 0.0, g + h, 1.0), 0.0)
        return ss_d, ss_h

    def step_nodes(self, temp_c: ArrayLike, hub_c: ArrayLike, brake_power_w: ArrayLike,
                   speed_mps: ArrayLike, ambient_c: ArrayLike, dt_s: ArrayLike,
                   group: DrumSelection = None) -> tuple[FloatOrArray, FloatOrArray]:
        """Return (drum, hub) temperatures after ``dt_s`` (h_r and C_d at the start)."""
        f11, f12, f21, f22, u_d, u_h, _, _ = self.transition_nodes(
            brake_power_w, speed_mps, ambient_c, dt_s, group, temp_c)
        t = np.asarray(temp_c, dtype=float)
        th = np.asarray(hub_c, dtype=float)
        return (scalar_or_array(f11 * t + f12 * th + u_d),
                scalar_or_array(f21 * t + f22 * th + u_h))

    def node_rates(self, temp_c: ArrayLike, hub_c: ArrayLike, brake_power_w: ArrayLike,
                   speed_mps: ArrayLike, ambient_c: ArrayLike,
                   group: DrumSelection = None) -> tuple[FloatOrArray, FloatOrArray]:
        """Return (dT_d/dt, dT_h/dt) (K/s) of the nonlinear equations (T^4, c(T) exact)."""
        t = np.asarray(temp_c, dtype=float)
        th = np.asarray(hub_c, dtype=float)
        amb = np.asarray(ambient_c, dtype=float)
        ha = np.asarray(self.conductance_w_per_k(speed_mps, group))
        g = np.asarray(self.flange_conductance_w_per_k(group), dtype=float)
        h = np.asarray(self.hub_loss_w_per_k(speed_mps, group))
        flow = g * (t - th)
        drum = (self.heat_fraction * np.asarray(brake_power_w, dtype=float) - ha * (t - amb)
                - np.asarray(self.radiated_power_w(t, amb, group)) - flow)
        return (scalar_or_array(drum / np.asarray(self.drum_heat_capacity_at(t, group))),
                scalar_or_array((flow - h * (th - amb))
                                / np.asarray(self.hub_heat_capacity_j_per_k(group))))

    # -- the first-order interface: the hub as the steady series path ----------------------
    def total_conductance_w_per_k(self, speed_mps: ArrayLike, ambient_c: ArrayLike,
                                  group: DrumSelection = None,
                                  temp_c: Optional[ArrayLike] = None) -> FloatOrArray:
        """Return K = h A + h_r A_r of one drum (W/K): its own losses to the air."""
        return super().total_conductance_w_per_k(speed_mps, ambient_c, group, temp_c)

    def reduced_conductance_w_per_k(self, speed_mps: ArrayLike, ambient_c: ArrayLike,
                                    group: DrumSelection = None,
                                    temp_c: Optional[ArrayLike] = None) -> FloatOrArray:
        """Return K + G H / (G + H): the drum's steady loss including the hub path (W/K)."""
        k_loss = np.asarray(self.total_conductance_w_per_k(speed_mps, ambient_c, group, temp_c))
        g = np.asarray(self.flange_conductance_w_per_k(group), dtype=float)
        h = np.asarray(self.hub_loss_w_per_k(speed_mps, group), dtype=float)
        return scalar_or_array(k_loss + series_conductance_w_per_k(g, h))

    def first_order_conductance_w_per_k(self, speed_mps: ArrayLike, ambient_c: ArrayLike,
                                        group: DrumSelection = None,
                                        temp_c: Optional[ArrayLike] = None) -> FloatOrArray:
        """Return L = K + G H / (G + H) of the first-order form (rate_coefficients, power_gain)."""
        return self.reduced_conductance_w_per_k(speed_mps, ambient_c, group, temp_c)

    def first_order_capacity_j_per_k(self, temp_c: Optional[ArrayLike] = None,
                                     group: DrumSelection = None) -> FloatOrArray:
        """Return C of the first-order form: the drum's own C_d(T), the hub not included."""
        return self.drum_heat_capacity_at(temp_c, group)

    def temperature_rate(self, temp_c: ArrayLike, brake_power_w: ArrayLike,
                         speed_mps: ArrayLike, ambient_c: ArrayLike,
                         group: DrumSelection = None) -> FloatOrArray:
        """Return dT_d/dt (K/s) of the first-order reduction (hub as its steady path)."""
        a, t_ss = self.rate_coefficients(brake_power_w, speed_mps, ambient_c, group, temp_c)
        return scalar_or_array(np.asarray(a) * (np.asarray(t_ss)
                                                - np.asarray(temp_c, dtype=float)))
