# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Descent simulation with energy bookkeeping (paper Eq. 1, 2, 6, 7, 13).

The exact energy ledger of a descent with the estimator's own model: a speed-holding driver
descends a :class:`~brake_monitor.physics.road_profile.RoadProfile` in a fixed gear using the
engine brake and the service brakes (no throttle unless ``allow_traction``). Each step holds
the forces constant, so the motion is uniformly accelerated and the energy of every force is
``F * ds`` exactly; the drums follow the exact step solution of their thermal model. The
ledger (Eq. 1 extended by the terms the paper sets to zero)::

    potential released + traction = rolling + air + engine braking + retarder
                                    + heat stored in drums + heat convected + heat to linings
                                    + kinetic energy change

closes to rounding error; :meth:`EnergyLedger.relative_error` reports it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Any, Optional, TYPE_CHECKING, Union

from brake_monitor.errors import ConfigError
from brake_monitor.physics.drum_model import drum_power_split_w, DrumThermalModel, PaperDrumModel
from brake_monitor.physics.engine_brake import engine_brake_force_n
from brake_monitor.physics.resistances import air_density as density, air_drag_force, G, \
    grade_force, rolling_force
from brake_monitor.physics.road_profile import RoadProfile
import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from brake_monitor.settings.model import Config, Drums

#: A float array (one entry per step, or steps x drum groups).
Floats = NDArray[np.float64]
#: One step of a descent: the Descent columns from ``time_s`` to ``traction_force_n``.
_Row = tuple[float, float, float, float, float, float, float, float, float, float, float,
             float, bool, float, float]


@dataclass
class EnergyLedger:
    """Energy terms of a descent (J); ``*_by_group`` arrays are per drum group, all drums."""

    potential_released_j: float = 0.0
    traction_j: float = 0.0
    rolling_j: float = 0.0
    air_j: float = 0.0
    engine_brake_j: float = 0.0
    retarder_j: float = 0.0
    service_brake_j: float = 0.0
    # the heat terms: None when the thermal model has no heat capacity (GSRS)
    drum_stored_j: Optional[float] = None
    drum_convected_j: Optional[float] = None
    lining_j: Optional[float] = None
    kinetic_change_j: float = 0.0
    drum_stored_by_group_j: Optional[Floats] = None
    drum_convected_by_group_j: Optional[Floats] = None

    @property
    def sources_j(self) -> float:
        """Energy put in: potential released + traction."""
        return self.potential_released_j + self.traction_j

    @property
    def sinks_j(self) -> float:
        """Energy taken out, with the service-brake work split into its heat terms."""
        mech = (self.rolling_j + self.air_j + self.engine_brake_j + self.retarder_j
                + self.kinetic_change_j)
        if self.drum_stored_j is None:
            return mech + self.service_brake_j
        # the three heat terms are set together (run_thermal)
        return (mech + self.drum_stored_j + self.drum_convected_j  # type: ignore[operator]
                + self.lining_j)

    @property
    def residual_j(self) -> float:
        """Return sources minus sinks (J); rounding error only."""
        return self.sources_j - self.sinks_j

    def relative_error(self) -> float:
        """Return |residual| / sources."""
        return abs(self.residual_j) / max(abs(self.sources_j), 1e-300)

    def rows(self) -> list[tuple[str, Optional[float]]]:
        """Return ``[(name, MJ), ...]`` for a printed ledger."""
        names = ('potential_released_j', 'traction_j', 'rolling_j', 'air_j', 'engine_brake_j',
                 'retarder_j', 'drum_stored_j', 'drum_convected_j', 'lining_j',
                 'kinetic_change_j', 'residual_j')
        return [(n[:-2], None if getattr(self, n) is None else getattr(self, n) / 1e6)
                for n in names]


@dataclass
class Descent:
    """Step-by-step result of :func:`simulate_descent`; arrays have one entry per step."""

    time_s: np.ndarray           # start of step
    dt_s: np.ndarray
    distance_m: np.ndarray       # start of step
    ds_m: np.ndarray
    speed_mps: np.ndarray        # start of step
    speed_end_mps: np.ndarray
    grade: np.ndarray
    grade_force_n: np.ndarray
    rolling_force_n: np.ndarray
    air_force_n: np.ndarray
    engine_brake_force_n: np.ndarray       # used
    engine_brake_available_n: np.ndarray
    engine_in_fitted_range: np.ndarray
    service_brake_force_n: np.ndarray
    traction_force_n: np.ndarray
    drum_power_w: np.ndarray     # (steps, groups): friction power at one drum of each group
    ambient_c: float
    mass_kg: float
    ledger: EnergyLedger = field(default_factory=EnergyLedger)
    drum_temp_c: Optional[Floats] = None   # (steps + 1, groups); set by run_thermal
    stopped: bool = False

    @property
    def mean_speed_mps(self) -> Floats:
        """Mean speed of each step, ds / dt."""
        return self.ds_m / self.dt_s


