# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Calibration stage 1: the vehicle's engine-brake scale from service-brake-free driving.

The engine-brake scale s (``calibration.engine_brake_scale``) is a property of the vehicle,
not of its drums: the thermocouples see only the service-brake energy that is left after
it, and on a descent at constant speed that energy and the drums' cooling both grow with
the time spent, so a drum fit alone trades s against heat capacity and convection
(``analysis/calibration.py``). Here s is fitted from the force balance alone (paper Eq. 2-5,
13-14; ../shared/models/grade_and_mass.md) in the phases where the service-brake force is
known to be zero: every brake switch off (CCVS SPN 597, EBC1 SPN 1121) and no service-brake
force formed, at least :data:`MIN_SPEED_MPS`. Over a window of such steps (at least
:data:`WINDOW_S`) the energy balance is::

    s E_eb + r E_roll = E_drive - E_ret - E_air - m g (h_1 - h_0) - delta m (v_1^2 - v_0^2) / 2

with E_x = sum F_x v dt over the window's steps (the forces the replay formed; E_eb at its
scale), h the GNSS altitude (SPN 580) averaged over +-:data:`ALTITUDE_AVERAGE_S` around each
end (a constant GNSS bias cancels; the filtered grade is not used: its force-balance
measurement already assumes s), and r an optional factor on the rolling resistance of Eq. 4
(``fit_rolling``, calibrate's default: a wrong rolling law then cannot bias s; fuelled
windows, a climb, separate the two; reported, not applied). Weighted least squares
over the windows; the standard errors from the residuals' scatter (reduced chi^2, at least
1), the correlation of s and r from the same covariance.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Optional, Sequence

import numpy as np
from numpy.typing import NDArray

Floats = NDArray[np.float64]

#: Least length of a force-balance window (s): GNSS altitude noise over mgh must be small
#: against the window's engine-braking energy.
WINDOW_S = 20.0
#: No window below this speed (m/s): the torques and the speed derivative are poor there.
MIN_SPEED_MPS = 5.0
#: GNSS altitude fixes within this many seconds of a window end are averaged (its height).
ALTITUDE_AVERAGE_S = 5.0
#: Standard deviation of one GNSS altitude fix assumed for the window weights (m).
ALTITUDE_STD_M = 1.0
#: Relative error of the formed forces' energies assumed for the window weights (ECU torque
#: and resistance errors, fraction of E_eb + E_roll + E_drive).
ENERGY_REL_STD = 0.05
#: Least engine-braking energy over all windows for s to be determined (J).
MIN_ENGINE_BRAKE_ENERGY_J = 5e6
#: Least number of windows.
MIN_WINDOWS = 3
#: Prior of the engine-brake scale where the bus reports the engine braking (EEC3 SPN 514
#: friction, ERC1 SPN 520 engine retarder: ECU torque accuracy, about 5 % of the torque;
#: the field truck's ERC1 reads 4 % low) and where a model (Table 6, the friction model)
#: forms it (calibration.PRIORS['engine_brake']). Standard deviations about 1.
BUS_PRIOR_STD = 0.05
MODEL_PRIOR_STD = 0.30
#: Beyond this |correlation| of s and r (fit_rolling) the windows do not separate them.
MAX_SCALE_ROLLING_CORRELATION = 0.995
#: Gravity (m/s^2).
G = 9.80665


