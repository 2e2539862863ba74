# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Critical slope length on engine braking alone (paper Eq. 16-19, Tables 8-9).

On a descent with only the engine brake (no service brake), Eq. 16 gives the acceleration
``a(V) = [m g sin(phi) - F_w(V) - F_f(V) - F_eb(V)] / m`` (phi the descent angle) and Eq. 17
the distance over which the speed rises from V1 to V2, ``x = integral V / a(V) dV``
(Eq. 18 written out). It is integrated numerically (trapezoid rule on a fine speed grid) with
the Table 6 engine brake of the chosen gear, Eq. 4 rolling resistance and Eq. 5 drag.

The critical slope length is the distance over which the speed rises by Table 8's allowed
change, from the minimum allowable speed to the slope-bottom speed of a design speed. Where the
net force vanishes first (a steady-state speed below the target) the speed never rises that far
and the slope length is not limited by this criterion (None).

Eq. 19 fits the distance-speed-slope surface of one truck, ``f(i, V) = P00 + P10 x + P01 y +
P20 x^2 + P11 x y``. Table 9's magnitudes fix the variables: x is the descent slope as a
fraction (P20 x^2 ~ 7e4 * 0.12^2 ~ 1e3 m only for x ~ 0.1), y the speed in km/h (P01 ~ 17.5 m
per km/h over 40-80 km/h) and f the distance in m (the residuals "more than 100" near
i = 0.03 of Figure 11b). A y in m/s or f in km would make Table 9's terms differ by orders of
magnitude from one another.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Optional, Sequence, TYPE_CHECKING, Union

from brake_monitor.errors import ConfigError
from brake_monitor.physics.energy_balance import energy_balance
from brake_monitor.physics.engine_brake import BoolOrArray, engine_brake_force_n
from brake_monitor.physics.resistances import air_density as density, check_grade, \
    FloatOrArray
import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    from brake_monitor.settings.model import Config, CriticalLengthSettings
    from brake_monitor.settings.model import EngineBrakeCalibration, Road, Vehicle

#: A Table 9 row: P00, P10, P01, P20, P11, R^2, RMSE.
Table9Row = tuple[float, float, float, float, float, float, float]

#: Table 8: design speed -> (slope-bottom average speed, minimum allowable speed, change), km/h.
TABLE8 = {120: (80.0, 60.0, 20.0), 100: (75.0, 55.0, 20.0), 80: (70.0, 50.0, 20.0),
          60: (55.0, 40.0, 15.0)}

#: Table 9: kW/t -> (P00, P10, P01, P20, P11, R^2, RMSE).
TABLE9 = {
    5: (15.7333, -7.81e3, 17.5105, 6.87e4, -137.8414, 0.9042, 72.362),
    6: (16.9578, -7.91e3, 17.6511, 6.96e4, -139.2092, 0.9030, 73.388),
    7: (18.0144, -8.00e3, 17.7718, 7.04e4, -140.3845, 0.9020, 74.276),
    8: (18.9461, -8.08e3, 17.8782, 7.10e4, -141.4217, 0.9011, 75.064),
}
COEFFICIENT_NAMES = ('P00', 'P10', 'P01', 'P20', 'P11')

_FINE_STEP_MPS = 0.01 / 3.6  # integration grid: 0.01 km/h


@dataclass(frozen=True)
class Truck:
    """The inputs of Eq. 16 for one truck: vehicle (drag, driveline), mass, power and gear."""

    vehicle: Vehicle
    road: Road
    mass_kg: float
    rated_power_kw: float
    gear: int
    air_density: float
    engine_brake: Optional[EngineBrakeCalibration] = None

    @classmethod
    def from_config(cls, config: Config, rated_power_kw: float, gear: Optional[int] = None,
                    mass_kg: Optional[float] = None,
                    air_density: Optional[float] = None) -> Truck:
        """Return the truck of the critical-length settings with ``rated_power_kw``."""
        settings = critical_length_settings(config)
        gear = settings.gear if gear is None else gear
        config.vehicle.gear_ratio(gear)
        return cls(config.vehicle, config.road,
                   settings.mass_kg if mass_kg is None else mass_kg, float(rated_power_kw),
                   gear, density(road=config.road) if air_density is None else air_density,
                   config.engine_brake)


