# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Measurements <-> standard ROS messages (common_interfaces only), both ways.

``can_ingest`` turns the :class:`~brake_monitor.j1939.ingest.Measurement` s of one frame
into messages with :class:`MessageBuilder`; the estimator turns messages back into the same
Measurements with :func:`measurements_from_msg`. The topic layout (README, section topics) is
the table :data:`TOPICS`. Units are SI (REP 103); every message is stamped with the receive
time of the frame its values came from. Values a message slot does not carry are NaN (floats)
or -1 (Joy buttons); the inverse skips them. Messages carry no source address: the inverse
gives ``source_address=None``.
"""

import math
from typing import Any, Iterable, NamedTuple, Optional, Sequence

from brake_monitor.measurement import DRUM_TEMPERATURE_PREFIX, Measurement
from builtin_interfaces.msg import Time
from geometry_msgs.msg import InertiaStamped, TwistStamped, Vector3Stamped
from sensor_msgs.msg import FluidPressure, JointState, Joy, NavSatFix, NavSatStatus, Temperature

NAN = math.nan
UNKNOWN_BUTTON = -1
DRUM_TOPIC_PREFIX = 'vehicle/drum_temperature/'
# A cached latitude/longitude or altitude older than this is not put into vehicle/fix (s);
# VP (PGN 65267) is sent every 5 s, VDS (65256) every 1 s.
FIX_MAX_AGE_S = 10.0


class TopicSpec(NamedTuple):
    """One topic: message type and the measurement names it carries, in slot order."""

    topic: str
    msg_type: type
    names: tuple[str, ...]
    doc: str


# Joint / axis / button layouts (slot order is part of the interface).
ENGINE_JOINTS = ('engine', 'engine_demand', 'engine_reference')
RETARDER_JOINTS = ('retarder', 'retarder_reference')
FRICTION_JOINTS = ('engine_friction', 'engine_parasitic_loss', 'engine_reference')
GEAR_AXES = ('current_gear', 'selected_gear', 'gear_ratio')
GEAR_BUTTONS = ('clutch_switch',)
BRAKE_AXES = ('brake_pedal_fraction',)
BRAKE_BUTTONS = ('brake_switch', 'ebs_brake_switch', 'foundation_brake_in_use',
                 'brake_temperature_warning', 'parking_brake')

TOPICS = {t.topic: t for t in (
    TopicSpec('vehicle/velocity', TwistStamped, ('wheel_speed_mps',),
              'twist.linear.x = wheel-based speed (m/s, SPN 84)'),
    TopicSpec('vehicle/velocity/navigation', TwistStamped, ('nav_speed_mps',),
              'twist.linear.x = navigation-based speed (m/s, SPN 517)'),
    TopicSpec('vehicle/velocity/tachograph', TwistStamped, ('tacho_speed_mps',),
              'twist.linear.x = tachograph speed (m/s, SPN 1624)'),
    TopicSpec('vehicle/fix', NavSatFix, ('latitude_deg', 'longitude_deg', 'altitude_m'),
              'latitude, longitude (deg, SPN 584/585), altitude (m, SPN 580)'),
    TopicSpec('vehicle/attitude', Vector3Stamped, ('pitch_rad', 'compass_bearing_rad'),
              'vector = roll, pitch, yaw (rad, REP 103): y = -SPN 583, z = pi/2 - SPN 165'),
    TopicSpec('vehicle/engine', JointState,
              ('engine_speed_rad_s', 'actual_engine_torque_fraction',
               'driver_demand_torque_fraction', 'engine_reference_torque_nm'),
              'joints engine (velocity rad/s SPN 190, effort N m SPN 513 x 544), '
              'engine_demand (effort N m, SPN 512 x 544), engine_reference (effort N m, 544)'),
    TopicSpec('vehicle/engine/friction', JointState,
              ('nominal_friction_torque_fraction', 'engine_parasitic_loss_fraction'),
              'joints engine_friction (effort N m, EEC3 SPN 514 x 544), engine_parasitic_loss '
              '(effort N m, SPN 2978 x 544), engine_reference (effort N m, 544)'),
    TopicSpec('vehicle/retarder', JointState,
              ('retarder_torque_fraction', 'retarder_reference_torque_nm'),
              'joints retarder (effort N m, SPN 520 x 556, negative = braking), '
              'retarder_reference (effort N m, SPN 556)'),
    TopicSpec('vehicle/gear', Joy, GEAR_AXES + GEAR_BUTTONS,
              'axes current gear (SPN 523), selected gear (524), gear ratio (526); '
              'buttons clutch switch (598)'),
    TopicSpec('vehicle/brake', Joy, BRAKE_AXES + BRAKE_BUTTONS,
              'axes brake pedal 0..1 (SPN 521); buttons brake switch (597), EBS brake switch '
              '(1121), foundation brake in use (2919), brake temperature warning (3839), '
              'parking brake (70)'),
    TopicSpec('vehicle/ambient_temperature', Temperature, ('ambient_temperature_c',),
              'temperature (deg C, SPN 171)'),
    TopicSpec('vehicle/barometric_pressure', FluidPressure, ('barometric_pressure_pa',),
              'fluid_pressure (Pa, SPN 108)'),
    TopicSpec('vehicle/tire_temperature', Temperature, ('tire_temperature_c',),
              'temperature (deg C, SPN 242)'),
    TopicSpec('vehicle/mass/combination', InertiaStamped, ('gross_combination_weight_kg',),
              'inertia.m = gross combination weight (kg, SPN 1760)'),
    TopicSpec('vehicle/mass/powered', InertiaStamped, ('powered_vehicle_weight_kg',),
              'inertia.m = powered vehicle weight (kg, SPN 1585)'),
    TopicSpec('vehicle/odometer', JointState, ('total_distance_m',),
              'joint odometer, position = total vehicle distance (m, SPN 917)'),
)}
_TOPIC_OF = {name: spec.topic for spec in TOPICS.values() for name in spec.names}


def topic_for(name: str) -> Optional[str]:
    """Return the topic that carries measurement ``name`` (None if none does)."""
    if name.startswith(DRUM_TEMPERATURE_PREFIX):
        return DRUM_TOPIC_PREFIX + name[len(DRUM_TEMPERATURE_PREFIX):]
    return _TOPIC_OF.get(name)


def topic_types(drum_names: Iterable[str] = ()) -> dict[str, type]:
    """Return ``{topic: msg_type}`` of every topic, drum topics for ``drum_names`` included."""
    out = {t: spec.msg_type for t, spec in TOPICS.items()}
    for d in drum_names:
        out[DRUM_TOPIC_PREFIX + d] = Temperature
    return out


def to_stamp(t: float) -> Time:
    """Return builtin_interfaces/Time for ``t`` seconds (nanosecond resolution)."""
    sec = math.floor(t)
    nanosec = int(round((t - sec) * 1e9))  # t - sec is exact; t * 1e9 would lose digits
    if nanosec >= 1_000_000_000:
        sec, nanosec = sec + 1, nanosec - 1_000_000_000
    return Time(sec=int(sec), nanosec=nanosec)


def from_stamp(stamp: Time) -> float:
    """Return a builtin_interfaces/Time as float seconds."""
    return stamp.sec + stamp.nanosec * 1e-9


def _finite(x: Optional[float]) -> bool:
    return x is not None and not math.isnan(x)


class MessageBuilder:
    """
    Build the messages for the Measurements of one frame; keep the state some need.

    State: the latest reference torques (SPN 544 / 556, or the fallbacks given here) to turn
    torque fractions into N m, and the latest position and altitude for ``vehicle/fix``.
    """

    def __init__(self, frame_id: str = 'base_link', fix_frame_id: str = 'gnss',
                 engine_reference_nm: Optional[float] = None,
                 retarder_reference_nm: Optional[float] = None) -> None:
        self.frame_id = frame_id
        self.fix_frame_id = fix_frame_id
        self.engine_reference_nm = engine_reference_nm or None
        self.retarder_reference_nm = retarder_reference_nm or None
        self._lat: Optional[tuple[float, float]] = None  # (timestamp, value)
        self._lon: Optional[tuple[float, float]] = None
        self._alt: Optional[tuple[float, float]] = None
        # measurement name -> count of values no topic carries
        self.unpublished: dict[str, int] = {}

    def build(self, measurements: Iterable[Measurement]) -> list[tuple[str, Any]]:
        """Return ``[(topic, msg)]`` for measurements (grouped by timestamp, then topic)."""
        groups: dict[tuple[float, str], dict[str, float]] = {}
        for m in measurements:
            topic = topic_for(m.name)
            if topic is None:
                self.unpublished[m.name] = self.unpublished.get(m.name, 0) + 1
                continue
            groups.setdefault((m.timestamp, topic), {})[m.name] = m.value
        out: list[tuple[str, Any]] = []
        for (ts, topic), values in groups.items():
            msg = self._message(topic, ts, values)
            if msg is not None:
                out.append((topic, msg))
        return out

    def _header(self, msg: Any, ts: float, frame_id: Optional[str] = None) -> Any:
        msg.header.stamp = to_stamp(ts)
        msg.header.frame_id = self.frame_id if frame_id is None else frame_id
        return msg

    def _message(self, topic: str, ts: float, v: dict[str, float]) -> Any:
        if topic.startswith(DRUM_TOPIC_PREFIX) or topic in (
                'vehicle/ambient_temperature', 'vehicle/tire_temperature'):
            (value,) = v.values()
            return self._header(Temperature(temperature=float(value), variance=0.0), ts)
        spec = TOPICS[topic]
        kind = spec.msg_type
        if kind is TwistStamped:
            msg = self._header(TwistStamped(), ts)
            msg.twist.linear.x = float(v[spec.names[0]])
            return msg
        if kind is FluidPressure:
            return self._header(FluidPressure(fluid_pressure=float(v[spec.names[0]]),
                                              variance=0.0), ts)
        if kind is InertiaStamped:
            msg = self._header(InertiaStamped(), ts)
            msg.inertia.m = float(v[spec.names[0]])
            return msg
        if topic == 'vehicle/fix':
            return self._fix(ts, v)
        if topic == 'vehicle/attitude':
            msg = self._header(Vector3Stamped(), ts)
            pitch, bearing = v.get('pitch_rad'), v.get('compass_bearing_rad')
            msg.vector.x = NAN  # roll: not on the bus
            msg.vector.y = -pitch if pitch is not None else NAN
            msg.vector.z = math.pi / 2 - bearing if bearing is not None else NAN
            return msg
        if topic == 'vehicle/engine':
            return self._engine(ts, v)
        if topic == 'vehicle/retarder':
            return self._retarder(ts, v)
        if topic == 'vehicle/engine/friction':
            return self._friction(ts, v)
        if topic == 'vehicle/odometer':
            return self._joints(ts, ('odometer',), position=[float(v['total_distance_m'])])
        if kind is Joy:
            axes_names = GEAR_AXES if topic == 'vehicle/gear' else BRAKE_AXES
            button_names = GEAR_BUTTONS if topic == 'vehicle/gear' else BRAKE_BUTTONS
            msg = self._header(Joy(), ts)
            msg.axes = [float(v[n]) if n in v else NAN for n in axes_names]
            msg.buttons = [int(round(v[n])) if n in v else UNKNOWN_BUTTON
                           for n in button_names]
            return msg
        raise AssertionError(f'no message builder for {topic}')  # pragma: no cover

    def _joints(self, ts: float, names: Sequence[str], position: Optional[list[float]] = None,
                velocity: Optional[list[float]] = None,
                effort: Optional[list[float]] = None) -> JointState:
        n = len(names)
        msg = self._header(JointState(), ts)
        msg.name = list(names)
        msg.position = position or [NAN] * n
        msg.velocity = velocity or [NAN] * n
        msg.effort = effort or [NAN] * n
        return msg

    def _engine(self, ts: float, v: dict[str, float]) -> Optional[JointState]:
        if 'engine_reference_torque_nm' in v:
            self.engine_reference_nm = v['engine_reference_torque_nm']
        ref = self.engine_reference_nm
        speed = v.get('engine_speed_rad_s', NAN)
        actual = v.get('actual_engine_torque_fraction')
        demand = v.get('driver_demand_torque_fraction')
        effort = [actual * ref if actual is not None and ref else NAN,
                  demand * ref if demand is not None and ref else NAN,
                  float(ref) if ref else NAN]
        if not _finite(speed) and not any(_finite(e) for e in effort):
            return None
        return self._joints(ts, ENGINE_JOINTS, velocity=[float(speed), NAN, NAN],
                            effort=effort)

    def _friction(self, ts: float, v: dict[str, float]) -> Optional[JointState]:
        """Return EEC3's friction and parasitic losses (SPN 514, 2978) in N m (x SPN 544)."""
        ref = self.engine_reference_nm
        if not ref:
            return None
        effort = [v[n] * ref if n in v else NAN
                  for n in ('nominal_friction_torque_fraction', 'engine_parasitic_loss_fraction')]
        return self._joints(ts, FRICTION_JOINTS, effort=effort + [float(ref)])

    def _retarder(self, ts: float, v: dict[str, float]) -> Optional[JointState]:
        if 'retarder_reference_torque_nm' in v:
            self.retarder_reference_nm = v['retarder_reference_torque_nm']
        ref = self.retarder_reference_nm
        fraction = v.get('retarder_torque_fraction')
        if not ref:
            return None
        effort = [fraction * ref if fraction is not None else NAN, float(ref)]
        return self._joints(ts, RETARDER_JOINTS, effort=effort)

    def _fix(self, ts: float, v: dict[str, float]) -> Optional[NavSatFix]:
        for name, attr in (('latitude_deg', '_lat'), ('longitude_deg', '_lon'),
                           ('altitude_m', '_alt')):
            if name in v:
                setattr(self, attr, (ts, v[name]))

        def fresh(item: Optional[tuple[float, float]]) -> bool:
            return item is not None and abs(ts - item[0]) <= FIX_MAX_AGE_S
        if not (fresh(self._lat) and fresh(self._lon)):
            return None
        msg = self._header(NavSatFix(), ts, self.fix_frame_id)
        # J1939 VP reports a position only with a fix (else not-available, never a number);
        # it does not say which constellation, nor the accuracy.
        msg.status.status = NavSatStatus.STATUS_FIX
        msg.status.service = 0
        # fresh(): not None
        msg.latitude = float(self._lat[1])  # type: ignore[index]
        msg.longitude = float(self._lon[1])  # type: ignore[index]
        msg.altitude = float(self._alt[1]) if fresh(self._alt) else NAN  # type: ignore[index]
        msg.position_covariance = [0.0] * 9
        msg.position_covariance_type = NavSatFix.COVARIANCE_TYPE_UNKNOWN
        return msg


