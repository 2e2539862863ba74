# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Driving resistances of a truck on a grade: gravity, rolling (Eq. 3-4), air (Eq. 5).

Sign convention: every force here is the force *opposing* forward motion (N). Grade is signed
rise over run (dz/dx): a descent has a negative grade, so its grade force is negative (gravity
pushes the truck on). The road angle is ``atan(grade)``.
"""

from __future__ import annotations

import math
from typing import Optional, overload, TYPE_CHECKING, Union

from brake_monitor.errors import ConfigError
import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    from brake_monitor.settings.model import Road, Vehicle

#: Standard gravity (m/s^2).
G = 9.80665
#: Specific gas constant of dry air (J/(kg K)).
R_DRY_AIR = 287.05
#: Largest |grade| accepted when no Road is given (the schema's upper bound of
#: ``road.max_abs_grade``).
MAX_ABS_GRADE = 0.30

#: A float or a float array: the inputs and results of the vectorised physics (0-d -> float).
FloatOrArray = Union[float, NDArray[np.float64]]


def check_grade(grade: ArrayLike, road: Optional[Road] = None) -> FloatOrArray:
    """Return ``grade`` as float/array; ConfigError('grade') if |grade| > road.max_abs_grade."""
    limit = road.max_abs_grade if road is not None else MAX_ABS_GRADE
    scalar: object = grade  # (ArrayLike does not list float for mypy)
    if scalar.__class__ is float and abs(scalar) <= limit:  # no numpy for the 10 Hz callers
        return scalar
    g = np.asarray(grade, dtype=float)
    bad = ~(np.abs(g) <= limit)  # also catches NaN
    if np.any(bad):
        worst = g[bad].flat[0] if g.ndim else float(g)
        raise ConfigError('grade', f'{worst:.4g} ({worst * 100:.3g} %) is outside '
                          f'+-{limit:.4g} (+-{limit * 100:.3g} %, road.max_abs_grade)')
    return float(g) if g.ndim == 0 else g


def road_angle_rad(grade: ArrayLike, road: Optional[Road] = None) -> FloatOrArray:
    """Return the road angle theta = atan(grade) (rad; negative downhill), grade checked."""
    return np.arctan(check_grade(grade, road))


def grade_force(mass_kg: FloatOrArray, grade: ArrayLike,
                road: Optional[Road] = None) -> FloatOrArray:
    """Return the grade resistance m g sin(theta) (N; negative on a descent)."""
    return mass_kg * G * np.sin(road_angle_rad(grade, road))


def rolling_resistance_coefficient(speed_mps: ArrayLike, road: Road) -> FloatOrArray:
    """Return the rolling resistance coefficient f = c0 + c1 V, V in km/h (Eq. 4)."""
    speed_kmh = np.abs(np.asarray(speed_mps, dtype=float)) * 3.6
    return road.rolling_resistance_c0 + road.rolling_resistance_c1_per_kmh * speed_kmh


def rolling_force(mass_kg: FloatOrArray, speed_mps: ArrayLike, grade: ArrayLike,
                  road: Road) -> FloatOrArray:
    """Return the rolling resistance F_f = f m g cos(theta) (N, Eq. 3)."""
    theta = road_angle_rad(grade, road)
    return rolling_resistance_coefficient(speed_mps, road) * mass_kg * G * np.cos(theta)


@overload
def air_density(temp_c: Optional[float] = None, pressure_kpa: Optional[float] = None,
                road: Optional[Road] = None) -> float:
    ...  # scalars (or defaults) in: a float out


@overload
def air_density(temp_c: Optional[FloatOrArray] = None,
                pressure_kpa: Optional[FloatOrArray] = None,
                road: Optional[Road] = None) -> FloatOrArray:
    ...


def air_density(temp_c: Optional[FloatOrArray] = None,
                pressure_kpa: Optional[FloatOrArray] = None,
                road: Optional[Road] = None) -> FloatOrArray:
    """
    Return the density of dry air rho = p / (R T) (kg/m^3, ideal gas, R = 287.05 J/(kg K)).

    A missing temperature or pressure (None or NaN, e.g. SPN 171/108 not received) is taken
    from ``road.ambient_temperature_c`` / ``road.ambient_pressure_kpa``.
    """
    def known(x: Optional[FloatOrArray]) -> bool:
        return x is not None and not (isinstance(x, float) and math.isnan(x))

    if not known(temp_c) or not known(pressure_kpa):
        if road is None:
            raise ConfigError('road', 'ambient temperature/pressure unknown and no road '
                              'defaults given')
        temp_c = temp_c if known(temp_c) else road.ambient_temperature_c
        pressure_kpa = pressure_kpa if known(pressure_kpa) else road.ambient_pressure_kpa
    kelvin = np.asarray(temp_c, dtype=float) + 273.15
    if np.any(kelvin <= 0.0) or np.any(np.asarray(pressure_kpa) <= 0.0):
        raise ConfigError('air_density', f'impossible ambient {temp_c} deg C, {pressure_kpa} kPa')
    rho = np.asarray(pressure_kpa, dtype=float) * 1000.0 / (R_DRY_AIR * kelvin)
    return float(rho) if rho.ndim == 0 else rho


def air_drag_force(speed_mps: ArrayLike, vehicle: Vehicle,
                   air_density: FloatOrArray) -> FloatOrArray:
    """Return the air resistance F_w = 1/2 C S rho u^2 (N, Eq. 5; still air, u = speed)."""
    u = np.asarray(speed_mps, dtype=float)
    force = 0.5 * vehicle.drag_coefficient * vehicle.frontal_area_m2 * air_density * u * np.abs(u)
    return float(force) if force.ndim == 0 else force


def total_resistance_n(vehicle: Vehicle, road: Road, speed_mps: ArrayLike, grade: ArrayLike,
                       air_density: FloatOrArray,
                       mass_kg: Optional[FloatOrArray] = None) -> FloatOrArray:
    """Return grade + rolling + air resistance (N) of ``vehicle`` (mass override optional)."""
    m = vehicle.mass_kg if mass_kg is None else mass_kg
    return (grade_force(m, grade, road) + rolling_force(m, speed_mps, grade, road)
            + air_drag_force(speed_mps, vehicle, air_density))
