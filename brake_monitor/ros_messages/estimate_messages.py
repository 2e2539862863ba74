# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Estimates and advice <-> standard ROS messages (common_interfaces only), both ways.

The ``estimator`` and ``advisor`` nodes publish with these builders and offline replay writes
the same messages into its MCAP, so both carry identical content; the parsers turn messages
back into numbers (tests, replay comparisons). Every message is stamped with the estimate's
time, the time of the speed measurement it came from. Topics are relative (REP 2003
consumers subscribe with ``qos_profile_sensor_data``):

- ``brake/drum_temperature/<group>``: sensor_msgs/Temperature, deg C, variance = std^2.
- ``brake/estimate``: sensor_msgs/JointState used as a stamped, named vector of float64: every
  field of the Estimate by name (``name[i]``, ``position[i]``; per group ``<field>.<group>``;
  booleans 0/1, unknown NaN). The advisor node rebuilds the exact Estimate from it, so it
  advises on the same numbers as offline replay.
- ``road/grade``: geometry_msgs/PoseWithCovarianceStamped: the truck's place on the road's
  longitudinal profile (frame ``profile_frame_id``): ``position.x`` = distance travelled (m),
  ``position.z`` = altitude (m), orientation = road inclination as a pitch about y (REP 103,
  FLU: pitch = -atan(grade), nose down positive), covariance of z and pitch (rows 2 and 4);
  the components not estimated (x, y, roll, yaw) carry variance :data:`NOT_ESTIMATED`.
  Common interfaces have no stamped scalar with a variance; this is the standard stamped type
  whose fields mean exactly a profile position and inclination with covariance.
- ``advice/drum_temperature_predicted/<group>``: sensor_msgs/Temperature, the temperature
  ``horizon_s`` after the stamp at the current grade and speed, variance = std^2.
- ``advice/safe_distance``: sensor_msgs/Range: distance the hottest group can still go before
  ``drums.fade_temperature_c``; +Inf when it never gets there (REP 117: nothing within
  range), NaN below the advisor's minimum speed; ``max_range`` = ``max_distance_m``,
  variance from the conservative distance.
- ``advice/recommended_gear``: std_msgs/UInt8, the gear advice (1 = lowest): the gear to
  select, 0 = "no change" (issue 10; before, every step carried the strongest braking gear
  and 0 meant "no gear in range"). Common interfaces have no stamped integer: the stamped
  gear advice is in ``advice/status`` (key ``gear_advice``).
- ``advice/safe_distance_conservative``: sensor_msgs/Range, the conservative bound of the safe
  distance (drum temperature and brake power ``+ confidence_sigma`` standard deviations).
- ``advice/max_safe_speed``: geometry_msgs/TwistStamped, ``twist.linear.x`` = the maximum safe
  speed (m/s, forward in ``frame_id``, REP 103) at ``confidence_sigma``: the highest constant
  speed at which the hottest group stays below ``warning_temperature_c`` for the horizon; 0 =
  no speed does. A speed limit is a velocity, so the stamped velocity type carries it; the
  other components are 0.
- ``advice/max_safe_speed_gsrs``: geometry_msgs/TwistStamped, GSRS's weight-specific speed
  for the same grade and horizon (the second opinion; NaN without GSRS coefficients).
- ``advice/status``: diagnostic_msgs/DiagnosticArray stamped with the estimate's time, one
  DiagnosticStatus: the advice's level (OK/WARN/ERROR; STALE is the node's, on
  ``/diagnostics``), its reasons as the message, and key/values with units in the keys:
  ``gear_advice`` (a gear or ``no change``), ``recommended_gear``, ``max_safe_speed_mps``,
  ``max_safe_speed_nominal_mps``, ``gsrs_safe_speed_mps``, ``time_to_warning_s``,
  ``safe_distance_m``, the observed gear ratios. The standard header-carrying type whose
  fields mean a level with reasons.
