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

Force balance (issue 9, :mod:`brake_monitor.estimation.grade_force_balance`): two more states,
``b`` the grade-equivalent bias of the force balance (torque, resistance and mass-model errors
that persist; Gauss-Markov over distance, ``grade.force_balance.bias_std`` /
``bias_distance_m``) and ``r = m / m_prior`` the vehicle mass relative to its prior (random
walk over distance, ``grade.mass_change_std_per_sqrt_km``). A window of service-brake-free
driving gives ``y = (F_wheel - F_air) / (m_prior G)`` with the model
``h = r (delta a / G + sin(theta) + b + f cos(theta))``, ``tan(theta) = g``: an EKF update
(linearised at the state) that ties grade and mass together (Sahlholm and Johansson 2010;
Vahidi et al. 2005). A gross combination weight (CVW SPN 1760) updates ``r`` directly. Without
force-balance updates the two states stay at their priors, uncorrelated, and altitude and
grade evolve as in the two-state filter.

GNSS altitude bias: a fifth state ``b_z`` (Gauss-Markov over distance,
``grade.altitude_bias_std_m`` / ``grade.altitude_bias_distance_m``), the slowly wandering
error of GNSS altitude, so that an altitude fix measures ``z + b_z`` (``H = [1, 0, 0, 0, 1]``)
and ``grade.altitude_std_m`` is its fast part. With the force balance fixing the grade, a
drifting GNSS altitude moves ``b_z``, not the grade.