def critical_length_settings(config: Config) -> CriticalLengthSettings:
    """Return ``config.critical_length``; ConfigError when the parameters lack the group."""
    if config.critical_length is None:
        raise ConfigError('critical_length', 'not set (config/calibration.yaml defines the '
                          'critical_length.* group)')
    return config.critical_length


def net_force_n(truck: Truck, grade: FloatOrArray,
                speed_mps: ArrayLike) -> tuple[FloatOrArray, BoolOrArray]:
    """
    Return the net forward force on engine braking alone (N, Eq. 16) and the range flag.

    Eq. 16's ``m g sin(phi) - F_w - F_f - F_eb``: the energy balance
    (:func:`~brake_monitor.physics.energy_balance.energy_balance`) with a = 0 and no retarder.
    ``grade`` is signed (negative downhill). Returns ``(force, in_fitted_range)``.
    """
    v = np.asarray(speed_mps, dtype=float)
    eb = engine_brake_force_n(v, truck.gear, truck.vehicle, truck.engine_brake,
                              truck.rated_power_kw)
    force = energy_balance(truck.vehicle, truck.road, truck.mass_kg, v, grade,
                           engine_brake_force_n=eb.force_n,
                           air_density=truck.air_density).net_force_n
    return force, eb.in_fitted_range


def acceleration_mps2(truck: Truck, grade: FloatOrArray, speed_mps: ArrayLike) -> FloatOrArray:
    """Return the acceleration on engine braking alone (m/s^2, Eq. 16)."""
    return net_force_n(truck, grade, speed_mps)[0] / truck.mass_kg


def steady_state_speed_mps(truck: Truck, grade: FloatOrArray, from_speed_mps: float,
                           max_speed_mps: float = 200.0 / 3.6) -> Optional[float]:
    """
    Return the speed where the net force vanishes, reached from ``from_speed_mps``, or None.

    Accelerating trucks settle at the first zero above the start speed, decelerating ones at
    the first zero below it; None when the net force keeps its sign (no steady state below
    ``max_speed_mps``, or the truck slows to a stop). Found on a 0.01 km/h grid and refined by
    bisection.
    """
    grade = check_grade(grade, truck.road)
    a0 = float(acceleration_mps2(truck, grade, from_speed_mps))
    if a0 == 0.0:
        return float(from_speed_mps)
    if a0 > 0:
        grid = np.arange(from_speed_mps, max_speed_mps + _FINE_STEP_MPS, 100 * _FINE_STEP_MPS)
    else:
        grid = np.arange(from_speed_mps, 0.0, -100 * _FINE_STEP_MPS)
    acc = acceleration_mps2(truck, grade, grid)
    change = np.nonzero(np.sign(acc) != np.sign(a0))[0]
    if change.size == 0:
        return None
    lo, hi = grid[change[0] - 1], grid[change[0]]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if np.sign(acceleration_mps2(truck, grade, mid)) == np.sign(a0):
            lo = mid
        else:
            hi = mid
    return float(0.5 * (lo + hi))


def distance_curve_m(accel_fn: Callable[[NDArray[np.float64]], ArrayLike], v1_mps: float,
                     speeds_mps: ArrayLike) -> NDArray[np.float64]:
    """
    Return x(V) = integral from v1 to V of v / a(v) dv at each of ``speeds_mps`` (Eq. 17).

    ``accel_fn`` maps a speed array to accelerations. NaN where a <= 0 somewhere on the way
    (the speed is never reached). Trapezoid rule on a 0.01 km/h grid.
    """
    speeds = np.atleast_1d(np.asarray(speeds_mps, dtype=float))
    top = float(np.max(speeds))
    n = max(int(np.ceil((top - v1_mps) / _FINE_STEP_MPS)), 1)
    grid = np.linspace(v1_mps, top, n + 1)
    acc = np.asarray(accel_fn(grid), dtype=float)
    with np.errstate(divide='ignore', invalid='ignore'):
        integrand = np.where(acc > 0, grid / acc, np.inf)
    pieces = 0.5 * (integrand[1:] + integrand[:-1]) * np.diff(grid)
    cumulative = np.concatenate(([0.0], np.cumsum(pieces)))
    with np.errstate(invalid='ignore'):
        x = np.interp(speeds, grid, cumulative)
    x[~np.isfinite(x) | (speeds < v1_mps)] = np.nan
    return x