@dataclass
class VehicleInputs:
    """
    The force balance of one bag's replay per output step (SI, forces at the wheels, N).

    ``engine_brake_force_n`` at the replay's ``engine_brake_scale``; ``service_free``: the
    service-brake force is known to be zero (every switch off); ``altitude``: the GNSS
    altitude fixes (times, m) as the bus gave them.
    """

    name: str
    time_s: Floats
    speed_mps: Floats
    mass_kg: Floats
    engine_brake_force_n: Floats
    drive_force_n: Floats
    retarder_force_n: Floats
    rolling_force_n: Floats
    air_force_n: Floats
    service_free: NDArray[np.bool_]
    engine_brake_scale: float = 1.0
    rotating_mass_factor: float = 1.0
    altitude: tuple[Floats, Floats] = field(
        default_factory=lambda: (np.zeros(0), np.zeros(0)))
    #: the engine braking the bus reported (Estimate.engine_brake_measured) per step
    measured: Optional[NDArray[np.bool_]] = None

    def measured_fraction(self) -> float:
        """Return the share of the engine-braking energy the bus reported (0-1)."""
        e = np.abs(np.asarray(self.engine_brake_force_n, dtype=float) * self.speed_mps)
        e = np.nan_to_num(e[:-1] * np.diff(self.time_s))
        if self.measured is None or not e.sum() > 0.0:
            return 0.0
        return float(np.sum(e[np.asarray(self.measured[:-1], dtype=bool)]) / e.sum())


@dataclass(frozen=True)
class BalanceWindow:
    """One window's energies (J): the row ``y = s e_eb + r e_roll`` of the regression."""

    bag: str
    start_s: float
    end_s: float
    e_eb: float  # at scale 1 (divided by the replay's scale)
    e_roll: float
    y: float
    std: float
    driving: bool  # fuelled (drive energy above engine braking)


@dataclass
class VehicleFit:
    """Stage 1's result: the engine-brake scale (and rolling factor) with standard errors."""

    engine_brake_scale: float
    engine_brake_std: float
    rolling_scale: float
    rolling_std: float
    correlation: float  # of s and r (0: r not fitted)
    windows: list[BalanceWindow]
    problems: list[str]
    fit_rolling: bool = False

    @property
    def determined(self) -> bool:
        """Return True when stage 1 found s: no problem said."""
        return not self.problems

    def lines(self) -> list[str]:
        """Return the report lines of stage 1."""
        braking = sum(1 for w in self.windows if not w.driving)
        driving = len(self.windows) - braking
        e_eb = sum(w.e_eb for w in self.windows) / 1e6
        out = [f'stage 1 (vehicle, force balance over {len(self.windows)} service-brake-free '
               f'windows of >= {WINDOW_S:g} s: {braking} engine braking, {driving} fuelled; '
               f'engine-braking energy {e_eb:.1f} MJ):',
               f'  calibration.engine_brake_scale {self.engine_brake_scale:12.5g} +- '
               f'{self.engine_brake_std:.3g}']
        if self.fit_rolling:
            out.append(f'  rolling resistance factor (x Eq. 4) {self.rolling_scale:10.5g} +- '
                       f'{self.rolling_std:.3g}  (correlation with the engine-brake scale '
                       f'{self.correlation:+.2f})')
        return out


def balance_windows(inp: VehicleInputs, window_s: float = WINDOW_S) -> list[BalanceWindow]:
    """Return the bag's service-brake-free windows of at least ``window_s`` (see the module)."""
    t = np.asarray(inp.time_s, dtype=float)
    if len(t) < 2:
        return []
    v = np.abs(np.asarray(inp.speed_mps, dtype=float))
    forces = (inp.engine_brake_force_n, inp.drive_force_n, inp.retarder_force_n,
              inp.rolling_force_n, inp.air_force_n, inp.mass_kg)
    finite = np.all([np.isfinite(np.asarray(f, dtype=float)) for f in forces], axis=0)
    ok = np.asarray(inp.service_free, dtype=bool) & (v >= MIN_SPEED_MPS) & finite
    alt_t = np.sort(np.asarray(inp.altitude[0], dtype=float)[np.isfinite(inp.altitude[1])])
    has_alt = np.zeros(len(t), dtype=bool)
    if len(alt_t):
        i = np.clip(np.searchsorted(alt_t, t), 1, len(alt_t)) if len(alt_t) > 1 else \
            np.zeros(len(t), dtype=int)
        near = np.minimum(np.abs(alt_t[np.minimum(i, len(alt_t) - 1)] - t),
                          np.abs(alt_t[np.maximum(i - 1, 0)] - t))
        has_alt = near <= ALTITUDE_AVERAGE_S
    out: list[BalanceWindow] = []
    k, n = 0, len(t)
    while k < n:
        if not ok[k]:
            k += 1
            continue
        end = k  # a run of usable steps without a gap of more than 2 s
        while end + 1 < n and ok[end + 1] and t[end + 1] - t[end] <= 2.0:
            end += 1
        start = -1  # windows of at least window_s, end to end, between altitude fixes
        for j in range(k, end + 1):
            if not has_alt[j]:
                continue
            if start < 0:
                start = j
            elif t[j] - t[start] >= window_s - 1e-6:
                w = _window(inp, start, j)
                if w is not None:
                    out.append(w)
                start = j
        k = end + 1
    return out


