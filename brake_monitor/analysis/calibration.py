# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Calibration of the drum model to a real truck: a least-squares fit against thermocouples.

Each bag is replayed once through the pipeline (``replay.recording``); what the fit needs of it
is a :class:`FitInputs`: per output step the speed, ambient, engine braking force and the rest
of the energy balance (Eq. 2, 6, 13), and the thermocouple readings. For one parameter vector
the drum temperatures follow open loop from the **same** thermal model the estimator runs
(:meth:`~brake_monitor.physics.drum_model.DrumThermalModel.transition`, Eq. 7-11, exact over
each step with the inputs held), with the service-brake force of the energy balance::

    F_sb = max(F_rest - s F_eb, 0)        (zero where the brake switch gated it off)
    P_j  = beta_j / n_j F_sb v            (drum_power_split_w, Eq. 11's beta)

Fitted (:class:`CalibrationParameters`): the brake force share beta_j of each group (they sum
to 1: the last is one minus the others), the effective heat capacity m_d c_d of one drum of
each group (written as ``drums.mass_kg`` at the configured c_d), a convection factor k_j per
group on Eq. 10's law (h A = k_j A_j (h0 + h1 V exp(-decay V)), written as
``drums.outer_area_m2``), optionally Eq. 10's h1 itself (shared), the engine-brake scale s
(``calibration.engine_brake_scale``; ``hold_engine_brake``: held at stage 1's value,
:mod:`brake_monitor.analysis.calibration_vehicle`, as ``calibrate`` does by default) and each
bag's initial drum temperature per group (a nuisance, not written).
``scipy.optimize.least_squares`` (trust region reflective, bounds); the correlation matrix of
the fitted parameters from its Jacobian (:func:`correlation_matrix`), pairs beyond
:data:`TRADE_CORRELATION` named (:func:`trading_pairs`).

A first-order model sees per group only a steady gain (beta_j P / (n_j h A)) and a time
constant (m c / h A): scaling beta_j, m c and h A of a group together is invisible in its
temperatures. So every physical parameter carries a weak prior around the configured value
(``PRIORS``: a residual (theta - theta_0) / sigma); the data decide where they can, the prior
where they cannot, and the standard errors (from the Jacobian) say which is which.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
import math
from typing import Any, Optional, Sequence, TYPE_CHECKING, Union

from brake_monitor.analysis.calibration_vehicle import VehicleInputs
from brake_monitor.errors import InputError
from brake_monitor.physics.drum_model import drum_power_split_w
from brake_monitor.physics.thermal_model import make_thermal_model
import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from brake_monitor.settings.model import Config, Drums

Floats = NDArray[np.float64]

#: Prior standard deviations of the physical parameters (see the module docstring): share
#: (absolute), heat capacity and convection factor (relative), engine-brake scale, h1
#: (relative). Chosen: a drawing gives a drum's mass to about 15 %, airflow over a drum is
#: known to 30 %, Table 6 against a real engine to 30 %.
PRIORS = {'share': 0.10, 'heat_capacity': 0.15, 'convection': 0.30, 'engine_brake': 0.30,
          'h1': 0.30}
#: Bounds of the fitted values: share (absolute), heat capacity, convection and h1 (factors
#: on the configured value), engine-brake scale, initial temperature (deg C).
BOUNDS = {'share': (0.02, 0.9), 'heat_capacity': (0.4, 2.5), 'convection': (0.25, 4.0),
          'engine_brake': (0.2, 3.0), 'h1': (0.25, 4.0), 'initial': (-40.0, 600.0)}
#: Less than this rise of the hottest group's thermocouples during a bag (K) is too little
#: braking (heat capacity and cooling are then not determined).
MIN_RISE_K = 20.0
#: The standard deviation of a thermocouple residual the residuals are divided by (K).
OBSERVATION_STD_K = 1.0
#: Model errors against a thermocouple stay correlated for about this long (s): a group's
#: residuals in a bag count as duration / this independent samples (their weight).
CORRELATION_S = 30.0
#: paper_radiation in open_loop_temperatures: passes of the closed-form solution, each with
#: the radiative conductance h_r(T) at the previous pass's trajectory (the first at ambient).
#: Three passes agree with a step-by-step solution within 0.05 K on the field set's descents
#: (test_radiation_model).
RADIATION_PASSES = 3
#: Prior standard deviation (absolute) and bounds of a fitted emissivity (paper_radiation).
EMISSIVITY_PRIOR = 0.15
EMISSIVITY_BOUNDS = (0.05, 1.0)
#: two_node: prior standard deviations and bounds of the hub heat capacity (factor on the
#: configured C_h), the flange conductance G (W/K, absolute: the prior max(G_0, 5 W/K) wide)
#: and the hub convection factor k_h (absolute). Chosen weak: a hub's effective mass and its
#: contact with the drum are known to a factor of two at best.
TWO_NODE_PRIORS = {'hub_capacity': 0.5, 'conductance_min_w_per_k': 5.0, 'hub_convection': 0.5}
TWO_NODE_BOUNDS = {'hub_capacity': (0.1, 5.0), 'conductance': (0.0, 200.0),
                   'hub_convection': (0.0, 5.0)}
#: two_node: prior standard deviation (K) of each fitted bag's hub start temperature around
#: the standstill split of its drum start (:func:`hub_start_c`, the configured hub terms).
#: Free, the hub start traded with the flange conductance (|rho| 0.98-0.997 on the field
#: set's descent7k_40): conductance 1.8-2.8 W/K against the truck's 6-8, and a fit that did
#: not transfer to a day whose hubs come from the replay before (descent7k_40 18.9 K MAE);
#: tied, 3.9-6.2 W/K and 10.7 K (benchmarks/bench_field_calibration.py).
HUB_START_PRIOR_K = 10.0
#: Steps of the drum model solved in closed form at once (open_loop_temperatures).
_CHUNK = 2048


