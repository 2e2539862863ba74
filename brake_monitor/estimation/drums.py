# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Drum temperature of each drum group: the calibrated thermal model inside a Kalman filter.

Process model: the paper's drum model (Eq. 7-11, :class:`~brake_monitor.physics.drum_model.
PaperDrumModel`, or GSRS behind the same interface), exact over a step with the inputs held::

    m_d c_d dT/dt = eta P - h A (1 + eps) (T - T_inf)
    T(t + dt) = T_ss + (T - T_ss) exp(-a (1 + eps) dt),   T_ss = T_inf + g P / (1 + eps)

with ``a = h A / (m_d c_d)`` and ``g = eta / (h A)`` from the model. The friction power at one
drum of group j is ``P_j = beta_j / n_j (F_sb + dF) v (1 + b_j)`` (Eq. 11's beta): F_sb is the
service-brake force of the energy balance (Eq. 2, 6, 13, :func:`~brake_monitor.physics.drum_model.
service_brake_force_n`) from speed, acceleration, grade, engine braking (Eq. 14, Table 6) and
retarder.

State ``[T_1..T_G, b_1..b_G, dF, eps]``: the group temperatures, and the input errors that
persist (so that their effect on the temperature accumulates instead of averaging out):

- ``b_j`` relative error of group j's brake force share (brake factor spread), random walk;
- ``dF`` error of the service-brake force (N), first-order Gauss-Markov in time with the
  stationary spread ``sigma_F`` the inputs imply: ``m g cos(theta) grade_std`` (the grade
  filter's uncertainty propagated), mass, engine brake, retarder and resistance errors; its
  variance is capped at ``sigma_F^2``;
- ``eps`` relative error of the cooling rate (Eq. 10; with thermal_model paper_radiation
  also of its radiation loss), random walk.

Fast input errors (acceleration from speed differences) and unmodelled effects enter as white
process noise. The filter is a linearised (extended) Kalman filter: filterpy's
``KalmanFilter.predict`` with the Jacobian as F and the exact mean step as the input term.
Thermocouples (``drum_temperature_c.<name>``) update the group whose name ``<name>`` is or
starts with; a sensor on a single drum gets a persistent offset state of its own (the
drum-to-drum spread), so that it cannot make its group more certain than the spread allows.
Offsets of several sensors in one group are deviations from the group mean (prior
``s^2 (I - J/n)``, :meth:`DrumEstimator.offset_correlation`): they average zero, and the group
temperature is the mean of its measured drums.
"""

from dataclasses import dataclass, replace
import math
import re
from typing import Optional, TYPE_CHECKING

from brake_monitor.errors import ConfigError, ParameterSource
from brake_monitor.estimation.kalman import KalmanFilter
from brake_monitor.physics.drum_model import DrumThermalModel
from brake_monitor.physics.parked_cooling import parked_cooling_scale, ParkedCooling
from brake_monitor.physics.thermal_model import make_thermal_model
from brake_monitor.settings.typed import ParameterGroup
import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from brake_monitor.settings.model import Config, Drums

_FIELDS_PER_GROUP = ('initial_temperature_std_c', 'share_std_fraction')


@dataclass(frozen=True)
class DrumFilterParams(ParameterGroup):
    """Parameters of the drum filter (node ``estimator``, ``drum.*``; defaults: config/)."""

    NODE = 'estimator'
    PREFIX = 'drum.'

    thermal_model: str
    initial_temperature_std_c: tuple
    initial_offset_c: float
    mass_std_fraction: float
    engine_brake_std_fraction: float
    retarder_std_fraction: float
    resistance_std_fraction: float
    acceleration_std_mps2: float
    force_error_time_constant_s: float
    share_std_fraction: tuple
    bias_drift_per_sqrt_h: float
    convection_std_fraction: float
    temperature_noise_c_per_sqrt_s: float
    use_thermocouples: bool
    thermocouple_std_c: float
    drum_spread_std_fraction: float
    gate_sigma: float
    require_brake_switch: bool
    offset_common_std_fraction: float
    thermocouple_lag_s: float
    model_force_std_fraction: float  # issue 9: the uncalibrated model's service-force error

    def validate(self, drums: 'Drums',  # type: ignore[override]  # needs the drums
                 source: ParameterSource = None) -> 'DrumFilterParams':
        """Check the per-group lists against ``drums.groups``; return self (ConfigError if not)."""
        n = len(drums.groups)
        for field in _FIELDS_PER_GROUP:
            values = getattr(self, field)
            if len(values) != n:
                raise ConfigError(f'drum.{field}', f'has {len(values)} items but drums.groups '
                                  f'has {n}', source)
        return self

    @classmethod
    def from_params(cls, params: dict,  # type: ignore[override]  # drums, not **context
                    drums: 'Drums', source: ParameterSource = None) -> 'DrumFilterParams':
        """Build from a flat node parameter dict (``drum.*`` keys) and check it for ``drums``."""
        return super().from_params(params, source, drums=drums)

    @classmethod
    def defaults(cls,  # type: ignore[override]  # drums, not **context
                 drums: 'Drums') -> 'DrumFilterParams':
        """Build from the package's config/ and check it for ``drums`` (three groups there)."""
        return super().defaults(drums=drums)


@dataclass
class DrumInputs:
    """
    Inputs held over the next step.

    ``service_force_n`` is the service-brake force of the energy balance (>= 0); ``coupled``
    says whether the service brakes act (brake switch on, or force > 0 without a switch), so
    that the force error dF reaches the drums; ``force_std_n`` is the stationary spread of dF,
    ``white_force_psd_n2s`` the spectral density of fast force errors (N^2 s).
    """

    speed_mps: float = 0.0
    ambient_c: float = 20.0
    service_force_n: float = 0.0
    coupled: bool = False
    force_std_n: float = 0.0
    white_force_psd_n2s: float = 0.0


class DrumEstimator:
    """
    Kalman filter of the drum group temperatures (filterpy ``KalmanFilter``).

    Use: :meth:`initialise` once (ambient), then per output step :meth:`predict_to` the step's
    time and :meth:`set_inputs` for the next interval; :meth:`update_thermocouple` at any
    time. :attr:`temperatures_c` and :attr:`stds_c` are per group, in ``drums.groups`` order.
    ``params``: a :class:`DrumFilterParams` (None: :meth:`DrumFilterParams.defaults`).
    """

    def __init__(self, config: 'Config', params: Optional[DrumFilterParams] = None,
                 model: Optional[DrumThermalModel] = None) -> None:
        self.config = config
        self.drums = config.drums
        self.params = (params or DrumFilterParams.defaults(self.drums)).validate(self.drums)
        self.model = model or make_thermal_model(self.params.thermal_model, config)
        self.names = self.drums.names
        g = len(self.names)
        self.n_groups = g
        self._i_force = 2 * g
        self._i_eps = 2 * g + 1
        # two_node: a hub temperature per group after eps (physics/two_node.py)
        self.hub_node = bool(getattr(self.model, 'hub_node', False))
        self._i_hub = 2 * g + 2
        # drum.thermocouple_lag_s > 0: what a lagged thermocouple on each group reads, a state
        self.lagged = self.params.thermocouple_lag_s > 0.0
        self._i_lag = self._i_hub + (g if self.hub_node else 0)
        self._n_base = self._i_lag + (g if self.lagged else 0)
        self.kf = KalmanFilter(dim_x=self._n_base, dim_z=1)
        self._per_drum_share = np.array([grp.brake_force_share / grp.count
                                         for grp in self.drums.groups])
        self._heat_capacity = np.array([grp.heat_capacity_j_per_k for grp in self.drums.groups])
        self.inputs = DrumInputs()
        self.time: Optional[float] = None
        self.counters = {'thermocouple_updates': 0, 'thermocouple_rejected': 0,
                         'thermocouple_unmatched': 0}
        self._group_of: dict[str, Optional[tuple[int, bool]]] = {}
        # single-drum thermocouple -> index of its offset state
        self._sensor_index: dict[str, int] = {}
        self._reset_offset_groups()
        self._resize(self._n_base)
        self._idx = np.arange(g)
        self._zero_power = np.zeros(g)
        self._share_list = self._per_drum_share.tolist()
        self._coef_key: Optional[tuple[float, float]] = None
        # a gap in the inputs: (start time, state at the start, the inputs held before it)
        self._gap: Optional[tuple[float, NDArray[np.float64], DrumInputs]] = None
        self._coef: Optional[tuple[list[float], list[float]]] = None
        self._drift_var_per_s = self.params.bias_drift_per_sqrt_h ** 2 / 3600.0
        self._temp_var_per_s = self.params.temperature_noise_c_per_sqrt_s ** 2
        # issue 9: a standing truck's drums cool by natural convection + radiation
        self.parked = ParkedCooling.from_params(getattr(config, 'params', None))

    # -- state ------------------------------------------------------------------------------
    @property
    def initialised(self) -> bool:
        """Return True once :meth:`initialise` ran."""
        return self.time is not None

    @property
    def temperatures_c(self) -> NDArray[np.float64]:
        """Return the group temperatures (deg C); before :meth:`initialise` the prior."""
        if not self.initialised:
            return np.full(self.n_groups, self.inputs.ambient_c + self.params.initial_offset_c)
        return self.kf.x[:self.n_groups, 0].copy()

    @property
    def stds_c(self) -> NDArray[np.float64]:
        """Return the group temperature standard deviations (deg C)."""
        if not self.initialised:
            return np.array(self.params.initial_temperature_std_c, dtype=float)
        return np.sqrt(np.maximum(np.diag(self.kf.P)[:self.n_groups], 0.0))

    @property
    def hub_temperatures_c(self) -> Optional[NDArray[np.float64]]:
        """Return the hub/wheel temperatures per group (deg C; two_node only, else None)."""
        if not self.hub_node or not self.initialised:
            return None
        return self.kf.x[self._i_hub:self._i_hub + self.n_groups, 0].copy()

    @property
    def covariance(self) -> NDArray[np.float64]:
        """Return a copy of the full state covariance."""
        return self.kf.P.copy()

    @property
    def force_error_n(self) -> float:
        """Return the estimated service-brake force error dF (N)."""
        return float(self.kf.x[self._i_force, 0])

    def initialise(self, time_s: float, ambient_c: float, force_std_n: float = 0.0) -> None:
        """Start at ``ambient + drum.initial_offset_c`` with the initial covariance."""
        p = self.params
        g = self.n_groups
        x = np.zeros((self._n_base, 1))
        x[:g, 0] = ambient_c + p.initial_offset_c
        parts: list[NDArray[np.float64]] = [
            np.square(p.initial_temperature_std_c), np.square(p.share_std_fraction),
            np.array([force_std_n ** 2, p.convection_std_fraction ** 2])]
        if self.hub_node:  # hubs start as the drums, as uncertain
            x[self._i_hub:self._i_hub + g, 0] = ambient_c + p.initial_offset_c
            parts.append(np.square(p.initial_temperature_std_c))
        if self.lagged:  # the sensors read the drums at the start (correlated, below)
            x[self._i_lag:self._i_lag + g, 0] = ambient_c + p.initial_offset_c
            parts.append(np.square(p.initial_temperature_std_c) + self._LAG_START_VAR)
        var: NDArray[np.float64] = np.concatenate(parts)
        self.kf = KalmanFilter(dim_x=self._n_base, dim_z=1)
        self.kf.x = x
        self.kf.P = np.diag(var)
        if self.lagged:
            idx = np.arange(g)
            self.kf.P[idx, idx + self._i_lag] = self.kf.P[idx + self._i_lag, idx] = var[:g]
        self._sensor_index = {}
        self._reset_offset_groups()
        self._resize(self._n_base)
        self.time = float(time_s)
        self.inputs = DrumInputs(ambient_c=ambient_c, force_std_n=force_std_n)

    def set_inputs(self, inputs: DrumInputs) -> None:
        """Hold ``inputs`` (a DrumInputs) from now until the next step."""
        self.inputs = inputs

    # -- gaps in the inputs -----------------------------------------------------------------
    def begin_gap(self) -> None:
        """
        No inputs from now on (a logger gap): hold standstill inputs until :meth:`end_gap`.

        The mean follows standstill (speed 0, no brake power: the drums cool, Eq. 7-8 with
        P = 0); what the truck really did over the gap is unknown, so :meth:`end_gap` widens
        the covariance by the other bound, the inputs held before the gap.
        """
        if self._gap is not None or not self.initialised:
            return
        assert self.time is not None  # initialised
        self._gap = (self.time, self.kf.x.copy(), self.inputs)
        self.inputs = replace(self.inputs, speed_mps=0.0, service_force_n=0.0, coupled=False)

    def end_gap(self) -> None:
        """
        Close the gap begun by :meth:`begin_gap` (call after predicting to its end).

        The temperatures the inputs held before the gap would have reached by now minus the
        standstill ones, ``d``, is the spread of the two bounds of the unknown gap; the
        temperature covariance grows by ``d d'`` (one sigma reaches the held-inputs bound).
        """
        if self._gap is None:
            return
        t0, x0, held = self._gap
        self._gap = None
        if len(x0) < self.kf.dim_x:  # a sensor's offset state added during the gap: mean 0
            x0 = np.vstack([x0, np.zeros((self.kf.dim_x - len(x0), 1))])
        assert self.time is not None  # initialised
        dt = self.time - t0
        if not dt > 0.0:
            return
        x_still = self.transition(dt, x0)[1]  # the held inputs now are the standstill ones
        x_held = self.transition(dt, x0, held)[1]
        g = self.n_groups
        d = x_held[:g] - x_still[:g]
        self.kf.P[:g, :g] += np.outer(d, d)

    # -- process ----------------------------------------------------------------------------
    def per_drum_power_w(self, inputs: Optional[DrumInputs] = None) -> NDArray[np.float64]:
        """Return the nominal friction power at one drum of each group (W) for ``inputs``."""
        u = inputs or self.inputs
        return self._per_drum_share * u.service_force_n * abs(u.speed_mps)

    def predict_to(self, time_s: float) -> None:
        """Advance to ``time_s`` with the held inputs (no-op when not ahead)."""
        dt = time_s - self.time  # type: ignore[operator]  # called once initialised
        if not dt > 0.0:
            return
        f, x_new, q = self.transition(dt)
        # Linearised step: P = F P F' + Q; the mean follows the exact solution (B u term).
        self.kf.predict(u=x_new[:, None] - f @ self.kf.x, B=self._eye, F=f, Q=q)
        self._cap_force_variance()
        self.time = float(time_s)

    def transition(self, dt: float, state: Optional[NDArray[np.float64]] = None,
                   inputs: Optional[DrumInputs] = None
                   ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """
        Return ``(F, x_new, Q)`` of a step of ``dt`` seconds.

        From ``state`` (a column, default the filter's) with ``inputs`` (default the held ones).
        """
        # Scalar loop over the few groups: much faster than numpy on arrays of three.
        u = self.inputs if inputs is None else inputs
        if self.lagged:
            return self._with_lag(dt, self.kf.x if state is None else state, u)
        return self._transition_base(dt, state, u)

    def _transition_base(self, dt: float, state: Optional[NDArray[np.float64]],
                         u: DrumInputs
                         ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Return ``(F, x_new, Q)`` of the thermal states (lag states: identity, no noise)."""
        if self.hub_node:
            return self._transition_two_node(dt, self.kf.x if state is None else state, u)
        g = self.n_groups
        x = (self.kf.x if state is None else state)[:, 0].tolist()
        i_f, i_e = self._i_force, self._i_eps
        force_err, eps = x[i_f], x[i_e]
        one_eps = max(1.0 + eps, 0.2)
        speed = abs(u.speed_mps)
        if getattr(self.model, 'temperature_dependent', False):  # paper_radiation: h_r(T)
            a0s, gains = self._coefficients_at(speed, u.ambient_c, x[:g])
        else:
            a0s, gains = self._coefficients(speed, u.ambient_c)
        if self.parked.applies(speed):
            a0s, gains = self._parked_coefficients(a0s, gains, x[:g], u.ambient_c)
        rho = math.exp(-dt / self.params.force_error_time_constant_s)
        x_new = list(x)
        x_new[i_f] = force_err * rho
        f = self._eye.copy()
        q = self._zeros.copy()
        f[i_f, i_f] = rho
        jw = []
        temp_var = self._temp_var_per_s * dt
        for j in range(g):
            a0, gain, share = a0s[j], gains[j], self._share_list[j]
            coupling = share * speed if u.coupled else 0.0  # W per N
            nominal = share * u.service_force_n * speed
            power = nominal * (1.0 + x[g + j]) + coupling * force_err
            phi = math.exp(-a0 * one_eps * dt)
            t_ss = u.ambient_c + gain * power / one_eps
            temp = x[j]
            x_new[j] = t_ss + (temp - t_ss) * phi
            k = (1.0 - phi) * gain / one_eps
            f[j, j] = phi
            f[j, g + j] = k * nominal
            f[j, i_f] = k * coupling
            f[j, i_e] = -k * power / one_eps - (temp - t_ss) * a0 * dt * phi
            q[j, j] = temp_var
            jw.append(a0 * gain * coupling)
        # Fast force errors: dT = (eta / (m c)) beta/n v int(F_w dt); white with density S.
        white = u.white_force_psd_n2s * dt
        if white > 0.0 and u.coupled:
            jw_array = np.array(jw)
            q[:g, :g] += np.outer(jw_array, jw_array) * white
        self._add_parameter_noise(q, dt, g, len(x), i_e, i_f, rho, u.force_std_n)
        return f, np.array(x_new), q

    def _add_parameter_noise(self, q: NDArray[np.float64], dt: float, g: int, n: int,
                             i_e: int, i_f: int, rho: float, force_std_n: float) -> None:
        """
        Add the process noise of the slow states to ``q`` over ``dt`` (both thermal models).

        Power-share errors, the emissivity factor and the single-drum sensor offsets drift
        (random walk); the force error is first order with correlation ``rho`` over ``dt``.
        """
        drift = self._drift_var_per_s * dt
        for j in range(g, 2 * g):
            q[j, j] = drift
        q[i_e, i_e] = drift
        for j in range(self._n_base, n):  # single-drum sensor offsets (states < n)
            q[j, j] = drift
        self._add_offset_drift_correlation(q, drift)
        q[i_f, i_f] = force_std_n ** 2 * (1.0 - rho * rho)

    #: Variance of a lag state's own error (K^2), at the start and stationary over time:
    #: keeps P positive definite.
    _LAG_START_VAR = 0.01

    def _with_lag(self, dt: float, state: NDArray[np.float64], u: DrumInputs
                  ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """
        Return ``(F, x_new, Q)`` with the thermocouple lag states y_j (drum.thermocouple_lag_s).

        A first-order sensor tau dy/dt = T_d - y over a step with the drum temperature linear
        from T0 to T1 (exact for that): y1 = e y0 + c0 T0 + c1 T1, e = exp(-dt / tau),
        r = tau (1 - e) / dt, c1 = 1 - r, c0 = r - e. T1 is the thermal step's, so y's row of F
        is c1 times T's plus c0 on T0 and e on y0, and T's process noise reaches y times c1.
        """
        f, x_new, q = self._transition_base(dt, state, u)
        drums = self._idx
        lags = drums + self._i_lag
        tau = self.params.thermocouple_lag_s
        one_minus_e = -math.expm1(-dt / tau)
        e = 1.0 - one_minus_e
        r = tau * one_minus_e / dt
        c1, c0 = 1.0 - r, r - e
        x0 = state[:, 0]
        x_new = np.asarray(x_new, dtype=float).copy()
        x_new[lags] = c1 * x_new[drums] + c0 * x0[drums] + e * x0[lags]
        f_t = f[drums, :].copy()
        f[lags, :] = c1 * f_t
        f[lags, drums] += c0
        f[lags, lags] += e
        m = np.eye(q.shape[0])
        m[lags, :] = 0.0
        m[lags, drums] = c1
        q = m @ q @ m.T
        # the sensor's own error: Gauss-Markov with stationary variance _LAG_START_VAR, so that
        # sensor and drum never become one state (a long step leaves y = T otherwise)
        q[lags, lags] += self._LAG_START_VAR * (1.0 - e * e)
        return f, x_new, q

    def _transition_two_node(self, dt: float, state: NDArray[np.float64], u: DrumInputs
                             ) -> tuple[NDArray[np.float64], NDArray[np.float64],
                                        NDArray[np.float64]]:
        """
        Return ``(F, x_new, Q)`` of a step with drum and hub nodes (thermal_model two_node).

        The mean: the exact 2 x 2 step of each group (TwoNodeDrumModel.transition_nodes, h_r
        and c(T) at the start); the Jacobian: its matrix for (T_d, T_h), its input gains for
        the share errors b_j and the force error dF, a finite difference for the cooling error
        eps (which scales both losses to the air, not the flange conductance).
        """
        model = self.model
        g, i_f, i_e, i_h = self.n_groups, self._i_force, self._i_eps, self._i_hub
        x = state[:, 0]
        td = x[:g]
        th = x[i_h:i_h + g]
        force_err, eps = float(x[i_f]), float(x[i_e])
        one_eps = max(1.0 + eps, 0.2)
        speed = abs(u.speed_mps)
        temps = np.clip(np.nan_to_num(td, nan=u.ambient_c), -60.0, 1500.0)
        share = self._per_drum_share
        coupling = share * speed if u.coupled else np.zeros(g)  # W per N
        nominal = share * u.service_force_n * speed
        power = nominal * (1.0 + x[g:2 * g]) + coupling * force_err
        parked = (parked_cooling_scale(model, self.parked, temps, u.ambient_c)
                  if self.parked.applies(speed) else 1.0)  # losses to the air at standstill
        f11, f12, f21, f22, u_d, u_h, w_d, w_h = model.transition_nodes(  # type: ignore
            power, speed, u.ambient_c, dt, None, temps, one_eps * parked)
        new_d = f11 * td + f12 * th + u_d
        new_h = f21 * td + f22 * th + u_h
        delta = 1e-4
        e11, e12, e21, e22, v_d, v_h, _, _ = model.transition_nodes(  # type: ignore
            power, speed, u.ambient_c, dt, None, temps, (one_eps + delta) * parked)
        rho = math.exp(-dt / self.params.force_error_time_constant_s)
        x_new = x.copy()
        x_new[:g] = new_d
        x_new[i_h:i_h + g] = new_h
        x_new[i_f] = force_err * rho
        f = self._eye.copy()
        q = self._zeros.copy()
        drums = self._idx
        hubs = drums + i_h
        f[drums, drums] = f11
        f[drums, hubs] = f12
        f[hubs, drums] = f21
        f[hubs, hubs] = f22
        f[drums, drums + g] = w_d * nominal
        f[hubs, drums + g] = w_h * nominal
        f[drums, i_f] = w_d * coupling
        f[hubs, i_f] = w_h * coupling
        f[drums, i_e] = (e11 * td + e12 * th + v_d - new_d) / delta
        f[hubs, i_e] = (e21 * td + e22 * th + v_h - new_h) / delta
        f[i_f, i_f] = rho
        temp_var = self._temp_var_per_s * dt
        q[drums, drums] = temp_var
        q[hubs, hubs] = temp_var
        white = u.white_force_psd_n2s * dt
        if white > 0.0 and u.coupled:  # fast force errors heat the drum node
            capacity = model.drum_heat_capacity_at(temps)  # type: ignore[attr-defined]
            jw = model.heat_fraction * coupling / np.asarray(capacity, dtype=np.float64)
            q[:g, :g] += np.outer(jw, jw) * white
        self._add_parameter_noise(q, dt, g, len(x), i_e, i_f, rho, u.force_std_n)
        return f, x_new, q

    def _resize(self, n: int) -> None:
        self._eye = np.eye(n)
        self._zeros = np.zeros((n, n))

    def _coefficients(self, speed: float, ambient_c: float) -> tuple[list[float], list[float]]:
        """Return ``(a, g)`` per group at ``speed``: cooling rate (1/s) and dT_ss/dP (K/W)."""
        key = (speed, ambient_c)
        if key != self._coef_key:
            g = self.n_groups
            a0, _ = self.model.rate_coefficients(self._zero_power, speed, ambient_c)
            gain = self.model.power_gain_k_per_w(speed)
            self._coef = ((np.asarray(a0, dtype=float) * np.ones(g)).tolist(),
                          (np.asarray(gain, dtype=float) * np.ones(g)).tolist())
            self._coef_key = key
        return self._coef  # type: ignore[return-value]  # set above on the first call

    def _coefficients_at(self, speed: float, ambient_c: float, temps_c: list
                         ) -> tuple[list[float], list[float]]:
        """
        Return ``(a, g)`` per group of a temperature-dependent model at the group temperatures.

        paper_radiation: the radiative conductance h_r(T) A_r at the step's start temperature
        (physics/radiation.py); not cached, the temperatures change every step.
        """
        temps = np.clip(np.nan_to_num(np.asarray(temps_c, dtype=float), nan=ambient_c),
                        -60.0, 1500.0)  # NaN-free, bounded
        a0, _ = self.model.rate_coefficients(  # type: ignore[call-arg]  # radiation model
            self._zero_power, speed, ambient_c, temp_c=temps)
        gain = self.model.power_gain_k_per_w(  # type: ignore[call-arg]  # radiation model
            speed, ambient_c=ambient_c, temp_c=temps)
        g = self.n_groups
        return ((np.asarray(a0, dtype=float) * np.ones(g)).tolist(),
                (np.asarray(gain, dtype=float) * np.ones(g)).tolist())

    def _parked_coefficients(self, a0s: list, gains: list, temps_c: list, ambient_c: float
                             ) -> tuple[list[float], list[float]]:
        """
        Return ``(a, g)`` per group at standstill: the model's, its loss to the air rescaled.

        Natural convection in place of Eq. 10's h0, and radiation where the model has none
        (physics/parked_cooling.py): a x s, g / s with s = L_parked / L_model at ``temps_c``.
        """
        scale = parked_cooling_scale(self.model, self.parked, temps_c, ambient_c).tolist()
        return ([a * s for a, s in zip(a0s, scale)], [k / s for k, s in zip(gains, scale)])

    def _add_parked_variance(self, start_c: NDArray[np.float64], ambient_c: float) -> None:
        """
        Add the parked cooling's own error to the group temperatures after a time off.

        A persistent relative error s (``parked_cooling.std_fraction``) of the cooling rate
        errs the integrated rate ln(theta_0 / theta_1) by s of it, so the rise theta_1 = T -
        T_inf by ``s ln(theta_0 / theta_1) theta_1`` (1 sigma; first order in s).
        """
        s = self.parked.std_fraction
        if s <= 0.0:
            return
        g = self.n_groups
        theta0 = np.asarray(start_c, dtype=float)[:g] - ambient_c
        theta1 = self.kf.x[:g, 0] - ambient_c
        ok = (theta0 > theta1) & (theta1 > 0.0)
        sigma = np.zeros(g)
        sigma[ok] = s * np.log(theta0[ok] / theta1[ok]) * theta1[ok]
        idx = np.arange(g)
        self.kf.P[idx, idx] += sigma * sigma

    def _cap_force_variance(self) -> None:
        i = self._i_force
        cap = self.inputs.force_std_n ** 2
        var = float(self.kf.P[i, i])
        if var > cap and var > 0.0:
            scale = np.ones(self.kf.P.shape[0])
            scale[i] = math.sqrt(cap / var)
            self.kf.P = self.kf.P * np.outer(scale, scale)
            self.kf.x[i, 0] *= scale[i]

    # -- thermocouples ----------------------------------------------------------------------
    def group_of(self, sensor: str) -> Optional[tuple[int, bool]]:
        """
        Return ``(group index, on one drum of several)`` of a thermocouple name, or None.

        ``<group>`` or ``<group>_<k>`` (any non-letter after the group name). A sensor is a
        thermocouple on one drum, also when named after its group (a test rig measures one
        drum per group), so it has an offset state unless the group has a single drum.
        """
        if sensor in self._group_of:
            return self._group_of[sensor]
        found = None
        for i, name in sorted(enumerate(self.names), key=lambda p: -len(p[1])):
            if sensor == name or (sensor.startswith(name)
                                  and re.match(r'[^A-Za-z]', sensor[len(name):])):
                found = (i, self.drums.groups[i].count > 1)
                break
        self._group_of[sensor] = found
        return found

    def _sensor_state(self, sensor: str) -> int:
        """Return the state index of a single-drum sensor's offset, adding it when new."""
        index = self._sensor_index.get(sensor)
        if index is None:
            n = self.kf.dim_x
            kf = KalmanFilter(dim_x=n + 1, dim_z=1)
            kf.x = np.vstack([self.kf.x, [[0.0]]])
            p = np.zeros((n + 1, n + 1))
            p[:n, :n] = self.kf.P
            # the caller matched the sensor to a group
            count = self.drums.groups[self.group_of(sensor)[0]].count  # type: ignore[index]
            # A drum's deviation from the mean of n drums: spread sqrt(1 - 1/n).
            p[n, n] = self.params.drum_spread_std_fraction ** 2 * (1.0 - 1.0 / count)
            kf.P = p
            self.kf = kf
            self._resize(n + 1)
            index = self._sensor_index[sensor] = n
            self._correlate_offset(self.group_of(sensor)[0], index)  # type: ignore[index]
        return index

    # -- offsets of several sensors in a group: deviations from the group mean -------------
    def _reset_offset_groups(self) -> None:
        # group index -> state indices of its correlated offsets (at most the group's count)
        self._offset_members: dict[int, list[int]] = {}
        self._offset_rows = np.zeros(0, dtype=int)
        self._offset_cols = np.zeros(0, dtype=int)
        self._offset_rho = np.zeros(0)

    def offset_correlation(self, group: int) -> float:
        """
        Return the prior correlation of two sensor offsets in ``group`` (of n drums).

        The offsets are the drums' deviations from the group mean (spread ``s`` =
        ``drum.drum_spread_std_fraction``), so ``cov = s^2 (I - J/n)``: each has variance
        ``s^2 (1 - 1/n)`` (as one sensor alone), two are correlated ``-1/(n-1)``, and with
        all n drums measured they sum to exactly zero -- the group temperature is the mean
        of its drums. ``drum.offset_common_std_fraction`` ``c`` adds a common-mode part
        (``cov += c^2 (J - I)``): the mean offset of a fully measured group has standard
        deviation ``c sqrt(1 - 1/n)``, and the covariance stays positive definite.
        """
        n = self.drums.groups[group].count
        spread_var = self.params.drum_spread_std_fraction ** 2
        if n < 2 or spread_var <= 0.0:
            return 0.0
        common_var = min(self.params.offset_common_std_fraction ** 2, spread_var)
        rho = (common_var * n / spread_var - 1.0) / (n - 1)
        return min(max(rho, -1.0 / (n - 1)), 0.0)

    def _correlate_offset(self, group: int, index: int) -> None:
        """
        Tie the new offset state ``index`` to the group's earlier offsets (Gaussian conditioning).

        Prior correlation :meth:`offset_correlation` (zero-sum deviations from the group mean:
        a linear equality constraint as in Simon 2010, "Kalman filtering with state
        constraints", IET Control Theory Appl. 4(8), here carried by the covariance). The new
        offset ``d = A d_S + w`` with ``A = C_nS C_SS^-1`` from the prior of the earlier ones
        ``S``, ``w`` independent: its mean and covariance follow the filter's ``d_S``. Sensors
        beyond the group's drum count (two on one drum, a misnamed topic) stay independent.
        """
        members = self._offset_members.setdefault(group, [])
        if len(members) >= self.drums.groups[group].count:
            return
        rho = self.offset_correlation(group)
        if members and rho != 0.0:
            k = len(members)
            c_ss = (1.0 - rho) * np.eye(k) + rho * np.ones((k, k))
            a = np.linalg.solve(c_ss, np.full(k, rho))  # C_SS symmetric: A' = C_SS^-1 C_Sn
            var_w = float(self.kf.P[index, index]) * (1.0 - rho * float(a.sum()))
            x, p = self.kf.x, self.kf.P
            x[index, 0] = float(a @ x[members, 0])
            cross = a @ p[members, :]
            p[index, :] = cross
            p[:, index] = cross
            p[index, index] = float(a @ p[np.ix_(members, members)] @ a) + max(var_w, 0.0)
        members.append(index)
        self._set_offset_pairs()

    def _set_offset_pairs(self) -> None:
        rows, cols, rhos = [], [], []
        for group, members in self._offset_members.items():
            rho = self.offset_correlation(group)
            for a in members:
                for b in members:
                    if a != b:
                        rows.append(a)
                        cols.append(b)
                        rhos.append(rho)
        self._offset_rows = np.array(rows, dtype=int)
        self._offset_cols = np.array(cols, dtype=int)
        self._offset_rho = np.array(rhos)

    def _add_offset_drift_correlation(self, q: NDArray[np.float64], drift: float) -> None:
        """Correlate the offsets' drift as their prior, so the zero sum holds over time."""
        if self._offset_rho.size:
            q[self._offset_rows, self._offset_cols] = drift * self._offset_rho

    def update_thermocouple(self, sensor: str, temp_c: float, time_s: float) -> bool:
        """
        Apply a thermocouple reading of ``sensor`` at ``time_s``; return True if used.

        A thermocouple on one drum of a group measures ``T_j + d (T_j - T_inf)`` with its own
        persistent offset ``d`` (a state, prior ``drum.drum_spread_std_fraction`` times
        sqrt(1 - 1/n) for n drums), so that repeated readings of one drum cannot make the
        group more certain than the drum-to-drum spread allows.
        """
        p = self.params
        if not p.use_thermocouples or not self.initialised or not math.isfinite(temp_c):
            return False
        where = self.group_of(sensor)
        if where is None:
            self.counters['thermocouple_unmatched'] += 1
            return False
        self.predict_to(time_s)
        i, single = where
        read = self._i_lag + i if self.lagged else i  # the sensor's lag state, else the drum
        if single:
            self._sensor_state(sensor)
        h = np.zeros((1, self.kf.dim_x))
        h[0, read] = 1.0
        predicted = float(self.kf.x[read, 0])
        if single:
            k = self._sensor_state(sensor)
            offset = float(self.kf.x[k, 0])
            rise = predicted - self.inputs.ambient_c
            h = (1.0 + offset) * h
            h[0, k] = rise
            predicted += offset * rise
        r = p.thermocouple_std_c ** 2
        innovation = temp_c - predicted
        s = float((h @ self.kf.P @ h.T)[0, 0]) + r
        if innovation * innovation > p.gate_sigma ** 2 * s:
            self.counters['thermocouple_rejected'] += 1
            return False
        # Extended Kalman update: filterpy forms z - H x, so pass z - h(x) + H x.
        z = innovation + float((h @ self.kf.x)[0, 0])
        self.kf.update(np.array([[z]]), R=np.array([[r]]), H=h)
        self.counters['thermocouple_updates'] += 1
        return True

    # -- issue 9: persisted state and the initial prior (estimation/drum_state_file.py) -----
    def state_names(self) -> tuple[str, ...]:
        """
        Return a name for each state of the filter, in state order.

        ``T.<group>``, ``share.<group>``, ``force_error_n``, ``cooling_eps``, then
        ``offset.<sensor>`` of single-drum thermocouples (a model with more states adds its
        own names here: the state file stores states by name).
        """
        names = [f'T.{g}' for g in self.names] + [f'share.{g}' for g in self.names]
        names += ['force_error_n', 'cooling_eps']
        if self.hub_node:  # two_node: the hub/wheel node of each group
            names += [f'T_hub.{g}' for g in self.names]
        if self.lagged:  # what each group's lagged thermocouple reads
            names += [f'T_sensor.{g}' for g in self.names]
        assert len(names) == self._n_base  # a new base state needs its name here
        by_index = {i: s for s, i in self._sensor_index.items()}
        names += [f'offset.{by_index.get(i, i)}' for i in range(len(names), self.kf.dim_x)]
        return tuple(names)

    def export_state(self) -> tuple[tuple[str, ...], NDArray[np.float64], NDArray[np.float64]]:
        """
        Return ``(names, mean, covariance)`` of the states a restart can carry.

        Sensor offsets are left out: they belong to a test rig's thermocouples, which are
        matched again (with their prior) when they report after the restart.
        """
        names = self.state_names()
        keep = [i for i, n in enumerate(names) if not n.startswith('offset.')]
        return (tuple(names[i] for i in keep), self.kf.x[keep, 0].copy(),
                self.kf.P[np.ix_(keep, keep)].copy())

    def restore(self, names: tuple[str, ...], mean: NDArray[np.float64],
                covariance: NDArray[np.float64], stamp_s: float, time_s: float,
                ambient_c: float, force_std_n: float = 0.0, max_step_s: float = 60.0) -> int:
        """
        Start from a saved state of ``stamp_s`` and propagate it to ``time_s``; return states used.

        States are matched by name (others keep their prior, uncorrelated); the temperatures
        then follow the thermal model at zero brake power, standstill and the current
        ``ambient_c`` over the gap (Eq. 7-8 with P = 0), in steps of at most ``max_step_s``;
        the covariance grows by the process noise over it (cooling-rate error included).
        With ``parked_cooling.enabled`` the standstill loss is natural convection + radiation
        (physics/parked_cooling.py) and its own sigma (``parked_cooling.std_fraction``) is
        added on the propagated temperatures.
        """
        self.initialise(stamp_s, ambient_c, force_std_n)
        own = {n: i for i, n in enumerate(self.state_names())}
        pairs = [(own[n], j) for j, n in enumerate(names) if n in own]
        mine = np.array([i for i, _ in pairs], dtype=int)
        theirs = np.array([j for _, j in pairs], dtype=int)
        if pairs:
            self.kf.x[mine, 0] = np.asarray(mean, dtype=float)[theirs]
            self.kf.P[np.ix_(mine, mine)] = np.asarray(covariance, dtype=float)[
                np.ix_(theirs, theirs)]
        i_f = self._i_force
        var_f = float(self.kf.P[i_f, i_f])
        if var_f > force_std_n ** 2:  # the force error of the last run is not this one's
            self._cap_force_variance()
        self.set_inputs(DrumInputs(ambient_c=ambient_c, force_std_n=force_std_n))
        start = self.kf.x[:self.n_groups, 0].copy()
        t = float(stamp_s)
        while t < time_s:
            t = min(t + max_step_s, float(time_s))
            self.predict_to(t)
        self.time = float(time_s)
        if self.parked.enabled:  # issue 9: the parked cooling's own sigma over the time off
            self._add_parked_variance(start, ambient_c)
        return len(pairs)

    def initialise_prior(self, time_s: float, ambient_c: float, offset_c: float,
                         std_c: Optional[tuple] = None, force_std_n: float = 0.0) -> None:
        """
        Start at ``ambient + offset_c`` with group std ``std_c`` (None: the initial std).

        As :meth:`initialise` with these in place of ``drum.initial_offset_c`` and
        ``drum.initial_temperature_std_c`` (hub and sensor states alike, where the model has
        them).
        """
        own = self.params
        std = own.initial_temperature_std_c if std_c is None else tuple(std_c)
        self.params = replace(own, initial_offset_c=offset_c, initial_temperature_std_c=std)
        try:
            self.initialise(time_s, ambient_c, force_std_n)
        finally:
            self.params = own
