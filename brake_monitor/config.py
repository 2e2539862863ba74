# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Typed vehicle, drum and road parameters built from a checked parameter set.

``load_config(files)`` is what command-line tools call; nodes build the same objects from their
declared ROS parameters with :func:`config_from_params` so both paths give identical objects.
"""

from dataclasses import dataclass

from brake_monitor.errors import ConfigError
from brake_monitor.parameters import load_parameters


@dataclass(frozen=True)
class Vehicle:
    """The truck: mass, engine, driveline and aerodynamics (paper Table 2, Eq. 5, 14, 15)."""

    name: str
    mass_kg: float
    rated_power_kw: float
    max_torque_nm: float
    max_speed_kmh: float
    gear_ratios: tuple
    final_drive_ratio: float
    driveline_efficiency: float
    tyre_rolling_radius_m: float
    drag_coefficient: float
    frontal_area_m2: float
    engine_idle_rpm: float
    engine_max_rpm: float

    @property
    def gear_count(self):
        """Return the number of forward gears."""
        return len(self.gear_ratios)

    def gear_ratio(self, gear):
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
    def heat_capacity_j_per_k(self):
        """Heat capacity of one drum m_d c_d (J/K)."""
        return self.mass_kg * self.specific_heat_j_per_kg_k


@dataclass(frozen=True)
class Drums:
    """All drum groups of the vehicle and the fade limit."""

    groups: tuple
    fade_temperature_c: float

    @property
    def names(self):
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
class Config:
    """Everything the physics needs, from one parameter set."""

    vehicle: Vehicle
    drums: Drums
    road: Road
    params: dict


def _group(params, prefix):
    n = len(prefix) + 1
    return {k[n:]: v for k, v in params.items() if k.startswith(prefix + '.')}


def config_from_params(params, source=None):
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
    return Config(vehicle, drums, road, dict(params))


def load_config(files=(), node=None):
    """Load defaults plus ``files`` and return a Config (ConfigError names file and parameter)."""
    pset = load_parameters(files, complete_groups=('vehicle', 'drums'))
    params = pset.for_node(node) if node else pset.shared()
    try:
        return config_from_params(params, source=', '.join(str(f) for f in files) or None)
    except ConfigError as err:
        if err.source is None:
            name = err.parameter
            raise ConfigError(name, err.problem, pset.source_of(name)) from None
        raise