@dataclass
class FitInputs:
    """
    What the fit needs of one bag: per output step inputs, thermocouple readings per group.

    Step arrays (length N): ``time_s``, ``speed_mps``, ``ambient_c``, ``engine_brake_force_n``
    (the force the replay formed, at ``engine_brake_scale``), ``rest_force_n`` (the energy
    balance's net force before engine braking: F_net + F_eb), ``gated`` (the brake switch held
    the service-brake force at zero). ``observations``: group name -> (times, readings) of
    every thermocouple of that group (several drums concatenated, time-sorted).
    """

    name: str
    time_s: Floats
    speed_mps: Floats
    ambient_c: Floats
    engine_brake_force_n: Floats
    rest_force_n: Floats
    gated: NDArray[np.bool_]
    engine_brake_scale: float = 1.0
    observations: dict[str, tuple[Floats, Floats]] = field(default_factory=dict)
    #: the bag's truth/brake_power (W, all drums) over each step, where recorded (simulated
    #: bags); ``power_override_w`` set to it: the fit sees the true input (model fidelity)
    truth_power_w: Optional[Floats] = None
    power_override_w: Optional[Floats] = None
    #: calibrate stage 1 (analysis/calibration_vehicle.py): the replay's force balance, and
    #: the rolling resistance formed per step (a fitted rolling factor r moves
    #: (1 - r) F_roll into the service-brake force)
    vehicle: Optional[VehicleInputs] = None
    rolling_force_n: Optional[Floats] = None
    rolling_scale: float = 1.0

    def service_power_w(self, scale: float) -> Floats:
        """Return the service-brake friction power of all drums (W) per step."""
        if self.power_override_w is not None:
            return self.power_override_w
        return self.service_force_n(scale) * np.abs(self.speed_mps)

    def service_force_n(self, scale: float) -> Floats:
        """Return the service-brake force (N) with the engine braking force times ``scale``."""
        f = self.rest_force_n - (scale / self.engine_brake_scale) * self.engine_brake_force_n
        if self.rolling_force_n is not None and self.rolling_scale != 1.0:
            f = f + (1.0 - self.rolling_scale) * self.rolling_force_n
        return np.where(self.gated, 0.0, np.maximum(f, 0.0))

    def braking_energy_j(self, scale: Optional[float] = None) -> float:
        """Return the service-brake friction energy of the bag (J)."""
        power = self.service_power_w(self.engine_brake_scale if scale is None else scale)
        return float(np.sum(power[:-1] * np.diff(self.time_s)))

    def max_rise_k(self) -> float:
        """Return the largest rise of a group's thermocouples over the bag (K; 0: none)."""
        rise = 0.0
        for times, values in self.observations.values():
            if len(times):
                first = float(np.mean(values[times <= times[0] + 1.0]))
                rise = max(rise, float(np.max(values)) - first)
        return rise


@dataclass(frozen=True)
class CalibrationParameters:
    """Physical parameters of a fit (per group tuples in ``drums.groups`` order)."""

    share: tuple[float, ...]
    heat_capacity_j_per_k: tuple[float, ...]
    convection_factor: tuple[float, ...]
    engine_brake_scale: float
    convection_h1_per_kmh: float
    #: paper_radiation's radiation.emissivity (None: the model has no radiation term)
    radiation_emissivity: Optional[float] = None
    #: two_node's two_node.* per group (None: a model without a hub node)
    hub_heat_capacity_j_per_k: Optional[tuple[float, ...]] = None
    conductance_w_per_k: Optional[tuple[float, ...]] = None
    hub_convection_factor: Optional[tuple[float, ...]] = None

    @classmethod
    def of_config(cls, config: Config, engine_brake_scale: float = 1.0) -> \
            CalibrationParameters:
        """Return the parameters a configuration has (convection factors 1)."""
        groups = config.drums.groups
        assert config.thermal is not None  # the paper model's calibration
        return cls(tuple(g.brake_force_share for g in groups),
                   tuple(g.heat_capacity_j_per_k for g in groups), (1.0,) * len(groups),
                   engine_brake_scale, config.thermal.convection_h1_per_kmh)

    def apply(self, config: Config) -> Config:
        """Return ``config`` with these drums (share, mass at c_d, area x factor) and h1."""
        groups = tuple(replace(g, brake_force_share=self.share[i],
                               mass_kg=self.heat_capacity_j_per_k[i]
                               / g.specific_heat_j_per_kg_k,
                               outer_area_m2=g.outer_area_m2 * self.convection_factor[i])
                       for i, g in enumerate(config.drums.groups))
        thermal = config.thermal
        if thermal is not None:
            thermal = replace(thermal, convection_h1_per_kmh=self.convection_h1_per_kmh)
        params = config.params
        if self.radiation_emissivity is not None:  # paper_radiation (physics/radiation.py)
            params = {**params, 'radiation.emissivity': self.radiation_emissivity}
        if self.hub_heat_capacity_j_per_k is not None:  # two_node (physics/two_node.py)
            params = {**params,
                      'two_node.hub_heat_capacity_j_per_k': list(self.hub_heat_capacity_j_per_k),
                      'two_node.conductance_w_per_k': list(self.conductance_w_per_k or ()),
                      'two_node.hub_convection_factor': list(self.hub_convection_factor or ())}
        return replace(config, drums=replace(config.drums, groups=groups), thermal=thermal,
                       params=params)


