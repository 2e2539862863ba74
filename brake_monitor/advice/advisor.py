# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Advice from an Estimate: drum temperature ahead, safe distance before fade, gear to select.

All three assume the truck goes on at the current speed on the current grade (a = 0), so the
service brakes take what the resistances (Eq. 3-5) and engine braking (Table 6, Eq. 14-15, or
the engine braking ERC1 reports in the engaged gear) leave of the grade force (Eq. 2, 6, 13);
each drum then follows the thermal model's exact solution for constant inputs (Eq. 11),
``T(t) = T_ss + (T0 - T_ss) exp(-a t)``:

- predicted temperature: T after ``horizon_s`` in the engaged gear (:meth:`~brake_monitor.
  drum_model.DrumThermalModel.step`), with a standard deviation from the estimate's and the
  brake force's uncertainty;
- safe distance: ``v t_fade`` for the group that reaches ``drums.fade_temperature_c`` first,
  ``t_fade = ln((T_ss - T0) / (T_ss - T_fade)) / a``; infinite when ``T_ss <= T_fade`` (the
  paper's cooling case below the critical grade i0); a conservative one starts from
  ``T0 + k sigma`` with the brake power ``+ k sigma`` (``confidence_sigma``);
- recommended gear: among the gears whose engine speed (Eq. 15) lies in [engine_idle_rpm,
  engine_max_rpm] (a new one ``gear.rpm_margin`` inside), the one with the largest engine
  braking force, so that the engine brake carries the load whenever any gear can; the
  previous recommendation is kept unless another gives ``gear.hysteresis_fraction`` more
  force or its engine speed leaves the range. The gears are the configured gearbox's until
  the learned one (:mod:`brake_monitor.advice.gearbox`) disagrees, then the observed ones;
- gear advice (what the driver is told, ``gear_advice``; 0 = "no change"): only while it
  matters, i.e. on a descent with the service brakes carrying more than
  ``gear.speak_force_fraction`` of m g in the engaged gear (until below
  ``gear.quiet_force_fraction``), or with the hottest group predicted to reach
  ``warning_temperature_c`` within the horizon; then the recommended gear if it is not the
  engaged one. It changes at most once per ``gear.hold_s`` unless the status worsens; an
  advice the driver followed turns into "no change" at once;
- maximum safe speed: the highest speed of a grid (``min_speed_mps`` to
  ``max_speed.ceiling_mps`` in ``max_speed.step_mps``) at which every group stays below
  ``warning_temperature_c`` to the end of the horizon, in the strongest braking gear at that
  speed, from ``T0 + k sigma`` with the brake power ``+ k sigma``; GSRS's weight-specific
  speed for the same grade and horizon beside it (:mod:`brake_monitor.physics.gsrs`); both
  recomputed once per :data:`MAX_SPEED_PERIOD_S` of estimate time and held in between;
- status (:func:`brake_monitor.advice.status.advice_level`, with
  :class:`~brake_monitor.advice.status.LevelHysteresis`): ERROR at or predicted to reach
  fade, WARN predicted to reach the warning limit or a degraded input, with the reasons.

The prediction over the road ahead is :meth:`Advisor._predict_ahead`, one vectorised call
per estimate for the engaged gear, the recommended gear and the speed grid; a look-ahead
along a known road replaces that one method.
"""

import bisect
from dataclasses import dataclass
import math
from typing import Iterable, NamedTuple, Optional, Sequence, TYPE_CHECKING, Union

from brake_monitor.advice.gearbox import GearboxLearner
from brake_monitor.advice.status import advice_level, AdviceLevel, Level, LevelHysteresis
from brake_monitor.errors import ConfigError, ParameterSource
from brake_monitor.physics.drum_model import drum_power_split_w
from brake_monitor.physics.energy_balance import energy_balance
from brake_monitor.physics.engine_brake import EngineBrakeCurve
from brake_monitor.physics.gsrs import c_to_f, emergency_stop_rise_f, final_temperature_f, \
    LB_PER_KG, M_PER_MILE, MPH_PER_MPS
from brake_monitor.physics.resistances import FloatOrArray, G
from brake_monitor.physics.thermal_model import make_thermal_model
from brake_monitor.settings.typed import ParameterGroup
import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:  # annotations only
    import os

    from brake_monitor.advice.lookahead import LookAhead, RoadAhead
    from brake_monitor.estimation.estimator import Estimate
    from brake_monitor.measurement import Measurement
    from brake_monitor.physics.road_profile import RoadProfile
    from brake_monitor.settings.model import Config

NODE = 'advisor'
#: Predictions of at most this many columns (speeds) run in plain Python, not numpy.
SCALAR_COLUMNS = 4
#: The maximum safe speeds are recomputed at most this often (s of estimate time).
MAX_SPEED_PERIOD_S = 1.0
#: An engaged gear unknown (SPN 523 neutral or missing) longer than this is a degraded input (s);
#: a shift with the clutch open takes about 1 s.
GEAR_UNKNOWN_S = 5.0


@dataclass(frozen=True)
class AdvisorSettings(ParameterGroup):
    """
    Parameters of node ``advisor`` used by the core (defaults: config/advisor.yaml).

    Types, ranges and choices are the schema's (:mod:`brake_monitor.settings.typed`);
    ``gear_rpm_margin`` is ``gear.rpm_margin``, ``gear_hysteresis_fraction``
    ``gear.hysteresis_fraction`` (a field ``a_b`` is the parameter ``a.b``).
    """

    NODE = NODE

    thermal_model: str
    horizon_s: float
    max_distance_m: float
    min_speed_mps: float
    confidence_sigma: float
    gear_rpm_margin: float
    gear_hysteresis_fraction: float
    warning_temperature_c: float
    status_hold_s: float
    status_hysteresis_c: float
    gear_hold_s: float
    gear_speak_force_fraction: float
    gear_quiet_force_fraction: float
    gearbox_tolerance_fraction: float
    gearbox_min_samples: int
    gearbox_min_speed_mps: float
    max_speed_ceiling_mps: float
    max_speed_step_mps: float
    grade_sigma: float

    def validate(self, source: ParameterSource = None) -> None:
        """Cross-field rules: quiet below speak, ceiling above the minimum speed."""
        super().validate(source)
        if self.gear_quiet_force_fraction > self.gear_speak_force_fraction:
            raise ConfigError('gear.quiet_force_fraction',
                              f'{self.gear_quiet_force_fraction:g} is above '
                              f'gear.speak_force_fraction {self.gear_speak_force_fraction:g}',
                              source)
        if self.max_speed_ceiling_mps <= self.min_speed_mps:
            raise ConfigError('max_speed.ceiling_mps',
                              f'{self.max_speed_ceiling_mps:g} is not above min_speed_mps '
                              f'{self.min_speed_mps:g}', source)


@dataclass(frozen=True)
class Advice:
    """
    Advice at one estimate, stamped with its time (SI; per-group tuples in group order).

    ``safe_distance_m`` is ``math.inf`` when no drum ever reaches the fade temperature at the
    current grade and speed, NaN below ``min_speed_mps``; ``recommended_gear`` (the strongest
    braking gear in range) None when no gear keeps the engine speed in range.
    ``gear_advice`` is what the driver is told: the gear to select, 0 for "no change".
    ``max_safe_speed_mps`` keeps the hottest group below ``warning_temperature_c`` to the end
    of the horizon at ``confidence_sigma`` (``..._nominal_mps`` on the estimate itself), in
    ``max_safe_speed_gear``; ``gsrs_safe_speed_mps`` is GSRS's weight-specific speed for the
    same grade and horizon. ``status_level`` is a :class:`~brake_monitor.advice.status.Level`
    value with ``status_message`` its reasons.
    """

    timestamp: float
    group_names: tuple[str, ...]
    horizon_s: float
    predicted_temperature_c: tuple[float, ...]
    predicted_std_c: tuple[float, ...]
    fade_temperature_c: float
    hottest_group: str
    time_to_fade_s: float
    safe_distance_m: float
    safe_distance_conservative_m: float
    required_brake_force_n: float
    service_brake_power_w: float
    current_gear: Optional[int]
    recommended_gear: Optional[int]
    recommended_engine_speed_rpm: float
    recommended_engine_brake_force_n: float
    engine_brake_carries_load: bool
    safe_distance_recommended_m: float
    warning_temperature_c: float = math.nan
    time_to_warning_s: float = math.nan
    gear_advice: int = 0
    speaking: bool = False
    max_safe_speed_mps: float = math.nan
    max_safe_speed_nominal_mps: float = math.nan
    max_safe_speed_gear: Optional[int] = None
    gsrs_safe_speed_mps: float = math.nan
    status_level: int = 0
    status_message: str = ''
    gearbox_disagrees: bool = False
    observed_gear_ratios: tuple[tuple[int, float], ...] = ()
    # the look-ahead on a known road (None without a road profile): advice/lookahead.py
    road_ahead: Optional['RoadAhead'] = None

    def row(self) -> dict[str, float]:
        """Return the replay CSV columns of the advice (SI, units in the names)."""
        out: dict[str, float] = {}
        for name, t, s in zip(self.group_names, self.predicted_temperature_c,
                              self.predicted_std_c):
            out[f'drum_{name}_predicted_c'] = t
            out[f'drum_{name}_predicted_std_c'] = s
        out.update({'safe_distance_m': self.safe_distance_m,
                    'safe_distance_conservative_m': self.safe_distance_conservative_m,
                    'time_to_fade_s': self.time_to_fade_s,
                    'required_brake_force_n': self.required_brake_force_n,
                    'recommended_gear': self.recommended_gear or 0,
                    'recommended_engine_speed_rpm': self.recommended_engine_speed_rpm,
                    'safe_distance_recommended_m': self.safe_distance_recommended_m})
        out.update(self.advice_columns())
        if self.road_ahead is not None:
            out.update(self.road_ahead.row())
        return out

    def advice_columns(self) -> dict[str, float]:
        """Return the columns of issue 10: gear advice, maximum safe speed, status."""
        return {'gear_advice': self.gear_advice,
                'time_to_warning_s': self.time_to_warning_s,
                'max_safe_speed_mps': self.max_safe_speed_mps,
                'max_safe_speed_nominal_mps': self.max_safe_speed_nominal_mps,
                'max_safe_speed_gear': self.max_safe_speed_gear or 0,
                'gsrs_safe_speed_mps': self.gsrs_safe_speed_mps,
                'status_level': self.status_level,
                'gearbox_disagrees': int(self.gearbox_disagrees)}


def _time_to_reach(t0: float, target: float, rate: float, steady: float) -> float:
    if t0 >= target:
        return 0.0
    if steady <= target:
        return math.inf
    return math.log((steady - t0) / (steady - target)) / rate


def time_to_reach_s(temp_c: ArrayLike, target_c: ArrayLike, rate_per_s: ArrayLike,
                    steady_c: ArrayLike) -> NDArray[np.float64]:
    """
    Return the time for ``T(t) = T_ss + (T0 - T_ss) exp(-a t)`` to reach ``target_c`` (s).

    ``t = ln((T_ss - T0) / (T_ss - T_f)) / a``; 0 when already there, ``math.inf`` when the
    steady state ``T_ss`` does not exceed it. Vectorised (numpy).
    """
    return np.vectorize(_time_to_reach, otypes=[float])(temp_c, target_c, rate_per_s, steady_c)


class Prediction(NamedTuple):
    """
    Drum temperatures ahead at constant speeds: arrays of shape (groups, speeds).

    ``temperature_c`` / ``std_c`` at the end of the horizon; ``conservative_c`` the same from
    ``T0 + k sigma`` with the brake power ``+ k sigma`` (``confidence_sigma``); ``peak_c`` the
    highest nominal temperature on the way (the status compares it with the limits);
    ``steady_c`` / ``steady_conservative_c`` and ``rate_per_s`` the exact solution's
    ``T_ss`` and ``a`` (Eq. 11), from which times to a limit follow; ``required_force_n``
    (one per speed) what all brakes must take to hold the speed (Eq. 2, 6, 13 at a = 0).
    """

    temperature_c: NDArray[np.float64]
    std_c: NDArray[np.float64]
    conservative_c: NDArray[np.float64]
    peak_c: NDArray[np.float64]
    steady_c: NDArray[np.float64]
    steady_conservative_c: NDArray[np.float64]
    rate_per_s: NDArray[np.float64]
    required_force_n: NDArray[np.float64]


class Advisor:
    """
    Turn Estimates into Advice (offline and in the ``advisor`` node).

    ``advise(estimate) -> Advice``; keeps the previous gear recommendation, the gear advice and
    the status for hysteresis, and learns the gearbox (:mod:`~brake_monitor.advice.gearbox`).
    ``config`` is a Config; ``params`` the flat parameter dict of node ``advisor``.

    Everything about the road ahead goes through :meth:`_predict_ahead` (today: the current
    grade held); a look-ahead along a known road profile replaces that one method.
    """

    def __init__(self, config: 'Config', params: Optional[dict] = None,
                 source: ParameterSource = None) -> None:
        if params is None:
            from brake_monitor.settings.files import load_parameters
            params = load_parameters().for_node(NODE)
        self.config = config
        self.settings = AdvisorSettings.from_params(params, source)
        s = self.settings
        if s.warning_temperature_c >= config.drums.fade_temperature_c:
            raise ConfigError('warning_temperature_c',
                              f'{s.warning_temperature_c:g} is not below '
                              f'drums.fade_temperature_c {config.drums.fade_temperature_c:g}',
                              source)
        self.model = make_thermal_model(s.thermal_model, config)
        self.vehicle = config.vehicle
        self.drums = config.drums
        self.engine_curve = EngineBrakeCurve(config)
        self.gearbox = GearboxLearner(config.vehicle, s.gearbox_tolerance_fraction,
                                      s.gearbox_min_samples, s.gearbox_min_speed_mps)
        self.recommended: Optional[int] = None
        self._unit_share = np.asarray(drum_power_split_w(1.0, self.drums), dtype=float)
        self._coef_key: Optional[tuple[float, float]] = None
        self._coef: Optional[tuple[list[float], list[float]]] = None
        n_grid = int(math.floor((s.max_speed_ceiling_mps - s.min_speed_mps)
                                / s.max_speed_step_mps + 1e-9)) + 1
        self.speed_grid_mps: NDArray[np.float64] = (
            s.min_speed_mps + s.max_speed_step_mps * np.arange(n_grid, dtype=float))
        self._grid_gears: Optional[tuple[object, NDArray[np.int64], NDArray[np.float64]]] = None
        self._grid_coef: Optional[tuple[NDArray[np.float64], NDArray[np.float64]]] = None
        self._factors_key: Optional[tuple[tuple[int, float], ...]] = None
        self._factors: list[tuple[int, float, float]] = []
        self.level = LevelHysteresis(s.status_hold_s)
        self.speaking = False
        self.gear_advice = 0
        self._advice_changed_at = -math.inf
        self._gear_known_at: Optional[float] = None
        self._max_speed: Optional[tuple[float, float, Optional[int], float]] = None
        self._max_speed_at = -math.inf
        #: The look-ahead on a known road (advice/lookahead.py); None = the current grade held.
        self._init_lookahead(params, source)

    @classmethod
    def from_files(cls, files: Iterable[Union[str, 'os.PathLike[str]']] = ()) -> 'Advisor':
        """Build from the default config plus parameter ``files`` (later files win)."""
        from brake_monitor.settings.model import config_from_params
        from brake_monitor.settings.files import COMPLETE_GROUPS, load_parameters
        params = load_parameters(files, complete_groups=COMPLETE_GROUPS).for_node(NODE)
        return cls(config_from_params(params), params)

    def required_force_n(self, estimate: 'Estimate') -> float:
        """
        Return the braking force that holds the current speed on the current grade (N).

        The energy balance (Eq. 2, 6, 13) at a = 0 before engine braking and retarder: what
        all brakes together must take; the grade is clipped to ``road.max_abs_grade``.
        """
        return float(self._required_force_n(estimate, estimate.speed_mps))

    def _required_force_n(self, estimate: 'Estimate', speed_mps: ArrayLike,
                          grade: Optional[ArrayLike] = None) -> FloatOrArray:
        """Return :meth:`required_force_n` at ``speed_mps`` and ``grade`` (vectorised)."""
        road, e = self.config.road, estimate
        grade = np.clip(e.grade if grade is None else grade, -road.max_abs_grade,
                        road.max_abs_grade)
        return energy_balance(
            self.vehicle, road, e.mass_kg, speed_mps, grade,
            air_density=e.air_density_kg_m3).net_force_n

    # -- the gearbox in use ------------------------------------------------------------------

    def gear_factors(self) -> list[tuple[int, float, float]]:
        """
        Return ``[(gear, rpm per m/s, N at the wheels per N m)]`` of the gearbox in use.

        The configured one (Eq. 15, Eq. 14 with Table 2's ratios) until the learned gearbox
        disagrees with it, then the observed overall ratios.
        """
        if not self.gearbox.disagrees:
            curve = self.engine_curve
            return [(g, curve.rpm_per_mps[g - 1], curve.force_per_nm[g - 1])
                    for g in range(1, self.vehicle.gear_count + 1)]
        ratios = tuple(sorted(self.gearbox.ratios_in_use().items()))
        if ratios != self._factors_key:
            veh = self.vehicle
            r = veh.tyre_rolling_radius_m
            self._factors = [(g, i * 60.0 / (2.0 * math.pi * r), i * veh.driveline_efficiency / r)
                             for g, i in ratios]
            self._factors_key = ratios
        return self._factors

    def engine_brake_force(self, speed_mps: float,
                           gear: Optional[int]) -> tuple[float, float]:
        """Return ``(force N, engine speed rpm)`` of engine braking in ``gear`` (Eq. 14-15)."""
        if gear is None:
            return 0.0, math.nan
        for g, rpm_per_mps, force_per_nm in self.gear_factors():
            if g == gear:
                rpm = rpm_per_mps * abs(speed_mps)
                return self._torque_nm(rpm) * force_per_nm, rpm
        return 0.0, math.nan  # a gear of neither the configured nor the observed gearbox

    def _torque_nm(self, engine_rpm: float) -> float:
        """
        Return Table 6's braking torque at ``engine_rpm`` (N m), as EngineBrakeCurve.torque_nm.

        The same piecewise-linear curve through the rows, held at the edge rows, in plain
        Python (bisect): a scalar np.interp costs more than the rest of the gear search.
        """
        rpm, torque = self.engine_curve._rpm, self.engine_curve._torque
        if engine_rpm <= rpm[0]:
            return torque[0]
        if engine_rpm >= rpm[-1]:
            return torque[-1]
        i = bisect.bisect_right(rpm, engine_rpm)
        x0, x1 = rpm[i - 1], rpm[i]
        y0, y1 = torque[i - 1], torque[i]
        return y0 + (y1 - y0) * (engine_rpm - x0) / (x1 - x0)

    def recommend_gear(self, speed_mps: float) -> tuple[Optional[int], float, float]:
        """
        Return ``(gear, engine rpm, engine brake force N)``: the strongest braking gear in range.

        Hysteresis: the previous recommendation stays while its engine speed is within
        [idle, max] and no new candidate (``gear.rpm_margin`` inside the range) brakes
        ``gear.hysteresis_fraction`` harder.
        """
        veh, s = self.vehicle, self.settings
        lo, hi = veh.engine_idle_rpm, veh.engine_max_rpm
        best = None
        keep = None
        for gear, rpm_per_mps, force_per_nm in self.gear_factors():
            rpm = rpm_per_mps * speed_mps
            if not lo <= rpm <= hi:
                continue
            force = self._torque_nm(rpm) * force_per_nm
            if gear == self.recommended:
                keep = (gear, rpm, force)
            if lo + s.gear_rpm_margin <= rpm <= hi - s.gear_rpm_margin and \
                    (best is None or force > best[2]):
                best = (gear, rpm, force)
        if keep is not None and (best is None or
                                 best[2] <= keep[2] * (1.0 + s.gear_hysteresis_fraction)):
            best = keep
        self.recommended = best[0] if best is not None else None
        return best if best is not None else (None, math.nan, 0.0)

    def best_gears(self, speeds_mps: NDArray[np.float64]
                   ) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """
        Return ``(gear, engine brake force N)`` of the strongest braking gear at each speed.

        Gears whose engine speed lies in [engine_idle_rpm, engine_max_rpm]; gear 0 and no force
        where none does (no hysteresis: what a driver settling at that speed would select).
        """
        veh, curve = self.vehicle, self.engine_curve
        gears = np.zeros(speeds_mps.shape, dtype=np.int64)
        force = np.zeros(speeds_mps.shape)
        rpm_table, torque_table = curve._rpm, curve._torque  # Table 6 at its rows (Eq. 14)
        for gear, rpm_per_mps, force_per_nm in self.gear_factors():
            rpm = rpm_per_mps * speeds_mps
            f = np.interp(rpm, rpm_table, torque_table) * force_per_nm
            better = (rpm >= veh.engine_idle_rpm) & (rpm <= veh.engine_max_rpm) & (f > force)
            gears = np.where(better, gear, gears)
            force = np.where(better, f, force)
        return gears, force

    def _grid_gears_now(self) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """Return :meth:`best_gears` on the speed grid, cached for the gearbox in use."""
        self.gear_factors()  # brings _factors_key up to date
        key = self._factors_key if self.gearbox.disagrees else None
        if self._grid_gears is None or self._grid_gears[0] != key:
            self._grid_gears = (key, *self.best_gears(self.speed_grid_mps))
        return self._grid_gears[1], self._grid_gears[2]

    # -- thermal coefficients -----------------------------------------------------------------

    def _coefficients(self, speed_mps: float,
                      ambient_c: float) -> tuple[list[float], list[float]]:
        """
        Return per group ``(a 1/s, g K/W per W of total brake power)`` at ``speed_mps``.

        Both models have ``T_ss = T_inf + g_drum P_drum`` with ``a`` independent of P, so one
        call per speed serves every brake power; ``P_drum = beta / n P`` (Eq. 11's beta).
        """
        key = (speed_mps, ambient_c)
        if key != self._coef_key:
            self._coef = self._coefficients_at(speed_mps, ambient_c)
            self._coef_key = key
        return self._coef  # type: ignore[return-value]  # set above on the first call

    def _coefficients_at(self, speed_mps: float,
                         ambient_c: float) -> tuple[list[float], list[float]]:
        n = len(self.drums.groups)
        a, _ = self.model.rate_coefficients(np.zeros(n), speed_mps, ambient_c)
        gain = self.model.power_gain_k_per_w(speed_mps)
        return ((np.asarray(a, dtype=float) * np.ones(n)).tolist(),
                (np.asarray(gain, dtype=float) * self._unit_share).tolist())

    def _grid_coefficients(self, ambient_c: float) -> tuple[NDArray[np.float64],
                                                            NDArray[np.float64]]:
        """
        Return ``(a, g)`` of :meth:`_coefficients` on the speed grid, (groups, speeds).

        Computed once: in both models ``a`` and ``g`` depend on speed only (Eq. 10-11's
        ``h A / (m c)`` and ``eta / (h A)``; GSRS's K1 and K2), not on the ambient.
        """
        if self._grid_coef is None:
            cols = [self._coefficients_at(float(v), ambient_c) for v in self.speed_grid_mps]
            self._grid_coef = (np.array([c[0] for c in cols]).T, np.array([c[1] for c in cols]).T)
        return self._grid_coef

    def _safe_distance(self, speed: float, temps: Sequence[float], a: Sequence[float],
                       t_ss: Sequence[float]) -> tuple[list[float], list[float]]:
        """Return per group ``(time to fade s, distance m)``; inf beyond max_distance_m."""
        fade, limit = self.drums.fade_temperature_c, self.settings.max_distance_m
        times: list[float] = []
        dists: list[float] = []
        for t0, rate, ss in zip(temps, a, t_ss):
            t = _time_to_reach(t0, fade, rate, ss)
            d = t * speed
            times.append(t)
            dists.append(math.inf if d > limit else d)
        return times, dists

    # -- the prediction: the one place a look-ahead replaces ---------------------------------

    def _predict_ahead(self, estimate: 'Estimate', speeds_mps: ArrayLike,
                       engine_brake_force_n: ArrayLike,
                       rate_per_s: NDArray[np.float64], gain_k_per_w: NDArray[np.float64],
                       grades: ArrayLike) -> Prediction:
        """
        Return the :class:`Prediction` at constant ``speeds_mps`` with these engine brakes.

        One column per speed. Today the grade of each column (``grades``: the current one,
        or it judged towards level) held for ``horizon_s``: the service brakes take what the
        resistances, the engine brake and the retarder leave of the grade force (Eq. 2, 6,
        13 at a = 0) and each group follows Eq. 11's exact solution
        ``T(t) = T_ss + (T0 - T_ss) exp(-a t)``; monotone, so the peak is ``max(T0, T(h))``.
        ``rate_per_s`` / ``gain_k_per_w`` are the model's ``a`` and ``dT_ss/dP`` per group
        and speed. A look-ahead along a known road (``self.lookahead``) replaces this method.
        """
        if len(speeds_mps) <= SCALAR_COLUMNS:  # type: ignore[arg-type]  # a sequence
            return self._predict_held_scalar(estimate, speeds_mps,  # type: ignore[arg-type]
                                             engine_brake_force_n,  # type: ignore[arg-type]
                                             rate_per_s, gain_k_per_w,
                                             grades)  # type: ignore[arg-type]
        speeds_mps = np.asarray(speeds_mps, dtype=float)
        engine_brake_force_n = np.asarray(engine_brake_force_n, dtype=float)
        e, s = estimate, self.settings
        k, h = s.confidence_sigma, s.horizon_s
        temps = np.asarray(e.drum_temperature_c, dtype=float)[:, None]
        stds = np.asarray(e.drum_temperature_std_c, dtype=float)[:, None]
        required = np.asarray(self._required_force_n(e, speeds_mps, grades), dtype=float)
        service = np.maximum(required - engine_brake_force_n - e.retarder_force_n, 0.0)
        power = service * speeds_mps
        # Brake power uncertainty: the estimator's persistent errors and the grade's.
        power_std = math.hypot(e.force_std_n, e.mass_kg * G * e.grade_std) * speeds_mps
        t_ss = e.ambient_c + gain_k_per_w * power
        t_ss_cons = t_ss + gain_k_per_w * (k * power_std)
        phi = np.exp(-rate_per_s * h)
        predicted = t_ss + (temps - t_ss) * phi
        predicted_std = np.hypot(phi * stds, (1.0 - phi) * gain_k_per_w * power_std)
        conservative = t_ss_cons + (temps + k * stds - t_ss_cons) * phi
        return Prediction(predicted, predicted_std, conservative, np.maximum(temps, predicted),
                          t_ss, t_ss_cons, rate_per_s, required)

    def _predict_held_scalar(self, estimate: 'Estimate', speeds_mps: Sequence[float],
                             engine_brake_force_n: Sequence[float],
                             rate_per_s: NDArray[np.float64], gain_k_per_w: NDArray[np.float64],
                             grades: Sequence[float]) -> Prediction:
        """
        Return :meth:`_predict_ahead`'s current-grade-held prediction for a few columns.

        The same equations in plain Python floats: the per-estimate columns are a handful,
        where numpy's per-call overhead would cost several times the arithmetic.
        """
        e, s = estimate, self.settings
        k, h = s.confidence_sigma, s.horizon_s
        road = self.config.road
        # Python floats throughout: arithmetic on numpy scalars costs ten times as much.
        power_std_per_mps = math.hypot(float(e.force_std_n), float(e.mass_kg * G * e.grade_std))
        rates, gains = rate_per_s.tolist(), gain_k_per_w.tolist()
        temps = [float(x) for x in e.drum_temperature_c]
        stds = [float(x) for x in e.drum_temperature_std_c]
        ambient, retarder = float(e.ambient_c), float(e.retarder_force_n)
        required: dict[tuple[float, float], float] = {}
        cols = []
        for j, (v, f_eb, grade) in enumerate(zip(speeds_mps, engine_brake_force_n, grades)):
            v, f_eb, grade = float(v), float(f_eb), float(grade)
            key = (v, grade)
            if key not in required:
                clipped = min(max(grade, -road.max_abs_grade), road.max_abs_grade)
                required[key] = float(energy_balance(
                    self.vehicle, road, e.mass_kg, v, clipped,
                    air_density=e.air_density_kg_m3).net_force_n)
            power = max(required[key] - f_eb - retarder, 0.0) * v
            power_std = power_std_per_mps * v
            col = []
            for t0, sd, a_row, g_row in zip(temps, stds, rates, gains):
                a, g = a_row[j], g_row[j]
                t_ss = ambient + g * power
                t_ss_cons = t_ss + g * (k * power_std)
                phi = math.exp(-a * h)
                predicted = t_ss + (t0 - t_ss) * phi
                col.append((predicted, math.hypot(phi * sd, (1.0 - phi) * g * power_std),
                            t_ss_cons + (t0 + k * sd - t_ss_cons) * phi, max(t0, predicted),
                            t_ss, t_ss_cons, a))
            cols.append(col)
        # fields x groups x columns
        fields = np.array(cols, dtype=float).transpose(2, 1, 0)
        req = np.array([required[(float(v), float(g))] for v, g in zip(speeds_mps, grades)])
        return Prediction(*fields, req)  # type: ignore[call-arg]  # 7 arrays + required

    # -- advice ------------------------------------------------------------------------------

    def advise(self, estimate: 'Estimate') -> Advice:
        """Return the Advice for ``estimate`` (an :class:`~.estimator.Estimate`)."""
        e, s = estimate, self.settings
        self.gearbox.update(e)
        v, amb, k = e.speed_mps, e.ambient_c, s.confidence_sigma
        temps = [float(x) for x in e.drum_temperature_c]
        stds = [float(x) for x in e.drum_temperature_std_c]
        moving = v >= s.min_speed_mps
        gear = e.gear
        if not moving:
            f_eb = 0.0
        elif e.engine_brake_measured:  # ERC1 reports the engine braking now: keep it
            f_eb = e.engine_brake_force_n
        else:
            f_eb, _ = self.engine_brake_force(v, gear)
        if moving:
            rec_gear, rec_rpm, rec_force = self.recommend_gear(v)
        else:
            rec_gear, rec_rpm, rec_force = None, math.nan, 0.0
            self.recommended = None
        # One prediction, one column each: the engaged gear, the recommended gear, the engaged
        # gear on the grade judged towards level (status and gear advice: grade noise on a
        # level road must not speak), and once per MAX_SPEED_PERIOD_S of estimate time the
        # speed grid of the maximum safe speed.
        due = self._max_speed is None or \
            abs(e.timestamp - self._max_speed_at) >= MAX_SPEED_PERIOD_S
        a_now, g_now = self._coefficients(v, amb)
        judged_grade = self.judged_grade(e)
        speeds: ArrayLike = [v, v, v]
        forces: ArrayLike = [f_eb, rec_force, f_eb]
        grades: ArrayLike = [e.grade, e.grade, judged_grade]
        rates = np.array([a_now, a_now, a_now]).T
        gains = np.array([g_now, g_now, g_now]).T
        if due:
            grid_gears, grid_force = self._grid_gears_now()
            a_grid, g_grid = self._grid_coefficients(amb)
            n_grid = len(self.speed_grid_mps)
            speeds = np.concatenate((speeds, self.speed_grid_mps))
            forces = np.concatenate((forces, grid_force))
            grades = np.concatenate((grades, np.full(n_grid, e.grade)))
            rates = np.concatenate((rates, a_grid), axis=1)
            gains = np.concatenate((gains, g_grid), axis=1)
        pred = self._predict_ahead(e, speeds, forces, rates, gains, grades)
        required = float(pred.required_force_n[0])
        fade, warning = self.drums.fade_temperature_c, s.warning_temperature_c
        predicted = pred.temperature_c[:, 0].tolist()
        hottest = max(range(len(temps)), key=predicted.__getitem__)
        # Times to the limits (scalar closed form; a handful of groups): warning and fade in
        # the engaged gear, fade from T0 + k sigma (conservative), fade in the recommended gear.
        rate = pred.rate_per_s[:, :2].tolist()
        steady = pred.steady_c[:, :2].tolist()
        steady_cons = pred.steady_conservative_c[:, 0].tolist()
        ttw = min(_time_to_reach(t, warning, r[0], ss[0])
                  for t, r, ss in zip(temps, rate, steady))
        if moving:
            t_fade = [_time_to_reach(t, fade, r[0], ss[0])
                      for t, r, ss in zip(temps, rate, steady)]
            if any(math.isfinite(x) for x in t_fade):
                hottest = min(range(len(temps)), key=t_fade.__getitem__)
            safe = self._distance(v, min(t_fade))
            safe_cons = self._distance(v, min(
                _time_to_reach(t + k * sd, fade, r[0], ss)
                for t, sd, r, ss in zip(temps, stds, rate, steady_cons)))
            rec_safe = self._distance(v, min(_time_to_reach(t, fade, r[1], ss[1])
                                             for t, r, ss in zip(temps, rate, steady)))
            ttf = t_fade[hottest]
        else:
            safe = safe_cons = rec_safe = ttf = math.nan
        if due:
            self._max_speed = (*self._max_safe_speed(pred, grid_gears, warning),
                               self._gsrs_speed(e))
            self._max_speed_at = e.timestamp
        max_speed, max_nominal, max_gear, gsrs_speed = self._max_speed  # type: ignore[misc]
        judged = pred.peak_c[:, 2].tolist()
        level = self._status(e, temps, judged, moving)
        advice_gear = self._gear_advice(
            e, moving, float(pred.required_force_n[2]) - f_eb - e.retarder_force_n, rec_gear,
            judged, level)
        observed = self.gearbox.observed()
        road_ahead = self.road_ahead(e)
        return Advice(
            timestamp=e.timestamp, group_names=e.group_names, horizon_s=s.horizon_s,
            predicted_temperature_c=tuple(predicted),
            predicted_std_c=tuple(pred.std_c[:, 0].tolist()),
            fade_temperature_c=fade, hottest_group=e.group_names[hottest], time_to_fade_s=ttf,
            safe_distance_m=safe, safe_distance_conservative_m=safe_cons,
            required_brake_force_n=required,
            service_brake_power_w=max(required - f_eb - e.retarder_force_n, 0.0) * v,
            current_gear=gear, recommended_gear=rec_gear, recommended_engine_speed_rpm=rec_rpm,
            recommended_engine_brake_force_n=rec_force,
            engine_brake_carries_load=bool(moving and rec_gear is not None and
                                           rec_force + e.retarder_force_n >= required),
            safe_distance_recommended_m=rec_safe, warning_temperature_c=warning,
            time_to_warning_s=ttw, gear_advice=advice_gear, speaking=self.speaking,
            max_safe_speed_mps=max_speed, max_safe_speed_nominal_mps=max_nominal,
            max_safe_speed_gear=max_gear, gsrs_safe_speed_mps=gsrs_speed,
            status_level=int(level.level), status_message=level.message,
            gearbox_disagrees=self.gearbox.disagrees,
            observed_gear_ratios=tuple(sorted(observed.items())), road_ahead=road_ahead)

    def judged_grade(self, estimate: 'Estimate') -> float:
        """Return the grade ``grade_sigma`` standard deviations towards level (0 at most)."""
        e, k = estimate, self.settings.grade_sigma
        if e.grade < 0.0:
            return min(e.grade + k * e.grade_std, 0.0)
        return max(e.grade - k * e.grade_std, 0.0)

    def _distance(self, speed_mps: float, time_s: float) -> float:
        """Return ``v t`` (m), ``math.inf`` beyond ``max_distance_m``."""
        d = time_s * speed_mps
        return math.inf if d > self.settings.max_distance_m else d

    def _max_safe_speed(self, pred: Prediction, grid_gears: NDArray[np.int64],
                        warning_c: float) -> tuple[float, float, Optional[int]]:
        """
        Return ``(conservative, nominal maximum safe speed m/s, its gear)`` from the grid.

        The highest grid speed (columns 3.. of ``pred``) at which every group's temperature at
        the end of the horizon stays below ``warning_c``: conservative from ``T0 + k sigma``
        and power ``+ k sigma``, nominal on the estimate; 0 when no speed does.
        """
        grid = self.speed_grid_mps

        def highest(temps: NDArray[np.float64]) -> tuple[float, int]:
            ok = np.flatnonzero(np.max(temps[:, 3:], axis=0) < warning_c)
            if ok.size == 0:
                return 0.0, 0
            i = int(ok[-1])
            return float(grid[i]), int(grid_gears[i])

        cons, gear = highest(pred.conservative_c)
        nominal, _ = highest(pred.temperature_c)
        return cons, nominal, (gear or None)

    def _gsrs_speed(self, estimate: 'Estimate') -> float:
        """
        Return GSRS's weight-specific speed on the current grade over the horizon (m/s).

        The FHWA check (models/gsrs.md: T_f + T_e <= T_max) of one segment at the current
        descent grade, as long as the truck travels in ``horizon_s`` at each grid speed,
        from the hottest group's temperature now; NaN without GSRS coefficients, 0 when no
        grid speed passes. GSRS's own engine braking (63.3 hp) and limit (T_max) apply.
        """
        coeffs = getattr(self.config, 'gsrs', None)
        if coeffs is None:
            return math.nan
        e = estimate
        mph = self.speed_grid_mps * MPH_PER_MPS
        length_mi = self.speed_grid_mps * self.settings.horizon_s / M_PER_MILE
        weight_lb = e.mass_kg * LB_PER_KG
        t0_f = float(c_to_f(max(e.drum_temperature_c)))
        t_f = final_temperature_f(t0_f, float(c_to_f(e.ambient_c)), weight_lb, -e.grade,
                                  length_mi, mph, coeffs)
        ok = np.flatnonzero(np.asarray(t_f) + np.asarray(
            emergency_stop_rise_f(weight_lb, mph, coeffs)) <= coeffs.max_temperature_f)
        return float(self.speed_grid_mps[ok[-1]]) if ok.size else 0.0

    def _status(self, e: 'Estimate', temps: Sequence[float], peak_c: Sequence[float],
                moving: bool) -> AdviceLevel:
        """Return the status with hysteresis (:func:`.status.advice_level`)."""
        s = self.settings
        peak = peak_c
        i = max(range(len(peak)), key=peak.__getitem__)
        degraded = []
        if e.grade_outage:
            degraded.append('grade sensors (altitude, pitch) silent')
        if not e.ambient_known:
            degraded.append('ambient temperature not received')
        if e.gear is not None or not moving or self._gear_known_at is None:
            self._gear_known_at = e.timestamp
        elif e.timestamp - self._gear_known_at > GEAR_UNKNOWN_S:  # longer than a shift
            degraded.append('engaged gear unknown')
        if self.gearbox.disagrees:
            degraded.append('gearbox differs from vehicle.gear_ratios, observed overall '
                            f'ratios {self.gearbox.describe()}')
        held = self.level.reported.level if self.level.reported is not None else Level.OK
        proposed = advice_level(e.group_names[i], max(temps), float(peak[i]),
                                s.warning_temperature_c, self.drums.fade_temperature_c,
                                s.horizon_s, tuple(degraded), held, s.status_hysteresis_c)
        return self.level.update(e.timestamp, proposed)

    def _gear_advice(self, e: 'Estimate', moving: bool, service_force_n: float,
                     rec_gear: Optional[int], peak_c: Sequence[float],
                     level: AdviceLevel) -> int:
        """
        Return the gear to tell the driver, 0 for "no change" (see the module docstring).

        Speaks while the service brakes carry more than ``gear.speak_force_fraction`` of
        ``m g`` on a descent (silent again below ``gear.quiet_force_fraction``) or the hottest
        group is predicted to reach the warning limit within the horizon. A change is held
        ``gear.hold_s`` unless the status worsened; a followed advice is "no change" at once.
        """
        s = self.settings
        share = service_force_n / (e.mass_kg * G)
        warm = max(peak_c) >= s.warning_temperature_c
        threshold = s.gear_quiet_force_fraction if self.speaking else s.gear_speak_force_fraction
        self.speaking = moving and ((e.grade < 0.0 and share > threshold) or warm)
        wanted = rec_gear if self.speaking and rec_gear is not None and rec_gear != e.gear else 0
        if wanted == self.gear_advice:
            return wanted
        followed = self.gear_advice != 0 and (e.gear == self.gear_advice or not moving)
        if followed or e.timestamp - self._advice_changed_at >= s.gear_hold_s or \
                self.level.worsened_since(self._advice_changed_at):
            self.gear_advice = wanted
            self._advice_changed_at = e.timestamp
        return self.gear_advice

    # -- the look-ahead on a known road (advice/lookahead.py) ---------------------------------

    def _init_lookahead(self, params: dict, source: ParameterSource) -> None:
        """Load ``lookahead.road_profile_file`` when set (ConfigError / InputError otherwise)."""
        from brake_monitor.advice import lookahead as la
        self.lookahead_settings = la.lookahead_settings(params, source)
        self.lookahead: Optional['LookAhead'] = None
        s = self.lookahead_settings
        if s is not None and s.road_profile_file:
            self.lookahead = la.LookAhead.from_file(self, s.road_profile_file, s)

    def set_road_profile(self, profile: Optional['RoadProfile']) -> None:
        """Use ``profile`` for the look-ahead from now on (None: current grade only)."""
        from brake_monitor.advice import lookahead as la
        if profile is None:
            self.lookahead = None
            return
        if self.lookahead_settings is None:
            self.lookahead_settings = la.LookAheadSettings.defaults()
        self.lookahead = la.LookAhead(self, profile, self.lookahead_settings)

    def observe(self, measurement: 'Measurement') -> None:
        """Take a measurement the look-ahead uses (GNSS latitude / longitude); others ignored."""
        if self.lookahead is not None:
            self.lookahead.observe(measurement)

    def road_ahead(self, estimate: 'Estimate') -> Optional['RoadAhead']:
        """Return the prediction ahead on the known road, or None without a profile."""
        return self.lookahead.update(estimate) if self.lookahead is not None else None

    def service_force_ahead_n(self, estimate: 'Estimate', grades: ArrayLike, speed_mps: float,
                              gear: Optional[int]) -> NDArray[np.float64]:
        """
        Return the service-brake force (N) at constant ``speed_mps`` on each of ``grades``.

        The energy balance of :meth:`required_force_n` (Eq. 2, 6, 13, a = 0) on each grade,
        less the present retarder force and the Table 6 engine brake (Eq. 14-15), clipped at
        0: the look-ahead's brake load. ``gear`` held, or None for the gear as driven: on each
        grade the one with the largest engine braking that does not exceed the force needed
        (the engine brake carries what it can without slowing the truck, the service brakes
        the rest; the speed-holding driver of the paper's Figure 6 and docs/simulator.md).
        """
        road, e = self.config.road, estimate
        g = np.clip(np.asarray(grades, dtype=float), -road.max_abs_grade, road.max_abs_grade)
        required = energy_balance(self.vehicle, road, e.mass_kg, speed_mps, g,
                                  air_density=e.air_density_kg_m3).net_force_n
        need = np.asarray(required, dtype=float) - e.retarder_force_n
        if gear is not None:
            f_eb, _ = self.engine_brake_force(speed_mps, gear)
            return np.maximum(need - f_eb, 0.0)
        forces = np.sort(np.array([0.0] + [self.engine_brake_force(speed_mps, k)[0]
                                           for k in self.gears_in_range(speed_mps)]))
        used = forces[np.searchsorted(forces, need, side='right') - 1]
        return np.maximum(need - used, 0.0)

    def gears_in_range(self, speed_mps: float) -> list[int]:
        """Return the gears whose engine speed (Eq. 15) lies in [idle, max] at ``speed_mps``."""
        veh, curve = self.vehicle, self.engine_curve
        return [k for k in range(1, veh.gear_count + 1)
                if veh.engine_idle_rpm <= curve.rpm_per_mps[k - 1] * speed_mps
                <= veh.engine_max_rpm]
