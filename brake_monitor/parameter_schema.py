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

_PHYSICS = _specs(
    ParamSpec('thermal.heat_fraction', 'double',
              'Share of service-brake friction heat that enters the drum (Eq. 11: 0.95); the '
              'rest is booked to the linings.', 0.5, 1.0),
    ParamSpec('thermal.convection_h0_w_per_m2k', 'double',
              'Eq. 10 h = h0 + h1 V exp(-decay V), V in km/h: h0 (W/(m^2 K)); paper 5.224.',
              0.0, 100.0),
    ParamSpec('thermal.convection_h1_per_kmh', 'double',
              'Eq. 10: h1 (W/(m^2 K) per km/h); paper 1.55.', 0.0, 20.0),
    ParamSpec('thermal.convection_decay_per_kmh', 'double',
              'Eq. 10: decay (per km/h); paper 2.778e-3.', 0.0, 0.1),
    ParamSpec('gsrs.k1_scale', 'double',
              'GSRS K1 = scale (a + b V): scale (Wyoming 1.5; 1981 original 1.0).', 0.1, 10.0),
    ParamSpec('gsrs.k1_a_per_h', 'double', 'GSRS K1: a (1/h); 1.1852.', 0.0, 100.0),
    ParamSpec('gsrs.k1_b_per_h_mph', 'double', 'GSRS K1: b (1/h per mph); 0.0331.', 0.0, 10.0),
    ParamSpec('gsrs.k2_a_hp_per_f', 'double', 'GSRS K2 = 1 / (a + b V): a (hp/degF); 0.1602.',
              0.001, 100.0),
    ParamSpec('gsrs.k2_b_hp_per_f_mph', 'double', 'GSRS K2: b (hp/degF per mph); 0.0078.',
              0.0, 10.0),
    ParamSpec('gsrs.drag_a_lb', 'double', 'GSRS F_drag = a + b V^2: a (lb); 459.35.',
              0.0, 10000.0),
    ParamSpec('gsrs.drag_b_lb_per_mph2', 'double', 'GSRS F_drag: b (lb/mph^2); 0.132.',
              0.0, 10.0),
    ParamSpec('gsrs.engine_brake_hp', 'double',
              'GSRS engine braking subtracted from HP_B (hp); Wyoming 63.3, 1981 about 73.',
              0.0, 1000.0),
    ParamSpec('gsrs.emergency_stop_f_per_lb_mph2', 'double',
              'GSRS T_e = k W V^2 of an emergency stop at the bottom: k (degF/(lb mph^2)); '
              '3.11e-7.', 0.0, 1e-4),
    ParamSpec('gsrs.max_temperature_f', 'double',
              'GSRS pass limit T_f + T_e <= T_max (degF); 500.', 200.0, 1200.0),
    ParamSpec('engine_brake.table6_2200_row', 'string',
              'Treatment of the out-of-line 2,200 rpm row of Table 6: extrapolated (from the '
              '1,100-2,100 rows), as_published, omitted (range ends at 2,100 rpm).',
              choices=('extrapolated', 'as_published', 'omitted')),
    ParamSpec('critical_length.mass_kg', 'double',
              'Mass of the trucks of the critical-length analysis (kg); paper 49 t.',
              1000.0, 100000.0),
    ParamSpec('critical_length.gear', 'integer',
              'Gear held on the descent (1 = lowest; not stated by the paper).', 1, 24),
    ParamSpec('critical_length.powers_kw', 'double_array',
              'Rated powers analysed (kW); paper 245, 294, 343, 392 (5-8 kW/t at 49 t).',
              50.0, 800.0, length=(1, 16)),
    ParamSpec('critical_length.grades_percent', 'double_array',
              'Descent grades analysed (%, positive = downhill); paper 1-12.', 0.1, 30.0,
              length=(1, 60)),
    ParamSpec('critical_length.initial_speed_kmh', 'double',
              'Speed V1 at the top of the descent (km/h; not stated by the paper).', 1.0, 150.0),
    ParamSpec('critical_length.final_speed_kmh', 'double',
              'Highest speed of the speed-distance surface (km/h).', 2.0, 200.0),
    ParamSpec('critical_length.speed_step_kmh', 'double',
              'Speed step of the surface points (km/h).', 0.1, 20.0),
    ParamSpec('critical_length.max_distance_m', 'double',
              'Longest distance of the surface points (m; the paper simulated a 5 km road).',
              100.0, 100000.0),
    ParamSpec('critical_length.design_speed_kmh', 'integer',
              'Design speed whose Table 8 row sets the critical length (60, 80, 100, 120).',
              60, 120),
)

