# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Measurement <-> ROS message conversions: every topic both ways, stamps, units, gaps."""

import math

from brake_monitor.measurement import Measurement, measurement_names
from brake_monitor.ros_messages import conversions as cv
import pytest

T = 1_700_000_123.456789


def _round_trip(measurements, builder=None):
    builder = builder or cv.MessageBuilder(engine_reference_nm=2400.0,
                                           retarder_reference_nm=3000.0)
    out = []
    for topic, msg in builder.build(measurements):
        out += cv.measurements_from_msg(topic, msg)
    return out


# One value per standard measurement name (SI), within each SPN's range.
VALUES = {
    'wheel_speed_mps': 16.5, 'nav_speed_mps': 16.4, 'tacho_speed_mps': 16.6,
    'engine_speed_rad_s': 157.0, 'driver_demand_torque_fraction': 0.05,
    'actual_engine_torque_fraction': -0.2, 'retarder_torque_fraction': -0.4,
    'selected_gear': 10.0, 'current_gear': -1.0, 'gear_ratio': 1.618, 'brake_switch': 1.0,
    'ebs_brake_switch': 0.0, 'brake_pedal_fraction': 0.2, 'foundation_brake_in_use': 1.0,
    'brake_temperature_warning': 0.0, 'parking_brake': 0.0, 'clutch_switch': 1.0,
    'latitude_deg': 34.2567891, 'longitude_deg': -108.9412345, 'altitude_m': 1200.5,
    'pitch_rad': math.radians(-3.0), 'compass_bearing_rad': math.radians(271.0),
    'ambient_temperature_c': -12.25, 'barometric_pressure_pa': 90500.0,
    'gross_combination_weight_kg': 49000.0, 'powered_vehicle_weight_kg': 18000.0,
    'total_distance_m': 123455.0, 'tire_temperature_c': 55.0,
    'engine_reference_torque_nm': 2400.0, 'retarder_reference_torque_nm': 3000.0,
    'nominal_friction_torque_fraction': 0.05, 'engine_parasitic_loss_fraction': 0.02,
}


def test_every_contract_name_has_a_topic_and_a_test_value():
    # docs/architecture.md "Measurements": every standard name is published somewhere.
    for name in measurement_names():
        assert cv.topic_for(name) is not None, name
        assert name in VALUES, name
    assert cv.topic_for('drum_temperature_c.drive') == 'vehicle/drum_temperature/drive'
    assert all(not t.startswith('/') for t in cv.topic_types(['drive']))  # relative names


def test_round_trip_every_measurement_one_frame_at_a_time():
    position = [Measurement(T, n, VALUES[n], 28) for n in ('latitude_deg', 'longitude_deg')]
    for name, value in VALUES.items():
        m = Measurement(T, name, value, 0)
        # a fix needs latitude and longitude together (both from VP, PGN 65267)
        extra = [p for p in position if p.name != name] if name in (
            'latitude_deg', 'longitude_deg', 'altitude_m') else []
        back = [b for b in _round_trip([m] + extra) if b.name == name]
        assert len(back) == 1, name
        assert back[0].value == pytest.approx(value, rel=1e-6, abs=1e-9), name
        assert back[0].timestamp == pytest.approx(T, abs=1e-9), name
        assert back[0].source_address is None


def test_round_trip_a_whole_frame_group_keeps_values_and_no_extras():
    # EEC1 carries SPN 190, 512, 513 in one frame: one JointState with three joints.
    ms = [Measurement(T, 'engine_speed_rad_s', 157.0, 0),
          Measurement(T, 'actual_engine_torque_fraction', -0.2, 0),
          Measurement(T, 'driver_demand_torque_fraction', 0.05, 0)]
    built = cv.MessageBuilder(engine_reference_nm=2400.0).build(ms)
    assert [t for t, _ in built] == ['vehicle/engine']
    msg = built[0][1]
    assert list(msg.name) == list(cv.ENGINE_JOINTS)
    assert msg.velocity[0] == 157.0
    assert msg.effort[0] == pytest.approx(-480.0)  # -20 % of 2400 N m (SPN 513 x SPN 544)
    assert msg.effort[1] == pytest.approx(120.0)
    back = {b.name: b.value for b in cv.measurements_from_msg('vehicle/engine', msg)}
    assert back == pytest.approx({'engine_speed_rad_s': 157.0,
                                  'actual_engine_torque_fraction': -0.2,
                                  'driver_demand_torque_fraction': 0.05,
                                  'engine_reference_torque_nm': 2400.0})


