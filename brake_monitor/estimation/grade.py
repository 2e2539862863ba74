# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Road grade from altitude and/or pitch against distance travelled: a two-state Kalman filter.

State ``[altitude z (m), grade g = dz/dx]`` evolves over distance travelled ``x`` (m, from wheel
speed), not over time, so a stopped truck neither learns nor forgets anything. The grade is a
random walk over distance (``grade.change_std_per_sqrt_km``); the exact discretisation of
``z' = g, g' = w`` over a step ``d`` gives ``F = [[1, d], [0, 1]]`` and
``Q = q [[d^3/3, d^2/2], [d^2/2, d]]`` with ``q = sigma_1km^2 / 1000 m``. The grade variance
is capped at ``grade.max_std^2``, the prior spread of road grades, by scaling the grade row and
column of P (which keeps P positive definite).

Measurements: altitude (VDS SPN 580, ``H = [1, 0]``) and pitch (VDS SPN 583, positive nose
up, ``grade = tan(pitch)``, ``H = [0, 1]``), each a scalar update with innovation gating.
Outages: with no fix the filter only predicts, so ``grade_std`` grows with distance; after
``grade.outage_s`` without a fix, or ``grade.reset_after_rejections`` rejected altitude fixes in
a row (a datum jump), the next altitude fix re-acquires the altitude (its variance set to the
fix's, its correlation with the grade dropped) while the grade estimate is kept.
"""

from dataclasses import dataclass
import math
from typing import Optional

from brake_monitor.errors import ConfigError, ParameterSource
from brake_monitor.estimation.kalman import KalmanFilter
from brake_monitor.settings.typed import ParameterGroup
import numpy as np
from numpy.typing import NDArray

_H_ALT = np.array([[1.0, 0.0]])
_H_GRADE = np.array([[0.0, 1.0]])


@dataclass(frozen=True)
class GradeFilterParams(ParameterGroup):
    """Parameters of the grade filter (node ``estimator``, ``grade.*``; defaults: config/)."""

    NODE = 'estimator'
    PREFIX = 'grade.'

    use_altitude: bool
    use_pitch: bool
    altitude_std_m: float
    pitch_std_rad: float
    change_std_per_sqrt_km: float
    max_std: float
    initial_covariance: tuple
    gate_sigma: float
    reset_after_rejections: int
    outage_s: float

    def validate(self, source: ParameterSource = None) -> None:
        """Check what the schema cannot: P0 a symmetric, positive definite 2x2, P0[1,1] capped."""
        cov = self.initial_covariance
        name = 'grade.initial_covariance'
        p = np.array(cov, dtype=float).reshape(2, 2)
        if not np.all(np.isfinite(p)) or p[0, 1] != p[1, 0]:
            raise ConfigError(name, f'{list(cov)} is not a symmetric matrix', source)
        if p[0, 0] <= 0.0 or np.linalg.det(p) <= 0.0:
            raise ConfigError(name, f'{list(cov)} is not positive definite', source)
        if p[1, 1] > self.max_std ** 2:
            raise ConfigError(name, f'grade variance {p[1, 1]:g} exceeds grade.max_std^2 '
                              f'{self.max_std ** 2:g}', source)


def random_walk_process(distance_m: float,
                        q: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Return ``(F, Q)`` of ``z' = g``, ``g' = white(q)`` over ``distance_m`` (exact)."""
    d = float(distance_m)
    f = np.array([[1.0, d], [0.0, 1.0]])
    qm = q * np.array([[d ** 3 / 3.0, d ** 2 / 2.0], [d ** 2 / 2.0, d]])
    return f, qm


class GradeEstimator:
    """
    Kalman filter of altitude and grade over distance travelled (filterpy ``KalmanFilter``).

    Call :meth:`predict_to` with the distance travelled before each update; feed
    :meth:`update_altitude` and :meth:`update_pitch`. :attr:`grade` and :attr:`grade_std` are
    valid at any time (prior ``0 +- sqrt(P0[1,1])`` before the first fix). ``params``: a
    :class:`GradeFilterParams` (None: :meth:`GradeFilterParams.defaults`, from config/).
    """

    def __init__(self, params: Optional[GradeFilterParams] = None) -> None:
        if params is None:
            params = GradeFilterParams.defaults()
        else:
            params.validate()
        self.params = params
        p = self.params
        self._q = p.change_std_per_sqrt_km ** 2 / 1000.0
        self._max_var = p.max_std ** 2
        self._p0 = np.array(p.initial_covariance, dtype=float).reshape(2, 2)
        self.kf = KalmanFilter(dim_x=2, dim_z=1)
        self.kf.P = self._p0.copy()
        self.kf.x = np.zeros((2, 1))
        self.distance_m = 0.0
        self.initialised = False  # altitude state tied to a fix
        self.last_fix_time: Optional[float] = None       # last accepted altitude or pitch
        self.last_altitude_time: Optional[float] = None  # last accepted altitude
        self.rejected_in_row = 0
        self.counters = {'altitude_fixes': 0, 'pitch_samples': 0, 'rejected': 0,
                         'reacquired': 0, 'outages': 0}

    # -- state ------------------------------------------------------------------------------
    @property
    def grade(self) -> float:
        """Return the grade estimate (rise over run; negative downhill)."""
        return float(self.kf.x[1, 0])

    @property
    def grade_std(self) -> float:
        """Return the standard deviation of the grade estimate."""
        return math.sqrt(max(float(self.kf.P[1, 1]), 0.0))

    @property
    def altitude_m(self) -> float:
        """Return the altitude estimate (m); NaN before the first altitude fix."""
        return float(self.kf.x[0, 0]) if self.initialised else math.nan

    @property
    def altitude_std_m(self) -> float:
        """Return the altitude standard deviation (m); NaN before the first altitude fix."""
        return math.sqrt(float(self.kf.P[0, 0])) if self.initialised else math.nan

    @property
    def covariance(self) -> NDArray[np.float64]:
        """Return a copy of the 2x2 covariance of [altitude, grade]."""
        return self.kf.P.copy()

    def memory_s(self, speed_mps: float) -> float:
        """
        Return the correlation time of the grade error at ``speed_mps`` (s): P_gg / (q v).

        A random walk tracked by a Kalman filter has an error that decorrelates over P/q of
        distance; during an outage P grows and so does the memory. Infinite when stopped.
        """
        speed = abs(speed_mps)
        if speed <= 0.0:
            return math.inf
        return float(self.kf.P[1, 1]) / (self._q * speed)

    def outage(self, now: float) -> bool:
        """Return True when no grade measurement was accepted for ``grade.outage_s``."""
        return self.last_fix_time is None or now - self.last_fix_time > self.params.outage_s

    # -- process ----------------------------------------------------------------------------
    def predict_to(self, distance_m: float) -> None:
        """Advance the state to ``distance_m`` travelled (no-op when not ahead)."""
        step = distance_m - self.distance_m
        if not step > 0.0:
            return
        f, q = random_walk_process(step, self._q)
        self.kf.predict(F=f, Q=q)
        self._cap_grade_variance()
        self.distance_m = float(distance_m)

    def _cap_grade_variance(self) -> None:
        var = float(self.kf.P[1, 1])
        if var > self._max_var:
            s = math.sqrt(self._max_var / var)
            scale = np.array([1.0, s])
            self.kf.P = self.kf.P * np.outer(scale, scale)

    # -- measurements -----------------------------------------------------------------------
    def _note_time(self, now: float) -> None:
        if self.last_fix_time is not None and now - self.last_fix_time > self.params.outage_s:
            self.counters['outages'] += 1

    def update_altitude(self, altitude_m: float, now: float) -> bool:
        """Apply an altitude fix (m) taken at time ``now`` (s); return True when accepted."""
        p = self.params
        if not p.use_altitude or not math.isfinite(altitude_m):
            return False
        self.counters['altitude_fixes'] += 1
        self._note_time(now)
        r = p.altitude_std_m ** 2
        lost = self.last_altitude_time is None or now - self.last_altitude_time > p.outage_s
        if not self.initialised or lost or self.rejected_in_row >= p.reset_after_rejections:
            self._acquire_altitude(altitude_m, r)
        elif not self._scalar_update(altitude_m, _H_ALT, r):
            self.rejected_in_row += 1
            return False
        self.rejected_in_row = 0
        self.last_altitude_time = now
        self.last_fix_time = now
        return True

    def _acquire_altitude(self, altitude_m: float, r: float) -> None:
        if self.initialised:
            self.counters['reacquired'] += 1
        self.kf.x[0, 0] = altitude_m
        self.kf.P[0, 0] = r
        self.kf.P[0, 1] = self.kf.P[1, 0] = 0.0
        self.initialised = True

    def update_pitch(self, pitch_rad: float, now: float) -> bool:
        """Apply a pitch sample (rad, positive nose up) as grade tan(pitch); True if accepted."""
        p = self.params
        if not p.use_pitch or not math.isfinite(pitch_rad) or abs(pitch_rad) >= 1.5:
            return False
        self.counters['pitch_samples'] += 1
        self._note_time(now)
        grade = math.tan(pitch_rad)
        # Linearised: d tan / d pitch = 1 + tan^2.
        r = (p.pitch_std_rad * (1.0 + grade * grade)) ** 2
        if not self._scalar_update(grade, _H_GRADE, r):
            return False
        self.last_fix_time = now
        return True

    def _scalar_update(self, z: float, h: NDArray[np.float64], r: float) -> bool:
        """Gate then apply one scalar measurement; return False when rejected."""
        innovation = z - float((h @ self.kf.x)[0, 0])
        s = float((h @ self.kf.P @ h.T)[0, 0]) + r
        if innovation * innovation > self.params.gate_sigma ** 2 * s:
            self.counters['rejected'] += 1
            return False
        self.kf.update(np.array([[z]]), R=np.array([[r]]), H=h)
        return True