def open_loop_temperatures(config: Config, inputs: FitInputs, engine_brake_scale: float,
                           initial_c: Union[Sequence[float], Floats],
                           model_name: str = 'paper',
                           hub_initial_c: Optional[Union[Sequence[float], Floats]] = None
                           ) -> Floats:
    """
    Return the drum group temperatures (N x G, deg C) at the output steps, open loop.

    From ``initial_c`` at the first step; step k's inputs held to step k+1, as the drum
    filter holds them; the model's exact transition (Eq. 11 form) for each step. two_node:
    the hubs from ``hub_initial_c`` (None: :func:`hub_start_c`), :func:`open_loop_two_node`.
    """
    drums = config.drums
    model = make_thermal_model(model_name, config)
    speed = np.abs(inputs.speed_mps)
    power = drum_power_split_w(inputs.service_power_w(engine_brake_scale), drums)  # N x G
    dt = np.diff(inputs.time_s)
    n, g = power.shape
    if n == 0:
        return np.zeros((0, g))
    if getattr(model, 'hub_node', False):
        if hub_initial_c is None:
            hub_initial_c = hub_start_c(model, initial_c, float(inputs.ambient_c[0]))
        return open_loop_two_node(model, inputs, power, initial_c, hub_initial_c)[0]
    out = np.empty((n, g))
    out[0] = np.asarray(initial_c, dtype=float)
    passes = RADIATION_PASSES if getattr(model, 'temperature_dependent', False) else 1
    temps: Optional[Floats] = None
    for _ in range(passes):  # paper_radiation: h_r(T) at the previous pass's trajectory
        kwargs = {} if temps is None else {'temp_c': temps[:-1]}
        f, u = model.transition(power[:-1], speed[:-1, None], inputs.ambient_c[:-1, None],
                                dt[:, None], list(drums.groups), **kwargs)
        f_all = np.broadcast_to(np.asarray(f, dtype=float), (n - 1, g))
        u_all = np.broadcast_to(np.asarray(u, dtype=float), (n - 1, g))
        for a in range(0, n - 1, _CHUNK):  # T_{k+1} = F_k T_k + u_k in closed form per chunk
            b = min(a + _CHUNK, n - 1)
            out[a + 1:b + 1] = _linear_recurrence(out[a], f_all[a:b], u_all[a:b])
        temps = np.clip(out, -60.0, 1500.0)
    return out


def hub_start_c(model: Any, initial_c: Union[Sequence[float], Floats], ambient_c: float
                ) -> Floats:
    """
    Return a hub start temperature per group when only the drums' is known (deg C).

    The steady split of a rise between drum and hub, ``T_h - T_inf = G / (G + H) (T_d -
    T_inf)`` at standstill (physics/two_node.py): hubs warm from an earlier descent.
    """
    g = np.asarray(model.flange_conductance_w_per_k(), dtype=float)
    h = np.asarray(model.hub_loss_w_per_k(0.0), dtype=float)
    split = np.where(g + h > 0.0, g / np.where(g + h > 0.0, g + h, 1.0), 0.0)
    return ambient_c + split * (np.asarray(initial_c, dtype=float) - ambient_c)


def open_loop_two_node(model: Any, inputs: FitInputs, power: Floats,
                       initial_c: Union[Sequence[float], Floats],
                       hub_initial_c: Union[Sequence[float], Floats]) -> tuple[Floats, Floats]:
    """
    Return ``(drum, hub)`` temperatures (N x G each, deg C) of two_node, open loop.

    The exact 2 x 2 step of each group (TwoNodeDrumModel.transition_nodes) with h_r(T_d) and
    c(T_d) of the previous pass's trajectory (:data:`RADIATION_PASSES` passes, the first at
    the start temperatures), the same steps the filter takes.
    """
    groups = list(model.drums.groups)
    speed = np.abs(inputs.speed_mps)
    dt = np.diff(inputs.time_s)
    n, g = power.shape
    drum = np.empty((n, g))
    hub = np.empty((n, g))
    drum[0] = np.asarray(initial_c, dtype=float)
    hub[0] = np.asarray(hub_initial_c, dtype=float)
    temps = np.broadcast_to(drum[0], (n - 1, g))
    for _ in range(RADIATION_PASSES):
        parts = model.transition_nodes(power[:-1], speed[:-1, None], inputs.ambient_c[:-1, None],
                                       dt[:, None], groups, temps)
        a11, a12, a21, a22, b1, b2 = _affine_scan(*(np.broadcast_to(
            np.asarray(v, dtype=float), (n - 1, g)) for v in parts[:6]))
        d0, h0 = drum[0], hub[0]
        drum = np.vstack([d0, a11 * d0 + a12 * h0 + b1])
        hub = np.vstack([h0, a21 * d0 + a22 * h0 + b2])
        temps = np.clip(drum[:-1], -60.0, 1500.0)
    return drum, hub


def _affine_scan(f11: Floats, f12: Floats, f21: Floats, f22: Floats, u1: Floats, u2: Floats
                 ) -> tuple[Floats, Floats, Floats, Floats, Floats, Floats]:
    """
    Return the compositions of the steps x_{k+1} = F_k x_k + u_k from step 0 (2 x 2 per group).

    Element k of the result maps x_0 to x_{k+1}. A Hillis-Steele prefix scan: log2(N) rounds
    of numpy over all steps, composing (F, u) then (F', u') into (F' F, F' u + u'); products of
    contractions, no division.
    """
    a11, a12, a21, a22, b1, b2 = (np.array(v, dtype=float) for v in (f11, f12, f21, f22, u1, u2))
    n = len(a11)
    d = 1
    while d < n:
        # element k (>= d) after element k - d: F_k F_{k-d}, F_k u_{k-d} + u_k
        p11, p12, p21, p22, q1, q2 = (v[:-d] for v in (a11, a12, a21, a22, b1, b2))
        c11, c12, c21, c22, r1, r2 = (v[d:] for v in (a11, a12, a21, a22, b1, b2))
        n11 = c11 * p11 + c12 * p21
        n12 = c11 * p12 + c12 * p22
        n21 = c21 * p11 + c22 * p21
        n22 = c21 * p12 + c22 * p22
        m1 = c11 * q1 + c12 * q2 + r1
        m2 = c21 * q1 + c22 * q2 + r2
        a11[d:], a12[d:], a21[d:], a22[d:], b1[d:], b2[d:] = n11, n12, n21, n22, m1, m2
        d *= 2
    return a11, a12, a21, a22, b1, b2


