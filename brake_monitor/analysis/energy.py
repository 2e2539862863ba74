# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Descent simulation with energy bookkeeping (paper Eq. 1, 2, 6, 7, 13).

A speed-holding driver descends a grade profile in a fixed gear using the engine brake and the
service brakes (no throttle unless ``allow_traction``). Each step holds the forces constant, so
the motion is uniformly accelerated and the energy of every force is ``F * ds`` exactly; the
drums follow the exact step solution of their thermal model. The ledger (Eq. 1 extended by the
terms the paper sets to zero)::

    potential released + traction = rolling + air + engine braking + retarder
                                    + heat stored in drums + heat convected + heat to linings
                                    + kinetic energy change

closes to rounding error; :meth:`EnergyLedger.relative_error` reports it.
"""

from dataclasses import dataclass, field
import math

from brake_monitor.errors import ConfigError
from brake_monitor.physics.drum_model import drum_power_split_w, PaperDrumModel
from brake_monitor.physics.engine_brake import engine_brake_force_n
from brake_monitor.physics.resistances import air_density as density, air_drag_force, \
    check_grade, G, grade_force, rolling_force
import numpy as np


@dataclass(frozen=True)
class GradeProfile:
    """Piecewise-constant grade: ``segments = ((length_m along the road, grade), ...)``."""

    segments: tuple

    @classmethod
    def constant(cls, length_m, grade):
        """Return a one-segment profile."""
        return cls(((float(length_m), float(grade)),))

    def checked(self, road):
        """Return self after checking lengths (> 0) and grades (|grade| <= road limit)."""
        if not self.segments:
            raise ConfigError('profile', 'has no segments')
        for length, grade in self.segments:
            if not length > 0 or math.isinf(length):
                raise ConfigError('profile', f'segment length {length} m must be positive')
            check_grade(grade, road)
        return self

    @property
    def length_m(self):
        """Total length along the road (m)."""
        return sum(length for length, _ in self.segments)

    @property
    def altitude_drop_m(self):
        """Height lost over the profile, sum of L sin(atan(-grade)) (m; positive downhill)."""
        return sum(length * math.sin(math.atan(-grade)) for length, grade in self.segments)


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
    drum_stored_j: float = None
    drum_convected_j: float = None
    lining_j: float = None
    kinetic_change_j: float = 0.0
    drum_stored_by_group_j: np.ndarray = None
    drum_convected_by_group_j: np.ndarray = None

    @property
    def sources_j(self):
        """Energy put in: potential released + traction."""
        return self.potential_released_j + self.traction_j

    @property
    def sinks_j(self):
        """Energy taken out, with the service-brake work split into its heat terms."""
        mech = (self.rolling_j + self.air_j + self.engine_brake_j + self.retarder_j
                + self.kinetic_change_j)
        if self.drum_stored_j is None:
            return mech + self.service_brake_j
        return mech + self.drum_stored_j + self.drum_convected_j + self.lining_j

    @property
    def residual_j(self):
        """Return sources minus sinks (J); rounding error only."""
        return self.sources_j - self.sinks_j

    def relative_error(self):
        """Return |residual| / sources."""
        return abs(self.residual_j) / max(abs(self.sources_j), 1e-300)

    def rows(self):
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
    drum_temp_c: np.ndarray = None   # (steps + 1, groups)
    stopped: bool = False

    @property
    def mean_speed_mps(self):
        """Mean speed of each step, ds / dt."""
        return self.ds_m / self.dt_s


def simulate_descent(config, profile, speed_mps, gear, dt_s=1.0, initial_speed_mps=None,
                     initial_temp_c=None, ambient_c=None, pressure_kpa=None, thermal_model=None,
                     allow_traction=True, max_accel_mps2=0.5, engine_brake_mode='as_needed',
                     mass_kg=None, rated_power_kw=None):
    """
    Simulate a descent of ``profile`` (GradeProfile, or a float grade over 10 km).

    The driver aims at ``speed_mps`` with at most ``max_accel_mps2``. The braking force
    needed is taken from the engine brake first (``as_needed``: up to the Table 6 force of
    ``gear``; ``full``: always the full force, speed may drop) and the rest from the service
    brakes (Eq. 2, 6); with ``allow_traction`` the engine drives when gravity does not suffice.
    The drums (one state per group, deg C) follow ``thermal_model`` (default: the paper's).
    Returns a Descent with its EnergyLedger.
    """
    road, vehicle, drums = config.road, config.vehicle, config.drums
    if not isinstance(profile, GradeProfile):
        profile = GradeProfile.constant(10000.0, profile)
    profile.checked(road)
    if gear is not None:
        vehicle.gear_ratio(gear)
    if engine_brake_mode not in ('as_needed', 'full'):
        raise ConfigError('engine_brake_mode', f'{engine_brake_mode!r} is not as_needed or full')
    if not dt_s > 0:
        raise ConfigError('dt_s', f'{dt_s} must be positive')
    m = vehicle.mass_kg if mass_kg is None else mass_kg
    ambient = road.ambient_temperature_c if ambient_c is None else ambient_c
    rho = density(ambient, pressure_kpa, road)
    v = float(speed_mps if initial_speed_mps is None else initial_speed_mps)
    if v < 0 or speed_mps < 0:
        raise ConfigError('speed_mps', 'speeds must not be negative')
    eb_cal = config.engine_brake

    rows = []
    s, t = 0.0, 0.0
    ends = np.cumsum([length for length, _ in profile.segments])
    k = 0
    stopped = False
    while k < len(ends):
        grade = profile.segments[k][1]
        f_g = float(grade_force(m, grade, road))
        f_r = float(rolling_force(m, v, grade, road))
        f_a = float(air_drag_force(v, vehicle, rho))
        if gear is None:
            f_eb_avail, in_range = 0.0, True
        else:
            eb = engine_brake_force_n(v, gear, vehicle, eb_cal, rated_power_kw)
            f_eb_avail, in_range = eb.force_n, bool(eb.in_fitted_range)
        a_des = min(max((speed_mps - v) / dt_s, -max_accel_mps2), max_accel_mps2)
        need = -f_g - f_r - f_a - m * a_des
        f_tr = 0.0
        if engine_brake_mode == 'full':
            f_eb = f_eb_avail
            f_sb = max(need - f_eb, 0.0)
        elif need >= 0.0:
            f_eb = min(f_eb_avail, need)
            f_sb = need - f_eb
        else:
            f_eb = f_sb = 0.0
            f_tr = -need if allow_traction else 0.0
        acc = (-f_g - f_r - f_a - f_eb - f_sb + f_tr) / m
        h = dt_s
        if v + acc * h <= 0.0:
            if v <= 0.0:
                stopped = True
                break
            h = v / -acc
        remaining = ends[k] - s
        ds = 0.5 * (2.0 * v + acc * h) * h
        if ds >= remaining:
            disc = v * v + 2.0 * acc * remaining
            h = 2.0 * remaining / (v + math.sqrt(max(disc, 0.0)))
            k += 1
        v1 = max(v + acc * h, 0.0)
        ds = 0.5 * (v + v1) * h
        rows.append((t, h, s, ds, v, v1, grade, f_g, f_r, f_a, f_eb, f_eb_avail, in_range,
                     f_sb, f_tr))
        s += ds
        t += h
        v = v1
        if v1 <= 0.0 and acc <= 0.0:
            stopped = True
            break
    if not rows:
        raise ConfigError('speed_mps', 'the truck does not move (zero speed, no traction)')
    cols = [np.array(c) for c in zip(*rows)]
    f_sb, ds, dt = cols[13], cols[3], cols[1]
    power = np.where(dt > 0, f_sb * ds / dt, 0.0)
    result = Descent(*cols, drum_power_w=drum_power_split_w(power, drums), ambient_c=ambient,
                     mass_kg=m, stopped=stopped)
    led = result.ledger
    led.potential_released_j = float(-np.sum(result.grade_force_n * ds))
    led.rolling_j = float(np.sum(result.rolling_force_n * ds))
    led.air_j = float(np.sum(result.air_force_n * ds))
    led.engine_brake_j = float(np.sum(result.engine_brake_force_n * ds))
    led.traction_j = float(np.sum(result.traction_force_n * ds))
    led.service_brake_j = float(np.sum(f_sb * ds))
    led.kinetic_change_j = float(0.5 * m * (result.speed_end_mps[-1] ** 2
                                            - result.speed_mps[0] ** 2))
    model = PaperDrumModel(config) if thermal_model is None else thermal_model
    start = ambient if initial_temp_c is None else initial_temp_c
    run_thermal(result, model, drums, start)
    return result


def run_thermal(result, model, drums, initial_temp_c):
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
            convected += model.convected_heat_j(temps[i], p, speeds[i], result.ambient_c, dt,
                                                drums.groups)
    result.drum_temp_c = temps
    led = result.ledger
    if books:
        stored = counts * model.heat_capacity_j_per_k(drums.groups) * (temps[-1] - temps[0])
        led.drum_stored_by_group_j = stored
        led.drum_convected_by_group_j = counts * convected
        led.drum_stored_j = float(np.sum(stored))
        led.drum_convected_j = float(np.sum(counts * convected))
        led.lining_j = (1.0 - model.heat_fraction) * led.service_brake_j
    else:
        led.drum_stored_j = led.drum_convected_j = led.lining_j = None
    return temps


def compare_thermal_models(config, profile, speed_mps, gear, initial_temp_c=None,
                           ambient_c=None, dt_s=1.0, **kwargs):
    """
    Run one descent through the paper model and GSRS; return a dict of both traces.

    Both models see the same per-drum friction power (from this package's energy balance).
    The dict also holds GSRS's own closed-form check of the whole truck (its own drag and
    63.3 hp engine braking) at the held speed: ``gsrs_native``.
    """
    from brake_monitor.physics.gsrs import c_to_f, check_descent, f_to_c, GsrsDrumModel, \
        LB_PER_KG, MPH_PER_MPS, segments_to_us
    if not isinstance(profile, GradeProfile):
        profile = GradeProfile.constant(10000.0, profile)
    paper = simulate_descent(config, profile, speed_mps, gear, dt_s=dt_s,
                             initial_temp_c=initial_temp_c, ambient_c=ambient_c, **kwargs)
    start = paper.drum_temp_c[0].copy()
    gsrs_temps = run_thermal(_copy_steps(paper), GsrsDrumModel(config), config.drums, start)
    m = paper.mass_kg
    native = check_descent(segments_to_us(profile), m * LB_PER_KG, speed_mps * MPH_PER_MPS,
                           float(c_to_f(start.mean())), float(c_to_f(paper.ambient_c)),
                           config.gsrs)
    return {
        'distance_m': np.append(paper.distance_m, paper.distance_m[-1] + paper.ds_m[-1]),
        'paper_c': paper.drum_temp_c,
        'gsrs_c': gsrs_temps,
        'groups': config.drums.names,
        'descent': paper,
        'gsrs_native_final_c': float(f_to_c(native.final_temperature_f)),
        'gsrs_native': native,
    }


def _copy_steps(result):
    """Return a shallow copy of a Descent with a fresh ledger (for a second thermal run)."""
    from dataclasses import replace
    ledger = EnergyLedger(**vars(result.ledger))
    return replace(result, ledger=ledger, drum_temp_c=None)


def potential_energy_j(mass_kg, profile):
    """Return m g times the profile's altitude drop (J), from geometry alone."""
    return mass_kg * G * profile.altitude_drop_m