def _height(inp: VehicleInputs, at_s: float) -> tuple[float, int]:
    """Return the mean GNSS altitude within +-ALTITUDE_AVERAGE_S of ``at_s`` and its count."""
    times, values = inp.altitude
    near = np.abs(np.asarray(times, dtype=float) - at_s) <= ALTITUDE_AVERAGE_S
    vals = np.asarray(values, dtype=float)[near]
    vals = vals[np.isfinite(vals)]
    if not len(vals):
        return math.nan, 0
    return float(np.mean(vals)), len(vals)


def _window(inp: VehicleInputs, a: int, b: int) -> Optional[BalanceWindow]:
    """Return the window of steps a..b (energies of the steps a -> b), or None (no altitude)."""
    t = inp.time_s
    h0, n0 = _height(inp, float(t[a]))
    h1, n1 = _height(inp, float(t[b]))
    if not (n0 and n1):
        return None
    sl = slice(a, b)
    dt = np.diff(t[a:b + 1])
    v = np.abs(inp.speed_mps[sl])

    def energy(f: Floats) -> float:
        return float(np.sum(np.asarray(f, dtype=float)[sl] * v * dt))

    scale = inp.engine_brake_scale or 1.0
    e_eb = energy(inp.engine_brake_force_n) / scale
    e_drive = energy(inp.drive_force_n)
    e_roll = energy(inp.rolling_force_n)
    mass = float(np.mean(inp.mass_kg[a:b + 1]))
    v0, v1 = float(abs(inp.speed_mps[a])), float(abs(inp.speed_mps[b]))
    kinetic = 0.5 * inp.rotating_mass_factor * mass * (v1 * v1 - v0 * v0)
    y = (e_drive - energy(inp.retarder_force_n) - energy(inp.air_force_n)
         - mass * G * (h1 - h0) - kinetic)
    std = math.hypot(mass * G * ALTITUDE_STD_M * math.sqrt(1.0 / n0 + 1.0 / n1),
                     ENERGY_REL_STD * (abs(e_eb) + abs(e_roll) + abs(e_drive)))
    return BalanceWindow(inp.name, float(t[a]), float(t[b]), e_eb, e_roll, y, std,
                         e_drive > e_eb)