def test_torque_waits_for_a_reference_and_learns_it_from_the_bus():
    b = cv.MessageBuilder()  # no fallback references
    (topic, msg), = b.build([Measurement(T, 'actual_engine_torque_fraction', -0.2, 0),
                             Measurement(T, 'engine_speed_rad_s', 100.0, 0)])
    assert math.isnan(msg.effort[0]) and msg.velocity[0] == 100.0
    assert b.build([Measurement(T, 'retarder_torque_fraction', -0.4, 15)]) == []
    b.build([Measurement(T + 1, 'engine_reference_torque_nm', 2000.0, 0)])  # EC1 (BAM)
    (topic, msg), = b.build([Measurement(T + 2, 'actual_engine_torque_fraction', -0.5, 0)])
    assert msg.effort[0] == pytest.approx(-1000.0)
    assert math.isnan(msg.velocity[0])
    back = cv.measurements_from_msg(topic, msg)
    assert 'engine_speed_rad_s' not in {m.name for m in back}  # NaN slot skipped


def test_joy_slots_not_in_the_frame_are_unknown():
    (topic, msg), = cv.MessageBuilder().build([Measurement(T, 'brake_switch', 1.0, 0)])
    assert topic == 'vehicle/brake'
    assert math.isnan(msg.axes[0])
    assert msg.buttons[0] == 1 and all(b == cv.UNKNOWN_BUTTON for b in msg.buttons[1:])
    assert [m.name for m in cv.measurements_from_msg(topic, msg)] == ['brake_switch']


def test_fix_needs_position_and_uses_fresh_altitude_only():
    b = cv.MessageBuilder(fix_frame_id='gnss')
    assert b.build([Measurement(T, 'altitude_m', 900.0, 28)]) == []  # no position yet
    (topic, fix), = b.build([Measurement(T + 1, 'latitude_deg', 34.5, 28),
                             Measurement(T + 1, 'longitude_deg', 108.9, 28)])
    assert fix.header.frame_id == 'gnss'
    assert fix.altitude == 900.0  # the VDS altitude of 1 s before
    assert fix.status.status == fix.status.STATUS_FIX
    assert fix.position_covariance_type == fix.COVARIANCE_TYPE_UNKNOWN
    later = T + 1 + cv.FIX_MAX_AGE_S + 0.5
    (topic, fix), = b.build([Measurement(later, 'latitude_deg', 34.6, 28),
                             Measurement(later, 'longitude_deg', 108.8, 28)])
    assert math.isnan(fix.altitude)  # the altitude is too old to be put into the fix
    assert b.build([Measurement(later + cv.FIX_MAX_AGE_S + 1, 'altitude_m', 950.0, 28)]) == []


def test_attitude_follows_rep_103():
    # J1939 SPN 583 pitch: positive = nose up. REP 103 (x forward, y left, z up): a rotation
    # about y by a positive angle turns the nose down. SPN 165 bearing: clockwise from north;
    # REP 103 yaw: counter-clockwise from east (ENU).
    (topic, msg), = cv.MessageBuilder().build([
        Measurement(T, 'pitch_rad', math.radians(-3.0), 28),
        Measurement(T, 'compass_bearing_rad', 0.0, 28)])
    assert topic == 'vehicle/attitude'
    assert math.isnan(msg.vector.x)  # roll is not on the bus
    assert msg.vector.y == pytest.approx(math.radians(3.0))  # descending: nose down
    assert msg.vector.z == pytest.approx(math.pi / 2)  # heading north = ENU yaw +90 deg


def test_stamps_keep_nanoseconds_and_never_use_now():
    stamp = cv.to_stamp(T)
    # T is a double: ~0.24 us resolution at 1.7e9 s; the stamp keeps what the double holds
    assert stamp.sec == 1_700_000_123
    assert stamp.nanosec == round((T - 1_700_000_123) * 1e9)
    assert abs(stamp.nanosec - 456789000) < 250
    assert cv.from_stamp(stamp) == pytest.approx(T, abs=1e-9)
    assert cv.to_stamp(0.9999999999).sec == 1 and cv.to_stamp(0.9999999999).nanosec == 0
    (_, msg), = cv.MessageBuilder().build([Measurement(T, 'wheel_speed_mps', 1.0, 0)])
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (stamp.sec, stamp.nanosec)


def test_unknown_names_are_counted_not_published():
    b = cv.MessageBuilder()
    assert b.build([Measurement(T, 'no_such_measurement', 1.0, 0)]) == []
    assert b.unpublished == {'no_such_measurement': 1}
    with pytest.raises(KeyError):
        cv.measurements_from_msg('vehicle/nothing', None)