def simulate_descent(config: Config, profile: Union[RoadProfile, float], speed_mps: float,
                     gear: Optional[int], dt_s: float = 1.0,
                     initial_speed_mps: Optional[float] = None,
                     initial_temp_c: Optional[float] = None, ambient_c: Optional[float] = None,
                     pressure_kpa: Optional[float] = None,
                     thermal_model: Optional[DrumThermalModel] = None,
                     allow_traction: bool = True, max_accel_mps2: float = 0.5,
                     engine_brake_mode: str = 'as_needed', mass_kg: Optional[float] = None,
                     rated_power_kw: Optional[float] = None) -> 'Descent':
    """
    Simulate a descent of ``profile`` (RoadProfile, or a float grade over 10 km of road).

    This is the package's *exact energy ledger*: the estimator's own forces (Eq. 2-6, 14) and
    drum model, integrated so that every term closes to rounding. It is not a field test: the
    field-test truth, deliberately not the estimator's model, is ``sim.truck.simulate``.

    The driver aims at ``speed_mps`` with at most ``max_accel_mps2``. The braking force
    needed is taken from the engine brake first (``as_needed``: up to the Table 6 force of
    ``gear``; ``full``: always the full force, speed may drop) and the rest from the service
    brakes (Eq. 2, 6); with ``allow_traction`` the engine drives when gravity does not suffice.
    Distances run along the road surface. The drums (one state per group, deg C) follow
    ``thermal_model`` (default: the paper's). Returns a Descent with its EnergyLedger.
    """
    road, vehicle = config.road, config.vehicle
    profile = _as_profile(profile).checked(road)
    if gear is not None:
        vehicle.gear_ratio(gear)
    if engine_brake_mode not in ('as_needed', 'full'):
        raise ConfigError('engine_brake_mode', f'{engine_brake_mode!r} is not as_needed or full')
    if not dt_s > 0:
        raise ConfigError('dt_s', f'{dt_s} must be positive')
    m = vehicle.mass_kg if mass_kg is None else mass_kg
    ambient = road.ambient_temperature_c if ambient_c is None else ambient_c
    v = float(speed_mps if initial_speed_mps is None else initial_speed_mps)
    if v < 0 or speed_mps < 0:
        raise ConfigError('speed_mps', 'speeds must not be negative')
    truck = _Truck(config, m, density(ambient, pressure_kpa, road), gear, rated_power_kw)
    rows, stopped = _drive(truck, profile, v, speed_mps, dt_s, max_accel_mps2,
                           engine_brake_mode, allow_traction)
    if not rows:
        raise ConfigError('speed_mps', 'the truck does not move (zero speed, no traction)')
    result = _descent(rows, config.drums, ambient, m, stopped)
    model = PaperDrumModel(config) if thermal_model is None else thermal_model
    start = ambient if initial_temp_c is None else initial_temp_c
    run_thermal(result, model, config.drums, start)
    return result


def _as_profile(profile: Union[RoadProfile, float]) -> RoadProfile:
    """Return ``profile``, or a 10 km (along the road) RoadProfile at that grade."""
    if isinstance(profile, RoadProfile):
        return profile
    return RoadProfile.constant(10000.0, profile)


@dataclass(frozen=True)
class _Truck:
    """What stays fixed over a descent: the truck, its mass, the air density and the gear."""

    config: Config
    mass_kg: float
    air_density: float
    gear: Optional[int]  # None: neutral, no engine braking
    rated_power_kw: Optional[float]

    def resistances(self, v: float, grade: float) -> tuple[float, float, float, float, bool]:
        """Return (grade, rolling, air force, engine brake available, in range) (Eq. 3-5, 14)."""
        c, m = self.config, self.mass_kg
        f_g = float(grade_force(m, grade, c.road))
        f_r = float(rolling_force(m, v, grade, c.road))
        f_a = float(air_drag_force(v, c.vehicle, self.air_density))
        if self.gear is None:
            return f_g, f_r, f_a, 0.0, True
        eb = engine_brake_force_n(v, self.gear, c.vehicle, c.engine_brake, self.rated_power_kw)
        # a scalar speed gives a scalar force
        return (f_g, f_r, f_a, eb.force_n,  # type: ignore[return-value]
                bool(eb.in_fitted_range))