def lagged_readings(time_s: Floats, temps: Floats, lag_s: float) -> Floats:
    """
    Return what a first-order sensor (time constant ``lag_s``) reads of ``temps`` (N x G).

    Exact for the temperature linear between the steps: ``y1 = T1 - tau s + (y0 - T0 + tau
    s) exp(-dt / tau)``, s the step's slope; the sensor starts at the temperature. 0: temps.
    """
    if lag_s <= 0.0 or len(time_s) < 2:
        return temps
    dt = np.maximum(np.diff(time_s), 1e-9)[:, None]
    decay = np.exp(-dt / lag_s)
    slope = np.diff(temps, axis=0) / dt
    # y1 = decay y0 + (T1 - tau s) - decay (T0 - tau s)
    u = temps[1:] - lag_s * slope - decay * (temps[:-1] - lag_s * slope)
    out = np.empty_like(temps)
    out[0] = temps[0]
    for a in range(0, len(dt), _CHUNK):
        b = min(a + _CHUNK, len(dt))
        out[a + 1:b + 1] = _linear_recurrence(out[a], decay[a:b] * np.ones_like(u[a:b]), u[a:b])
    return out


def _linear_recurrence(t0: Floats, f: Floats, u: Floats) -> Floats:
    """
    Return T_1..T_n of T_{k+1} = F_k T_k + u_k from T_0 (rows: steps, columns: groups).

    T_k = Q_k (T_0 + sum_{i<k} u_i / Q_{i+1}) with Q_k = prod_{i<k} F_i; a chunk of
    :data:`_CHUNK` steps keeps Q_k far from underflow (F = exp(-a dt) near 1).
    """
    q = np.exp(np.cumsum(np.log(np.maximum(f, 1e-300)), axis=0))
    return q * (t0 + np.cumsum(u / q, axis=0))


def at_times(time_s: Floats, temps: Floats, times: Floats) -> Floats:
    """Return ``temps`` (one group, at the steps) interpolated at ``times``."""
    return np.interp(times, time_s, temps)


@dataclass(frozen=True)
class ErrorStats:
    """Errors of a temperature against its reference: mean absolute, RMS, maximum (K)."""

    mae: float
    rmse: float
    max_abs: float
    samples: int

    @classmethod
    def of(cls, errors: Floats) -> ErrorStats:
        """Return the statistics of an error array (NaN when empty)."""
        e = np.asarray(errors, dtype=float)
        e = e[np.isfinite(e)]
        if not len(e):
            return cls(math.nan, math.nan, math.nan, 0)
        return cls(float(np.mean(np.abs(e))), float(np.sqrt(np.mean(e * e))),
                   float(np.max(np.abs(e))), len(e))


# ---------------------------------------------------------------------------------------------
# The fit
# ---------------------------------------------------------------------------------------------

@dataclass
class FitResult:
    """
    A calibration: the fitted parameters, their standard errors, per bag initial temperatures.

    ``names``/``values``/``std_errors``: the physical parameters in print order;
    ``problems``: why the fit is not to be trusted (empty: a good fit); ``errors``: (bag,
    group) -> ErrorStats of the open-loop model against the thermocouples, for fitted and
    ``holdout`` bags.
    """

    parameters: CalibrationParameters
    names: list[str]
    values: list[float]
    std_errors: list[float]
    initial_c: dict[str, tuple[float, ...]]
    errors: dict[tuple[str, str], ErrorStats]
    holdout: set[str]
    problems: list[str]
    braking_energy_mj: dict[str, float]
    max_rise_k: dict[str, float]
    cost: float
    nfev: int
    condition_number: float
    #: two_node: each fitted bag's fitted hub start temperatures per group (not written)
    hub_initial_c: dict[str, tuple[float, ...]] = field(default_factory=dict)
    #: the fitted (free) parameters' names, their correlation matrix, and the pairs with
    #: |rho| > TRADE_CORRELATION: (name, name, rho)
    free_names: list[str] = field(default_factory=list)
    correlation: Optional[Floats] = None
    trades: list[tuple[str, str, float]] = field(default_factory=list)
    #: the engine-brake scale was held (stage 1), not fitted
    engine_brake_held: bool = False


