# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Engine braking: engine speed (Eq. 15), braking torque (Table 6), force at the wheels (Eq. 14).

Table 6 of the paper gives, for engine speeds 1,100-2,200 rpm in 100 rpm rows, a logarithmic fit
of braking torque against rated power, ``T = a(n) ln(P) + b(n)`` (P in kW, T negative = braking).
Between rows the torque is interpolated linearly in engine speed. Functions here return the
torque *magnitude* (N m, >= 0).

Outside the fitted range nothing is extrapolated silently: the torque is held at the edge row
and the result says so (``in_fitted_range`` False; ``rpm_in_range`` / ``power_in_range`` tell
which input left the range). The power range is that of the engines behind the fits and the
400 kW check, 190-400 kW.

The 2,200 rpm row (``T = -1630 ln P + 7632.8``) is out of line: the slopes a(n) of the rows
1,100-2,100 step by -81.6 per 100 rpm on average (-75 to -87), then jump by -405 to the
2,200 row, and at 400 kW that row gives 2,133 N m where the paper's own 400 kW relation
``T = 1.0702 n - 644.49`` gives 1,710 N m (+25 %), while the rows 1,100-2,100 agree with it
within 0.5 %. A misprint or a fit to saturated simulation data is likelier than a real
40 % jump in braking torque over the last 100 rpm, so by default
(``engine_brake.table6_2200_row: extrapolated``) the row is replaced by the least-squares line
of the 1,100-2,100 rows' coefficients evaluated at 2,200 rpm. ``as_published`` keeps the
printed row; ``omitted`` ends the fitted range at 2,100 rpm.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple, Optional, TYPE_CHECKING, Union

from brake_monitor.physics.resistances import FloatOrArray
from brake_monitor.settings.schema import TABLE6_2200_ROWS
import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    from brake_monitor.settings.model import Config, EngineBrakeCalibration, Vehicle

#: Engine speed of the rows of Table 6 (rpm).
TABLE6_RPM = (1100.0, 1200.0, 1300.0, 1400.0, 1500.0, 1600.0, 1700.0, 1800.0, 1900.0,
              2000.0, 2100.0, 2200.0)
#: Coefficient a(n) of ``T = a ln(P) + b`` (N m per ln kW), paper Table 6.
TABLE6_SLOPE = (-409.2, -484.3, -570.9, -653.4, -733.8, -815.8, -898.3, -979.6, -1060.0,
                -1144.0, -1225.0, -1630.0)
#: Coefficient b(n) (N m), paper Table 6.
TABLE6_INTERCEPT = (1916.8, 2263.6, 2673.2, 3060.2, 3435.4, 3819.4, 4206.4, 4587.0, 4965.0,
                    5355.7, 5733.7, 7632.8)
#: R^2 of each fit, paper Table 6.
TABLE6_R2 = (0.9971, 0.9968, 0.9970, 0.9971, 0.9970, 0.9970, 0.9970, 0.9970, 0.9971, 0.9970,
             0.9970, 0.9970)
#: The paper's 400 kW relation T = 1.0702 n - 644.49 (N m, magnitude; n in rpm).
LINEAR_400KW = (1.0702, -644.49)
#: Rated powers of the engines behind Table 6 and the 400 kW check (kW).
FITTED_POWER_KW = (190.0, 400.0)
#: Treatments of the 2,200 rpm row (the schema's choices of ``engine_brake.table6_2200_row``).
ROW_2200_CHOICES = TABLE6_2200_ROWS

#: Eq. 15 constant: V[km/h] = 0.377 r n / (i_g i_0); exactly 3.6 * 2 pi / 60 = 0.37699.
EQ15_CONSTANT = 3.6 * 2.0 * math.pi / 60.0

#: A bool or a bool array (vectorised range flags).
BoolOrArray = Union[bool, np.bool_, NDArray[np.bool_]]
#: The Table 6 2,200 rpm row choice: a calibration, a ROW_2200_CHOICES name or None (default).
EngineBrakeChoice = Union['EngineBrakeCalibration', str, None]
#: Table 6 as arrays: engine speed (rpm), slope a(n), intercept b(n).
Table6 = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]


def _in_fitted_range(result: Union[EngineBrakeTorque, EngineBrakeForce]) -> BoolOrArray:
    """Return True where both engine speed and rated power are inside the fitted range."""
    return np.logical_and(result.rpm_in_range, result.power_in_range)