def _split_braking(need: float, f_eb_avail: float, engine_brake_mode: str,
                   allow_traction: bool) -> tuple[float, float, float]:
    """
    Return (engine brake, service brake, traction) force (N) for the force ``need``ed.

    Engine brake first, the rest from the service brakes (Eq. 6); ``need < 0``: traction.
    """
    if engine_brake_mode == 'full':
        return f_eb_avail, max(need - f_eb_avail, 0.0), 0.0
    if need >= 0.0:
        f_eb = min(f_eb_avail, need)
        return f_eb, need - f_eb, 0.0
    return 0.0, 0.0, -need if allow_traction else 0.0


def _step_duration(v: float, acc: float, dt_s: float,
                   remaining_m: float) -> Optional[tuple[float, bool]]:
    """
    Return (h, reaches the interval end) of one uniformly accelerated step, None if stopped.

    The step is shortened to stop at zero speed or to end exactly at the interval's end.
    """
    h = dt_s
    if v + acc * h <= 0.0:
        if v <= 0.0:
            return None
        h = v / -acc
    ds = 0.5 * (2.0 * v + acc * h) * h
    if ds < remaining_m:
        return h, False
    disc = v * v + 2.0 * acc * remaining_m
    return 2.0 * remaining_m / (v + math.sqrt(max(disc, 0.0))), True


def _drive(truck: _Truck, profile: RoadProfile, v: float, speed_mps: float, dt_s: float,
           max_accel_mps2: float, engine_brake_mode: str,
           allow_traction: bool) -> tuple[list[_Row], bool]:
    """Return (rows of the Descent columns, stopped) of the driven descent (Eq. 2)."""
    m = truck.mass_kg
    grades = profile.grades.tolist()
    ends = profile.path_distances_m[1:]
    rows: list[_Row] = []
    s, t = 0.0, 0.0
    k = 0
    while k < len(ends):
        grade = grades[k]
        f_g, f_r, f_a, f_eb_avail, in_range = truck.resistances(v, grade)
        a_des = min(max((speed_mps - v) / dt_s, -max_accel_mps2), max_accel_mps2)
        need = -f_g - f_r - f_a - m * a_des
        f_eb, f_sb, f_tr = _split_braking(need, f_eb_avail, engine_brake_mode, allow_traction)
        acc = (-f_g - f_r - f_a - f_eb - f_sb + f_tr) / m
        step = _step_duration(v, acc, dt_s, ends[k] - s)
        if step is None:
            return rows, True
        h, reaches_end = step
        k += reaches_end
        v1 = max(v + acc * h, 0.0)
        ds = 0.5 * (v + v1) * h
        rows.append((t, h, s, ds, v, v1, grade, f_g, f_r, f_a, f_eb, f_eb_avail, in_range,
                     f_sb, f_tr))
        s += ds
        t += h
        v = v1
        if v1 <= 0.0 and acc <= 0.0:
            return rows, True
    return rows, False


def _descent(rows: list[_Row], drums: Drums, ambient_c: float, mass_kg: float,
             stopped: bool) -> Descent:
    """Return the Descent of ``rows`` with the mechanical terms of its ledger (F ds, Eq. 1)."""
    cols = [np.array(c) for c in zip(*rows)]
    f_sb, ds, dt = cols[13], cols[3], cols[1]
    power = np.where(dt > 0, f_sb * ds / dt, 0.0)
    # cols are the first 15 Descent fields, in order
    result = Descent(*cols,  # type: ignore[arg-type, misc]
                     drum_power_w=drum_power_split_w(power, drums), ambient_c=ambient_c,
                     mass_kg=mass_kg, stopped=stopped)
    led = result.ledger
    led.potential_released_j = float(-np.sum(result.grade_force_n * ds))
    led.rolling_j = float(np.sum(result.rolling_force_n * ds))
    led.air_j = float(np.sum(result.air_force_n * ds))
    led.engine_brake_j = float(np.sum(result.engine_brake_force_n * ds))
    led.traction_j = float(np.sum(result.traction_force_n * ds))
    led.service_brake_j = float(np.sum(f_sb * ds))
    led.kinetic_change_j = float(0.5 * mass_kg * (result.speed_end_mps[-1] ** 2
                                                  - result.speed_mps[0] ** 2))
    return result