class _Layout:
    """
    The parameter vector of the fit.

    G-1 shares, G heat capacities, G factors, [h1], [eps], [two_node: G hub capacity
    factors, G conductances, G hub convection factors], s, G T0 per bag, [two_node: G hub T0
    per bag].
    """

    def __init__(self, config: Config, bags: Sequence[FitInputs], fit_h1: bool,
                 base_scale: float, fit_radiation: bool = False,
                 fit_two_node: bool = False) -> None:
        self.config = config
        self.g = g = len(config.drums.groups)
        self.fit_h1 = fit_h1
        self.fit_radiation = fit_radiation
        self.fit_two_node = fit_two_node
        self.nominal = CalibrationParameters.of_config(config, base_scale)
        self.emissivity0 = float(config.params.get('radiation.emissivity', 0.7))
        if fit_two_node:
            p = config.params
            self.hub_cap0 = np.asarray(p['two_node.hub_heat_capacity_j_per_k'], dtype=float)
            self.conductance0 = np.asarray(p['two_node.conductance_w_per_k'], dtype=float)
            self.hub_conv0 = np.asarray(p['two_node.hub_convection_factor'], dtype=float)
        self.bags = bags
        self._two_node_model: Any = None  # two_node: the configured model (hub start prior)
        self.i_share = 0
        self.i_cap = g - 1
        self.i_conv = 2 * g - 1
        self.i_h1 = 3 * g - 1
        self.i_rad = self.i_h1 + (1 if fit_h1 else 0)
        self.i_two = self.i_rad + (1 if fit_radiation else 0)
        self.i_eb = self.i_two + (3 * g if fit_two_node else 0)
        self.i_t0 = self.i_eb + 1
        self.i_hub0 = self.i_t0 + g * len(bags)
        self.size = self.i_hub0 + (g * len(bags) if fit_two_node else 0)

    def x0(self) -> Floats:
        nom = self.nominal
        x = [*nom.share[:-1], *([1.0] * self.g), *([1.0] * self.g)]
        if self.fit_h1:
            x.append(1.0)
        if self.fit_radiation:
            x.append(self.emissivity0)
        if self.fit_two_node:
            x.extend([1.0] * self.g)
            x.extend(self.conductance0)
            x.extend(self.hub_conv0)
        x.append(nom.engine_brake_scale)
        for bag in self.bags:
            x.extend(_first_readings(bag, self.config.drums))
        if self.fit_two_node:
            model = make_thermal_model('two_node', self.config)
            for bag in self.bags:
                x.extend(hub_start_c(model, _first_readings(bag, self.config.drums),
                                     float(bag.ambient_c[0])))
        return np.array(x)

    def bounds(self) -> tuple[Floats, Floats]:
        lo: list[float] = []
        hi: list[float] = []
        two = self.g if self.fit_two_node else 0
        table = {**BOUNDS, 'emissivity': EMISSIVITY_BOUNDS, **TWO_NODE_BOUNDS}
        for key, count in (('share', self.g - 1), ('heat_capacity', self.g),
                           ('convection', self.g), ('h1', 1 if self.fit_h1 else 0),
                           ('emissivity', 1 if self.fit_radiation else 0),
                           ('hub_capacity', two), ('conductance', two), ('hub_convection', two),
                           ('engine_brake', 1), ('initial', self.g * len(self.bags)),
                           ('initial', two * len(self.bags))):
            a, b = table[key]
            lo.extend([a] * count)
            hi.extend([b] * count)
        return np.array(lo), np.array(hi)

    def parameters(self, x: Floats) -> CalibrationParameters:
        g, nom = self.g, self.nominal
        shares = list(x[:g - 1])
        shares.append(1.0 - sum(shares))
        h1 = nom.convection_h1_per_kmh * (x[self.i_h1] if self.fit_h1 else 1.0)
        hub: tuple[Optional[tuple[float, ...]], ...] = (None, None, None)
        if self.fit_two_node:
            i = self.i_two
            hub = (tuple(float(c * f) for c, f in zip(self.hub_cap0, x[i:i + g])),
                   tuple(float(v) for v in x[i + g:i + 2 * g]),
                   tuple(float(v) for v in x[i + 2 * g:i + 3 * g]))
        return CalibrationParameters(
            tuple(float(v) for v in shares),
            tuple(float(c * f) for c, f in zip(nom.heat_capacity_j_per_k,
                                               x[self.i_cap:self.i_cap + g])),
            tuple(float(v) for v in x[self.i_conv:self.i_conv + g]),
            float(x[self.i_eb]), float(h1),
            float(x[self.i_rad]) if self.fit_radiation else None, *hub)

    def initial(self, x: Floats, b: int) -> Floats:
        return x[self.i_t0 + self.g * b:self.i_t0 + self.g * (b + 1)]

    def hub_initial(self, x: Floats, b: int) -> Optional[Floats]:
        """Return bag ``b``'s fitted hub start temperatures (two_node; else None)."""
        if not self.fit_two_node:
            return None
        return x[self.i_hub0 + self.g * b:self.i_hub0 + self.g * (b + 1)]

    def _hub_start_priors(self, x: Floats) -> list[float]:
        """Return each bag's hub start minus the standstill split, over HUB_START_PRIOR_K."""
        if self._two_node_model is None:
            self._two_node_model = make_thermal_model('two_node', self.config)
        out: list[float] = []
        for b, bag in enumerate(self.bags):
            hubs = self.hub_initial(x, b)
            assert hubs is not None  # fit_two_node
            want = hub_start_c(self._two_node_model, self.initial(x, b),
                               float(bag.ambient_c[0]))
            out.extend(float(v) for v in (hubs - want) / HUB_START_PRIOR_K)
        return out

    def priors(self, x: Floats) -> Floats:
        """Return the prior residuals (theta - theta_0) / sigma."""
        g, nom = self.g, self.nominal
        out = [(x[i] - nom.share[i]) / PRIORS['share'] for i in range(g - 1)]
        last = 1.0 - float(np.sum(x[:g - 1]))
        out.append((last - nom.share[-1]) / PRIORS['share'])
        out.extend((x[self.i_cap:self.i_cap + g] - 1.0) / PRIORS['heat_capacity'])
        out.extend((x[self.i_conv:self.i_conv + g] - 1.0) / PRIORS['convection'])
        if self.fit_h1:
            out.append((x[self.i_h1] - 1.0) / PRIORS['h1'])
        if self.fit_radiation:
            out.append((x[self.i_rad] - self.emissivity0) / EMISSIVITY_PRIOR)
        if self.fit_two_node:
            i = self.i_two
            out.extend((x[i:i + g] - 1.0) / TWO_NODE_PRIORS['hub_capacity'])
            width = np.maximum(self.conductance0, TWO_NODE_PRIORS['conductance_min_w_per_k'])
            out.extend((x[i + g:i + 2 * g] - self.conductance0) / width)
            out.extend((x[i + 2 * g:i + 3 * g] - self.hub_conv0)
                       / TWO_NODE_PRIORS['hub_convection'])
            out.extend(self._hub_start_priors(x))
        out.append((x[self.i_eb] - nom.engine_brake_scale) / PRIORS['engine_brake'])
        return np.array(out, dtype=float)


def _first_readings(bag: FitInputs, drums: Drums) -> list[float]:
    """Return each group's first thermocouple reading (the mean of those at the first time)."""
    out = []
    for grp in drums.groups:
        obs = bag.observations.get(grp.name)
        if obs is None or not len(obs[0]):
            out.append(float(bag.ambient_c[0]))
            continue
        times, values = obs
        first = values[times <= times[0] + 1.0]
        out.append(float(np.mean(first)))
    return out