def _m(ts: float, name: str, value: float) -> Measurement:
    return Measurement(ts, name, value, None)


def measurements_from_msg(topic: str, msg: Any,
                          dropped: Optional[dict[str, int]] = None) -> list[Measurement]:
    """
    Return the Measurements a message of ``topic`` carries (NaN / -1 slots skipped).

    A value that is not finite where the message carries one (an inf anywhere, a NaN speed
    or temperature) is never returned: it is counted in ``dropped`` (name -> count) if given.
    """
    out = []
    for m in _measurements(topic, msg):
        if math.isfinite(m.value):
            out.append(m)
        elif dropped is not None:
            dropped[m.name] = dropped.get(m.name, 0) + 1
    return out


def _measurements(topic: str, msg: Any) -> list[Measurement]:
    spec = TOPICS.get(topic)
    if spec is None and not topic.startswith(DRUM_TOPIC_PREFIX):
        raise KeyError(f'{topic} is not a brake_monitor vehicle topic')
    ts = from_stamp(msg.header.stamp)
    if spec is None:
        return [_m(ts, DRUM_TEMPERATURE_PREFIX + topic[len(DRUM_TOPIC_PREFIX):],
                   msg.temperature)]
    name = spec.names[0]
    kind = spec.msg_type
    if kind is TwistStamped:
        return [_m(ts, name, msg.twist.linear.x)]
    if kind is Temperature:
        return [_m(ts, name, msg.temperature)]
    if kind is FluidPressure:
        return [_m(ts, name, msg.fluid_pressure)]
    if kind is InertiaStamped:
        return [_m(ts, name, msg.inertia.m)]
    out: list[Measurement] = []
    if topic == 'vehicle/fix':
        for n, x in zip(spec.names, (msg.latitude, msg.longitude, msg.altitude)):
            if _finite(x):
                out.append(_m(ts, n, x))
    elif topic == 'vehicle/attitude':
        if _finite(msg.vector.y):
            out.append(_m(ts, 'pitch_rad', -msg.vector.y))
        if _finite(msg.vector.z):
            out.append(_m(ts, 'compass_bearing_rad', (math.pi / 2 - msg.vector.z)
                          % (2 * math.pi)))
    elif kind is JointState:
        out = _from_joints(ts, msg)
    elif kind is Joy:
        axes = GEAR_AXES if topic == 'vehicle/gear' else BRAKE_AXES
        buttons = GEAR_BUTTONS if topic == 'vehicle/gear' else BRAKE_BUTTONS
        out = [_m(ts, n, float(x)) for n, x in zip(axes, msg.axes) if _finite(x)]
        out += [_m(ts, n, float(b)) for n, b in zip(buttons, msg.buttons)
                if b != UNKNOWN_BUTTON]
    return out


