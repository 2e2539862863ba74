# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Drum temperature-rise models in the form a Kalman filter needs (paper Eq. 7-11).

Every model is a first-order linear ODE per drum with inputs held constant over a step::

    dT/dt = a (T_ss - T),     a = a(speed) (1/s),  T_ss = T_inf + g(speed) P

with ``P`` the service-brake friction power at that drum (W): the energy balance gives it
(:func:`service_brake_power_w`, Eq. 2/6/13) and :func:`drum_power_split_w` shares it over the
drums. Its exact solution over ``dt`` is ``T1 = T_ss + (T0 - T_ss) exp(-a dt)`` (Eq. 11 with
``L / V = dt``), so a Kalman filter uses ``F = exp(-a dt)`` and the input term
``(1 - F) T_ss``.

The paper model (:class:`PaperDrumModel`): a drum of mass m_d, specific heat c_d and outer area
A absorbs ``heat_fraction`` (0.95, Eq. 11) of the friction heat and loses ``h A (T - T_inf)``
by convection (Eq. 9), so ``m_d c_d dT/dt = 0.95 P - h A (T - T_inf)``; heating above the
critical grade i0 (P > 0), cooling below it (P = 0). The remaining 5 % is booked as heat to
the linings.

Eq. 10 is printed as ``h = 5.224 + 1.55Ve^{-2.778x10^-3}``; a constant factor e^-0.002778 makes
no sense, so it is read ``h = 5.224 + 1.55 V exp(-2.778e-3 V)`` with V in km/h: 2.778e-3 is
exactly 0.01 / 3.6, the km/h form of a decay ``exp(-0.01 v)`` with v in m/s, and with V in
km/h the curve is concave like the usual ``h ~ V^0.5..0.8`` of forced convection (h = 84
W/(m^2 K) at 60 km/h, 5.2 at standstill, natural convection). All three numbers are
calibration parameters (``thermal.*``).
"""

from __future__ import annotations

from typing import Optional, Sequence, TYPE_CHECKING, Union

from brake_monitor.errors import ConfigError
from brake_monitor.physics.energy_balance import energy_balance
from brake_monitor.physics.resistances import air_drag_force, FloatOrArray
import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    from brake_monitor.physics.engine_brake import EngineBrakeChoice
    from brake_monitor.settings.model import Config, DrumGroup, Drums, Road, \
        ThermalCalibration, Vehicle

#: The drums a DrumThermalModel method works on (see DrumThermalModel): one group, one group
#: per array element, a Drums, or None for the model's own.
DrumSelection = Union['DrumGroup', Sequence['DrumGroup'], 'Drums', None]


def per_drum_groups(drums: Drums) -> tuple[DrumGroup, ...]:
    """Return a tuple with one DrumGroup per drum (each group repeated ``count`` times)."""
    return tuple(g for g in drums.groups for _ in range(g.count))


def _as_groups(group: DrumSelection, default: Optional[Drums]
               ) -> tuple[FloatOrArray, FloatOrArray, FloatOrArray]:
    if group is None:
        group = default
    if group is None:
        raise ConfigError('group', 'no drum group given and the model has no drums')
    if hasattr(group, 'groups'):  # a Drums
        group = group.groups
    if hasattr(group, 'mass_kg'):  # one DrumGroup
        # hasattr found a DrumGroup; mypy narrows only the attribute it tested
        return (group.mass_kg,
                group.specific_heat_j_per_kg_k,  # type: ignore[union-attr]
                group.outer_area_m2)  # type: ignore[union-attr]
    groups = tuple(group)
    return (np.array([g.mass_kg for g in groups]),
            np.array([g.specific_heat_j_per_kg_k for g in groups]),
            np.array([g.outer_area_m2 for g in groups]))


def scalar_or_array(x: ArrayLike) -> FloatOrArray:
    """Return ``x`` as a float when it is 0-d, else as a float array (vectorised results)."""
    x = np.asarray(x, dtype=float)
    return float(x) if x.ndim == 0 else x


class DrumThermalModel:
    """
    Common interface of the drum thermal models (paper, GSRS), vectorised with numpy.

    ``group`` is a DrumGroup, a sequence of DrumGroups (one per array element, e.g.
    :func:`per_drum_groups`), a Drums, or None for the groups the model was built with (one
    element per group). Temperatures in deg C, powers in W per drum, speed in m/s.
    """

    #: Share of the friction power that enters the drum (the rest: linings).
    heat_fraction = 1.0

    def __init__(self, drums: Optional[Drums] = None) -> None:
        self.drums = drums

    def rate_coefficients(self, brake_power_w: ArrayLike, speed_mps: ArrayLike,
                          ambient_c: ArrayLike,
                          group: DrumSelection = None) -> tuple[FloatOrArray, FloatOrArray]:
        """Return ``(a_per_s, steady_temp_c)`` of dT/dt = a (T_ss - T) for constant inputs."""
        raise NotImplementedError

    def power_gain_k_per_w(self, speed_mps: ArrayLike,
                           group: DrumSelection = None) -> FloatOrArray:
        """Return dT_ss/dP (K per W of friction power at the drum)."""
        raise NotImplementedError

    def temperature_rate(self, temp_c: ArrayLike, brake_power_w: ArrayLike,
                         speed_mps: ArrayLike, ambient_c: ArrayLike,
                         group: DrumSelection = None) -> FloatOrArray:
        """Return dT/dt (K/s) of each drum."""
        a, t_ss = self.rate_coefficients(brake_power_w, speed_mps, ambient_c, group)
        return scalar_or_array(a * (t_ss - np.asarray(temp_c, dtype=float)))

    def step(self, temp_c: ArrayLike, brake_power_w: ArrayLike, speed_mps: ArrayLike,
             ambient_c: ArrayLike, dt_s: ArrayLike,
             group: DrumSelection = None) -> FloatOrArray:
        """Return the temperature after ``dt_s`` with constant inputs (exact, Eq. 11 form)."""
        a, t_ss = self.rate_coefficients(brake_power_w, speed_mps, ambient_c, group)
        decay = np.exp(-a * np.asarray(dt_s, dtype=float))
        return scalar_or_array(t_ss + (np.asarray(temp_c, dtype=float) - t_ss) * decay)

    def transition(self, brake_power_w: ArrayLike, speed_mps: ArrayLike, ambient_c: ArrayLike,
                   dt_s: ArrayLike,
                   group: DrumSelection = None) -> tuple[FloatOrArray, FloatOrArray]:
        """Return ``(F, u)`` with T1 = F T0 + u for a step (F = exp(-a dt), u = (1 - F) T_ss)."""
        a, t_ss = self.rate_coefficients(brake_power_w, speed_mps, ambient_c, group)
        f = np.exp(-a * np.asarray(dt_s, dtype=float))
        return scalar_or_array(f), scalar_or_array((1.0 - f) * t_ss)


class PaperDrumModel(DrumThermalModel):
    """
    The paper's drum model, Eq. 7-11: m_d c_d dT/dt = eta P - h(V) A (T - T_inf).

    ``calibration``: a Config (its ``thermal`` and ``drums``) or a ThermalCalibration.
    """

    def __init__(self, calibration: Union[Config, ThermalCalibration],
                 drums: Optional[Drums] = None) -> None:
        thermal = getattr(calibration, 'thermal', calibration)
        if thermal is None or not hasattr(thermal, 'heat_fraction'):
            raise ConfigError('thermal', 'no thermal calibration (config/calibration.yaml)')
        super().__init__(drums if drums is not None else getattr(calibration, 'drums', None))
        # duck-typed: has the Eq. 10-11 calibration (checked above), not a Config
        self.thermal: ThermalCalibration = thermal  # type: ignore[assignment]
        self.heat_fraction = thermal.heat_fraction

    def convection_coefficient(self, speed_mps: ArrayLike) -> FloatOrArray:
        """Return h (W/(m^2 K)) of Eq. 10, h = h0 + h1 V exp(-decay V), V in km/h."""
        t = self.thermal
        v = np.abs(np.asarray(speed_mps, dtype=float)) * 3.6
        h1 = t.convection_h1_per_kmh * v * np.exp(-t.convection_decay_per_kmh * v)
        return scalar_or_array(t.convection_h0_w_per_m2k + h1)

    def conductance_w_per_k(self, speed_mps: ArrayLike,
                            group: DrumSelection = None) -> FloatOrArray:
        """Return h A of one drum (W/K)."""
        _, _, area = _as_groups(group, self.drums)
        return self.convection_coefficient(speed_mps) * area

    def heat_capacity_j_per_k(self, group: DrumSelection = None) -> FloatOrArray:
        """Return m_d c_d of one drum (J/K, Eq. 8)."""
        mass, c, _ = _as_groups(group, self.drums)
        return scalar_or_array(np.asarray(mass) * c)

    def rate_coefficients(self, brake_power_w: ArrayLike, speed_mps: ArrayLike,
                          ambient_c: ArrayLike,
                          group: DrumSelection = None) -> tuple[FloatOrArray, FloatOrArray]:
        """Return ``(a, T_ss)``: a = h A / (m c), T_ss = T_inf + eta P / (h A) (Eq. 11)."""
        mass, c, area = _as_groups(group, self.drums)
        ha = self.convection_coefficient(speed_mps) * area
        a = ha / (np.asarray(mass) * c)
        t_ss = (np.asarray(ambient_c, dtype=float)
                + self.heat_fraction * np.asarray(brake_power_w, dtype=float) / ha)
        return scalar_or_array(a), scalar_or_array(t_ss)

    def power_gain_k_per_w(self, speed_mps: ArrayLike,
                           group: DrumSelection = None) -> FloatOrArray:
        """Return dT_ss/dP = eta / (h A) (K/W)."""
        return scalar_or_array(self.heat_fraction / self.conductance_w_per_k(speed_mps, group))

    def convected_heat_j(self, temp_c: ArrayLike, brake_power_w: ArrayLike,
                         speed_mps: ArrayLike, ambient_c: ArrayLike, dt_s: ArrayLike,
                         group: DrumSelection = None) -> FloatOrArray:
        """
        Return the heat one drum convects over a step, h A * integral (T - T_inf) dt (Eq. 9).

        Closed form of the exact trajectory: ``h A [(T_ss - T_inf) dt + (T0 - T_ss)
        (1 - exp(-a dt)) / a]``.
        """
        a, t_ss = self.rate_coefficients(brake_power_w, speed_mps, ambient_c, group)
        ha = self.conductance_w_per_k(speed_mps, group)
        dt = np.asarray(dt_s, dtype=float)
        t0 = np.asarray(temp_c, dtype=float)
        amb = np.asarray(ambient_c, dtype=float)
        return scalar_or_array(ha * ((t_ss - amb) * dt - (t0 - t_ss) * np.expm1(-a * dt) / a))


def service_brake_force_n(vehicle: Vehicle, road: Road, speed_mps: ArrayLike,
                          accel_mps2: ArrayLike, grade: ArrayLike,
                          engine_brake_force_n: ArrayLike, retarder_force_n: ArrayLike = 0.0,
                          air_density: Optional[FloatOrArray] = None,
                          mass_kg: Optional[float] = None) -> FloatOrArray:
    """
    Return the service-brake force the energy balance requires (N, >= 0; Eq. 2, 6, 13).

    :func:`~brake_monitor.physics.energy_balance.energy_balance` clipped at zero: it is zero
    where engine braking and the resistances already hold the truck (below the critical grade
    i0: cooling). ``mass_kg`` None: the vehicle's mass.
    """
    m = vehicle.mass_kg if mass_kg is None else mass_kg
    force = energy_balance(vehicle, road, m, speed_mps, grade, accel_mps2, engine_brake_force_n,
                           retarder_force_n, air_density).net_force_n
    return scalar_or_array(np.maximum(force, 0.0))


def service_brake_power_w(vehicle: Vehicle, road: Road, speed_mps: ArrayLike,
                          accel_mps2: ArrayLike, grade: ArrayLike,
                          engine_brake_force_n: ArrayLike, retarder_force_n: ArrayLike = 0.0,
                          air_density: Optional[FloatOrArray] = None,
                          mass_kg: Optional[float] = None) -> FloatOrArray:
    """Return the friction power all service brakes turn into heat (W, >= 0): F_mb * V."""
    force = service_brake_force_n(vehicle, road, speed_mps, accel_mps2, grade,
                                  engine_brake_force_n, retarder_force_n, air_density, mass_kg)
    return scalar_or_array(force * np.abs(np.asarray(speed_mps, dtype=float)))


def drum_power_split_w(total_power_w: ArrayLike, drums: Drums) -> NDArray[np.float64]:
    """
    Return the friction power at one drum of each group (W), shape (..., n_groups).

    Per drum = total * brake_force_share / count (beta of Eq. 11).
    """
    share = np.array([g.brake_force_share / g.count for g in drums.groups])
    return np.asarray(total_power_w, dtype=float)[..., None] * share


def critical_grade(vehicle: Vehicle, road: Road, speed_mps: ArrayLike, gear: int,
                   air_density: Optional[FloatOrArray] = None,
                   engine_brake: EngineBrakeChoice = None, mass_kg: Optional[float] = None,
                   rated_power_kw: Optional[float] = None) -> FloatOrArray:
    """
    Return the critical grade (signed, <= 0): below it engine braking alone holds the speed.

    The paper's critical slope i0 (Eq. 11) is ``-critical_grade``: on steeper descents the
    service brakes heat, on gentler ones they cool. It is the grade where the net force of
    :func:`~brake_monitor.physics.energy_balance.energy_balance` with engine braking alone and
    a = 0 vanishes, solved in closed form: m g sin(phi) = f m g cos(phi) + F_w + F_eb for the
    descent angle phi: phi = atan(f) + asin(q / sqrt(1 + f^2)),
    q = (F_w + F_eb) / (m g). Vectorised over ``speed_mps``; NaN where no grade balances.
    """
    from brake_monitor.physics.engine_brake import engine_brake_force_n
    from brake_monitor.physics.resistances import G, air_density as density, \
        rolling_resistance_coefficient
    if air_density is None:
        air_density = density(road=road)
    m = vehicle.mass_kg if mass_kg is None else mass_kg
    f = rolling_resistance_coefficient(speed_mps, road)
    f_eb = engine_brake_force_n(speed_mps, gear, vehicle, engine_brake, rated_power_kw).force_n
    q = (air_drag_force(speed_mps, vehicle, air_density) + f_eb) / (m * G)
    ratio = q / np.sqrt(1.0 + f * f)
    with np.errstate(invalid='ignore'):
        phi = np.arctan(f) + np.arcsin(np.where(ratio <= 1.0, ratio, np.nan))
    return scalar_or_array(-np.tan(phi))