def model_errors(config: Config, params: CalibrationParameters, bag: FitInputs,
                 initial_c: Union[Sequence[float], Floats], model_name: str = 'paper',
                 hub_initial_c: Optional[Union[Sequence[float], Floats]] = None,
                 lag_s: float = 0.0) -> dict[str, Floats]:
    """
    Return group -> open-loop model minus thermocouple readings (K) for one bag.

    ``lag_s``: the thermocouples' first-order lag (drum.thermocouple_lag_s), applied to the
    model before it is compared (:func:`lagged_readings`).
    """
    temps = open_loop_temperatures(params.apply(config), bag, params.engine_brake_scale,
                                   initial_c, model_name, hub_initial_c)
    temps = lagged_readings(bag.time_s, temps, lag_s)
    out = {}
    for j, grp in enumerate(config.drums.groups):
        obs = bag.observations.get(grp.name)
        if obs is None or not len(obs[0]):
            continue
        times, values = obs
        out[grp.name] = at_times(bag.time_s, temps[:, j], times) - values
    return out


def fit(config: Config, bags: Sequence[FitInputs], holdout: Sequence[FitInputs] = (),
        fit_h1: bool = False, model_name: str = 'paper',
        min_rise_k: float = MIN_RISE_K, lag_s: float = 0.0,
        hold_engine_brake: Optional[tuple[float, float]] = None) -> FitResult:
    """
    Fit the drum model of ``config`` to the thermocouples of ``bags``; return a FitResult.

    ``holdout`` bags are not fitted: their errors use the fitted parameters and each group's
    first thermocouple reading as the initial temperature (two_node: the hubs from
    :func:`hub_start_c`). ``fit_h1`` also fits Eq. 10's h1 (needs bags at several speeds).
    ``lag_s``: the thermocouples' lag (:func:`model_errors`). two_node also fits the hub heat
    capacity, flange conductance and hub convection factor of each group and each bag's hub
    start temperatures. ``hold_engine_brake``: (value, std) of the engine-brake scale from
    stage 1 (analysis/calibration_vehicle.py), held, not fitted (its std reported). The
    parameters' correlation matrix (:func:`correlations`) names the pairs that trade.
    InputError: a bag without thermocouples of any group.
    """
    from scipy.optimize import least_squares
    if not bags:
        raise InputError('calibrate: no bag to fit')
    for bag in [*bags, *holdout]:
        if not any(len(o[0]) for o in bag.observations.values()):
            raise InputError(f'{bag.name}: no thermocouple of a drum group '
                             f'({", ".join(config.drums.names)}) in the bag')
    base_scale = bags[0].engine_brake_scale
    layout = _Layout(config, bags, fit_h1, base_scale,
                     model_name in ('paper_radiation', 'two_node'), model_name == 'two_node')

    weights = [{g: _weight(obs) for g, obs in bag.observations.items()} for bag in bags]

    def residuals(x: Floats) -> Floats:
        params = layout.parameters(x)
        parts: list[Floats] = []
        for b, bag in enumerate(bags):
            errs = model_errors(config, params, bag, layout.initial(x, b), model_name,
                                layout.hub_initial(x, b), lag_s)
            parts.extend(e * weights[b][g] for g, e in errs.items())
        data = np.concatenate(parts) / OBSERVATION_STD_K if parts else np.zeros(0)
        return np.concatenate([data, layout.priors(x)])

    lo, hi = layout.bounds()
    x0 = np.clip(layout.x0(), lo, hi)
    free = np.ones(layout.size, dtype=bool)
    if hold_engine_brake is not None:  # stage 1's vehicle parameter, held
        free[layout.i_eb] = False
        x0[layout.i_eb] = float(np.clip(hold_engine_brake[0], lo[layout.i_eb],
                                        hi[layout.i_eb]))

    def full(xf: Floats) -> Floats:
        x = x0.copy()
        x[free] = xf
        return x

    sol = least_squares(lambda xf: residuals(full(xf)), x0[free], bounds=(lo[free], hi[free]),
                        x_scale='jac', method='trf')
    x = full(sol.x)
    params = layout.parameters(x)
    jac = sol.jac
    n_data = len(sol.fun) - len(layout.priors(x))
    problems: list[str] = []
    std_free, cond = _standard_errors(jac, sol.fun, n_data, int(free.sum()))
    std = np.zeros(layout.size)
    std[free] = std_free
    if hold_engine_brake is not None:
        std[layout.i_eb] = float(hold_engine_brake[1])
    x_names = _x_names(layout, config)
    corr = correlation_matrix(jac, sol.fun, n_data)
    trades = trading_pairs(corr, [n for n, f in zip(x_names, free) if f])
    if not math.isfinite(cond) or cond > 1e10:
        problems.append(f'singular Jacobian (condition number {cond:.3g}): the bags do not '
                        'determine the parameters')
    names, values, errors = _physical(layout, x, std, config)
    _check_bounds(layout, x, lo, hi, names, problems)
    energy = {b.name: b.braking_energy_j(params.engine_brake_scale) / 1e6
              for b in [*bags, *holdout]}
    rise = {b.name: b.max_rise_k() for b in [*bags, *holdout]}
    for bag in bags:
        if rise[bag.name] < min_rise_k:
            problems.append(f'too little braking in {bag.name}: the thermocouples rose '
                            f'{rise[bag.name]:.1f} K at most over the bag '
                            f'(service-brake energy {energy[bag.name]:.1f} MJ); at least '
                            f'{min_rise_k:g} K are needed to fit heat capacity and cooling')
    if not sol.success:
        problems.append(f'the fit did not converge: {sol.message}')
    initial = {bag.name: tuple(float(v) for v in layout.initial(x, b))
               for b, bag in enumerate(bags)}
    stats: dict[tuple[str, str], ErrorStats] = {}
    for b, bag in enumerate(bags):
        for grp, err in model_errors(config, params, bag, initial[bag.name], model_name,
                                     layout.hub_initial(x, b), lag_s).items():
            stats[(bag.name, grp)] = ErrorStats.of(err)
    for bag in holdout:
        init = _first_readings(bag, config.drums)
        for grp, err in model_errors(config, params, bag, init, model_name,
                                     lag_s=lag_s).items():
            stats[(bag.name, grp)] = ErrorStats.of(err)
    hub_initial: dict[str, tuple[float, ...]] = {}
    for b, bag in enumerate(bags if layout.fit_two_node else ()):
        hubs = layout.hub_initial(x, b)
        assert hubs is not None  # fit_two_node
        hub_initial[bag.name] = tuple(float(v) for v in hubs)
    return FitResult(params, names, values, errors, initial, stats,
                     {b.name for b in holdout}, problems, energy, rise, float(sol.cost),
                     int(sol.nfev), cond, hub_initial,
                     [n for n, f in zip(x_names, free) if f], corr, trades,
                     hold_engine_brake is not None)