def fit_vehicle(bags: Sequence[VehicleInputs], fit_rolling: bool = False,
                window_s: float = WINDOW_S) -> VehicleFit:
    """
    Fit the engine-brake scale s (and, ``fit_rolling``, the rolling factor r) of the bags.

    Weighted linear least squares over every bag's windows (:func:`balance_windows`). Without
    ``fit_rolling`` r is 1 (the configured Eq. 4). Not determined (problems said, s = 1):
    fewer than :data:`MIN_WINDOWS` windows or less than :data:`MIN_ENGINE_BRAKE_ENERGY_J` of
    engine braking in them.
    """
    windows = [w for b in bags for w in balance_windows(b, window_s)]
    problems: list[str] = []
    e_eb = sum(w.e_eb for w in windows)
    if len(windows) < MIN_WINDOWS:
        problems.append(f'{len(windows)} service-brake-free window(s) of >= {window_s:g} s '
                        f'with GNSS altitude (at least {MIN_WINDOWS} needed)')
    elif e_eb < MIN_ENGINE_BRAKE_ENERGY_J:
        problems.append(f'too little engine braking with the brakes off: {e_eb / 1e6:.1f} MJ '
                        f'in the windows (at least {MIN_ENGINE_BRAKE_ENERGY_J / 1e6:g} MJ)')
    if problems:
        return VehicleFit(1.0, math.inf, 1.0, 0.0, 0.0, windows, problems, fit_rolling)
    w = np.array([1.0 / x.std for x in windows])
    y = np.array([x.y for x in windows])
    cols = [np.array([x.e_eb for x in windows])]
    if fit_rolling:
        cols.append(np.array([x.e_roll for x in windows]))
    else:
        y = y - np.array([x.e_roll for x in windows])
    a = np.column_stack(cols) * w[:, None]
    b = y * w
    theta, *_ = np.linalg.lstsq(a, b, rcond=None)
    resid = b - a @ theta
    dof = max(len(b) - len(theta), 1)
    s2 = max(float(resid @ resid) / dof, 1.0)
    cov = np.linalg.pinv(a.T @ a) * s2
    std = np.sqrt(np.maximum(np.diag(cov), 0.0))
    corr = 0.0
    if fit_rolling and std[0] > 0 and std[1] > 0:
        corr = float(cov[0, 1] / (std[0] * std[1]))
    if fit_rolling and abs(corr) > MAX_SCALE_ROLLING_CORRELATION:
        problems.append(f'the engine-brake scale and the rolling factor are not separable '
                        f'(correlation {corr:+.3f}): the bags need fuelled windows too')
        return VehicleFit(1.0, math.inf, 1.0, 0.0, corr, windows, problems, fit_rolling)
    r = float(theta[1]) if fit_rolling else 1.0
    r_std = float(std[1]) if fit_rolling else 0.0
    return VehicleFit(float(theta[0]), float(std[0]), r, r_std, corr, windows, problems,
                      fit_rolling)


@dataclass(frozen=True)
class ScaleEstimate:
    """The engine-brake scale stage 2 holds: stage 1 and the source's prior combined."""

    value: float
    std: float
    prior_std: float
    measured_fraction: float
    stage1: Optional[VehicleFit]

    def lines(self) -> list[str]:
        """Report what stage 2 holds and why (lines)."""
        src = (f'{100 * self.measured_fraction:.0f} % of the engine braking reported by the '
               f'bus (EEC3/ERC1): prior 1 +- {self.prior_std:.3g}')
        fit = self.stage1
        if fit is None or not fit.determined:
            why = '; '.join(fit.problems) if fit is not None else 'not run'
            return [f'  stage 1 does not determine the scale ({why}); held at the prior: '
                    f'{self.value:.4g} +- {self.std:.3g} ({src})']
        return [f'  held in stage 2: {self.value:.4g} +- {self.std:.3g} (stage 1 '
                f'{fit.engine_brake_scale:.4g} +- {fit.engine_brake_std:.3g} combined with '
                f'the {src})']


def combine_scale(fit: Optional[VehicleFit], measured_fraction: float,
                  nominal: float = 1.0) -> ScaleEstimate:
    """
    Return the engine-brake scale to hold: stage 1 and the prior, inverse-variance weighted.

    The prior is ``nominal`` +- :data:`BUS_PRIOR_STD` where the bus reports the engine
    braking, +- :data:`MODEL_PRIOR_STD` where a model forms it (mixed by the energy share).
    """
    f = min(max(measured_fraction, 0.0), 1.0)
    prior_std = math.sqrt(f * BUS_PRIOR_STD ** 2 + (1.0 - f) * MODEL_PRIOR_STD ** 2)
    value, std = nominal, prior_std
    if fit is not None and fit.determined and math.isfinite(fit.engine_brake_std) \
            and fit.engine_brake_std > 0.0:
        w1, w0 = 1.0 / fit.engine_brake_std ** 2, 1.0 / prior_std ** 2
        value = (w1 * fit.engine_brake_scale + w0 * nominal) / (w1 + w0)
        std = 1.0 / math.sqrt(w1 + w0)
    return ScaleEstimate(value, std, prior_std, f, fit)