Brake law (issue 9, :mod:`brake_monitor.estimation.service_brake`): a sixth state ``kappa``,
the service-brake gain relative to its prior ``K0`` (prior 1 +-
``service_brake.gain_prior_std_fraction``, random walk over distance
``service_brake.gain_change_std_per_sqrt_km``, its variance capped at the prior's), and a
seventh ``omega``, the chambers' push-out offset in pedal units (prior
``service_brake.pedal_threshold_fraction`` +- ``threshold_std_fraction``, constant): the
force is ``K0 max(kappa u - omega, 0)`` with u the lagged pedal. A window with the pedal
applied is still a force-balance measurement: ``m a = F_wheel - K0 (kappa u - omega) - F_roll
- F_air - m g sin(theta)``, so ``y = r (...) + kappa K0 <u I> / (m0 G) - omega K0 <I> / (m0
G)`` (I: pushed out), linear in kappa and omega (two more columns of the same EKF update).
GNSS altitude anchors the grade's slow part, windows without braking separate kappa from the
grade, windows with braking give the grade while braking. Without pedal windows (the default:
``service_brake.use_pedal`` false) kappa and omega stay at their priors, uncorrelated, and the
other five states evolve as before. Braking windows rejected in a row release the gain (its
prior variance), not the grade.
"""

from dataclasses import dataclass
import math
from typing import Optional

from brake_monitor.errors import ConfigError, ParameterSource
from brake_monitor.estimation.kalman import KalmanFilter
from brake_monitor.settings.typed import ParameterGroup
import numpy as np
from numpy.typing import NDArray

_H_ALT = np.array([[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0]])
_H_GRADE = np.array([[0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]])
_H_MASS = np.array([[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]])
#: State indices: altitude, grade, force-balance bias, relative mass, GNSS altitude bias,
#: relative service-brake gain and the chambers' push-out offset (issue 9, service_brake.py).
I_ALT, I_GRADE, I_BIAS, I_MASS, I_ALT_BIAS, I_GAIN, I_OFFSET = 0, 1, 2, 3, 4, 5, 6
N_STATES = 7
_G = 9.80665  # standard gravity, as physics.resistances.G
#: While altitude or pitch are being received, the force balance waits until they brought the
#: grade std below this, or for at most FORCE_BALANCE_WAIT_S after the first fix: a service
#: brake the switches do not report (issue 8) would otherwise pull an unconverged grade onto
#: the balance's, where the gate could not catch it later.
FORCE_BALANCE_WAIT_STD = 0.01
FORCE_BALANCE_WAIT_S = 20.0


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
    # issue 9: the force-balance grade measurement and the mass state
    use_force_balance: bool
    force_balance_period_s: float
    force_balance_bias_std: float
    force_balance_bias_distance_m: float
    force_balance_min_speed_mps: float
    force_balance_max_accel_mps2: float
    force_balance_speed_std_mps: float
    force_balance_settle_s: float
    rotating_mass_factor: float
    mass_change_std_per_sqrt_km: float
    use_cvw: bool
    mass_cvw_std_fraction: float
    mass_cvw_range: tuple
    altitude_bias_std_m: float
    altitude_bias_distance_m: float
    # issue 9 part 2: honest window noise (the persistent part is the bias state)
    force_balance_white_fraction: float
    force_balance_torque_resolution_fraction: float
    force_balance_reset_after_rejections: int
    force_balance_max_evidence_fraction: float
    # issue 9 part 2: a loaded road profile's grade as a measurement (grade_profile.py)
    profile_use: bool
    profile_file: str
    profile_grade_std: float
    profile_period_m: float
    profile_max_chainage_std_m: float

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

    def __init__(self, params: Optional[GradeFilterParams] = None,
                 mass_prior_kg: float = 1.0, mass_prior_std_fraction: float = 0.05,
                 gain_prior_std_fraction: float = 0.3,
                 gain_change_std_per_sqrt_km: float = 0.05,
                 pedal_threshold: float = 0.045, pedal_threshold_std: float = 0.01) -> None:
        if params is None:
            params = GradeFilterParams.defaults()
        else:
            params.validate()
        self.params = params
        p = self.params
        self._q = p.change_std_per_sqrt_km ** 2 / 1000.0
        self._max_var = p.max_std ** 2
        self._p0 = np.zeros((N_STATES, N_STATES))
        self._p0[:2, :2] = np.array(p.initial_covariance, dtype=float).reshape(2, 2)
        self._p0[I_BIAS, I_BIAS] = p.force_balance_bias_std ** 2
        self._p0[I_MASS, I_MASS] = max(mass_prior_std_fraction, 1e-6) ** 2
        self._p0[I_ALT_BIAS, I_ALT_BIAS] = p.altitude_bias_std_m ** 2
        self._gain_var0 = max(gain_prior_std_fraction, 1e-6) ** 2
        self._gain_q = gain_change_std_per_sqrt_km ** 2 / 1000.0
        self._p0[I_GAIN, I_GAIN] = self._gain_var0
        self._p0[I_OFFSET, I_OFFSET] = max(pedal_threshold_std, 1e-6) ** 2
        self.mass_prior_kg = float(mass_prior_kg)
        self.mass_prior_std_fraction = float(mass_prior_std_fraction)
        self.kf = KalmanFilter(dim_x=N_STATES, dim_z=1)
        self.kf.P = self._p0.copy()
        self.kf.x = np.zeros((N_STATES, 1))
        self.kf.x[I_MASS, 0] = 1.0
        self.kf.x[I_GAIN, 0] = 1.0
        self.kf.x[I_OFFSET, 0] = pedal_threshold
        self.brake_gain_updates = 0  # force-balance windows with the pedal applied
        self._brake_rejected_in_row = 0
        self.mass_measured = False  # a CVW weight was applied
        self.force_balance_updates = 0
        self.last_sensor_time: Optional[float] = None  # last accepted altitude or pitch
        self.first_sensor_time: Optional[float] = None
        self.distance_m = 0.0
        self.initialised = False  # altitude state tied to a fix
        self.last_fix_time: Optional[float] = None       # last accepted altitude or pitch
        self.last_altitude_time: Optional[float] = None  # last accepted altitude
        self.rejected_in_row = 0
        self._fb_rejected_in_row = 0  # force-balance windows rejected in a row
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
        return self.kf.P[:2, :2].copy()

    @property
    def full_covariance(self) -> NDArray[np.float64]:
        """Return a copy of the covariance of all six states (see ``I_*``)."""
        return self.kf.P.copy()

    @property
    def mass_kg(self) -> float:
        """Return the vehicle mass estimate (kg): the prior times the relative mass state."""
        return self.mass_prior_kg * float(self.kf.x[I_MASS, 0])

    @property
    def mass_std_kg(self) -> float:
        """Return the standard deviation of the mass estimate (kg)."""
        return self.mass_prior_kg * math.sqrt(max(float(self.kf.P[I_MASS, I_MASS]), 0.0))

    @property
    def brake_gain(self) -> float:
        """Return the service-brake gain relative to its prior (kappa, service_brake.py)."""
        return float(self.kf.x[I_GAIN, 0])

    @property
    def brake_gain_std(self) -> float:
        """Return the standard deviation of the relative brake gain."""
        return math.sqrt(max(float(self.kf.P[I_GAIN, I_GAIN]), 0.0))

    @property
    def pedal_offset(self) -> float:
        """Return the chambers' push-out offset omega (pedal fraction x relative gain)."""
        return float(self.kf.x[I_OFFSET, 0])

    @property
    def brake_law_covariance(self) -> NDArray[np.float64]:
        """Return a copy of the 2x2 covariance of [kappa, omega]."""
        return self.kf.P[I_GAIN:I_OFFSET + 1, I_GAIN:I_OFFSET + 1].copy()

    @property
    def force_balance_bias(self) -> float:
        """Return the force balance's grade-equivalent bias estimate (fraction)."""
        return float(self.kf.x[I_BIAS, 0])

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
        f2, q2 = random_walk_process(step, self._q)
        p = self.params
        phi = math.exp(-step / p.force_balance_bias_distance_m)
        phi_z = math.exp(-step / p.altitude_bias_distance_m)
        f = np.eye(N_STATES)
        f[:2, :2] = f2
        f[I_BIAS, I_BIAS] = phi
        f[I_ALT_BIAS, I_ALT_BIAS] = phi_z
        q = np.zeros((N_STATES, N_STATES))
        q[:2, :2] = q2
        q[I_BIAS, I_BIAS] = p.force_balance_bias_std ** 2 * (1.0 - phi * phi)
        q[I_ALT_BIAS, I_ALT_BIAS] = p.altitude_bias_std_m ** 2 * (1.0 - phi_z * phi_z)
        q[I_MASS, I_MASS] = p.mass_change_std_per_sqrt_km ** 2 * step / 1000.0
        q[I_GAIN, I_GAIN] = self._gain_q * step
        self.kf.predict(F=f, Q=q)
        self._cap_grade_variance()
        self._cap_gain_variance()
        self.distance_m = float(distance_m)

    def _cap_grade_variance(self) -> None:
        var = float(self.kf.P[1, 1])
        if var > self._max_var:
            s = math.sqrt(self._max_var / var)
            scale = np.ones(N_STATES)
            scale[I_GRADE] = s
            self.kf.P = self.kf.P * np.outer(scale, scale)

    def _cap_gain_variance(self) -> None:
        """Cap the gain's variance at its prior's (scaling its row and column: P stays PD)."""
        var = float(self.kf.P[I_GAIN, I_GAIN])
        if var > self._gain_var0:
            scale = np.ones(N_STATES)
            scale[I_GAIN] = math.sqrt(self._gain_var0 / var)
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
        self.last_sensor_time = now
        if self.first_sensor_time is None:
            self.first_sensor_time = now
        return True

    def _acquire_altitude(self, altitude_m: float, r: float) -> None:
        if self.initialised:
            self.counters['reacquired'] += 1
        self.kf.x[0, 0] = altitude_m - float(self.kf.x[I_ALT_BIAS, 0])
        self.kf.P[0, 0] = r
        self.kf.P[0, 1:] = 0.0
        self.kf.P[1:, 0] = 0.0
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
        self.last_sensor_time = now
        if self.first_sensor_time is None:
            self.first_sensor_time = now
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

    # -- issue 9: force balance and mass ------------------------------------------------------
    def update_force_balance(self, wheel_minus_air_n: float, accel_mps2: float,
                             rolling_coefficient: float, variance_n2: float,
                             now: float, pedal_force_n: float = 0.0,
                             pedal_offset_n: float = 0.0) -> bool:
        """
        Apply one force-balance window (EKF); return True when accepted.

        ``wheel_minus_air_n``: engine drive minus engine braking and retarder at the wheels,
        minus air drag (N), over a window without service braking; ``accel_mps2`` the window's
        acceleration, ``rolling_coefficient`` f (Eq. 4), ``variance_n2`` the force variance
        from the input sigmas. Model ``y = r (delta a / G + sin(theta) + b + f cos(theta))``
        ``+ (kappa pedal_force_n - omega pedal_offset_n) / (m0 G)``; ``pedal_force_n`` = K0 x
        the window's mean of the lagged pedal while pushed out, ``pedal_offset_n`` = K0 x the
        part of the window pushed out (both 0: no service braking).
        """
        p = self.params
        m0 = self.mass_prior_kg
        if not p.use_force_balance or not (math.isfinite(wheel_minus_air_n)
                                           and math.isfinite(accel_mps2)
                                           and math.isfinite(pedal_force_n)
                                           and math.isfinite(pedal_offset_n)
                                           and math.isfinite(variance_n2) and m0 > 0.0):
            return False
        if self._waiting_for_sensors(now):
            self.counters['force_balance_waiting'] = \
                self.counters.get('force_balance_waiting', 0) + 1
            return False
        x = self.kf.x[:, 0]
        g, b, r = float(x[I_GRADE]), float(x[I_BIAS]), float(x[I_MASS])
        c = 1.0 / math.sqrt(1.0 + g * g)
        sin_t = g * c
        base = p.rotating_mass_factor * accel_mps2 / _G + sin_t + b + rolling_coefficient * c
        braking = pedal_force_n > 0.0
        c_gain = pedal_force_n / (m0 * _G)
        c_offset = pedal_offset_n / (m0 * _G)
        h_val = r * base + float(x[I_GAIN]) * c_gain - float(x[I_OFFSET]) * c_offset
        # d sin/d tan = c^3, d cos/d tan = -tan c^3
        h = np.array([[0.0, r * (c ** 3) * (1.0 - rolling_coefficient * g), r, base, 0.0,
                       c_gain, -c_offset]])
        y = wheel_minus_air_n / (m0 * _G)
        rr = variance_n2 / (m0 * _G) ** 2
        innovation = y - h_val
        s = float((h @ self.kf.P @ h.T)[0, 0]) + rr
        if not s > 0.0:
            return False
        if innovation * innovation > p.gate_sigma ** 2 * s and braking:
            return self._reject_braking_window(h, rr)
        if innovation * innovation > p.gate_sigma ** 2 * s:
            self.counters['force_balance_rejected'] = \
                self.counters.get('force_balance_rejected', 0) + 1
            self._fb_rejected_in_row += 1
            if self._fb_rejected_in_row < p.force_balance_reset_after_rejections:
                return False
            self._release_grade()  # windows agree against the state: a grade step
            h[0, I_GRADE] = r * (c ** 3) * (1.0 - rolling_coefficient * g)
            s = float((h @ self.kf.P @ h.T)[0, 0]) + rr
        if braking:
            self._brake_rejected_in_row = 0
            self.brake_gain_updates += 1
            self.counters['brake_gain_updates'] = self.brake_gain_updates
        else:
            self._fb_rejected_in_row = 0
        z_lin = innovation + float((h @ self.kf.x)[0, 0])
        self.kf.update(np.array([[z_lin]]), R=np.array([[rr]]), H=h)
        self._cap_grade_variance()
        self.force_balance_updates += 1
        self.counters['force_balance_updates'] = self.force_balance_updates
        self._note_time(now)
        self.last_fix_time = now
        return True

    def _reject_braking_window(self, h: NDArray[np.float64], rr: float) -> bool:
        """
        Count a rejected window with the pedal applied; release the gain after several.

        Windows that agree with each other against the state while braking say the gain
        moved (fade), not the grade: the gain's variance goes back to its prior's, its
        correlations dropped. Return False (the window is not applied).
        """
        self.counters['brake_windows_rejected'] = \
            self.counters.get('brake_windows_rejected', 0) + 1
        self._brake_rejected_in_row += 1
        if self._brake_rejected_in_row >= self.params.force_balance_reset_after_rejections:
            self.counters['brake_gain_released'] = \
                self.counters.get('brake_gain_released', 0) + 1
            self._forget_state(I_GAIN, self._gain_var0)
            self._brake_rejected_in_row = 0
        return False

    def _release_grade(self) -> None:
        """
        Forget the grade after force-balance windows were rejected in a row (a grade step).

        A random walk cannot follow a step between two road sections; windows that agree
        with each other against the state say the state is wrong. The grade variance is set
        to ``grade.max_std^2`` and its correlations dropped (P stays positive definite).
        """
        self.counters['force_balance_released'] = \
            self.counters.get('force_balance_released', 0) + 1
        self._forget_state(I_GRADE, self._max_var)
        self._fb_rejected_in_row = 0

    def _forget_state(self, index: int, variance: float) -> None:
        """Set the variance of state ``index``, its correlations dropped (P stays PD)."""
        self.kf.P[index, :] = 0.0
        self.kf.P[:, index] = 0.0
        self.kf.P[index, index] = variance

    def _waiting_for_sensors(self, now: float) -> bool:
        """Return True while altitude / pitch, being received, have not converged yet."""
        last, first = self.last_sensor_time, self.first_sensor_time
        if last is None or first is None or now - last > self.params.outage_s:
            return False
        return self.grade_std > FORCE_BALANCE_WAIT_STD and now - first < FORCE_BALANCE_WAIT_S

    def force_balance_grade(self, wheel_minus_air_n: float, accel_mps2: float,
                            rolling_coefficient: float, pedal_force_n: float = 0.0,
                            pedal_offset_n: float = 0.0) -> float:
        """Return the grade the window alone implies at the current mass, bias, gain."""
        r = float(self.kf.x[I_MASS, 0])
        m = self.mass_prior_kg * r
        if not m > 0.0:
            return math.nan
        wheel_minus_air_n -= self.brake_gain * pedal_force_n - self.pedal_offset * pedal_offset_n
        sin_t = (wheel_minus_air_n / (m * _G) - self.params.rotating_mass_factor * accel_mps2
                 / _G - rolling_coefficient - self.force_balance_bias)
        sin_t = min(max(sin_t, -0.95), 0.95)
        return sin_t / math.sqrt(1.0 - sin_t * sin_t)

    def update_profile_grade(self, grade: float, variance: float, now: float) -> bool:
        """Apply a road profile's grade at the matched chainage ; True when accepted."""
        if not (math.isfinite(grade) and variance > 0.0):
            return False
        if not self._scalar_update(grade, _H_GRADE, variance):
            return False
        self._note_time(now)
        self.last_fix_time = now
        return True

    def update_mass(self, mass_kg: float, std_kg: float) -> bool:
        """Apply a mass measurement (kg, e.g. CVW SPN 1760) with its std; True when accepted."""
        m0 = self.mass_prior_kg
        if not (math.isfinite(mass_kg) and std_kg > 0.0 and m0 > 0.0):
            return False
        if not self._scalar_update(mass_kg / m0, _H_MASS, (std_kg / m0) ** 2):
            return False
        self.mass_measured = True
        return True
