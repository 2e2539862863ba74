# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The road designer's assessment of a planned profile (``brake-monitor assess``).

For each truck (default: the paper's 5-8 kW/t trucks at 49 t, Tables 8-9) on a
:class:`~brake_monitor.physics.road_profile.RoadProfile` at a constant speed:

- drum temperature along the road with the paper's model (Eq. 7-11) and with GSRS
  (:class:`~brake_monitor.physics.gsrs.GsrsDrumModel`) side by side, both fed the same
  friction power of this package's energy balance
  (:func:`~brake_monitor.analysis.energy.compare_thermal_models`: the speed-holding driver
  takes what the engine brake of the gear cannot, Eq. 2, 6, 13);
- where (distance along the road) and whether the hottest drum group reaches the warning and
  the fade limits with either model;
- per grade section (the file's named sections, else the whole road): the critical slope
  length on engine braking alone at the section's mean descent slope (Eq. 16-18 with Table 8's
  speeds, :mod:`~brake_monitor.analysis.critical_length`) and whether the section is longer;
  the recommended gear and maximum safe speed (the highest speed on a grid, each in the gear
  with the strongest engine braking in range, whose hottest group stays below the warning limit
  through the section, entering at the temperature the assessment speed brings it in with) —
  what a sign at the top of the grade would say — and GSRS's weight-specific speed beside it.

The gear at a speed is the one with the largest Table 6 engine braking force (Eq. 14-15)
whose engine speed lies in ``[vehicle.engine_idle_rpm, vehicle.engine_max_rpm]``, as the
advisor recommends it.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
import math
from typing import Any, Optional, Sequence, TYPE_CHECKING

from brake_monitor.analysis import critical_length as cl
from brake_monitor.analysis.energy import compare_thermal_models, simulate_descent
from brake_monitor.errors import ConfigError
from brake_monitor.physics.engine_brake import engine_brake_force_n, engine_speed_rpm
from brake_monitor.physics.gsrs import weight_specific_speed_si
from brake_monitor.physics.road_profile import RoadProfile
import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from brake_monitor.settings.model import Config

#: The paper's trucks (Tables 8-9): 5-8 kW/t at 49 t.
PAPER_POWER_TO_WEIGHT_KW_PER_T = (5.0, 6.0, 7.0, 8.0)
PAPER_MASS_KG = 49000.0
#: JTG D20-2017 as the paper quotes it: below a 2.5 % average continuous descent the slope
#: length is not limited; above it, it is.
JTG_D20_UNLIMITED_BELOW = 0.025


@dataclass(frozen=True)
class AssessTruck:
    """One truck of the assessment: its configuration (vehicle, drums), mass and power."""

    name: str
    config: Config
    mass_kg: float
    rated_power_kw: float

    @property
    def power_to_weight_kw_per_t(self) -> float:
        """Return the power-to-weight ratio (kW/t)."""
        return self.rated_power_kw / (self.mass_kg / 1000.0)


def paper_trucks(config: Config, mass_kg: float = PAPER_MASS_KG) -> list[AssessTruck]:
    """Return the paper's 5, 6, 7 and 8 kW/t trucks at ``mass_kg`` on ``config``'s vehicle."""
    return [AssessTruck(f'{k:g} kW/t', config, mass_kg, k * mass_kg / 1000.0)
            for k in PAPER_POWER_TO_WEIGHT_KW_PER_T]


def truck_from_config(config: Config, name: str) -> AssessTruck:
    """Return the truck of a vehicle file: its ``vehicle.mass_kg`` and rated power."""
    v = config.vehicle
    return AssessTruck(name, config, v.mass_kg, v.rated_power_kw)


@dataclass(frozen=True)
class Section:
    """A grade section: horizontal start/end (m from the profile start), along-road length."""

    name: str
    start_m: float
    end_m: float
    slope_length_m: float
    drop_m: float
    mean_grade: float        # signed, negative downhill (drop over horizontal length)
    steepest_grade: float    # the most negative interval grade

    @property
    def jtg_d20_length_limited(self) -> bool:
        """Return whether JTG D20 limits this section's length (mean descent above 2.5 %)."""
        return -self.mean_grade > JTG_D20_UNLIMITED_BELOW


def grade_sections(profile: RoadProfile) -> list[Section]:
    """Return the profile's named sections, or the whole road as one section."""
    starts = [(float(x), n) for x, n in profile.sections] or [(0.0, profile.name)]
    ends = [x for x, _ in starts[1:]] + [profile.length_m]
    out = []
    for (start, name), end in zip(starts, ends):
        part = profile.between(start, end, name)
        out.append(Section(name, start, end, part.path_length_m(), part.drop_m,
                           part.mean_grade, float(np.min(part.grades))))
    return out


def best_gear(truck: AssessTruck, speed_mps: float) -> Optional[int]:
    """Return the gear with the strongest engine braking in the engine's speed range."""
    v = truck.config.vehicle
    best: Optional[tuple[float, int]] = None
    for gear in range(1, v.gear_count + 1):
        rpm = float(engine_speed_rpm(speed_mps, gear, v))
        if not v.engine_idle_rpm <= rpm <= v.engine_max_rpm:
            continue
        force = float(engine_brake_force_n(speed_mps, gear, v, truck.config.engine_brake,
                                           truck.rated_power_kw).force_n)
        if best is None or force > best[0]:
            best = (force, gear)
    return None if best is None else best[1]


def _first_reach(distance_m: NDArray[np.float64], hottest_c: NDArray[np.float64],
                 limit_c: float) -> Optional[float]:
    """Return the distance where ``hottest_c`` first reaches ``limit_c`` (linear) or None."""
    above = np.nonzero(hottest_c >= limit_c)[0]
    if above.size == 0:
        return None
    k = int(above[0])
    if k == 0:
        return float(distance_m[0])
    t0, t1 = hottest_c[k - 1], hottest_c[k]
    return float(distance_m[k - 1] + (distance_m[k] - distance_m[k - 1]) * (limit_c - t0)
                 / (t1 - t0))


@dataclass
class SectionResult:
    """What one truck meets on one section, and what the sign at its top would say."""

    section: Section
    critical_length_m: dict[int, Optional[float]]   # Table 8 design speed -> L (None: unlimited)
    entry_paper_c: float                             # hottest group entering, paper model
    peak_paper_c: float
    peak_gsrs_c: float
    safe_speed_kmh: Optional[float]                  # paper model, below the warning limit
    safe_gear: Optional[int]
    gsrs_weight_specific_speed_kmh: Optional[float]
    # Table 8 design speed -> the paper's own Eq. 19 surface (Table 9 row of this truck's kW/t)
    # between Table 8's speeds, f(i, V_bottom) - f(i, V_min); None without a Table 9 row
    eq19_length_m: dict[int, Optional[float]] = field(default_factory=dict)

    def exceeds_critical(self, design_speed_kmh: int) -> Optional[bool]:
        """Return whether the section is longer than its critical length (None: unlimited)."""
        length = self.critical_length_m.get(design_speed_kmh)
        if self.section.mean_grade >= 0.0 or length is None:
            return None
        return self.section.slope_length_m > length


@dataclass
class TruckResult:
    """One truck on the whole profile at the assessment speed, both models side by side."""

    truck: AssessTruck
    speed_kmh: float
    gear: Optional[int]
    distance_m: NDArray[np.float64]          # along the road, n + 1 points
    chainage_m: NDArray[np.float64]          # horizontal, the same points
    paper_c: NDArray[np.float64]             # (n + 1, groups)
    gsrs_c: NDArray[np.float64]
    groups: tuple[str, ...]
    warning_c: float
    fade_c: float
    sections: list[SectionResult] = field(default_factory=list)

    @property
    def peak_paper_c(self) -> float:
        """Return the hottest group's peak with the paper's model."""
        return float(np.max(self.paper_c))

    @property
    def peak_gsrs_c(self) -> float:
        """Return the hottest group's peak with GSRS."""
        return float(np.max(self.gsrs_c))

    def reaches_m(self, model: str, limit_c: float) -> Optional[float]:
        """Return where (m along the road) ``model`` ('paper'/'gsrs') reaches ``limit_c``."""
        temps = self.paper_c if model == 'paper' else self.gsrs_c
        return _first_reach(self.distance_m, np.max(temps, axis=1), limit_c)


def _speed_grid(config: Config, step_kmh: float, min_kmh: float) -> NDArray[np.float64]:
    return np.arange(min_kmh, config.vehicle.max_speed_kmh + 1e-9, step_kmh)[::-1]


def _run(truck: AssessTruck, profile: RoadProfile, speed_mps: float, gear: Optional[int],
         initial_c: Any, gsrs: bool = True) -> dict[str, Any]:
    config = truck.config
    if gsrs:
        return compare_thermal_models(config, profile, speed_mps, gear,
                                      initial_temp_c=initial_c, mass_kg=truck.mass_kg,
                                      rated_power_kw=truck.rated_power_kw)
    d = simulate_descent(config, profile, speed_mps, gear, initial_temp_c=initial_c,
                         mass_kg=truck.mass_kg, rated_power_kw=truck.rated_power_kw)
    return {'paper_c': d.drum_temp_c}


def safe_speed_kmh(truck: AssessTruck, part: RoadProfile, entry_c: NDArray[np.float64],
                   limit_c: float, step_kmh: float = 5.0,
                   min_kmh: float = 10.0) -> tuple[Optional[float], Optional[int]]:
    """
    Return (speed km/h, gear): the highest grid speed keeping the paper model below ``limit_c``.

    Each speed in its :func:`best_gear`, entering ``part`` at the group temperatures
    ``entry_c``; (None, None) when no speed of the grid does.
    """
    for kmh in _speed_grid(truck.config, step_kmh, min_kmh):
        v = float(kmh) / 3.6
        gear = best_gear(truck, v)
        if gear is None:
            continue
        run = _run(truck, part, v, gear, entry_c, gsrs=False)
        if float(np.max(run['paper_c'])) < limit_c:
            return float(kmh), gear
    return None, None


def assess_truck(truck: AssessTruck, profile: RoadProfile, speed_kmh: float, warning_c: float,
                 fade_c: float, step_kmh: float = 5.0, min_kmh: float = 10.0) -> TruckResult:
    """Return the TruckResult of ``truck`` on ``profile`` at ``speed_kmh`` (see the module)."""
    if not speed_kmh > 0:
        raise ConfigError('--speed', f'{speed_kmh:g} km/h must be positive')
    config = truck.config
    profile = profile.checked(config.road)
    v = speed_kmh / 3.6
    gear = best_gear(truck, v)
    if gear is None:
        raise ConfigError('--speed', f'{speed_kmh:g} km/h: no gear keeps the engine of '
                          f'{truck.name} in [{config.vehicle.engine_idle_rpm:g}, '
                          f'{config.vehicle.engine_max_rpm:g}] rpm')
    ambient = config.road.ambient_temperature_c
    run = _run(truck, profile, v, gear, ambient)
    distance = np.asarray(run['distance_m'], dtype=float)
    chainage = np.interp(distance, profile.path_distances_m, profile.distances_m)
    result = TruckResult(truck, float(speed_kmh), gear, distance, chainage,
                         np.asarray(run['paper_c']), np.asarray(run['gsrs_c']),
                         tuple(run['groups']), warning_c, fade_c)
    cl_truck = cl.Truck.from_config(config, truck.rated_power_kw, mass_kg=truck.mass_kg)
    for sec in grade_sections(profile):
        inside = (chainage >= sec.start_m - 1e-6) & (chainage <= sec.end_m + 1e-6)
        k0 = int(np.argmax(inside))
        entry = result.paper_c[k0]
        lengths: dict[int, Optional[float]] = {}
        for design in sorted(cl.TABLE8):
            lengths[design] = (cl.critical_length_m(cl_truck, sec.mean_grade, design)
                               if sec.mean_grade < 0 else None)
        eq19 = {design: table9_length_m(truck, sec.mean_grade, design) for design in lengths}
        part = profile.between(sec.start_m, sec.end_m, sec.name)
        safe, safe_gear = safe_speed_kmh(truck, part, entry, warning_c, step_kmh, min_kmh)
        gsrs_entry = float(np.max(result.gsrs_c[k0]))
        wss = weight_specific_speed_si(part, truck.mass_kg, gsrs_entry, ambient, config,
                                       step_kmh=step_kmh,
                                       max_kmh=config.vehicle.max_speed_kmh)
        if wss is not None:  # the GSRS grid runs in mph: keep it within the truck's speed
            wss = min(wss, config.vehicle.max_speed_kmh)
        result.sections.append(SectionResult(
            sec, lengths, float(np.max(entry)), float(np.max(result.paper_c[inside])),
            float(np.max(result.gsrs_c[inside])), safe, safe_gear, wss, eq19))
    return result


def table9_length_m(truck: AssessTruck, grade: float, design_speed_kmh: int) -> Optional[float]:
    """
    Return the paper's Eq. 19 (Table 9) slope length between Table 8's speeds (m) or None.

    ``f(i, V_bottom) - f(i, V_min)`` with the Table 9 row of the truck's power-to-weight ratio
    (5-8 kW/t) at descent slope ``i = -grade``; None for a climb or without a row.
    """
    row = cl.table9_row(truck.power_to_weight_kw_per_t)
    if row is None or grade >= 0.0:
        return None
    bottom, minimum, _ = cl.TABLE8[design_speed_kmh]
    return float(cl.eq19(row, -grade, bottom) - cl.eq19(row, -grade, minimum))


def assess(trucks: Sequence[AssessTruck], profile: RoadProfile, speed_kmh: float,
           warning_c: float, fade_c: float, **kwargs: Any) -> list[TruckResult]:
    """Return one TruckResult per truck."""
    return [assess_truck(t, profile, speed_kmh, warning_c, fade_c, **kwargs) for t in trucks]


def with_power(config: Config, rated_power_kw: float) -> Config:
    """Return ``config`` with another rated power (the vehicle otherwise unchanged)."""
    return replace(config, vehicle=replace(config.vehicle, rated_power_kw=rated_power_kw))


def fmt_m(value: Optional[float]) -> str:
    """Return a distance for the table: m, or 'never' / 'unlimited' for None."""
    return '-' if value is None or not math.isfinite(value) else f'{value:.0f}'
