# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
FHWA Grade Severity Rating System brake-temperature model (../shared/models/gsrs.md).

The formulas are kept in the source's US units (W lb, V mph, L miles, T degF, hp; the
descent grade ``theta`` is a positive fraction as in GSRS); SI enters and leaves only through
:class:`GsrsDrumModel` (the DrumThermalModel interface) and the ``*_si`` helpers::

    T_f  = T_0 + (T_inf - T_0 + K2 HP_B) (1 - exp(-K1 L / V))
    K1   = s (a1 + b1 V)            1/h (Wyoming: s = 1.5)
    K2   = 1 / (a2 + b2 V)          degF per hp
    HP_B = (W theta - F_drag) V / 375 - HP_engine,   F_drag = a + b V^2 (lb)
    T_e  = k W V^2                  emergency stop at the bottom; pass if T_f + T_e <= T_max

T_f is the exact solution of dT/dt = K1 (T_inf + K2 HP_B - T) over a segment (t in hours).
HP_B < 0 (drag and engine braking hold the truck) is taken as 0: brakes are not a heat sink.
"""

from __future__ import annotations

import math
from typing import Iterable, NamedTuple, Optional, TYPE_CHECKING, Union

from brake_monitor.errors import ConfigError
from brake_monitor.physics.drum_model import DrumSelection, DrumThermalModel, \
    scalar_or_array
from brake_monitor.physics.resistances import FloatOrArray
from brake_monitor.physics.road_profile import RoadProfile
import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:
    from brake_monitor.settings.model import Config, Drums, GsrsCoefficients

LB_PER_KG = 1.0 / 0.45359237
MPH_PER_MPS = 3600.0 / 1609.344
M_PER_MILE = 1609.344
W_PER_HP = 745.69987158227
LB_MPH_PER_HP = 375.0  # 1 hp = 550 ft lb/s = 375 lb mph

#: GSRS segments ``[(descent grade theta > 0, length), ...]``.
Segments = Iterable[tuple[float, float]]


def f_to_c(temp_f: ArrayLike) -> FloatOrArray:
    """Return degF as deg C."""
    return (np.asarray(temp_f, dtype=float) - 32.0) * (5.0 / 9.0)


def c_to_f(temp_c: ArrayLike) -> FloatOrArray:
    """Return deg C as degF."""
    return np.asarray(temp_c, dtype=float) * 1.8 + 32.0


def _coefficients(calibration: Union[Config, GsrsCoefficients, None]) -> GsrsCoefficients:
    coeffs = getattr(calibration, 'gsrs', calibration)
    if coeffs is None or not hasattr(coeffs, 'k1_scale'):
        raise ConfigError('gsrs', 'no GSRS coefficients (config/calibration.yaml)')
    return coeffs  # type: ignore[return-value]  # duck-typed: has the GSRS coefficients


def k1_per_h(speed_mph: ArrayLike, coeffs: GsrsCoefficients) -> FloatOrArray:
    """Return K1 = s (a + b V) (1/h)."""
    v = np.asarray(speed_mph, dtype=float)
    return coeffs.k1_scale * (coeffs.k1_a_per_h + coeffs.k1_b_per_h_mph * v)


def k2_f_per_hp(speed_mph: ArrayLike, coeffs: GsrsCoefficients) -> FloatOrArray:
    """Return K2 = 1 / (a + b V) (degF per hp)."""
    v = np.asarray(speed_mph, dtype=float)
    return 1.0 / (coeffs.k2_a_hp_per_f + coeffs.k2_b_hp_per_f_mph * v)


def drag_force_lb(speed_mph: ArrayLike, coeffs: GsrsCoefficients) -> FloatOrArray:
    """Return GSRS rolling + air drag F_drag = a + b V^2 (lb)."""
    v = np.asarray(speed_mph, dtype=float)
    return coeffs.drag_a_lb + coeffs.drag_b_lb_per_mph2 * v * v


def brake_horsepower(weight_lb: FloatOrArray, descent_grade: ArrayLike, speed_mph: ArrayLike,
                     coeffs: GsrsCoefficients, clamp: bool = True) -> FloatOrArray:
    """Return HP_B = (W theta - F_drag) V / 375 - HP_engine (hp), >= 0 unless ``clamp=False``."""
    v = np.asarray(speed_mph, dtype=float)
    hp = ((weight_lb * np.asarray(descent_grade, dtype=float) - drag_force_lb(v, coeffs)) * v
          / LB_MPH_PER_HP - coeffs.engine_brake_hp)
    return np.maximum(hp, 0.0) if clamp else hp


def emergency_stop_rise_f(weight_lb: FloatOrArray, speed_mph: ArrayLike,
                          coeffs: GsrsCoefficients) -> FloatOrArray:
    """Return T_e = k W V^2 (degF), the rise of an emergency stop at the bottom."""
    v = np.asarray(speed_mph, dtype=float)
    return coeffs.emergency_stop_f_per_lb_mph2 * weight_lb * v * v


def final_temperature_f(t0_f: FloatOrArray, t_inf_f: FloatOrArray, weight_lb: FloatOrArray,
                        descent_grade: ArrayLike, length_mi: FloatOrArray, speed_mph: ArrayLike,
                        coeffs: GsrsCoefficients) -> FloatOrArray:
    """Return T_f of one constant-grade segment (degF), the closed form of gsrs.md."""
    v = np.asarray(speed_mph, dtype=float)
    hp = brake_horsepower(weight_lb, descent_grade, v, coeffs)
    k1 = k1_per_h(v, coeffs)
    return t0_f + (t_inf_f - t0_f + k2_f_per_hp(v, coeffs) * hp) * \
        (1.0 - np.exp(-k1 * length_mi / v))


class GsrsCheck(NamedTuple):
    """Result of a GSRS descent check."""

    final_temperature_f: float
    emergency_stop_rise_f: float
    limit_f: float
    passes: bool
    segment_temperatures_f: tuple[float, ...]


def check_descent(segments: Segments, weight_lb: float, speed_mph: float, t0_f: float,
                  t_inf_f: float, coeffs: GsrsCoefficients) -> GsrsCheck:
    """
    Chain segments ``[(descent_grade, length_mi), ...]`` at one speed and check the limit.

    Each segment starts at the previous one's T_f; pass if T_f + T_e <= T_max.
    """
    _check_positive('speed_mph', float(speed_mph))
    temps = []
    t = t0_f
    for grade, length in segments:
        t = float(final_temperature_f(t, t_inf_f, weight_lb, grade, length, speed_mph, coeffs))
        temps.append(t)
    t_e = float(emergency_stop_rise_f(weight_lb, speed_mph, coeffs))
    limit = coeffs.max_temperature_f
    return GsrsCheck(t, t_e, limit, t + t_e <= limit, tuple(temps))


def weight_specific_speed_mph(segments: Segments, weight_lb: float, t0_f: float, t_inf_f: float,
                              coeffs: GsrsCoefficients, min_mph: float = 5.0,
                              max_mph: float = 80.0, step_mph: float = 1.0) -> Optional[float]:
    """
    Return the weight-specific speed: the highest speed of the grid that passes (or None).

    The grid runs from ``min_mph`` to ``max_mph`` in ``step_mph`` (GSRS tables use 5 mph).
    """
    speeds = np.arange(min_mph, max_mph + 0.5 * step_mph, step_mph)
    best = None
    for v in speeds:
        if check_descent(segments, weight_lb, float(v), t0_f, t_inf_f, coeffs).passes:
            best = float(v)
    return best


def segments_to_us(profile: RoadProfile) -> list[tuple[float, float]]:
    """
    Return a RoadProfile's intervals as GSRS ``[(theta, miles), ...]`` (theta > 0 down).

    The length of an interval is its length along the road surface (GSRS's L).
    """
    return [(-grade, length / M_PER_MILE)
            for length, grade in zip(profile.path_lengths_m.tolist(), profile.grades.tolist())]


def weight_specific_speed_si(profile: RoadProfile, mass_kg: float, initial_temp_c: float,
                             ambient_c: float,
                             calibration: Union[Config, GsrsCoefficients, None],
                             step_kmh: float = 1.0, max_kmh: float = 130.0) -> Optional[float]:
    """Return the GSRS weight-specific speed of a RoadProfile (km/h, or None)."""
    coeffs = _coefficients(calibration)
    mph = weight_specific_speed_mph(segments_to_us(profile), mass_kg * LB_PER_KG,
                                    float(c_to_f(initial_temp_c)), float(c_to_f(ambient_c)),
                                    coeffs, min_mph=5.0, max_mph=max_kmh / 1.609344,
                                    step_mph=step_kmh / 1.609344)
    return None if mph is None else mph * 1.609344


class GsrsDrumModel(DrumThermalModel):
    """
    GSRS behind the DrumThermalModel interface: dT/dt = K1 (T_inf + K2 HP_B - T).

    GSRS lumps all brakes of the truck; with ``P`` the friction power at one drum, the truck's
    brake horsepower is taken as ``HP_B = N P / 745.7 W`` with N the number of drums
    (``drum_count``, default: all drums of ``drums``), so equal shares reproduce the vehicle
    formula exactly. Drum mass and area do not enter (``group`` only sets the output shape).
    All friction heat counts (``heat_fraction`` 1).
    """

    heat_fraction = 1.0

    def __init__(self, calibration: Union[Config, GsrsCoefficients], drums: Optional[Drums] = None,
                 drum_count: Optional[int] = None) -> None:
        super().__init__(drums if drums is not None else getattr(calibration, 'drums', None))
        self.coeffs = _coefficients(calibration)
        if drum_count is None:
            if self.drums is None:
                raise ConfigError('drums', 'GsrsDrumModel needs drums or drum_count')
            drum_count = sum(g.count for g in self.drums.groups)
        self.drum_count = drum_count

    def _shape(self, group: DrumSelection) -> FloatOrArray:
        group = self.drums if group is None else group
        if group is None or hasattr(group, 'mass_kg'):
            return 1.0
        groups = group.groups if hasattr(group, 'groups') else tuple(group)
        return np.ones(len(groups))

    def power_gain_k_per_w(self, speed_mps: ArrayLike,
                           group: DrumSelection = None) -> FloatOrArray:
        """Return dT_ss/dP = (5/9) K2 N / 745.7 (K/W)."""
        v = np.abs(np.asarray(speed_mps, dtype=float)) * MPH_PER_MPS
        gain = (5.0 / 9.0) * k2_f_per_hp(v, self.coeffs) * self.drum_count / W_PER_HP
        return scalar_or_array(gain * self._shape(group))

    def rate_coefficients(self, brake_power_w: ArrayLike, speed_mps: ArrayLike,
                          ambient_c: ArrayLike,
                          group: DrumSelection = None) -> tuple[FloatOrArray, FloatOrArray]:
        """Return ``(a, T_ss)``: a = K1 / 3600 s, T_ss = T_inf + (5/9) K2 HP_B (deg C)."""
        v = np.abs(np.asarray(speed_mps, dtype=float)) * MPH_PER_MPS
        a = k1_per_h(v, self.coeffs) / 3600.0 * self._shape(group)
        power = np.maximum(np.asarray(brake_power_w, dtype=float), 0.0)
        t_ss = np.asarray(ambient_c, dtype=float) + self.power_gain_k_per_w(speed_mps, group) \
            * power
        return scalar_or_array(a), scalar_or_array(t_ss)


def _check_positive(name: str, value: float) -> None:
    if not value > 0 or math.isinf(value):
        raise ConfigError(name, f'{value} must be positive')