def distance_between_speeds_m(truck: Truck, grade: FloatOrArray, v1_mps: float,
                              v2_mps: float) -> Optional[float]:
    """Return the distance over which speed rises from v1 to v2 on engine braking (m) or None."""
    grade = check_grade(grade, truck.road)
    if v2_mps <= v1_mps:
        raise ConfigError('speed', f'final speed {v2_mps} must exceed the initial {v1_mps}')
    x = distance_curve_m(lambda v: acceleration_mps2(truck, grade, v), v1_mps, [v2_mps])[0]
    return None if np.isnan(x) else float(x)


def critical_length_m(truck: Truck, grade: FloatOrArray,
                      design_speed_kmh: int = 80) -> Optional[float]:
    """
    Return the critical slope length (m): speed rises by Table 8's change, or None.

    From the minimum allowable speed to the slope-bottom speed of ``design_speed_kmh``
    (Table 8); None when a steady state below the slope-bottom speed is reached first.
    """
    if design_speed_kmh not in TABLE8:
        raise ConfigError('design_speed_kmh', f'{design_speed_kmh} is not in Table 8 '
                          '(60, 80, 100, 120)')
    bottom, minimum, _ = TABLE8[design_speed_kmh]
    return distance_between_speeds_m(truck, grade, minimum / 3.6, bottom / 3.6)


@dataclass
class SurfaceFit:
    """Eq. 19 least-squares fit of distance over (slope, speed) for one truck."""

    coefficients: NDArray[np.float64]   # P00, P10, P01, P20, P11
    r2: float
    rmse_m: float
    points: int

    def predict(self, slope: ArrayLike, speed_kmh: ArrayLike) -> FloatOrArray:
        """Return f(x, y) of Eq. 19 (m) with x = descent slope fraction, y = speed in km/h."""
        return eq19(self.coefficients, slope, speed_kmh)


def eq19(coefficients: Union[Sequence[float], NDArray[np.float64]], slope: ArrayLike,
         speed_kmh: ArrayLike) -> FloatOrArray:
    """Return Eq. 19 f = P00 + P10 x + P01 y + P20 x^2 + P11 x y."""
    p00, p10, p01, p20, p11 = coefficients[:5]
    x = np.asarray(slope, dtype=float)
    y = np.asarray(speed_kmh, dtype=float)
    return p00 + p10 * x + p01 * y + p20 * x * x + p11 * x * y


def fit_eq19(slope: ArrayLike, speed_kmh: ArrayLike, distance_m: ArrayLike) -> SurfaceFit:
    """Return the SurfaceFit of Eq. 19 to the points (least squares, R^2, RMSE)."""
    x = np.asarray(slope, dtype=float)
    y = np.asarray(speed_kmh, dtype=float)
    f = np.asarray(distance_m, dtype=float)
    if x.size < 5:
        raise ConfigError('critical_length', f'only {x.size} surface points; need 5 to fit '
                          'Eq. 19')
    design = np.column_stack([np.ones_like(x), x, y, x * x, x * y])
    coefficients = np.linalg.lstsq(design, f, rcond=None)[0]
    residual = f - design @ coefficients
    ss_res = float(residual @ residual)
    ss_tot = float(np.sum((f - f.mean()) ** 2))
    return SurfaceFit(coefficients, 1.0 - ss_res / ss_tot if ss_tot > 0 else 1.0,
                      float(np.sqrt(ss_res / f.size)), int(f.size))