_J1939_NODE = 'can_ingest'
_J1939_PROP = 'Proprietary signals (one item per signal, arrays of equal length): '
_J1939 = _specs(
    ParamSpec('j1939.preferred_source.measurements', 'string_array',
              'Measurement names with a preferred J1939 source address (see '
              'docs/architecture.md, Measurements).', length=(1, 64), node=_J1939_NODE),
    ParamSpec('j1939.preferred_source.addresses', 'integer_array',
              'Preferred source address of each of j1939.preferred_source.measurements '
              '(0 = engine #1, 3 = transmission #1, 11 = brakes, 15 = engine retarder).',
              0, 253, length=(1, 64), same_length_as='j1939.preferred_source.measurements',
              node=_J1939_NODE),
    ParamSpec('j1939.fallback_after_s', 'double',
              'Another source is used when the one in use sent no valid value for '
              'max(this, j1939.fallback_periods x the PGN period) seconds (frame time).',
              0.05, 600.0, node=_J1939_NODE),
    ParamSpec('j1939.fallback_periods', 'double',
              'Silence before falling back, in nominal periods of the PGN.', 1.0, 100.0,
              node=_J1939_NODE),
    ParamSpec('j1939.bam_timeout_s', 'double',
              'BAM reassembly: longest gap between TP.CM/TP.DT packets (J1939-21 T1: 0.75 s).',
              0.05, 10.0, node=_J1939_NODE),
    ParamSpec('j1939.proprietary.enabled', 'bool',
              'Decode the proprietary signals j1939.proprietary.* (e.g. a thermocouple-to-CAN '
              'module on Proprietary B, PF 0xFF).', node=_J1939_NODE),
    ParamSpec('j1939.proprietary.measurements', 'string_array',
              _J1939_PROP + 'measurement name, e.g. drum_temperature_c.<drum group>.',
              length=(1, 64), node=_J1939_NODE),
    ParamSpec('j1939.proprietary.units', 'string_array',
              _J1939_PROP + 'unit of the scaled (SI) value, for CSV output.', length=(1, 64),
              same_length_as='j1939.proprietary.measurements', node=_J1939_NODE),
    ParamSpec('j1939.proprietary.pgn', 'integer_array',
              _J1939_PROP + 'PGN (Proprietary B: 65280-65535).', 0, 0x3FFFF, length=(1, 64),
              same_length_as='j1939.proprietary.measurements', node=_J1939_NODE),
    ParamSpec('j1939.proprietary.source_address', 'integer_array',
              _J1939_PROP + 'source address of the sender.', 0, 253, length=(1, 64),
              same_length_as='j1939.proprietary.measurements', node=_J1939_NODE),
    ParamSpec('j1939.proprietary.start_bit', 'integer_array',
              _J1939_PROP + 'start bit, 0-based, little-endian ((byte-1)*8 + bit-1).',
              0, 14279, length=(1, 64), same_length_as='j1939.proprietary.measurements',
              node=_J1939_NODE),
    ParamSpec('j1939.proprietary.length_bits', 'integer_array',
              _J1939_PROP + 'length in bits.', 1, 64, length=(1, 64),
              same_length_as='j1939.proprietary.measurements', node=_J1939_NODE),
    ParamSpec('j1939.proprietary.scale', 'double_array',
              _J1939_PROP + 'value = raw * scale + offset (SI unit).', length=(1, 64),
              same_length_as='j1939.proprietary.measurements', node=_J1939_NODE),
    ParamSpec('j1939.proprietary.offset', 'double_array',
              _J1939_PROP + 'offset (SI unit).', length=(1, 64),
              same_length_as='j1939.proprietary.measurements', node=_J1939_NODE),
    ParamSpec('j1939.proprietary.minimum', 'double_array',
              _J1939_PROP + 'smallest valid value; lower values are never emitted.',
              length=(1, 64), same_length_as='j1939.proprietary.measurements', node=_J1939_NODE),
    ParamSpec('j1939.proprietary.maximum', 'double_array',
              _J1939_PROP + 'largest valid value; higher values are never emitted.',
              length=(1, 64), same_length_as='j1939.proprietary.measurements', node=_J1939_NODE),
    ParamSpec('j1939.proprietary.encoding', 'string_array',
              _J1939_PROP + 'j1939 (unsigned, J1939-71 not-available/error codes; 2, 4, 8, '
              '16 or 32 bits), unsigned (no codes) or signed (two\'s complement, no codes).',
              choices=('j1939', 'unsigned', 'signed'), length=(1, 64),
              same_length_as='j1939.proprietary.measurements', node=_J1939_NODE),
)

SCHEMA = {}
for _group in (_VEHICLE, _DRUMS, _ROAD, _PHYSICS, _J1939):
    SCHEMA.update(_group)


def specs_for_node(node):
    """Return the specs a node declares: the shared ones and its own."""
    return [s for (n, _), s in SCHEMA.items() if n in (SHARED, node)]