def test_non_finite_values_from_a_topic_are_dropped_and_counted():
    """Issue 8: another node publishes vehicle/gear with inf, a NaN speed, an inf position."""
    from geometry_msgs.msg import TwistStamped
    from sensor_msgs.msg import Joy, NavSatFix
    dropped = {}
    gear = Joy(axes=[math.inf, 10.0, math.nan], buttons=[0])
    assert {m.name: m.value for m in cv.measurements_from_msg('vehicle/gear', gear, dropped)} \
        == {'selected_gear': 10.0, 'clutch_switch': 0.0}
    speed = TwistStamped()
    speed.twist.linear.x = math.nan
    assert cv.measurements_from_msg('vehicle/velocity', speed, dropped) == []
    fix = NavSatFix(latitude=-math.inf, longitude=108.9, altitude=math.nan)
    assert [m.name for m in cv.measurements_from_msg('vehicle/fix', fix, dropped)] == \
        ['longitude_deg']
    assert dropped == {'current_gear': 1, 'wheel_speed_mps': 1, 'latitude_deg': 1}
    assert cv.measurements_from_msg('vehicle/velocity', speed) == []  # no counter: still dropped


@pytest.mark.parametrize('field, value', [
    ('gear', math.inf), ('drum_temperature_c.drive', math.nan),
    ('speed_mps', math.inf), ('mass_kg', -math.inf),
])
def test_estimate_with_non_finite_numbers_is_refused(config, field, value):
    """Issue 8: the advisor node gets a brake/estimate it cannot use: one ValueError, no crash."""
    from brake_monitor.ros_messages import estimate_messages as em
    from helpers.advice_helpers import estimate
    msg = em.estimate_to_joint_state(estimate(config))
    assert em.estimate_from_joint_state(msg).gear == 10
    msg.position[msg.name.index(field)] = value
    with pytest.raises(ValueError, match=f'brake/estimate: {field} is'):
        em.estimate_from_joint_state(msg)


def test_one_key_value_formatter_for_nodes_and_replay(config):
    """The nodes' /diagnostics, the replay's and advice/status format values with one function."""
    from brake_monitor.advice.advisor import Advisor
    from brake_monitor.nodes import diagnostics as node_diagnostics
    from brake_monitor.ros_messages import diagnostic_messages as dm
    from brake_monitor.ros_messages import estimate_messages as em
    from helpers.advice_helpers import estimate
    assert node_diagnostics.format_value is dm.format_value
    assert [dm.format_value(v) for v in (True, False, 1.0 / 3.0, math.nan, None, 7, 'drive')] \
        == ['true', 'false', '0.333333', 'nan', '', '7', 'drive']
    advice = Advisor(config).advise(estimate(config, grade=-0.07))
    values = {kv.key: kv.value for kv in em.status_array(advice).status[0].values}
    assert values['safe_distance_m'] == dm.format_value(advice.safe_distance_m)
    assert values['gearbox_disagrees'] == dm.format_value(advice.gearbox_disagrees)
    node = node_diagnostics.make_status('n', 'truck', 0, 'ok', {'x_m': 2.0 / 3.0, 'b': True})
    assert node_diagnostics.status_values(node) == {'x_m': '0.666667', 'b': 'true'}


def test_safe_distance_and_road_ahead_ranges_are_built_alike(config):
    """advice/safe_distance: range, max_range, variance ((d - d_cons) / sigma)^2, else 0."""
    import dataclasses
    from brake_monitor.advice.advisor import Advisor
    from brake_monitor.ros_messages import estimate_messages as em
    from helpers.advice_helpers import estimate
    from sensor_msgs.msg import Range
    advice = Advisor(config).advise(estimate(config, grade=-0.07))
    msg = em.safe_distance_msg(advice, 'base_link', 5.0e4, 2.0)
    d, cons = advice.safe_distance_m, advice.safe_distance_conservative_m
    assert math.isfinite(d) and cons < d
    assert (msg.range, msg.max_range, msg.min_range) == (pytest.approx(d), 5.0e4, 0.0)
    assert msg.variance == pytest.approx(((d - cons) / 2.0) ** 2)
    assert cv.from_stamp(msg.header.stamp) == pytest.approx(advice.timestamp)
    endless = em.safe_distance_msg(dataclasses.replace(advice, safe_distance_m=math.inf))
    assert endless.range == math.inf and endless.variance == 0.0
    ahead = em.range_msg(msg.header.stamp, 'base_link', 1234.5, 5.0e4)
    assert (ahead.radiation_type, ahead.field_of_view, ahead.variance) == \
        (Range.ULTRASOUND, 0.0, 0.0) == (msg.radiation_type, msg.field_of_view, 0.0)