@dataclass
class TruckAnalysis:
    """Speed-distance results of one truck on every grade, with its Eq. 19 fit."""

    rated_power_kw: float
    power_to_weight_kw_per_t: float
    slopes: NDArray[np.float64]        # descent slope fractions (positive)
    steady_state_kmh: list[Optional[float]]
    # per slope: engine speed at V_ss inside Table 6 rows (None: no steady state)
    steady_state_in_range: list[Optional[bool]]
    critical_length_m: dict[int, list[Optional[float]]]  # design speed -> per slope (m)
    points: NDArray[np.float64]        # (k, 3): slope, speed km/h, distance m
    out_of_range_points: int           # surface points whose engine speed left Table 6
    fit: SurfaceFit


def analyse_truck(config: Config, rated_power_kw: float, slopes: Optional[ArrayLike] = None,
                  settings: Optional[CriticalLengthSettings] = None) -> TruckAnalysis:
    """Return the TruckAnalysis of one rated power with the critical-length settings."""
    s = critical_length_settings(config) if settings is None else settings
    truck = Truck.from_config(config, rated_power_kw, gear=s.gear, mass_kg=s.mass_kg)
    slopes = np.array(s.grades_percent if slopes is None else slopes, dtype=float) / 100.0
    v1 = s.initial_speed_kmh / 3.6
    speeds_kmh = np.arange(s.initial_speed_kmh, s.final_speed_kmh + 1e-9, s.speed_step_kmh)
    steady, steady_ok, points, outside = [], [], [], 0
    lengths: dict[int, list[Optional[float]]] = {d: [] for d in TABLE8}
    for slope in slopes:
        grade = -slope
        check_grade(grade, config.road)
        v_ss = steady_state_speed_mps(truck, grade, v1)
        steady.append(None if v_ss is None else v_ss * 3.6)
        steady_ok.append(None if v_ss is None else bool(net_force_n(truck, grade, v_ss)[1]))
        for design in TABLE8:
            lengths[design].append(critical_length_m(truck, grade, design))
        usable = speeds_kmh if v_ss is None or v_ss < v1 else speeds_kmh[speeds_kmh < v_ss * 3.6]
        usable = usable[usable > s.initial_speed_kmh]
        if usable.size == 0:
            continue
        x = distance_curve_m(
            lambda v, g=grade: acceleration_mps2(truck, g, v),  # type: ignore[misc]
            v1, usable / 3.6)
        keep = np.isfinite(x) & (x <= s.max_distance_m)
        rows = np.column_stack([np.full(keep.sum(), slope), usable[keep], x[keep]])
        points.append(rows)
        _, in_range = net_force_n(truck, grade, usable[keep] / 3.6)
        outside += int(np.sum(~np.asarray(in_range)))
    pts = np.vstack(points) if points else np.empty((0, 3))
    fit = fit_eq19(pts[:, 0], pts[:, 1], pts[:, 2])
    return TruckAnalysis(float(rated_power_kw), rated_power_kw / (s.mass_kg / 1000.0), slopes,
                         steady, steady_ok, lengths, pts, outside, fit)


def table9_row(power_to_weight_kw_per_t: float) -> Optional[Table9Row]:
    """Return Table 9's row for a power-to-weight ratio (5-8 kW/t, rounded) or None."""
    key = int(round(power_to_weight_kw_per_t))
    if abs(power_to_weight_kw_per_t - key) > 0.05:
        return None
    return TABLE9.get(key)


def compare_with_table9(analysis: TruckAnalysis) -> Optional[dict[str, Any]]:
    """
    Return how far our surface is from Table 9's on our own points, or None without a row.

    ``rms_m``: RMS of (Table 9 f - our distance) over our points; ``rms_fit_m``: RMS of
    (Table 9 f - our fitted f); ``relative``: rms_m over the mean distance.
    """
    row = table9_row(analysis.power_to_weight_kw_per_t)
    if row is None or analysis.points.size == 0:
        return None
    x, y, f = analysis.points.T
    theirs = eq19(row, x, y)
    ours = analysis.fit.predict(x, y)
    rms = float(np.sqrt(np.mean((theirs - f) ** 2)))
    return {'rms_m': rms, 'rms_fit_m': float(np.sqrt(np.mean((theirs - ours) ** 2))),
            'relative': rms / float(np.mean(f)), 'mean_distance_m': float(np.mean(f)),
            'table9': row}
