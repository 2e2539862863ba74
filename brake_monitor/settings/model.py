# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Typed vehicle, drum and road parameters built from a checked parameter set.

``load_config(files)`` is what command-line tools call; nodes build the same objects from their
declared ROS parameters with :func:`config_from_params` so both paths give identical objects.
"""

from dataclasses import dataclass
import os
from typing import Any, Collection, Optional, Union

from brake_monitor.errors import ConfigError, ParameterSource
from brake_monitor.settings.files import COMPLETE_GROUPS, load_parameters, Params


@dataclass(frozen=True)
class Vehicle:
    """The truck: mass, engine, driveline and aerodynamics (paper Table 2, Eq. 5, 14, 15)."""

    name: str
    mass_kg: float
    rated_power_kw: float
    max_torque_nm: float
    max_speed_kmh: float
    gear_ratios: tuple[float, ...]
    final_drive_ratio: float
    driveline_efficiency: float
    tyre_rolling_radius_m: float
    drag_coefficient: float
    frontal_area_m2: float
    engine_idle_rpm: float
    engine_max_rpm: float

    @property
    def gear_count(self) -> int:
        """Return the number of forward gears."""
        return len(self.gear_ratios)

    def gear_ratio(self, gear: int) -> float:
        """Return i_g of forward gear ``gear`` (1 = lowest); ConfigError if there is none."""
        if isinstance(gear, bool) or not isinstance(gear, int) or not \
                1 <= gear <= self.gear_count:
            raise ConfigError('gear', f'{gear!r} is not a gear of this gearbox '
                              f'(1..{self.gear_count})')
        return self.gear_ratios[gear - 1]


@dataclass(frozen=True)
class DrumGroup:
    """Drums of one axle group, all alike (Eq. 8, 11: n, m_d, c_d, A, beta)."""

    name: str
    count: int
    mass_kg: float
    specific_heat_j_per_kg_k: float
    outer_area_m2: float
    brake_force_share: float

    @property
    def heat_capacity_j_per_k(self) -> float:
        """Heat capacity of one drum m_d c_d (J/K)."""
        return self.mass_kg * self.specific_heat_j_per_kg_k


@dataclass(frozen=True)
class Drums:
    """All drum groups of the vehicle and the fade limit."""

    groups: tuple[DrumGroup, ...]
    fade_temperature_c: float

    @property
    def names(self) -> tuple[str, ...]:
        """Group names in order."""
        return tuple(g.name for g in self.groups)


@dataclass(frozen=True)
class Road:
    """Ambient defaults and rolling resistance of the road (Eq. 4)."""

    ambient_temperature_c: float
    ambient_pressure_kpa: float
    rolling_resistance_c0: float
    rolling_resistance_c1_per_kmh: float
    max_abs_grade: float


@dataclass(frozen=True)
class ThermalCalibration:
    """
    Paper drum model calibration (Eq. 10, 11; ``thermal.*``).

    ``heat_fraction`` is the share of service-brake friction heat that enters the drum (the
    0.95 of Eq. 11; the rest goes to the linings). Eq. 10 is read as
    ``h = h0 + h1 V exp(-decay V)`` with V in km/h (see docs/paper_comparison.md, Eq. 10).
    """

    heat_fraction: float
    convection_h0_w_per_m2k: float
    convection_h1_per_kmh: float
    convection_decay_per_kmh: float


@dataclass(frozen=True)
class GsrsCoefficients:
    """FHWA GSRS brake-temperature coefficients, US units (``gsrs.*``; models/gsrs.md)."""

    k1_scale: float
    k1_a_per_h: float
    k1_b_per_h_mph: float
    k2_a_hp_per_f: float
    k2_b_hp_per_f_mph: float
    drag_a_lb: float
    drag_b_lb_per_mph2: float
    engine_brake_hp: float
    emergency_stop_f_per_lb_mph2: float
    max_temperature_f: float


@dataclass(frozen=True)
class EngineBrakeCalibration:
    """Engine braking model choices (``engine_brake.*``, Table 6)."""

    table6_2200_row: str


@dataclass(frozen=True)
class CriticalLengthSettings:
    """Inputs of the critical slope length analysis (Eq. 16-19, Table 8; ``critical_length.*``)."""

    mass_kg: float
    gear: int
    powers_kw: tuple[float, ...]
    grades_percent: tuple[float, ...]
    initial_speed_kmh: float
    final_speed_kmh: float
    speed_step_kmh: float
    max_distance_m: float
    design_speed_kmh: int


@dataclass(frozen=True)
class Config:
    """Everything the physics needs, from one parameter set."""

    vehicle: Vehicle
    drums: Drums
    road: Road
    params: Params
    thermal: Optional[ThermalCalibration] = None
    gsrs: Optional[GsrsCoefficients] = None
    engine_brake: Optional[EngineBrakeCalibration] = None
    critical_length: Optional[CriticalLengthSettings] = None


def _group(params: Params, prefix: str) -> Params:
    n = len(prefix) + 1
    return {k[n:]: v for k, v in params.items() if k.startswith(prefix + '.')}


def config_from_params(params: Params, source: ParameterSource = None) -> Config:
    """Build a Config from a flat ``{name: value}`` dict of checked parameters."""
    v = _group(params, 'vehicle')
    vehicle = Vehicle(**{**v, 'gear_ratios': tuple(v['gear_ratios'])})
    d = _group(params, 'drums')
    names = d['groups']
    if len(set(names)) != len(names):
        raise ConfigError('drums.groups', f'names repeat: {names}', source)
    share_sum = sum(d['brake_force_share'])
    if abs(share_sum - 1.0) > 1e-3:
        raise ConfigError('drums.brake_force_share', f'sums to {share_sum:.4f}, not 1', source)
    groups = tuple(
        DrumGroup(name, d['count'][i], d['mass_kg'][i], d['specific_heat_j_per_kg_k'][i],
                  d['outer_area_m2'][i], d['brake_force_share'][i])
        for i, name in enumerate(names))
    drums = Drums(groups, d['fade_temperature_c'])
    road = Road(**_group(params, 'road'))
    return Config(vehicle, drums, road, dict(params), **_calibration(params, vehicle, source))


def _calibration(params: Params, vehicle: Vehicle, source: ParameterSource) -> dict[str, Any]:
    """Typed calibration groups present in ``params`` (thermal, gsrs, engine_brake, ...)."""
    out: dict[str, Any] = {}
    for key, cls in (('thermal', ThermalCalibration), ('gsrs', GsrsCoefficients),
                     ('engine_brake', EngineBrakeCalibration)):
        values = _group(params, key)
        if values:
            out[key] = cls(**values)
    c = _group(params, 'critical_length')
    if c:
        if not 1 <= c['gear'] <= vehicle.gear_count:
            raise ConfigError('critical_length.gear', f"{c['gear']} is not a gear of this "
                              f'gearbox (1..{vehicle.gear_count})', source)
        if c['design_speed_kmh'] not in (60, 80, 100, 120):
            raise ConfigError('critical_length.design_speed_kmh', f"{c['design_speed_kmh']} "
                              'is not a design speed of Table 8 (60, 80, 100, 120)', source)
        if c['final_speed_kmh'] <= c['initial_speed_kmh']:
            raise ConfigError('critical_length.final_speed_kmh', 'must exceed '
                              'critical_length.initial_speed_kmh', source)
        out['critical_length'] = CriticalLengthSettings(
            **{**c, 'powers_kw': tuple(c['powers_kw']),
               'grades_percent': tuple(c['grades_percent'])})
    return out


def load_config(files: Collection[Union[str, 'os.PathLike[str]']] = (),
                node: Optional[str] = None) -> Config:
    """Load defaults plus ``files`` and return a Config (ConfigError names file and parameter)."""
    pset = load_parameters(files, complete_groups=COMPLETE_GROUPS)
    params = pset.for_node(node) if node else pset.shared()
    try:
        return config_from_params(params, source=', '.join(str(f) for f in files) or None)
    except ConfigError as err:
        if err.source is None:
            name = err.parameter
            raise ConfigError(name, err.problem, pset.source_of(name)) from None
        raise
