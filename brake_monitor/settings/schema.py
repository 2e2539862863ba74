# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Every parameter of brake_monitor: name, type, description, range.

One schema serves both consumers: the nodes declare each parameter from it (type and
``ParameterDescriptor`` with its range), and the command-line tools check YAML files against it
(:mod:`brake_monitor.settings.files`). Default values are not here: they live in ``config/*.yaml``.

Keys are ``(node, name)``; ``node`` is :data:`SHARED` for parameters every node reads from the
``/**`` section (vehicle, drums, road, calibration), else the node's name.
"""

from dataclasses import dataclass
from typing import Optional

SHARED = '/**'

#: Drum thermal models (``drum.thermal_model``, the advisor's ``thermal_model``): Eq. 7-11 or GSRS;
#: :func:`brake_monitor.physics.thermal_model.make_thermal_model` builds them by these names.
THERMAL_MODELS = ('paper', 'gsrs', 'paper_radiation', 'two_node')
#: Treatments of the out-of-line 2,200 rpm row of Table 6 (``engine_brake.table6_2200_row``).
TABLE6_2200_ROWS = ('extrapolated', 'as_published', 'omitted')


@dataclass(frozen=True)
class ParamSpec:
    """One parameter: ROS type name, description, and the checks its values must pass."""

    name: str
    ros_type: str  # double, integer, bool, string, double_array, integer_array, string_array
    description: str
    minimum: Optional[float] = None
    maximum: Optional[float] = None
    choices: Optional[tuple[str, ...]] = None
    length: Optional[tuple[int, Optional[int]]] = None  # (min, max) items; max None = unbounded
    same_length_as: Optional[str] = None
    node: str = SHARED


def _specs(*specs: ParamSpec) -> dict[tuple[str, str], ParamSpec]:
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

_CI = 'can_ingest'
_CAN_INGEST = _specs(
    ParamSpec('source.type', 'string',
              'Where frames come from: live (a python-can bus), bag (a ROS 2 bag of '
              'can_msgs/msg/Frame) or log (a CAN log file).', choices=('live', 'bag', 'log'),
              node=_CI),
    ParamSpec('source.interface', 'string',
              'python-can interface of a live bus (socketcan, virtual, udp_multicast, pcan, '
              'kvaser, ...).', node=_CI),
    ParamSpec('source.channel', 'string',
              'Channel of a live bus (can0, vcan0, a multicast group, PCAN_USBBUS1, ...).',
              node=_CI),
    ParamSpec('source.bitrate', 'integer',
              'Bit rate of a live bus (bit/s); J1939-11: 250000, J1939-14: 500000. Ignored by '
              'interfaces configured outside the program (socketcan).', 10000, 1000000, node=_CI),
    ParamSpec('source.reconnect_min_s', 'double',
              'First wait before reopening a lost live bus (s); doubles up to the maximum.',
              0.05, 60.0, node=_CI),
    ParamSpec('source.reconnect_max_s', 'double',
              'Longest wait between attempts to reopen a lost live bus (s).', 0.1, 600.0,
              node=_CI),
    ParamSpec('source.silence_reopen_s', 'double',
              'Reopen a live bus after this long without any frame (an adapter that goes '
              'quiet instead of failing, s); 0 = only when the bus fails.', 0.0, 3600.0,
              node=_CI),
    ParamSpec('source.bag_path', 'string',
              'ROS 2 bag folder or file (sqlite3 or MCAP) when source.type is bag.', node=_CI),
    ParamSpec('source.bag_topic', 'string',
              'Topic of the can_msgs/msg/Frame messages in the bag (ros2_socketcan: '
              'from_can_bus).', node=_CI),
    ParamSpec('source.log_path', 'string',
              'CAN log file when source.type is log (candump -l or console output, .asc, .blf, '
              '.trc, .csv, .mf4).', node=_CI),
    ParamSpec('source.reorder_window_s', 'double',
              'Recorded frames up to this much older than the newest are put back in time '
              'order; older ones are dropped as late (s).', 0.0, 60.0, node=_CI),
    ParamSpec('source.clock_jump_s', 'double',
              'A recorded stamp more than this ahead of the newest (or more than '
              'source.reorder_window_s behind) is a jump: a clock step if '
              'source.clock_confirm_frames frames agree, else rejected (s).', 0.001, 3600.0,
              node=_CI),
    ParamSpec('source.clock_confirm_frames', 'integer',
              'Frames in a row that make a jump of the recorded stamps a clock step (re-based '
              'when back, a gap when forward).', 1, 100000, node=_CI),
    ParamSpec('replay.rate', 'double',
              'Replay speed of a bag or log as a multiple of real time; 0 = as fast as possible.',
              0.0, 1000.0, node=_CI),
    ParamSpec('replay.loop', 'bool', 'Start the bag or log again when it ends.', node=_CI),
    ParamSpec('replay.exit_at_end', 'bool',
              'Stop the node (exit status 0) when a bag or log ends (without replay.loop).',
              node=_CI),
    ParamSpec('replay.publish_clock', 'bool',
              'Publish /clock from the frame times of a bag or log, so that nodes run with '
              'use_sim_time.', node=_CI),
    ParamSpec('replay.start_delay_s', 'double',
              'Wall-clock wait before a bag or log starts, so that the other nodes of a launch '
              'have subscribed (s).', 0.0, 600.0, node=_CI),
    ParamSpec('replay.wait_for_subscribers', 'integer',
              'Before a bag or log starts, wait (at most replay.start_delay_s) until every '
              'topic of the node has this many subscribers; 0 = wait replay.start_delay_s.',
              0, 100, node=_CI),
    ParamSpec('replay.clock_period_s', 'double',
              'Smallest step of frame time between two /clock messages (s).', 0.001, 1.0,
              node=_CI),
    ParamSpec('diagnostics.period_s', 'double', 'Period of /diagnostics (s, node clock).',
              0.1, 60.0, node=_CI),
    ParamSpec('diagnostics.source_stale_s', 'double',
              'The source is reported stale (ERROR) when no frame arrived for this long (s).',
              0.1, 600.0, node=_CI),
    ParamSpec('stale.timeout_s', 'double',
              'A signal is stale when its last value is older than this (s, node clock).',
              0.1, 600.0, node=_CI),
    ParamSpec('stale.slow_signals', 'string_array',
              'Measurement names with their own stale timeout (slow or on-request PGNs).',
              length=(1, 64), node=_CI),
    ParamSpec('stale.slow_timeouts_s', 'double_array',
              'Stale timeout of each of stale.slow_signals (s).', 0.1, 3600.0, length=(1, 64),
              same_length_as='stale.slow_signals', node=_CI),
    ParamSpec('stale.required_signals', 'string_array',
              'Measurement names this vehicle must send: never received within '
              'stale.learning_period_s of traffic is ERROR (other signals: OK, not sent by '
              'this vehicle).', length=(1, 64), node=_CI),
    ParamSpec('stale.learning_period_s', 'double',
              'Frame time after the first frame within which every signal the vehicle sends '
              'has appeared once (s).', 1.0, 86400.0, node=_CI),
    ParamSpec('frame_id', 'string', 'frame_id of the vehicle messages (REP 105 base_link).',
              node=_CI),
    ParamSpec('fix_frame_id', 'string', 'frame_id of vehicle/fix (the GNSS antenna).',
              node=_CI),
    ParamSpec('hardware_id', 'string',
              'hardware_id in /diagnostics; empty = interface:channel or the file name.',
              node=_CI),
    ParamSpec('engine_reference_torque_nm', 'double',
              'Engine reference torque (N m) until EC1 (SPN 544) is received; 0 = none (engine '
              'torque is not published before EC1).', 0.0, 10000.0, node=_CI),
    ParamSpec('retarder_reference_torque_nm', 'double',
              'Retarder reference torque (N m) until RC (SPN 556) is received; 0 = none.',
              0.0, 20000.0, node=_CI),
    ParamSpec('batch_period_s', 'double',
              'Frames are decoded and published together at most this often: the per-signal '
              'topics and one vehicle/measurements batch per period (s).', 0.001, 1.0,
              node=_CI),
    ParamSpec('replay.max_lead_s', 'double',
              'Flow control of a bag or log replay: stay at most this far (frame time) ahead '
              'of the newest brake/estimate and advice/safe_distance while '
              'vehicle/measurements has a subscriber, so a replay faster than the estimator '
              'or the advisor loses nothing; 0 = no pacing (s).',
              0.0, 3600.0, node=_CI),
    ParamSpec('replay.wait_for_consumers_s', 'double',
              'Before a paced bag or log replay (replay.max_lead_s > 0) sends its first frame, '
              'wait at most this long (wall time) until every consumer the graph shows '
              '(vehicle/measurements subscribers, brake/estimate and advice/safe_distance '
              'publishers) is matched (what is sent before is lost); 0 = no wait (s).',
              0.0, 600.0, node=_CI),
    ParamSpec('replay.expect_consumers', 'bool',
              'A paced replay also waits (replay.wait_for_consumers_s) for an estimator and an '
              'advisor to appear in the graph: for a launch that starts them beside can_ingest '
              '(they may still be importing); false: a replay with none in the graph starts at '
              'once (a recorder only).', node=_CI),
    ParamSpec('publish_signals', 'string',
              'Per-signal vehicle/* topics: subscribed = a topic is published while it has a '
              'subscriber (the estimator reads vehicle/measurements; a recorder or a tool '
              'gets every message), always, or never (vehicle/measurements only).',
              choices=('subscribed', 'always', 'never'), node=_CI),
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
              choices=TABLE6_2200_ROWS),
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
    ParamSpec('calibration.engine_brake_scale', 'double',
              'Factor on the engine braking force the estimator forms (Table 6 or ERC1, '
              'Eq. 14); fitted by brake-monitor calibrate, 1 = the model as it is.', 0.1, 5.0),
    # thermal_model paper_radiation (issue 9): Eq. 7-11 + eps sigma A_r (T^4 - T_inf^4)
    ParamSpec('radiation.emissivity', 'double',
              'paper_radiation: emissivity eps of the drum surface (Stefan-Boltzmann loss eps '
              'sigma A_r (T^4 - T_inf^4)); oxidised cast iron 0.6-0.8; calibrate fits it.',
              0.0, 1.0),
    ParamSpec('radiation.area_fraction', 'double',
              'paper_radiation: radiating area A_r as a fraction of the drum outer area A '
              '(drums.outer_area_m2; the part that sees the open air, not wheel or hub).',
              0.0, 2.0),
    # thermal_model two_node (issue 9): drum + hub/wheel per drum (physics/two_node.py)
    ParamSpec('two_node.hub_heat_capacity_j_per_k', 'double_array',
              'two_node: heat capacity C_h of the hub and wheel one drum is bolted to (J/K; one '
              'per drums.groups); calibrate fits it.', 100.0, 500000.0, length=(1, 8),
              same_length_as='drums.groups'),
    ParamSpec('two_node.conductance_w_per_k', 'double_array',
              'two_node: flange conductance G from drum to hub, G (T_d - T_h) (W/K; one per '
              'drums.groups); 0 = the drum alone (paper_radiation); calibrate fits it.',
              0.0, 1000.0, length=(1, 8), same_length_as='drums.groups'),
    ParamSpec('two_node.hub_convection_factor', 'double_array',
              "two_node: the hub's convective loss to the air as a factor k_h on the drum's "
              'Eq. 10 h(V) A, k_h h A (T_h - T_inf) (one per drums.groups); calibrate fits it.',
              0.0, 10.0, length=(1, 8), same_length_as='drums.groups'),
    ParamSpec('two_node.heat_capacity_slope_per_k', 'double',
              "two_node: the drum's specific heat rises with temperature, c(T) = c_20 (1 + k "
              '(T - 20 degC)) (1/K; 0 = constant).', 0.0, 0.005),
    # Issue 9: a standing truck's drums (physics/parked_cooling.py), every thermal model
    ParamSpec('parked_cooling.enabled', 'bool',
              'At standstill (and over the time off a drum state is propagated) the drums lose '
              "heat by natural convection (Churchill & Chu) in place of Eq. 10's h0, and by "
              'radiation (radiation.*) where the thermal model has none; false: Eq. 10 as is.'),
    ParamSpec('parked_cooling.max_speed_mps', 'double',
              'Speeds at or below this are standstill for the parked cooling (m/s).', 0.0, 2.0),
    ParamSpec('parked_cooling.drum_diameter_m', 'double',
              "Outer diameter D of a drum, the horizontal cylinder of the natural convection's "
              'Nu_D (m).', 0.1, 1.0),
    ParamSpec('parked_cooling.std_fraction', 'double',
              'Relative std of the parked cooling rate (persistent over a stop), added on a '
              "drum state's temperatures propagated over the time off; 0 = none.", 0.0, 2.0),
)

_EST = 'estimator'
_ESTIMATOR = _specs(
    ParamSpec('speed_measurement', 'string',
              'Measurement that drives the output step and the distance travelled: one estimate '
              'per sample (CCVS SPN 84 wheel speed, 10 Hz, by default).',
              choices=('wheel_speed_mps', 'nav_speed_mps', 'tacho_speed_mps'), node=_EST),
    ParamSpec('acceleration_window_s', 'double',
              'Acceleration is the speed difference over this window (s).', 0.1, 10.0,
              node=_EST),
    ParamSpec('input_timeout_s', 'double',
              'An input (gear, brake switch, engine speed, retarder, ...) older than this is '
              'treated as not received (s, measurement time).', 0.1, 60.0, node=_EST),
    ParamSpec('fuel_cut_demand_fraction', 'double',
              'Driver demand torque (SPN 512) at or below which the engine is motored, i.e. '
              'engine braking per Table 6 (fraction of reference torque).', 0.0, 0.2,
              node=_EST),
    ParamSpec('reorder_window_s', 'double',
              'ROS node only: measurements are buffered this long (measurement time) and fed '
              'to the core in time order, so the node matches offline replay (s).', 0.0, 5.0,
              node=_EST),
    ParamSpec('retarder_location', 'string',
              'What ERC1 (SPN 520 x 556) reports: engine = the engine retarder (SA 0x0F), i.e. '
              'the engine braking torque, which then replaces the Table 6 model (through '
              'gearbox and final drive, Eq. 14); driveline = a retarder after the gearbox, '
              'added to Table 6 engine braking (through the final drive).',
              choices=('engine', 'driveline'), node=_EST),
    ParamSpec('frame_id', 'string', 'frame_id of the temperature estimates (REP 105).',
              node=_EST),
    ParamSpec('profile_frame_id', 'string',
              'frame_id of road/grade: the along-track profile frame (x = distance travelled, '
              'z = altitude).', node=_EST),
    ParamSpec('diagnostics.period_s', 'double', 'Period of /diagnostics (s, node clock).',
              0.1, 60.0, node=_EST),
    ParamSpec('diagnostics.stale_s', 'double',
              'Diagnostics report STALE when no speed measurement arrived for this long '
              '(s, node clock).', 0.1, 600.0, node=_EST),
    ParamSpec('hardware_id', 'string', 'hardware_id in /diagnostics (the vehicle).',
              node=_EST),
    # Road grade filter: state [altitude, grade] over distance travelled.
    ParamSpec('grade.use_altitude', 'bool', 'Use altitude (VDS SPN 580) for the grade.',
              node=_EST),
    ParamSpec('grade.use_pitch', 'bool',
              'Use vehicle pitch (VDS SPN 583, grade = tan(pitch)) for the grade.', node=_EST),
    ParamSpec('grade.altitude_std_m', 'double',
              'Standard deviation of one altitude fix (m).', 0.05, 100.0, node=_EST),
    ParamSpec('grade.pitch_std_rad', 'double',
              'Standard deviation of one pitch sample as a road angle, including body pitch '
              '(rad).', 0.0001, 0.3, node=_EST),
    ParamSpec('grade.change_std_per_sqrt_km', 'double',
              'Road grade random walk: standard deviation of the grade change over 1 km of '
              'road (fraction per sqrt(km)).', 0.0001, 0.5, node=_EST),
    ParamSpec('grade.max_std', 'double',
              'Grade standard deviation is capped at this prior spread of road grades '
              '(fraction).', 0.001, 0.3, node=_EST),
    ParamSpec('grade.initial_covariance', 'double_array',
              'Initial covariance of [altitude (m), grade] as a row-major 2x2 matrix '
              '[m^2, m, m, 1]; symmetric, positive definite.', -1.0e6, 1.0e6, length=(4, 4),
              node=_EST),
    ParamSpec('grade.gate_sigma', 'double',
              'A fix whose innovation exceeds this many standard deviations is rejected.',
              2.0, 100.0, node=_EST),
    ParamSpec('grade.reset_after_rejections', 'integer',
              'After this many consecutive rejected altitude fixes the altitude is re-acquired '
              '(a jump of the GPS datum).', 1, 1000, node=_EST),
    ParamSpec('grade.outage_s', 'double',
              'No altitude or pitch for this long is a grade-sensor outage (flagged; altitude '
              're-acquired on the next fix) (s).', 0.5, 3600.0, node=_EST),
    # Issue 9: grade from the force balance (state b) and the vehicle mass (state r = m/m0).
    ParamSpec('grade.use_force_balance', 'bool',
              'Update grade and mass with the longitudinal force balance in windows without '
              'service braking (brake switches off, no pedal, clutch closed, no gear shift).',
              node=_EST),
    ParamSpec('grade.force_balance.period_s', 'double',
              'Length of one force-balance window: acceleration = speed difference over it, '
              'forces averaged (s).', 0.2, 30.0, node=_EST),
    ParamSpec('grade.force_balance.bias_std', 'double',
              'Stationary std of the force balance grade-equivalent bias (engine torque, '
              'resistance and mass-model errors that persist) (fraction).', 0.0001, 0.1,
              node=_EST),
    ParamSpec('grade.force_balance.bias_distance_m', 'double',
              'Correlation distance of that bias (m; Gauss-Markov over distance).', 10.0,
              1.0e6, node=_EST),
    ParamSpec('grade.force_balance.min_speed_mps', 'double',
              'No force-balance window below this speed (m/s): rolling resistance and '
              'torque estimates are poor at crawling speed.', 0.0, 40.0, node=_EST),
    ParamSpec('grade.force_balance.max_accel_mps2', 'double',
              'No force-balance window with a larger |acceleration| (m/s^2).', 0.05, 10.0,
              node=_EST),
    ParamSpec('grade.force_balance.speed_std_mps', 'double',
              'Std of one wheel-speed sample for the window acceleration (m/s).', 0.0, 2.0,
              node=_EST),
    ParamSpec('grade.force_balance.settle_s', 'double',
              'A window starts this long after a gear change, clutch or brake event (s).',
              0.0, 30.0, node=_EST),
    ParamSpec('grade.rotating_mass_factor', 'double',
              'm_eff = factor x m: rotating inertia of wheels and driveline (3-5 % of m in top '
              'gears).', 1.0, 2.0, node=_EST),
    ParamSpec('grade.mass_change_std_per_sqrt_km', 'double',
              'Random walk of the relative mass state (fraction per sqrt(km)).', 0.0, 1.0,
              node=_EST),
    ParamSpec('grade.use_cvw', 'bool',
              'Use the gross combination weight CVW SPN 1760 (an EBS estimate) as a mass '
              'measurement when plausible (mass_cvw_range of vehicle.mass_kg).', node=_EST),
    ParamSpec('grade.mass_cvw_std_fraction', 'double',
              'Relative std of one CVW weight (fraction).', 0.001, 0.5, node=_EST),
    ParamSpec('grade.mass_cvw_range', 'double_array',
              'A CVW weight outside [low, high] x vehicle.mass_kg is implausible and not used.',
              0.0, 10.0, length=(2, 2), node=_EST),
    ParamSpec('grade.altitude_bias_std_m', 'double',
              'Stationary std of the slowly wandering GNSS altitude error (m); a state of the '
              'filter, grade.altitude_std_m is the fast part.', 0.01, 100.0, node=_EST),
    ParamSpec('grade.altitude_bias_distance_m', 'double',
              'Correlation distance of the GNSS altitude error (m; Gauss-Markov over '
              'distance).', 10.0, 1.0e6, node=_EST),
    ParamSpec('grade.force_balance.white_fraction', 'double',
              'Part of the force-balance input std (torque, resistance) that is white from '
              'window to window and enters the measurement noise; the persistent rest is '
              'the bias state (grade.force_balance.bias_std) (fraction).', 0.0, 1.0,
              node=_EST),
    ParamSpec('grade.force_balance.torque_resolution_fraction', 'double',
              'Resolution of the reported engine torques (EEC1 SPN 513, EEC3 SPN 514: 1 % of '
              'the EC1 reference torque per bit); uniform quantisation var = res^2 / 12 per '
              'window (fraction of reference torque).', 0.0, 0.1, node=_EST),
    ParamSpec('grade.force_balance.reset_after_rejections', 'integer',
              'After this many force-balance windows rejected in a row the grade is released '
              '(variance grade.max_std^2) and the window applied: a step between road '
              'sections the random walk cannot follow.', 1, 1000, node=_EST),
    ParamSpec('grade.force_balance.max_evidence_fraction', 'double',
              'No force-balance window while the evidence of braking with the switches off '
              '(plausibility.brake_switch_sigma CUSUM) exceeds this part of its alarm level '
              'plausibility.brake_switch_sigma_s; below it the evidence may be the grade '
              'error itself (0: any evidence blocks, as before).', 0.0, 1.0, node=_EST),
    ParamSpec('grade.profile.use', 'bool',
              'Use a loaded road profile (grade.profile.file or set_road_profile), matched by '
              'GNSS and odometry, as a grade measurement.', node=_EST),
    ParamSpec('grade.profile.file', 'string',
              'Road profile file (.csv / .gpx, as lookahead.road_profile_file) for the grade '
              'measurement; empty: none.', node=_EST),
    ParamSpec('grade.profile.grade_std', 'double',
              "Std of the profile's grade (fraction): surveyed profiles ~0.001, map-derived "
              'elevation models several times more.', 0.0001, 0.1, node=_EST),
    ParamSpec('grade.profile.period_m', 'double',
              "One profile grade update per this distance travelled (m): the profile's errors "
              'are correlated along the road.', 1.0, 10000.0, node=_EST),
    ParamSpec('grade.profile.max_chainage_std_m', 'double',
              'No profile update while the matched chainage std exceeds this (m).', 0.1,
              10000.0, node=_EST),
    # issue 9: the service-brake force from the pedal (estimation/service_brake.py): a gain
    # state in the grade filter, learned from force-balance windows with the pedal applied.
    ParamSpec('service_brake.use_pedal', 'bool',
              'Use the brake pedal (EBC1 SPN 521): force-balance windows while braking learn '
              'the brake gain, and once learned the drum filter takes gain x pedal as its '
              'service-brake force (else the energy balance).', node=_EST),
    ParamSpec('service_brake.pedal_threshold_fraction', 'double',
              'Pedal fraction below which the chambers do not push out: push-out pressure over '
              'full application pressure (20-50 kPa of ~800 kPa: 0.025-0.06).', 0.0, 0.3,
              node=_EST),
    ParamSpec('service_brake.lag_s', 'double',
              'Time constant of the chamber pressure behind the pedal demand (s; FMVSS 121 '
              'S5.3.3: 60 psi in the farthest chamber within 0.45 s).', 0.0, 5.0, node=_EST),
    ParamSpec('service_brake.gain_prior_n', 'double',
              'Prior brake gain: tyre force at full pedal above the threshold (N); 0: vehicle '
              'mass x service_brake.full_pedal_decel_mps2 / (1 - threshold).', 0.0, 1.0e7,
              node=_EST),
    ParamSpec('service_brake.full_pedal_decel_mps2', 'double',
              'Nominal deceleration at full pedal for the prior gain (m/s^2; UNECE R13 asks '
              '>= 5.0 m/s^2 of a laden N3 truck).', 1.0, 12.0, node=_EST),
    ParamSpec('service_brake.gain_prior_std_fraction', 'double',
              'Std of the prior brake gain (fraction of it).', 0.01, 1.0, node=_EST),
    ParamSpec('service_brake.gain_change_std_per_sqrt_km', 'double',
              'Random walk of the relative brake gain over distance (per sqrt(km)): lining '
              'fade (mu -10..25 % from 150 to 350 degC), load.', 0.0, 1.0, node=_EST),
    ParamSpec('service_brake.learned_std_fraction', 'double',
              'The brake law counts as learned (the drum filter takes the pedal force) while '
              'the relative std of its force at the typical pedal is below this (fraction).',
              0.001, 0.5, node=_EST),
    ParamSpec('service_brake.pedal_resolution_fraction', 'double',
              'Resolution of the pedal position (SPN 521: 0.4 %/bit); uniform quantisation '
              'res / sqrt(12) (fraction).', 0.0, 0.1, node=_EST),
    ParamSpec('service_brake.white_fraction', 'double',
              'Fast error of the pedal force law (chamber dynamics, drum spread) as a fraction '
              'of the force: force-balance window noise and the drum filter white force noise.',
              0.0, 1.0, node=_EST),
    ParamSpec('service_brake.white_time_s', 'double',
              'Correlation time of that fast error (s): white PSD = 2 (fraction F)^2 time.',
              0.0, 600.0, node=_EST),
    ParamSpec('service_brake.threshold_std_fraction', 'double',
              'Std of the prior push-out threshold (pedal fraction), a state of the grade '
              'filter learned with the gain.', 0.0001, 0.2, node=_EST),
    # Drum temperature filter: one state per drum group + share errors + a force error.
    ParamSpec('drum.thermal_model', 'string',
              'Thermal process model inside the filter: the paper model (Eq. 9-11) or GSRS.',
              choices=THERMAL_MODELS, node=_EST),
    ParamSpec('drum.initial_temperature_std_c', 'double_array',
              'Initial standard deviation of each drum group temperature (deg C; one per '
              'drums.groups); the initial temperature is the ambient.', 0.1, 500.0,
              length=(1, 8), node=_EST),
    ParamSpec('drum.initial_offset_c', 'double',
              'Initial drum temperature above ambient (deg C).', -20.0, 400.0, node=_EST),
    ParamSpec('drum.mass_std_fraction', 'double',
              'Relative standard deviation of the vehicle mass (fraction).', 0.0, 0.5,
              node=_EST),
    ParamSpec('drum.engine_brake_std_fraction', 'double',
              'Relative standard deviation of the Table 6 engine braking force (fraction; the '
              'paper reports 5.84 % against simulation, 7-9 % against literature).', 0.0, 1.0,
              node=_EST),
    ParamSpec('drum.retarder_std_fraction', 'double',
              'Relative standard deviation of the retarder force (fraction).', 0.0, 1.0,
              node=_EST),
    ParamSpec('drum.resistance_std_fraction', 'double',
              'Relative standard deviation of rolling + air resistance (Eq. 3-5) (fraction).',
              0.0, 1.0, node=_EST),
    ParamSpec('drum.acceleration_std_mps2', 'double',
              'Standard deviation of the acceleration from speed differences (m/s^2).', 0.0,
              5.0, node=_EST),
    ParamSpec('drum.force_error_time_constant_s', 'double',
              'Correlation time of the service-brake force error state (s): grade and mass '
              'errors persist.', 1.0, 36000.0, node=_EST),
    ParamSpec('drum.share_std_fraction', 'double_array',
              "Relative standard deviation of each group's heating: brake force share, heat "
              'capacity and heat fraction (one per drums.groups).', 0.0, 1.0, length=(1, 8),
              node=_EST),
    ParamSpec('drum.bias_drift_per_sqrt_h', 'double',
              'Random walk of the share and cooling-rate errors (fraction per sqrt(hour)).',
              0.0, 1.0, node=_EST),
    ParamSpec('drum.convection_std_fraction', 'double',
              'Relative standard deviation of the cooling rate (Eq. 9-10; radiation, 5-10 % '
              'of the heat per the paper, is not modelled).', 0.0, 1.0, node=_EST),
    ParamSpec('drum.temperature_noise_c_per_sqrt_s', 'double',
              'Unmodelled temperature random walk (deg C per sqrt(s)).', 0.0, 10.0, node=_EST),
    ParamSpec('drum.use_thermocouples', 'bool',
              'Update with drum thermocouples (measurements drum_temperature_c.<name>).',
              node=_EST),
    ParamSpec('drum.thermocouple_std_c', 'double',
              'Standard deviation of one thermocouple reading (deg C).', 0.05, 100.0,
              node=_EST),
    ParamSpec('drum.drum_spread_std_fraction', 'double',
              'Drum-to-drum spread of the rise above ambient (brake factor, mass, airflow); a '
              'thermocouple on one of n drums differs from the group mean by this times '
              'sqrt(1 - 1/n).', 0.0, 1.0, node=_EST),
    ParamSpec('drum.gate_sigma', 'double',
              'A thermocouple reading whose innovation exceeds this many standard deviations '
              'is rejected.', 2.0, 1000.0, node=_EST),
    ParamSpec('drum.require_brake_switch', 'bool',
              'Service brake heat only while the brake switch (SPN 597/1121) or foundation '
              'brake use (SPN 2919) says braking; when neither was received, from the force '
              'balance alone.', node=_EST),
    ParamSpec('drum.offset_common_std_fraction', 'double',
              'Thermocouples on several drums of a group: their offsets are deviations from '
              'the group mean, so they average zero up to this common-mode part (fraction of '
              'the rise above ambient; 0: exactly zero-sum when every drum is measured).',
              0.0, 1.0, node=_EST),
    ParamSpec('thermocouples.topic_pattern', 'string',
              'Topics of test-rig drum thermocouples (sensor_msgs/msg/Temperature), with or '
              'without the leading /: <group> is a drum group, <k> the drum number; they '
              'become measurements drum_temperature_c.<group>_<k>.', node=_EST),
    ParamSpec('thermocouples.subscribe', 'bool',
              'Node: subscribe to the thermocouple topics of thermocouples.topic_pattern '
              '(one per drum of drums.*) and use them as measurements (replay reads them '
              'from the bag unless --no-thermocouples).', node=_EST),
    ParamSpec('input_batch', 'bool',
              "ROS node only: take the vehicle measurements from can_ingest's "
              'vehicle/measurements batch (one ordered stream, one wake-up per batch) instead '
              'of the per-signal vehicle/* topics; drum thermocouple topics are subscribed '
              'either way.', node=_EST),
    # Engine torque as the bus reports it (issue 9): EEC3 friction, ERC1, EEC1 drive torque.
    ParamSpec('engine_torque.use_eec3', 'bool',
              'Use the engine friction EEC3 SPN 514 (x EC1 SPN 544) where received; false: '
              'the friction model engine_torque.friction_nm always.', node=_EST),
    ParamSpec('engine_torque.friction_nm', 'double_array',
              'Engine friction without EEC3: T_f = c0 + c1 u + c2 u^2 (N m), u = engine speed '
              '/ 1000 rpm (FMEP form; calibrate fits it). Used with ERC1 of the engine '
              'retarder (compression brake) and for the drive torque.', -10000.0, 10000.0,
              length=(3, 3), node=_EST),
    ParamSpec('engine_torque.friction_std_fraction', 'double',
              'Relative standard deviation of the friction model (fraction).', 0.0, 1.0,
              node=_EST),
    ParamSpec('engine_torque.reported_std_fraction', 'double',
              'Standard deviation of an ECU torque percentage, SPN 513 or 514 (fraction of '
              'the reference torque SPN 544; 1 % resolution, a few % accuracy).', 0.0, 0.5,
              node=_EST),
    ParamSpec('engine_torque.without_retarder', 'string',
              'Engine braking in fuel cut when no ERC1 of the engine retarder is received: '
              'table6 (the paper model, friction and compression brake together) or friction '
              '(an engine without a compression brake: EEC3 or the friction model alone).',
              choices=('table6', 'friction'), node=_EST),
    ParamSpec('engine_torque.add_parasitic_losses', 'bool',
              'Add EEC3 SPN 2978 (accessory parasitic losses) to SPN 514 friction: true for '
              'ECUs (and the simulator) that report the accessories apart; false where SPN 514 '
              'already includes them (its J1939-71 definition).', node=_EST),
    # Thermocouple lag (issue 9 part 4): a drum thermocouple reads T - tau dT/dt.
    ParamSpec('drum.thermocouple_lag_s', 'double',
              "Time constant tau of a drum thermocouple's first-order lag (s): the filter "
              'compares a reading with T_d - tau dT_d/dt of its model; 0 = no lag.', 0.0, 60.0,
              node=_EST),
    ParamSpec('drum.model_force_std_fraction', 'double',
              "The uncalibrated model's own persistent error of the service-brake force, as a "
              'fraction of it (heat share into the drums, brake distribution, road-load law): '
              "part of the force error's std that a known grade (grade.profile.*) does not "
              'shrink; 0 = off.', 0.0, 1.0, node=_EST),
    # Issue 9: drum state that survives restarts (estimation/drum_state_file.py), the prior.
    ParamSpec('drum_state.file', 'string',
              'Drum state file (JSON: the drum filter state by name, model, VIN, stamp): read '
              'at start and propagated over the time off; the node writes it every '
              'drum_state.period_s and at shutdown. Empty: off.', node=_EST),
    ParamSpec('drum_state.period_s', 'double',
              'Node: write the drum state file this often (s, steady clock; 0: at shutdown '
              'only).', 0.0, 86400.0, node=_EST),
    ParamSpec('drum_state.max_age_s', 'double',
              'A drum state older than this at the first measurement is refused and the prior '
              'used (s of measurement time).', 0.0, 30.0 * 86400.0, node=_EST),
    ParamSpec('drum_state.warm_prior_offset_c', 'double',
              'No usable state and the truck moving at the start: initial drum temperature '
              'above ambient (deg C).', -20.0, 400.0, node=_EST),
    ParamSpec('drum_state.warm_prior_std_c', 'double',
              'No usable state and the truck moving at the start: initial std of each drum '
              'group temperature (deg C).', 0.1, 500.0, node=_EST),
    ParamSpec('drum_state.cold_max_speed_mps', 'double',
              'A first speed sample at most this fast is a cold start (parked: ambient + '
              'drum.initial_offset_c, std drum.initial_temperature_std_c), faster the warm '
              'prior (m/s).', 0.0, 50.0, node=_EST),
)

#: Plausibility rows (``plausibility.<name>: [minimum, maximum, max_rate]``, the measurement's
#: SI unit; max_rate per second, 0 = none): :mod:`brake_monitor.estimation.plausibility`.
PLAUSIBILITY_SIGNALS = (
    ('wheel_speed_mps', 'wheel speed, SPN 84 (m/s; rate: acceleration m/s^2)'),
    ('nav_speed_mps', 'navigation speed, SPN 517 (m/s; rate: acceleration m/s^2)'),
    ('tacho_speed_mps', 'tachograph speed, SPN 1624 (m/s; rate: acceleration m/s^2)'),
    ('engine_speed_rad_s', 'engine speed, SPN 190 (rad/s)'),
    ('driver_demand_torque_fraction', 'driver demand torque, SPN 512 (fraction)'),
    ('actual_engine_torque_fraction', 'actual engine torque, SPN 513 (fraction)'),
    ('nominal_friction_torque_fraction', 'nominal friction torque, EEC3 SPN 514 (fraction)'),
    ('engine_parasitic_loss_fraction', 'estimated engine parasitic losses, EEC3 SPN 2978 '
     '(fraction)'),
    ('engine_reference_torque_nm', 'engine reference torque, SPN 544 (N m)'),
    ('retarder_torque_fraction', 'retarder torque, SPN 520 (fraction)'),
    ('retarder_reference_torque_nm', 'retarder reference torque, SPN 556 (N m)'),
    ('selected_gear', 'selected gear, SPN 524'),
    ('current_gear', 'current gear, SPN 523'),
    ('gear_ratio', 'actual gear ratio, SPN 526'),
    ('brake_switch', 'brake switch, SPN 597 (0/1)'),
    ('ebs_brake_switch', 'EBS brake switch, SPN 1121 (0/1)'),
    ('brake_pedal_fraction', 'brake pedal position, SPN 521 (fraction)'),
    ('foundation_brake_in_use', 'foundation brake use, SPN 2919 (0/1)'),
    ('brake_temperature_warning', 'brake temperature warning, SPN 3839 (0/1)'),
    ('parking_brake', 'parking brake switch, SPN 70 (0/1)'),
    ('clutch_switch', 'clutch switch, SPN 598 (0/1)'),
    ('latitude_deg', 'latitude, SPN 584 (deg)'),
    ('longitude_deg', 'longitude, SPN 585 (deg)'),
    ('altitude_m', 'altitude, SPN 580 (m)'),
    ('pitch_rad', 'pitch, SPN 583 (rad; grade = tan(pitch))'),
    ('compass_bearing_rad', 'compass bearing, SPN 165 (rad)'),
    ('ambient_temperature_c', 'ambient air temperature, SPN 171 (deg C)'),
    ('barometric_pressure_pa', 'barometric pressure, SPN 108 (Pa)'),
    ('gross_combination_weight_kg', 'gross combination weight, SPN 1760 (kg; maximum also '
     'capped at plausibility.mass_max_factor x vehicle.mass_kg)'),
    ('powered_vehicle_weight_kg', 'powered vehicle weight, SPN 1585 (kg; maximum also capped '
     'at plausibility.mass_max_factor x vehicle.mass_kg)'),
    ('total_distance_m', 'total vehicle distance, SPN 917 (m)'),
    ('tire_temperature_c', 'tire temperature, SPN 242 (deg C)'),
    ('drum_temperature_c', 'every drum thermocouple drum_temperature_c.<name> (deg C; rate: '
     'K/s)'),
)
_PLAUSIBILITY = _specs(
    *(ParamSpec(f'plausibility.{name}', 'double_array',
                f'Plausible [minimum, maximum, max_rate] of {what}: a value outside, or '
                'changing faster than max_rate per second since the last accepted one '
                '(0: no limit), is dropped and counted.', -1e12, 1e12, length=(3, 3),
                node=_EST)
      for name, what in PLAUSIBILITY_SIGNALS),
    ParamSpec('plausibility.mass_max_factor', 'double',
              'A weight (SPN 1760, 1585) above this times vehicle.mass_kg is dropped.',
              1.0, 10.0, node=_EST),
    ParamSpec('plausibility.brake_switch_sigma', 'double',
              'The brake switches disagree with the energy balance when they say off while it '
              'requires a service-brake force (Eq. 2, 6, 13): its excess over this many '
              'standard deviations of its error is the evidence, integrated over time.',
              0.0, 100.0, node=_EST),
    ParamSpec('plausibility.brake_switch_sigma_s', 'double',
              'When the evidence (a one-sided CUSUM, sigma x s) reaches this, the brake '
              'switches are distrusted: the service-brake heat follows the energy balance '
              'until a switch says on again.', 0.1, 10000.0, node=_EST),
)

_ADV = 'advisor'
_ADVISOR = _specs(
    ParamSpec('thermal_model', 'string',
              "Thermal model of the predictions (as the estimator's drum.thermal_model).",
              choices=THERMAL_MODELS, node=_ADV),
    ParamSpec('horizon_s', 'double',
              'Predicted drum temperature this far ahead at the current grade and speed (s).',
              1.0, 7200.0, node=_ADV),
    ParamSpec('max_distance_m', 'double',
              'Safe distances beyond this are reported as unlimited (m).', 100.0, 1.0e7,
              node=_ADV),
    ParamSpec('min_speed_mps', 'double',
              'Below this speed no gear is recommended and the safe distance is not computed '
              '(m/s).', 0.1, 20.0, node=_ADV),
    ParamSpec('confidence_sigma', 'double',
              'The conservative safe distance starts from the drum temperature plus this many '
              'standard deviations.', 0.0, 5.0, node=_ADV),
    ParamSpec('gear.rpm_margin', 'double',
              'A newly recommended gear keeps its engine speed this far inside '
              '[vehicle.engine_idle_rpm, vehicle.engine_max_rpm] (rpm).', 0.0, 500.0,
              node=_ADV),
    ParamSpec('gear.hysteresis_fraction', 'double',
              'The recommendation changes only for a gear with this much more engine braking '
              'force, or when the engine speed of the current one leaves the range.', 0.0,
              1.0, node=_ADV),
    ParamSpec('frame_id', 'string', 'frame_id of the advice messages (REP 105).', node=_ADV),
    ParamSpec('diagnostics.period_s', 'double', 'Period of /diagnostics (s, node clock).',
              0.1, 60.0, node=_ADV),
    ParamSpec('diagnostics.stale_s', 'double',
              'Diagnostics report STALE when no estimate arrived for this long (s).', 0.1,
              600.0, node=_ADV),
    ParamSpec('hardware_id', 'string', 'hardware_id in /diagnostics (the vehicle).',
              node=_ADV),
    ParamSpec('warning_temperature_c', 'double',
              'Drum temperature the driver is warned of (deg C, below '
              'drums.fade_temperature_c): WARN when the hottest group is predicted to reach '
              'it within the horizon; the maximum safe speed keeps below it.', 50.0, 1000.0,
              node=_ADV),
    ParamSpec('status.hold_s', 'double',
              'A lower status level is reported only after the state has been lower for this '
              'long (s, estimate time); a higher one at once.', 0.0, 600.0, node=_ADV),
    ParamSpec('status.hysteresis_c', 'double',
              'WARN (ERROR) for a predicted temperature clears only when the prediction is this '
              'far below the warning (fade) temperature (K).', 0.0, 100.0, node=_ADV),
    ParamSpec('status.check_period_s', 'double',
              'The node checks for a stale estimate this often and publishes /diagnostics at '
              'once when the level changes (s, node clock).', 0.01, 10.0, node=_ADV),
    ParamSpec('status.no_speed_s', 'double',
              'ERROR (no speed) when no estimate has arrived this long after the node started '
              '(s, node clock); STALE before.', 0.1, 3600.0, node=_ADV),
    ParamSpec('gear.hold_s', 'double',
              'Gear advice changes at most once in this time (s) unless the status worsens '
              '(a followed advice becomes "no change" at once).', 0.0, 600.0, node=_ADV),
    ParamSpec('gear.speak_force_fraction', 'double',
              'Gear advice is given on a descent when the service brakes would carry more '
              'than this fraction of the weight m g at the current speed and gear.', 0.0,
              0.2, node=_ADV),
    ParamSpec('gear.quiet_force_fraction', 'double',
              'Once given, gear advice stops when that service-brake share falls below this '
              'fraction of m g (force hysteresis; at most gear.speak_force_fraction).', 0.0,
              0.2, node=_ADV),
    ParamSpec('gearbox.tolerance_fraction', 'double',
              'The learned overall ratio of a gear (engine speed SPN 190 over wheel speed '
              'SPN 84) disagrees with vehicle.gear_ratios x final_drive_ratio beyond this '
              'relative difference: WARN, advice from the observed ratios.', 0.001, 1.0,
              node=_ADV),
    ParamSpec('gearbox.min_samples', 'integer',
              'Samples (estimates in the gear, moving) before a gear counts as learned.', 1,
              100000, node=_ADV),
    ParamSpec('gearbox.min_speed_mps', 'double',
              'Gear ratios are learned only above this speed (m/s).', 0.5, 30.0, node=_ADV),
    ParamSpec('max_speed.ceiling_mps', 'double',
              'Highest speed the maximum safe speed is searched up to (m/s; the legal or '
              'governed top speed of the truck).', 1.0, 60.0, node=_ADV),
    ParamSpec('max_speed.step_mps', 'double',
              'Speed grid of the maximum safe speed search (m/s).', 0.05, 5.0, node=_ADV),
    ParamSpec('grade_sigma', 'double',
              'The status and the gear advice judge the engaged gear on the grade this many '
              'standard deviations towards level, so that grade noise on a level road does '
              'not speak (the displayed predictions use the estimate itself).', 0.0, 5.0,
              node=_ADV),
    # look-ahead on a known road (advice/lookahead.py)
    ParamSpec('lookahead.road_profile_file', 'string',
              'Road profile for the look-ahead: a CSV (chainage_m, elevation_m, optional '
              'lat, lon, section) or GPX track with elevations; a bare name is looked up in '
              "the package's config/roads/ (g4218.csv); '' = none (current grade held).",
              node=_ADV),
    ParamSpec('lookahead.step_m', 'double',
              'Step of the prediction along the road ahead (m).', 1.0, 1000.0, node=_ADV),
    ParamSpec('lookahead.period_s', 'double',
              'The look-ahead is recomputed every this much estimate time (s).', 0.0, 600.0,
              node=_ADV),
    ParamSpec('lookahead.bottom_rise_m', 'double',
              'The descent ends where the road climbs this much above its lowest point so far '
              '(m).', 0.0, 1000.0, node=_ADV),
    ParamSpec('lookahead.min_speed_kmh', 'double',
              'Lowest speed of the safe-speed search (km/h).', 5.0, 100.0, node=_ADV),
    ParamSpec('lookahead.speed_step_kmh', 'double',
              'Speed step of the safe-speed search (km/h).', 0.5, 20.0, node=_ADV),
    ParamSpec('lookahead.gnss_sigma_m', 'double',
              'Standard deviation of a GNSS position for map matching (m).', 0.1, 100.0,
              node=_ADV),
    ParamSpec('lookahead.odometry_error_fraction', 'double',
              'Odometry error per metre travelled between fixes (fraction).', 0.0, 0.5,
              node=_ADV),
    ParamSpec('lookahead.max_offset_m', 'double',
              'A GNSS fix farther than this from the road profile is refused (m).', 1.0,
              1000.0, node=_ADV),
    ParamSpec('lookahead.search_m', 'double',
              'Map matching looks for the truck this far (plus 3 sigma) around the chainage '
              'odometry predicts, so it does not jump to a parallel branch (m).', 1.0, 10000.0,
              node=_ADV),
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
              _J1939_PROP + 'value = raw * scale + offset (SI unit).', -1e6, 1e6, length=(1, 64),
              same_length_as='j1939.proprietary.measurements', node=_J1939_NODE),
    ParamSpec('j1939.proprietary.offset', 'double_array',
              _J1939_PROP + 'offset (SI unit).', -1e9, 1e9, length=(1, 64),
              same_length_as='j1939.proprietary.measurements', node=_J1939_NODE),
    ParamSpec('j1939.proprietary.minimum', 'double_array',
              _J1939_PROP + 'smallest valid value; lower values are never emitted.',
              -1e12, 1e12, length=(1, 64), same_length_as='j1939.proprietary.measurements',
              node=_J1939_NODE),
    ParamSpec('j1939.proprietary.maximum', 'double_array',
              _J1939_PROP + 'largest valid value; higher values are never emitted.',
              -1e12, 1e12, length=(1, 64), same_length_as='j1939.proprietary.measurements',
              node=_J1939_NODE),
    ParamSpec('j1939.proprietary.encoding', 'string_array',
              _J1939_PROP + 'j1939 (unsigned, J1939-71 not-available/error codes; 2, 4, 8, '
              "16 or 32 bits), unsigned (no codes) or signed (two's complement, no codes).",
              choices=('j1939', 'unsigned', 'signed'), length=(1, 64),
              same_length_as='j1939.proprietary.measurements', node=_J1939_NODE),
)

SCHEMA = {}
for _group in (_VEHICLE, _DRUMS, _ROAD, _CAN_INGEST, _PHYSICS, _J1939):
    SCHEMA.update(_group)
for _group in (_ESTIMATOR, _PLAUSIBILITY, _ADVISOR):  # estimator and advisor nodes
    SCHEMA.update(_group)


def specs_for_node(node: str) -> list[ParamSpec]:
    """Return the specs a node declares: the shared ones and its own."""
    return [s for (n, _), s in SCHEMA.items() if n in (SHARED, node)]