def truth_errors(config: Config, result: FitResult, bag: FitInputs,
                 truth: dict[str, tuple[Floats, Floats]], model_name: str = 'paper'
                 ) -> dict[str, ErrorStats]:
    """
    Return group -> ErrorStats of the fitted open-loop model against a truth (simulated bags).

    ``truth``: group -> (times, temperatures) of ``truth/drum_temperature/<group>`` (the mean
    of the group's drums). The model starts where the fit put it (a fitted bag) or from the
    first thermocouple readings (held out), as in :func:`fit`; no sensor lag (the truth has
    none).
    """
    initial = result.initial_c.get(bag.name)
    if initial is None:
        initial = tuple(_first_readings(bag, config.drums))
    temps = open_loop_temperatures(result.parameters.apply(config), bag,
                                   result.parameters.engine_brake_scale, initial, model_name,
                                   result.hub_initial_c.get(bag.name))
    out = {}
    for j, grp in enumerate(config.drums.names):
        if grp not in truth:
            continue
        times, values = truth[grp]
        inside = (times >= bag.time_s[0]) & (times <= bag.time_s[-1])
        out[grp] = ErrorStats.of(at_times(bag.time_s, temps[:, j], times[inside])
                                 - values[inside])
    return out


def _weight(observation: tuple[Floats, Floats]) -> float:
    """
    Return the weight of one group's residuals in a bag: sqrt(independent / samples).

    Independent samples: the readings' time span over :data:`CORRELATION_S` (at least 1).
    """
    times = observation[0]
    if not len(times):
        return 1.0
    independent = max((float(times[-1] - times[0])) / CORRELATION_S, 1.0)
    return math.sqrt(min(independent / len(times), 1.0))


def _standard_errors(jac: Floats, fun: Floats, n_data: int, size: int
                     ) -> tuple[Floats, float]:
    """
    Return ``(standard errors of x, condition number of J)`` from the Jacobian at the optimum.

    cov = s^2 (J'J)^-1 with s^2 the data residuals' reduced chi^2 (at least 1). Residuals
    of a thermocouple are correlated in time, so these are lower bounds.
    """
    j = np.asarray(jac, dtype=float)
    sv = np.linalg.svd(j, compute_uv=False)
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf
    dof = max(n_data - size, 1)
    s2 = max(float(np.sum(fun[:n_data] ** 2)) / dof, 1.0)
    try:
        cov = np.linalg.pinv(j.T @ j) * s2
    except np.linalg.LinAlgError:
        return np.full(size, math.nan), math.inf
    return np.sqrt(np.maximum(np.diag(cov), 0.0)), cond


#: Two fitted parameters whose estimates correlate beyond this trade: the bags determine a
#: combination of them, not each (said by calibrate).
TRADE_CORRELATION = 0.9


def correlation_matrix(jac: Floats, fun: Floats, n_data: int) -> Floats:
    """Return the fitted parameters' correlation matrix from the Jacobian, (J'J)^-1 scaled."""
    j = np.asarray(jac, dtype=float)
    cov = np.linalg.pinv(j.T @ j)
    d = np.sqrt(np.maximum(np.diag(cov), 0.0))
    d = np.where(d > 0.0, d, 1.0)
    return np.clip(cov / np.outer(d, d), -1.0, 1.0)


def trading_pairs(corr: Floats, names: Sequence[str],
                  limit: float = TRADE_CORRELATION) -> list[tuple[str, str, float]]:
    """Return (name, name, rho) of every pair of parameters with |rho| > ``limit``."""
    out = []
    n = len(names)
    for a in range(n):
        for b in range(a + 1, n):
            if abs(corr[a, b]) > limit:
                out.append((names[a], names[b], float(corr[a, b])))
    return sorted(out, key=lambda p: -abs(p[2]))


def _x_names(layout: _Layout, config: Config) -> list[str]:
    """Return a short name of each element of the fit's parameter vector (its order)."""
    groups = config.drums.names
    names = [f'share[{g}]' for g in groups[:-1]]
    names += [f'heat_capacity[{g}]' for g in groups]
    names += [f'convection[{g}]' for g in groups]
    if layout.fit_h1:
        names.append('h1')
    if layout.fit_radiation:
        names.append('emissivity')
    if layout.fit_two_node:
        for what in ('hub_capacity', 'conductance', 'hub_convection'):
            names += [f'{what}[{g}]' for g in groups]
    names.append('engine_brake_scale')
    for bag in layout.bags:
        names += [f'T0[{bag.name}:{g}]' for g in groups]
    if layout.fit_two_node:
        for bag in layout.bags:
            names += [f'hub_T0[{bag.name}:{g}]' for g in groups]
    return names


