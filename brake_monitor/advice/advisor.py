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
  force or its engine speed leaves the range.
"""

from dataclasses import dataclass
import math
from typing import Iterable, Optional, Sequence, TYPE_CHECKING, Union

from brake_monitor.errors import ParameterSource
from brake_monitor.physics.drum_model import drum_power_split_w
from brake_monitor.physics.energy_balance import energy_balance
from brake_monitor.physics.engine_brake import EngineBrakeCurve
from brake_monitor.physics.resistances import G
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


@dataclass(frozen=True)
class AdvisorSettings(ParameterGroup):
    """
    Parameters of node ``advisor`` used by the core (defaults: config/advisor.yaml).

    Types, ranges and choices are the schema's (:mod:`brake_monitor.settings.typed`);
    ``gear_rpm_margin`` is ``gear.rpm_margin``, ``gear_hysteresis_fraction``
    ``gear.hysteresis_fraction``. No rule spans two fields: :meth:`validate` is the base's.
    """

    NODE = NODE

    thermal_model: str
    horizon_s: float
    max_distance_m: float
    min_speed_mps: float
    confidence_sigma: float
    gear_rpm_margin: float
    gear_hysteresis_fraction: float


@dataclass(frozen=True)
class Advice:
    """
    Advice at one estimate, stamped with its time (SI; per-group tuples in group order).

    ``safe_distance_m`` is ``math.inf`` when no drum ever reaches the fade temperature at the
    current grade and speed, NaN below ``min_speed_mps``; ``recommended_gear`` None when no
    gear keeps the engine speed in range.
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
        if self.road_ahead is not None:
            out.update(self.road_ahead.row())
        return out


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