class EngineBrakeTorque(NamedTuple):
    """Braking torque magnitude at the crankshaft; whether the inputs were in Table 6's range."""

    torque_nm: FloatOrArray
    engine_speed_rpm: FloatOrArray
    rpm_in_range: BoolOrArray
    power_in_range: bool

    @property
    def in_fitted_range(self) -> BoolOrArray:
        """Return True where both engine speed and rated power are inside the fitted range."""
        return _in_fitted_range(self)


class EngineBrakeForce(NamedTuple):
    """Engine braking force at the wheels (Eq. 14) with the torque it came from."""

    force_n: FloatOrArray
    torque_nm: FloatOrArray
    engine_speed_rpm: FloatOrArray
    rpm_in_range: BoolOrArray
    power_in_range: bool

    @property
    def in_fitted_range(self) -> BoolOrArray:
        """Return True where both engine speed and rated power are inside the fitted range."""
        return _in_fitted_range(self)


def table6_rows(row_2200: str = 'extrapolated') -> Table6:
    """
    Return Table 6 as read-only arrays ``(rpm, a, b)`` with the 2,200 rpm row treated as chosen.

    ``extrapolated``: the 2,200 row is replaced by the least-squares lines a(n), b(n) through
    the rows 1,100-2,100 evaluated at 2,200 rpm. ``as_published``: the printed row.
    ``omitted``: the table ends at 2,100 rpm. Computed once per choice (cached).
    """
    if row_2200 not in ROW_2200_CHOICES:
        from brake_monitor.errors import ConfigError
        raise ConfigError('engine_brake.table6_2200_row',
                          f'{row_2200!r} is not one of {", ".join(ROW_2200_CHOICES)}')
    return _table6_rows(row_2200)


@functools.lru_cache(maxsize=None)
def _table6_rows(row_2200: str) -> Table6:
    rpm = np.array(TABLE6_RPM)
    a = np.array(TABLE6_SLOPE)
    b = np.array(TABLE6_INTERCEPT)
    if row_2200 == 'omitted':
        rpm, a, b = rpm[:-1], a[:-1], b[:-1]
    elif row_2200 == 'extrapolated':
        a[-1] = np.polyval(np.polyfit(rpm[:-1], a[:-1], 1), rpm[-1])
        b[-1] = np.polyval(np.polyfit(rpm[:-1], b[:-1], 1), rpm[-1])
    for arr in (rpm, a, b):
        arr.setflags(write=False)
    return rpm, a, b


def linear_400kw_torque_nm(engine_speed_rpm: ArrayLike) -> FloatOrArray:
    """Return the paper's 400 kW relation T = 1.0702 n - 644.49 (N m magnitude)."""
    k, c = LINEAR_400KW
    return k * np.asarray(engine_speed_rpm, dtype=float) + c


def _row_2200(engine_brake: EngineBrakeChoice) -> str:
    if engine_brake is None:
        return 'extrapolated'
    if isinstance(engine_brake, str):
        return engine_brake
    return engine_brake.table6_2200_row


def engine_brake_torque_nm(engine_speed_rpm: ArrayLike, rated_power_kw: float,
                           engine_brake: EngineBrakeChoice = None) -> EngineBrakeTorque:
    """
    Return the engine braking torque magnitude from Table 6 (N m) as an EngineBrakeTorque.

    Each row gives ``|T| = -(a ln P + b)``; between rows |T| is interpolated linearly in
    engine speed; outside the rows it is held at the edge row and ``rpm_in_range`` is False.
    ``engine_brake`` is an EngineBrakeCalibration, a ``table6_2200_row`` choice or None
    (``extrapolated``). Vectorised over ``engine_speed_rpm``.
    """
    rpm, a, b = table6_rows(_row_2200(engine_brake))
    power = float(rated_power_kw)
    if not power > 0.0:
        from brake_monitor.errors import ConfigError
        raise ConfigError('rated_power_kw', f'{power} must be positive')
    row_torque = np.maximum(-(a * math.log(power) + b), 0.0)
    n = np.asarray(engine_speed_rpm, dtype=float)
    torque = np.interp(n, rpm, row_torque)
    in_rpm = (n >= rpm[0]) & (n <= rpm[-1])
    in_power = FITTED_POWER_KW[0] <= power <= FITTED_POWER_KW[1]
    if n.ndim == 0:
        return EngineBrakeTorque(float(torque), float(n), bool(in_rpm), in_power)
    return EngineBrakeTorque(torque, n, in_rpm, in_power)