"""

import dataclasses
import math
from typing import Any, Iterable, Optional, TYPE_CHECKING

from brake_monitor.estimation.estimator import Estimate
from brake_monitor.ros_messages.conversions import from_stamp, to_stamp
from brake_monitor.ros_messages.diagnostic_messages import format_value
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseWithCovarianceStamped, TwistStamped
from sensor_msgs.msg import JointState, Range, Temperature
from std_msgs.msg import UInt8

if TYPE_CHECKING:  # annotations only
    from brake_monitor.advice.advisor import Advice

DRUM_TOPIC = 'brake/drum_temperature/'
ESTIMATE_TOPIC = 'brake/estimate'
GRADE_TOPIC = 'road/grade'
PREDICTED_TOPIC = 'advice/drum_temperature_predicted/'
SAFE_DISTANCE_TOPIC = 'advice/safe_distance'
GEAR_TOPIC = 'advice/recommended_gear'
SAFE_DISTANCE_CONSERVATIVE_TOPIC = 'advice/safe_distance_conservative'
MAX_SPEED_TOPIC = 'advice/max_safe_speed'
GSRS_SPEED_TOPIC = 'advice/max_safe_speed_gsrs'
STATUS_TOPIC = 'advice/status'
#: name of the DiagnosticStatus on advice/status
STATUS_NAME = 'advisor: brake advice'
#: Variance of the pose components road/grade does not estimate (x, y, roll, yaw).
NOT_ESTIMATED = 1.0e9
_Z, _PITCH = 2, 4  # indices in the 6x6 pose covariance (x, y, z, roll, pitch, yaw)


def estimate_topics(group_names: Iterable[str]) -> dict[str, type]:
    """Return ``{topic: msg_type}`` the estimator publishes for ``group_names``."""
    out = {DRUM_TOPIC + g: Temperature for g in group_names}
    out[GRADE_TOPIC] = PoseWithCovarianceStamped
    out[ESTIMATE_TOPIC] = JointState
    return out


def advice_topics(group_names: Iterable[str]) -> dict[str, type]:
    """Return ``{topic: msg_type}`` the advisor publishes for ``group_names``."""
    out = {PREDICTED_TOPIC + g: Temperature for g in group_names}
    out[SAFE_DISTANCE_TOPIC] = Range
    out[GEAR_TOPIC] = UInt8
    out[SAFE_DISTANCE_CONSERVATIVE_TOPIC] = Range
    out[MAX_SPEED_TOPIC] = TwistStamped
    out[GSRS_SPEED_TOPIC] = TwistStamped
    out[STATUS_TOPIC] = DiagnosticArray
    return out


def _temperature(stamp: Any, frame_id: str, temp_c: float, std_c: float) -> Temperature:
    msg = Temperature(temperature=float(temp_c), variance=float(std_c) ** 2)
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    return msg


def grade_msg(estimate: Estimate, frame_id: str = 'road_profile') -> PoseWithCovarianceStamped:
    """Return road/grade (PoseWithCovarianceStamped) of an Estimate."""
    msg = PoseWithCovarianceStamped()
    msg.header.stamp = to_stamp(estimate.timestamp)
    msg.header.frame_id = frame_id
    grade = estimate.grade
    pitch = -math.atan(grade)
    msg.pose.pose.position.x = float(estimate.distance_m)
    altitude = estimate.altitude_m
    known_altitude = altitude is not None and math.isfinite(altitude)
    msg.pose.pose.position.z = float(altitude) if known_altitude else 0.0
    msg.pose.pose.orientation.y = math.sin(pitch / 2.0)
    msg.pose.pose.orientation.w = math.cos(pitch / 2.0)
    cov = [0.0] * 36
    for i in range(6):
        cov[7 * i] = NOT_ESTIMATED
    dpitch = 1.0 / (1.0 + grade * grade)  # d(-pitch)/d(grade)
    cov[7 * _PITCH] = (estimate.grade_std * dpitch) ** 2
    if known_altitude:
        cov[7 * _Z] = estimate.altitude_std_m ** 2
        cross = estimate.altitude_grade_cov
        cov[6 * _Z + _PITCH] = cov[6 * _PITCH + _Z] = -cross * dpitch
    msg.pose.covariance = cov
    return msg


def grade_from_msg(msg: PoseWithCovarianceStamped) -> tuple[float, float, float, float]:
    """Return ``(grade, grade_std, distance_m, altitude_m)`` of a road/grade message."""
    q = msg.pose.pose.orientation
    pitch = 2.0 * math.atan2(q.y, q.w)
    grade = math.tan(-pitch)
    std = math.sqrt(max(msg.pose.covariance[7 * _PITCH], 0.0)) * (1.0 + grade * grade)
    z_var = msg.pose.covariance[7 * _Z]
    altitude = msg.pose.pose.position.z if z_var < NOT_ESTIMATED else math.nan
    return grade, std, msg.pose.pose.position.x, altitude


def estimate_messages(estimate: Estimate, frame_id: str = 'base_link',
                      profile_frame_id: str = 'road_profile') -> list[tuple[str, Any]]:
    """Return ``[(topic, msg)]`` the estimator publishes for one Estimate."""
    stamp = to_stamp(estimate.timestamp)
    out = [(DRUM_TOPIC + g, _temperature(stamp, frame_id, t, s))
           for g, t, s in zip(estimate.group_names, estimate.drum_temperature_c,
                              estimate.drum_temperature_std_c)]
    out.append((GRADE_TOPIC, grade_msg(estimate, profile_frame_id)))
    out.append((ESTIMATE_TOPIC, estimate_to_joint_state(estimate, frame_id)))
    return out


_PER_GROUP = ('drum_temperature_c', 'drum_temperature_std_c', 'drum_power_w')
_BOOL = ('grade_outage', 'drum_initialised', 'ambient_known', 'engine_braking',
         'engine_brake_measured', 'engine_brake_in_range')
_SKIP = ('timestamp', 'group_names')
#: Fields every Estimate has as finite numbers; a brake/estimate with another value is refused.
_FINITE = ('distance_m', 'speed_mps', 'grade', 'grade_std', 'mass_kg') + _PER_GROUP


def estimate_to_joint_state(estimate: Estimate, frame_id: str = 'base_link') -> JointState:
    """Return brake/estimate: the whole Estimate as a JointState (names, float64 positions)."""
    msg = JointState()
    msg.header.stamp = to_stamp(estimate.timestamp)
    msg.header.frame_id = frame_id
    names: list[str] = []
    values: list[float] = []
    for f in dataclasses.fields(Estimate):
        if f.name in _SKIP:
            continue
        value = getattr(estimate, f.name)
        if f.name in _PER_GROUP:
            for g, v in zip(estimate.group_names, value):
                names.append(f'{f.name}.{g}')
                values.append(float(v))
            continue
        names.append(f.name)
        values.append(math.nan if value is None else float(value))
    msg.name = names
    msg.position = values
    return msg


def estimate_from_joint_state(msg: JointState) -> Estimate:
    """
    Return the Estimate carried by a brake/estimate JointState (inverse of the builder).

    Raises KeyError for a missing field, ValueError for a non-finite value where the Estimate
    has a number (:data:`_FINITE`, an infinite gear or brake switch).
    """
    values = dict(zip(msg.name, msg.position))
    groups: list[str] = []
    for name in msg.name:
        if name.startswith(_PER_GROUP[0] + '.'):
            groups.append(name[len(_PER_GROUP[0]) + 1:])
    kwargs: dict[str, Any] = {'timestamp': from_stamp(msg.header.stamp),
                              'group_names': tuple(groups)}
    for f in dataclasses.fields(Estimate):
        name = f.name
        if name in _SKIP:
            continue
        if name in _PER_GROUP:
            kwargs[name] = tuple(_finite(values, f'{name}.{g}') for g in groups)
            continue
        if name not in values:
            raise KeyError(f'brake/estimate has no {name!r}')
        v = _finite(values, name) if name in _FINITE else values[name]
        if math.isinf(v) and name in ('gear', 'braking'):
            raise ValueError(f'brake/estimate: {name} is {v}')
        if name in _BOOL:
            v = bool(v)
        elif name == 'braking':
            v = None if math.isnan(v) else bool(v)
        elif name == 'gear':
            v = None if math.isnan(v) else int(v)
        kwargs[name] = v
    return Estimate(**kwargs)


def _finite(values: dict[str, float], name: str) -> float:
    v = values[name]
    if not math.isfinite(v):
        raise ValueError(f'brake/estimate: {name} is {v}')
    return v


def safe_distance_msg(advice: 'Advice', frame_id: str = 'base_link',
                      max_distance_m: float = 1.0e5, confidence_sigma: float = 2.0) -> Range:
    """Return advice/safe_distance (sensor_msgs/Range) of an Advice."""
    d = advice.safe_distance_m
    cons = advice.safe_distance_conservative_m
    variance = 0.0  # unknown
    if math.isfinite(d) and math.isfinite(cons) and confidence_sigma > 0.0:
        variance = ((d - cons) / confidence_sigma) ** 2
    return range_msg(to_stamp(advice.timestamp), frame_id, d, max_distance_m, variance)


def range_msg(stamp: Any, frame_id: str, distance_m: float, max_distance_m: float,
              variance: float = 0.0) -> Range:
    """
    Return a sensor_msgs/Range of a distance ahead (m); ``variance`` 0 means unknown.

    The advisor's distances (advice/safe_distance, the road-ahead topics) are not a ranger's:
    radiation type and field of view carry no meaning.
    """
    msg = Range()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.radiation_type = Range.ULTRASOUND  # not a ranger: the field has no meaning here
    msg.field_of_view = 0.0
    msg.min_range = 0.0
    msg.max_range = float(max_distance_m)
    msg.range = float(distance_m)
    msg.variance = float(variance)
    return msg


def advice_messages(advice: 'Advice', frame_id: str = 'base_link', max_distance_m: float = 1.0e5,
                    confidence_sigma: float = 2.0,
                    hardware_id: str = 'truck') -> list[tuple[str, Any]]:
    """Return ``[(topic, msg)]`` the advisor publishes for one Advice."""
    stamp = to_stamp(advice.timestamp)
    out = [(PREDICTED_TOPIC + g, _temperature(stamp, frame_id, t, s))
           for g, t, s in zip(advice.group_names, advice.predicted_temperature_c,
                              advice.predicted_std_c)]
    out.append((SAFE_DISTANCE_TOPIC, safe_distance_msg(advice, frame_id, max_distance_m,
                                                       confidence_sigma)))
    out.append((GEAR_TOPIC, UInt8(data=int(advice.gear_advice))))
    out.extend(advice_extra_messages(advice, frame_id, max_distance_m, hardware_id))
    return out


def advice_extra_messages(advice: 'Advice', frame_id: str = 'base_link',
                          max_distance_m: float = 1.0e5,
                          hardware_id: str = 'truck') -> list[tuple[str, Any]]:
    """Return the topics of issue 10: conservative distance, maximum safe speeds, status."""
    stamp = to_stamp(advice.timestamp)
    cons = Range(radiation_type=Range.ULTRASOUND, field_of_view=0.0, min_range=0.0,
                 max_range=float(max_distance_m),
                 range=float(advice.safe_distance_conservative_m), variance=0.0)
    cons.header.stamp = stamp
    cons.header.frame_id = frame_id
    return [(SAFE_DISTANCE_CONSERVATIVE_TOPIC, cons),
            (MAX_SPEED_TOPIC, speed_msg(stamp, frame_id, advice.max_safe_speed_mps)),
            (GSRS_SPEED_TOPIC, speed_msg(stamp, frame_id, advice.gsrs_safe_speed_mps)),
            (STATUS_TOPIC, status_array(advice, hardware_id))]


def speed_msg(stamp: Any, frame_id: str, speed_mps: float) -> TwistStamped:
    """Return a TwistStamped with ``twist.linear.x = speed_mps`` (a speed limit, m/s)."""
    msg = TwistStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.twist.linear.x = float(speed_mps)
    return msg


def advice_status_values(advice: 'Advice') -> dict[str, object]:
    """Return the key/values of advice/status (keys with units; gear 0 = ``no change``)."""
    values: dict[str, object] = {
        'gear_advice': advice.gear_advice or 'no change',
        'recommended_gear': advice.recommended_gear or 'none',
        'current_gear': advice.current_gear if advice.current_gear is not None else 'unknown',
        'max_safe_speed_mps': advice.max_safe_speed_mps,
        'max_safe_speed_nominal_mps': advice.max_safe_speed_nominal_mps,
        'max_safe_speed_gear': advice.max_safe_speed_gear or 'none',
        'gsrs_safe_speed_mps': advice.gsrs_safe_speed_mps,
        'time_to_warning_s': advice.time_to_warning_s,
        'time_to_fade_s': advice.time_to_fade_s,
        'safe_distance_m': advice.safe_distance_m,
        'safe_distance_conservative_m': advice.safe_distance_conservative_m,
        'hottest_group': advice.hottest_group,
        'warning_temperature_c': advice.warning_temperature_c,
        'fade_temperature_c': advice.fade_temperature_c,
        'gearbox_disagrees': advice.gearbox_disagrees}
    for gear, ratio in advice.observed_gear_ratios:
        values[f'observed_ratio_gear_{gear}'] = ratio
    return values


def status_array(advice: 'Advice', hardware_id: str = 'truck') -> DiagnosticArray:
    """Return advice/status: the advice's level and reasons, stamped with the estimate's time."""
    st = DiagnosticStatus(level=bytes([int(advice.status_level)]), name=STATUS_NAME,
                          message=advice.status_message, hardware_id=hardware_id or 'truck',
                          values=[KeyValue(key=k, value=format_value(v))
                                  for k, v in advice_status_values(advice).items()])
    array = DiagnosticArray(status=[st])
    array.header.stamp = to_stamp(advice.timestamp)
    return array


def stamp_of(msg: Any) -> Optional[float]:
    """Return the header stamp of a message in seconds (None for unstamped messages)."""
    header = getattr(msg, 'header', None)
    return from_stamp(header.stamp) if header is not None else None