def run_thermal(result: Descent, model: DrumThermalModel, drums: Drums,
                initial_temp_c: Union[float, Floats]) -> Floats:
    """
    Run ``model`` over the steps of ``result``; fill ``drum_temp_c`` and the heat ledger.

    The heat terms (stored, convected, linings) are booked only for models that have a heat
    capacity (the paper's); returns the (steps + 1, groups) temperature array.
    """
    n_groups = len(drums.groups)
    temps = np.empty((len(result.dt_s) + 1, n_groups))
    temps[0] = initial_temp_c
    counts = np.array([g.count for g in drums.groups], dtype=float)
    books = hasattr(model, 'convected_heat_j')
    convected = np.zeros(n_groups)
    speeds = result.mean_speed_mps
    for i, dt in enumerate(result.dt_s):
        p = result.drum_power_w[i]
        temps[i + 1] = model.step(temps[i], p, speeds[i], result.ambient_c, dt, drums.groups)
        if books:
            # books: the model keeps a heat ledger (the paper's)
            convected += model.convected_heat_j(temps[i], p,  # type: ignore[attr-defined]
                                                speeds[i], result.ambient_c, dt,
                                                drums.groups)
    result.drum_temp_c = temps
    led = result.ledger
    if books:
        stored = (counts * model.heat_capacity_j_per_k(drums.groups)  # type: ignore[attr-defined]
                  * (temps[-1] - temps[0]))
        led.drum_stored_by_group_j = stored
        led.drum_convected_by_group_j = counts * convected
        led.drum_stored_j = float(np.sum(stored))
        led.drum_convected_j = float(np.sum(counts * convected))
        led.lining_j = (1.0 - model.heat_fraction) * led.service_brake_j
    else:
        led.drum_stored_j = led.drum_convected_j = led.lining_j = None
    return temps


def compare_thermal_models(config: Config, profile: Union[RoadProfile, float], speed_mps: float,
                           gear: Optional[int], initial_temp_c: Optional[float] = None,
                           ambient_c: Optional[float] = None, dt_s: float = 1.0,
                           **kwargs: Any) -> dict[str, Any]:
    """
    Run one descent through the paper model and GSRS; return a dict of both traces.

    Both models see the same per-drum friction power (from this package's energy balance).
    The dict also holds GSRS's own closed-form check of the whole truck (its own drag and
    63.3 hp engine braking) at the held speed: ``gsrs_native``.
    """
    from brake_monitor.physics.gsrs import c_to_f, check_descent, f_to_c, GsrsDrumModel, \
        LB_PER_KG, MPH_PER_MPS, segments_to_us
    profile = _as_profile(profile)
    paper = simulate_descent(config, profile, speed_mps, gear, dt_s=dt_s,
                             initial_temp_c=initial_temp_c, ambient_c=ambient_c, **kwargs)
    start = paper.drum_temp_c[0].copy()  # type: ignore[index]  # set by simulate_descent
    gsrs_temps = run_thermal(_copy_steps(paper), GsrsDrumModel(config), config.drums, start)
    m = paper.mass_kg
    native = check_descent(segments_to_us(profile), m * LB_PER_KG, speed_mps * MPH_PER_MPS,
                           float(c_to_f(start.mean())), float(c_to_f(paper.ambient_c)),
                           config.gsrs)  # type: ignore[arg-type]  # GsrsDrumModel checked it
    return {
        'distance_m': np.append(paper.distance_m, paper.distance_m[-1] + paper.ds_m[-1]),
        'paper_c': paper.drum_temp_c,
        'gsrs_c': gsrs_temps,
        'groups': config.drums.names,
        'descent': paper,
        'gsrs_native_final_c': float(f_to_c(native.final_temperature_f)),
        'gsrs_native': native,
    }


def _copy_steps(result: Descent) -> Descent:
    """Return a shallow copy of a Descent with a fresh ledger (for a second thermal run)."""
    from dataclasses import replace
    ledger = EnergyLedger(**vars(result.ledger))
    return replace(result, ledger=ledger, drum_temp_c=None)


def potential_energy_j(mass_kg: float, profile: RoadProfile) -> float:
    """Return m g times the RoadProfile's height drop (J), from geometry alone."""
    return mass_kg * G * profile.drop_m