def _from_joints(ts: float, msg: JointState) -> list[Measurement]:
    joints = {n: i for i, n in enumerate(msg.name)}

    def get(field: str, joint: str) -> float:
        i = joints.get(joint)
        values = getattr(msg, field)
        return values[i] if i is not None and i < len(values) else NAN
    out: list[Measurement] = []
    if 'odometer' in joints:
        x = get('position', 'odometer')
        return [_m(ts, 'total_distance_m', x)] if _finite(x) else []
    for joint, speed, torque, ref_joint, ref_name in (
            ('engine', 'engine_speed_rad_s', 'actual_engine_torque_fraction',
             'engine_reference', 'engine_reference_torque_nm'),
            ('engine_demand', None, 'driver_demand_torque_fraction',
             'engine_reference', None),
            ('retarder', None, 'retarder_torque_fraction', 'retarder_reference',
             'retarder_reference_torque_nm'),
            ('engine_friction', None, 'nominal_friction_torque_fraction', 'engine_reference',
             None),
            ('engine_parasitic_loss', None, 'engine_parasitic_loss_fraction',
             'engine_reference', None)):
        if joint not in joints:
            continue
        ref = get('effort', ref_joint)
        if speed and _finite(get('velocity', joint)):
            out.append(_m(ts, speed, get('velocity', joint)))
        effort = get('effort', joint)
        if _finite(effort) and _finite(ref) and ref:
            out.append(_m(ts, torque, effort / ref))
        if ref_name and _finite(ref):
            out.append(_m(ts, ref_name, ref))
    return out
