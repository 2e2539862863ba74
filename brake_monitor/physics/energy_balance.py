# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The longitudinal energy balance of a truck on a grade, written once (paper Eq. 2, 6, 13, 16).

Per metre travelled, the grade force the truck releases goes into rolling and air resistance
(Eq. 3-5), engine braking, a retarder, the service brakes (Eq. 2 with F_b = F_mb + F_eb of
Eq. 6; Eq. 13 solved for the brakes) and kinetic energy (m a; rotating inertia neglected, as in
the paper). :func:`energy_balance` returns the force that is left for the service brakes; the
service-brake force and power (:mod:`brake_monitor.physics.drum_model`), the estimator, the
advisor's required braking force and the critical slope length (Eq. 16) all use it.

Signs as in :mod:`brake_monitor.physics.resistances`: grade signed rise over run (negative
downhill), every force except the result opposing forward motion (N).
"""

from __future__ import annotations

from typing import NamedTuple, Optional, TYPE_CHECKING

from brake_monitor.physics.resistances import air_density as road_air_density, \
    air_drag_force, FloatOrArray, grade_force, rolling_force
import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:
    from brake_monitor.settings.model import Road, Vehicle


class EnergyBalance(NamedTuple):
    """
    The parts of the energy balance (N): floats for scalar inputs, else numpy arrays.

    ``net_force_n`` is the service-brake force the balance requires for the given acceleration
    (Eq. 2, 6, 13; negative: the other forces already brake harder, the brakes cool). With
    ``accel_mps2 = 0`` and no service braking it is the net forward force ``m a`` of Eq. 16.
    """

    #: m g sin(theta), negative on a descent.
    grade_force_n: FloatOrArray
    #: Rolling plus air resistance F_f + F_w (Eq. 3-5).
    resistance_n: FloatOrArray
    #: -m g sin(theta) - F_f - F_w - F_eb - F_ret - m a.
    net_force_n: FloatOrArray


def _number(x: ArrayLike) -> FloatOrArray:
    """Return a float as it is, anything else (list, array) as a float array."""
    return x if x.__class__ is float else np.asarray(x, dtype=float)


def _plain(x: FloatOrArray) -> FloatOrArray:
    """Return a 0-d result as a float; arrays unchanged."""
    return x if isinstance(x, np.ndarray) and x.ndim else float(x)


def energy_balance(vehicle: Vehicle, road: Road, mass_kg: FloatOrArray, speed_mps: ArrayLike,
                   grade: ArrayLike, accel_mps2: ArrayLike = 0.0,
                   engine_brake_force_n: ArrayLike = 0.0, retarder_force_n: ArrayLike = 0.0,
                   air_density: Optional[FloatOrArray] = None) -> EnergyBalance:
    """
    Return the grade force, the resistances and the service-brake force left (Eq. 2, 6, 13).

    ``F_mb = -m g sin(theta) - (F_f + F_w) - F_eb - F_ret - m a`` (N), rolling (Eq. 3-4) and
    air (Eq. 5, still air) resistance of ``vehicle`` on ``road``. With the engine brake alone
    and ``accel_mps2 = 0`` it is Eq. 16's net force ``m g sin(phi) - F_w - F_f - F_eb``.
    Vectorised with numpy over every argument; ``air_density`` None: the road's ambient
    default. The grade is checked against ``road.max_abs_grade`` (ConfigError).
    """
    if air_density is None:
        air_density = road_air_density(road=road)
    # Scalars become floats first: float arithmetic is cheaper than numpy scalars' (10 Hz).
    f_grade = _plain(grade_force(mass_kg, grade, road))
    resist = _plain(rolling_force(mass_kg, speed_mps, grade, road)) \
        + _plain(air_drag_force(speed_mps, vehicle, air_density))
    net = (-f_grade - resist - _number(engine_brake_force_n) - _number(retarder_force_n)
           - mass_kg * _number(accel_mps2))
    return EnergyBalance(f_grade, resist, _plain(net))