def engine_speed_rpm(speed_mps: ArrayLike, gear: int, vehicle: Vehicle) -> FloatOrArray:
    """Return engine speed n (rpm) from vehicle speed and gear, Eq. 15 V = 0.377 r n/(i_g i_0)."""
    ratio = vehicle.gear_ratio(gear) * vehicle.final_drive_ratio
    speed_kmh = np.asarray(speed_mps, dtype=float) * 3.6
    n = speed_kmh * ratio / (EQ15_CONSTANT * vehicle.tyre_rolling_radius_m)
    return float(n) if n.ndim == 0 else n


def torque_to_wheel_force_n(torque_nm: ArrayLike, gear: int, vehicle: Vehicle) -> FloatOrArray:
    """Return the force at the wheels of a crankshaft torque, Eq. 14 F = T i_g i_0 eta_T / r."""
    ratio = vehicle.gear_ratio(gear) * vehicle.final_drive_ratio
    return (np.asarray(torque_nm, dtype=float) * ratio * vehicle.driveline_efficiency
            / vehicle.tyre_rolling_radius_m)


def engine_brake_force_n(speed_mps: ArrayLike, gear: int, vehicle: Vehicle,
                         engine_brake: EngineBrakeChoice = None,
                         rated_power_kw: Optional[float] = None) -> EngineBrakeForce:
    """
    Return the engine braking force at the wheels (N, >= 0) as an EngineBrakeForce.

    Engine speed from Eq. 15, torque from Table 6 (:func:`engine_brake_torque_nm`) at
    ``rated_power_kw`` (default ``vehicle.rated_power_kw``), force from Eq. 14. Outside the
    fitted range the edge row is used and ``in_fitted_range`` is False.
    """
    power = vehicle.rated_power_kw if rated_power_kw is None else rated_power_kw
    n = engine_speed_rpm(speed_mps, gear, vehicle)
    t = engine_brake_torque_nm(n, power, engine_brake)
    force = torque_to_wheel_force_n(t.torque_nm, gear, vehicle)
    if np.ndim(force) == 0:
        force = float(force)
    return EngineBrakeForce(force, t.torque_nm, t.engine_speed_rpm, t.rpm_in_range,
                            t.power_in_range)


class EngineBrakeCurve:
    """
    Table 6 engine braking torque of the configured engine, fast enough for 10 Hz.

    :func:`engine_brake_torque_nm` interpolates linearly between
    the rows of Table 6 and holds the edge rows; it is evaluated once at the rows, and the same
    piecewise-linear curve is interpolated per call, with Eq. 14 and 15 as per-gear factors
    (the estimator at 10 Hz and the advisor's gear search call it often).
    """

    def __init__(self, config: Config) -> None:
        self.vehicle = config.vehicle
        cal = getattr(config, 'engine_brake', None)
        rpm = table6_rows(getattr(cal, 'table6_2200_row', 'extrapolated'))[0]
        at_rows = engine_brake_torque_nm(rpm, self.vehicle.rated_power_kw, cal)
        self._rpm = rpm.tolist()
        self._torque = np.asarray(at_rows.torque_nm, dtype=float).tolist()
        self._power_ok = bool(at_rows.power_in_range)
        # Eq. 15 and Eq. 14 are linear in speed and torque: per-gear factors, computed once.
        gears = range(1, self.vehicle.gear_count + 1)
        self.rpm_per_mps = [float(engine_speed_rpm(1.0, g, self.vehicle)) for g in gears]
        self.force_per_nm = [float(torque_to_wheel_force_n(1.0, g, self.vehicle))
                             for g in gears]

    def torque_nm(self, engine_rpm: float) -> tuple[float, bool]:
        """Return ``(|T_eb| N m, in fitted range)`` at ``engine_rpm`` (Table 6)."""
        value = float(np.interp(engine_rpm, self._rpm, self._torque))
        return value, self._power_ok and self._rpm[0] <= engine_rpm <= self._rpm[-1]

    def force_n(self, speed_mps: float, gear: int) -> tuple[float, float, bool]:
        """Return ``(force N, engine rpm, in range)`` at the wheels in ``gear`` (Eq. 14-15)."""
        self.vehicle.gear_ratio(gear)  # ConfigError for a gear the gearbox lacks
        rpm = self.rpm_per_mps[gear - 1] * abs(speed_mps)
        torque, in_range = self.torque_nm(rpm)
        return torque * self.force_per_nm[gear - 1], rpm, in_range
