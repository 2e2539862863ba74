# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Every parameter of brake_monitor: name, type, description, range.

One schema serves both consumers: the nodes declare each parameter from it (type and
``ParameterDescriptor`` with its range), and the command-line tools check YAML files against it
(:mod:`brake_monitor.parameters`). Default values are not here: they live in ``config/*.yaml``.

Keys are ``(node, name)``; ``node`` is :data:`SHARED` for parameters every node reads from the
``/**`` section (vehicle, drums, road, calibration), else the node's name.
"""

from dataclasses import dataclass

SHARED = '/**'


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: ROS type name, description, and the checks its values must pass."""

    name: str
    type: str  # double, integer, bool, string, double_array, integer_array, string_array
    description: str
    minimum: float = None
    maximum: float = None
    choices: tuple = None
    length: tuple = None  # (min, max) items for arrays; max None = unbounded
    same_length_as: str = None
    node: str = SHARED


def _specs(*specs):
    return {(s.node, s.name): s for s in specs}


_VEHICLE = _specs(
    ParamSpec('vehicle.name', 'string', 'Vehicle model, for reports.'),
    ParamSpec('vehicle.mass_kg', 'double', 'Gross combination mass m (kg); Table 2: 49 t.',
              1000.0, 100000.0),
    ParamSpec('vehicle.rated_power_kw', 'double', 'Engine rated power P (kW); Table 2: 397.',
              50.0, 800.0),
    ParamSpec('vehicle.max_torque_nm', 'double', 'Engine maximum torque (N m); Table 2: 2500.',
              100.0, 5000.0),
    ParamSpec('vehicle.max_speed_kmh', 'double', 'Vehicle maximum speed (km/h); Table 2: 101.',
              20.0, 200.0),
    ParamSpec('vehicle.gear_ratios', 'double_array',
              'Gearbox ratio i_g of gears 1..N, lowest gear first (Table 2).',
              0.3, 30.0, length=(1, 24)),
    ParamSpec('vehicle.final_drive_ratio', 'double',
              'Main (final drive) ratio i_0; Table 2: 4.11.', 1.0, 15.0),
    ParamSpec('vehicle.driveline_efficiency', 'double',
              'Mechanical efficiency of the driveline eta_T; Table 2: 0.8.', 0.3, 1.0),
    ParamSpec('vehicle.tyre_rolling_radius_m', 'double',
              'Tyre rolling radius r (m); Table 2: 537.7 mm.', 0.2, 1.0),
    ParamSpec('vehicle.drag_coefficient', 'double',
              'Air resistance coefficient C (Eq. 5); not in the paper.', 0.2, 1.5),
    ParamSpec('vehicle.frontal_area_m2', 'double',
              'Windward area S (m^2, Eq. 5); not in the paper.', 1.0, 15.0),
    ParamSpec('vehicle.engine_idle_rpm', 'double', 'Engine idle speed (rpm).', 300.0, 1200.0),
    ParamSpec('vehicle.engine_max_rpm', 'double',
              'Highest engine speed allowed when engine braking (rpm).', 1200.0, 4000.0),
)

_DRUMS = _specs(
    ParamSpec('drums.groups', 'string_array',
              'Names of drum groups (axle groups), e.g. steer, drive, trailer.', length=(1, 8)),
    ParamSpec('drums.count', 'integer_array', 'Number of drums n in each group.', 1, 12,
              length=(1, 8), same_length_as='drums.groups'),
    ParamSpec('drums.mass_kg', 'double_array', 'Mass m_d of one drum in each group (kg).',
              5.0, 200.0, length=(1, 8), same_length_as='drums.groups'),
    ParamSpec('drums.specific_heat_j_per_kg_k', 'double_array',
              'Specific heat c_d of the drum material (J/(kg K)).', 300.0, 1000.0,
              length=(1, 8), same_length_as='drums.groups'),
    ParamSpec('drums.outer_area_m2', 'double_array',
              'Outer (convective) area A of one drum (m^2).', 0.02, 2.0,
              length=(1, 8), same_length_as='drums.groups'),
    ParamSpec('drums.brake_force_share', 'double_array',
              'Braking force distribution beta: share of the service-brake force on each group '
              '(sums to 1).', 0.0, 1.0, length=(1, 8), same_length_as='drums.groups'),
    ParamSpec('drums.fade_temperature_c', 'double',
              'Drum temperature at which fade begins; the safe-distance limit (deg C).',
              100.0, 800.0),
)

_ROAD = _specs(
    ParamSpec('road.ambient_temperature_c', 'double',
              'Ambient air temperature T_inf when AMB (SPN 171) is not received (deg C).',
              -50.0, 60.0),
    ParamSpec('road.ambient_pressure_kpa', 'double',
              'Barometric pressure when AMB (SPN 108) is not received (kPa).', 40.0, 110.0),
    ParamSpec('road.rolling_resistance_c0', 'double',
              'Rolling resistance f = c0 + c1 V (Eq. 4): c0.', 0.0, 0.05),
    ParamSpec('road.rolling_resistance_c1_per_kmh', 'double',
              'Rolling resistance f = c0 + c1 V (Eq. 4): c1 per km/h.', 0.0, 0.001),
    ParamSpec('road.max_abs_grade', 'double',
              'Largest road grade magnitude accepted (fraction; 0.30 = 30 %).', 0.01, 0.30),
)

SCHEMA = {}
for _group in (_VEHICLE, _DRUMS, _ROAD):
    SCHEMA.update(_group)


def specs_for_node(node):
    """Return the specs a node declares: the shared ones and its own."""
    return [s for (n, _), s in SCHEMA.items() if n in (SHARED, node)]