class Advisor:
    """
    Turn Estimates into Advice (offline and in the ``advisor`` node).

    ``advise(estimate) -> Advice``; keeps the previous gear recommendation for hysteresis.
    ``config`` is a Config; ``params`` the flat parameter dict of node ``advisor``.
    """

    def __init__(self, config: 'Config', params: Optional[dict] = None,
                 source: ParameterSource = None) -> None:
        if params is None:
            from brake_monitor.settings.files import load_parameters
            params = load_parameters().for_node(NODE)
        self.config = config
        self.settings = AdvisorSettings.from_params(params, source)
        self.model = make_thermal_model(self.settings.thermal_model, config)
        self.vehicle = config.vehicle
        self.drums = config.drums
        self.engine_curve = EngineBrakeCurve(config)
        self.recommended: Optional[int] = None
        self._unit_share = np.asarray(drum_power_split_w(1.0, self.drums), dtype=float)
        self._coef_key: Optional[tuple[float, float]] = None
        self._coef: Optional[tuple[list[float], list[float]]] = None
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
        road, e = self.config.road, estimate
        grade = min(max(e.grade, -road.max_abs_grade), road.max_abs_grade)
        return energy_balance(  # type: ignore[return-value]  # scalar inputs: a float
            self.vehicle, road, e.mass_kg, e.speed_mps, grade,
            air_density=e.air_density_kg_m3).net_force_n

    def engine_brake_force(self, speed_mps: float,
                           gear: Optional[int]) -> tuple[float, float]:
        """Return ``(force N, engine speed rpm)`` of engine braking in ``gear`` (Eq. 14-15)."""
        if gear is None:
            return 0.0, math.nan
        force, rpm, _ = self.engine_curve.force_n(speed_mps, gear)
        return force, rpm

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
        curve = self.engine_curve
        for gear in range(1, veh.gear_count + 1):
            rpm = curve.rpm_per_mps[gear - 1] * speed_mps
            if not lo <= rpm <= hi:
                continue
            force = curve.torque_nm(rpm)[0] * curve.force_per_nm[gear - 1]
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

    def _coefficients(self, speed_mps: float,
                      ambient_c: float) -> tuple[list[float], list[float]]:
        """
        Return per group ``(a 1/s, g K/W per W of total brake power)`` at ``speed_mps``.

        Both models have ``T_ss = T_inf + g_drum P_drum`` with ``a`` independent of P, so one
        call per speed serves every brake power; ``P_drum = beta / n P`` (Eq. 11's beta).
        """
        key = (speed_mps, ambient_c)
        if key != self._coef_key:
            n = len(self.drums.groups)
            a, _ = self.model.rate_coefficients(np.zeros(n), speed_mps, ambient_c)
            gain = self.model.power_gain_k_per_w(speed_mps)
            self._coef = ((np.asarray(a, dtype=float) * np.ones(n)).tolist(),
                          (np.asarray(gain, dtype=float) * self._unit_share).tolist())
            self._coef_key = key
        return self._coef  # type: ignore[return-value]  # set above on the first call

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

    def advise(self, estimate: 'Estimate') -> Advice:
        """Return the Advice for ``estimate`` (an :class:`~.estimator.Estimate`)."""
        e, s = estimate, self.settings
        v, amb, k = e.speed_mps, e.ambient_c, s.confidence_sigma
        temps = [float(x) for x in e.drum_temperature_c]
        stds = [float(x) for x in e.drum_temperature_std_c]
        required = self.required_force_n(e)
        moving = v >= s.min_speed_mps
        gear = e.gear
        if not moving:
            f_eb = 0.0
        elif e.engine_brake_measured:  # ERC1 reports the engine braking now: keep it
            f_eb = e.engine_brake_force_n
        else:
            f_eb, _ = self.engine_brake_force(v, gear)
        service = max(required - f_eb - e.retarder_force_n, 0.0)
        a, gain = self._coefficients(v, amb)
        # Brake power uncertainty: the estimator's persistent errors and the grade's.
        power_std = math.hypot(e.force_std_n, e.mass_kg * G * e.grade_std) * v
        t_ss = [amb + g * service * v for g in gain]
        t_ss_cons = [ss + g * k * power_std for ss, g in zip(t_ss, gain)]
        h = s.horizon_s
        phi = [math.exp(-rate * h) for rate in a]
        predicted = [ss + (t0 - ss) * f for ss, t0, f in zip(t_ss, temps, phi)]
        predicted_std = [math.hypot(f * sd, (1.0 - f) * g * power_std)
                         for f, sd, g in zip(phi, stds, gain)]
        hottest = max(range(len(temps)), key=predicted.__getitem__)
        if moving:
            t_fade, dist = self._safe_distance(v, temps, a, t_ss)
            _, dist_cons = self._safe_distance(
                v, [t0 + k * sd for t0, sd in zip(temps, stds)], a, t_ss_cons)
            if any(math.isfinite(x) for x in t_fade):
                hottest = min(range(len(temps)), key=t_fade.__getitem__)
            rec_gear, rec_rpm, rec_force = self.recommend_gear(v)
            rec_service = max(required - rec_force - e.retarder_force_n, 0.0)
            _, rec_dist = self._safe_distance(v, temps, a,
                                              [amb + g * rec_service * v for g in gain])
            safe, safe_cons, rec_safe = min(dist), min(dist_cons), min(rec_dist)
            ttf = t_fade[hottest]
        else:
            rec_gear, rec_rpm, rec_force = None, math.nan, 0.0
            self.recommended = None
            safe = safe_cons = rec_safe = ttf = math.nan
        first = hottest
        road_ahead = self.road_ahead(e)
        return Advice(
            timestamp=e.timestamp, group_names=e.group_names, horizon_s=h,
            predicted_temperature_c=tuple(predicted), predicted_std_c=tuple(predicted_std),
            fade_temperature_c=self.drums.fade_temperature_c,
            hottest_group=e.group_names[first], time_to_fade_s=ttf, safe_distance_m=safe,
            safe_distance_conservative_m=safe_cons, required_brake_force_n=required,
            service_brake_power_w=service * v, current_gear=gear,
            recommended_gear=rec_gear, recommended_engine_speed_rpm=rec_rpm,
            recommended_engine_brake_force_n=rec_force,
            engine_brake_carries_load=bool(moving and rec_gear is not None and
                                           rec_force + e.retarder_force_n >= required),
            safe_distance_recommended_m=rec_safe, road_ahead=road_ahead)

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