def _physical(layout: _Layout, x: Floats, std: Floats, config: Config
              ) -> tuple[list[str], list[float], list[float]]:
    """Return names, values and standard errors of the physical parameters."""
    g, nom = layout.g, layout.nominal
    names, values, errs = [], [], []
    groups = config.drums.names
    share_std = list(std[:g - 1])
    # the last share is 1 - sum of the others: its variance from theirs (independent approx.)
    share_std.append(float(np.sqrt(np.sum(np.square(share_std)))))
    params = layout.parameters(x)
    for j, name in enumerate(groups):
        names.append(f'drums.brake_force_share[{name}]')
        values.append(params.share[j])
        errs.append(share_std[j])
    for j, name in enumerate(groups):
        names.append(f'heat capacity of one {name} drum (J/K)')
        values.append(params.heat_capacity_j_per_k[j])
        errs.append(float(std[layout.i_cap + j]) * nom.heat_capacity_j_per_k[j])
    for j, name in enumerate(groups):
        names.append(f'convection factor {name} (x Eq. 10 h A)')
        values.append(params.convection_factor[j])
        errs.append(float(std[layout.i_conv + j]))
    if layout.fit_h1:
        names.append('thermal.convection_h1_per_kmh')
        values.append(params.convection_h1_per_kmh)
        errs.append(float(std[layout.i_h1]) * nom.convection_h1_per_kmh)
    if layout.fit_radiation:
        names.append('radiation.emissivity')
        values.append(float(x[layout.i_rad]))
        errs.append(float(std[layout.i_rad]))
    if layout.fit_two_node:
        i = layout.i_two
        for j, name in enumerate(groups):
            names.append(f'two_node.hub_heat_capacity_j_per_k[{name}]')
            values.append(float(params.hub_heat_capacity_j_per_k[j]))  # type: ignore[index]
            errs.append(float(std[i + j]) * float(layout.hub_cap0[j]))
        for j, name in enumerate(groups):
            names.append(f'two_node.conductance_w_per_k[{name}]')
            values.append(float(x[i + g + j]))
            errs.append(float(std[i + g + j]))
        for j, name in enumerate(groups):
            names.append(f'two_node.hub_convection_factor[{name}]')
            values.append(float(x[i + 2 * g + j]))
            errs.append(float(std[i + 2 * g + j]))
    names.append('calibration.engine_brake_scale')
    values.append(params.engine_brake_scale)
    errs.append(float(std[layout.i_eb]))
    return names, values, errs


def _check_bounds(layout: _Layout, x: Floats, lo: Floats, hi: Floats, names: list[str],
                  problems: list[str]) -> None:
    """Add a problem for each physical parameter at (within 0.1 % of) its bound."""
    span = hi - lo
    at = (x - lo < 1e-3 * span) | (hi - x < 1e-3 * span)
    g = layout.g
    # x index -> physical name index (the last share has no x of its own)
    index = list(range(g - 1)) + list(range(g, layout.i_t0 + 1))
    for i in range(layout.i_t0):
        if at[i]:
            problems.append(f'{names[index[i]]} is at its bound ({x[i]:.4g} in '
                            f'[{lo[i]:g}, {hi[i]:g}])')
    last = 1.0 - float(np.sum(x[:g - 1]))
    a, b = BOUNDS['share']
    if not a <= last <= b:
        problems.append(f'{names[g - 1]} = {last:.4g} is outside [{a:g}, {b:g}]')


# ---------------------------------------------------------------------------------------------
# The parameter file
# ---------------------------------------------------------------------------------------------

def _round(x: float) -> float:
    """Return ``x`` to 6 significant digits (a readable YAML value)."""
    return float(f'{x:.6g}')


def parameters_yaml(config: Config, result: FitResult, header: Sequence[str] = ()) -> str:
    """
    Return the ``--params-file`` YAML of a fit (``/**: ros__parameters:``).

    The whole ``drums`` group (a file that sets part of it must set all: fitted share, mass
    = heat capacity / c_d, area = A x convection factor; count, c_d and fade limit as
    configured), ``calibration.engine_brake_scale``, and Eq. 10's ``thermal.*`` when h1 was
    fitted. ``header``: comment lines (the command, the fit's figures).
    """
    import yaml
    fitted = result.parameters.apply(config)
    groups = fitted.drums.groups
    drums: dict[str, Any] = {
        'groups': [g.name for g in groups],
        'count': [g.count for g in groups],
        'mass_kg': [_round(g.mass_kg) for g in groups],
        'specific_heat_j_per_kg_k': [_round(g.specific_heat_j_per_kg_k) for g in groups],
        'outer_area_m2': [_round(g.outer_area_m2) for g in groups],
        'brake_force_share': [_round(g.brake_force_share) for g in groups],
        'fade_temperature_c': _round(fitted.drums.fade_temperature_c),
    }
    shares = drums['brake_force_share']
    shares[-1] = _round(1.0 - sum(shares[:-1]))  # sums to 1 after rounding
    body: dict[str, object] = {'drums': drums, 'calibration': {
        'engine_brake_scale': _round(result.parameters.engine_brake_scale)}}
    if any(n.startswith('thermal.') for n in result.names) and fitted.thermal is not None:
        t = fitted.thermal
        body['thermal'] = {'heat_fraction': _round(t.heat_fraction),
                           'convection_h0_w_per_m2k': _round(t.convection_h0_w_per_m2k),
                           'convection_h1_per_kmh': _round(t.convection_h1_per_kmh),
                           'convection_decay_per_kmh': _round(t.convection_decay_per_kmh)}
    if result.parameters.radiation_emissivity is not None:  # paper_radiation
        body['radiation'] = {
            'emissivity': _round(result.parameters.radiation_emissivity),
            'area_fraction': _round(float(config.params.get('radiation.area_fraction', 0.6)))}
    selected = 'paper_radiation'
    fitted_params = result.parameters
    if fitted_params.hub_heat_capacity_j_per_k is not None:  # two_node
        selected = 'two_node'
        body['two_node'] = {
            'hub_heat_capacity_j_per_k': [_round(v)
                                          for v in fitted_params.hub_heat_capacity_j_per_k],
            'conductance_w_per_k': [_round(v) for v in fitted_params.conductance_w_per_k or ()],
            'hub_convection_factor': [_round(v)
                                      for v in fitted_params.hub_convection_factor or ()],
            'heat_capacity_slope_per_k': _round(float(
                config.params.get('two_node.heat_capacity_slope_per_k', 0.0)))}
    doc: dict[str, object] = {'/**': {'ros__parameters': body}}
    if result.parameters.radiation_emissivity is not None:  # the file selects its model
        doc['estimator'] = {'ros__parameters': {'drum': {'thermal_model': selected}}}
        doc['advisor'] = {'ros__parameters': {'thermal_model': selected}}
    text = yaml.safe_dump(doc, sort_keys=False, default_flow_style=None)
    return ''.join(f'# {line}\n' for line in header) + text
