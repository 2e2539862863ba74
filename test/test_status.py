# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Diagnostic level policy (advice/status.py): level and message for each node state."""

import dataclasses
import math

from brake_monitor.advice import status
from brake_monitor.advice.advisor import Advisor
from brake_monitor.advice.status import Level
from helpers.advice_helpers import estimate
import pytest

COUNTERS = {'estimates': 12, 'measurements': 340, 'late': 2, 'repeated_altitude': 0}
DRUM_COUNTERS = {'thermocouple_updates': 5}


def test_levels_are_those_of_diagnostic_msgs():
    msg = pytest.importorskip('diagnostic_msgs.msg')
    for level in Level:
        assert bytes([level]) == getattr(msg.DiagnosticStatus, level.name)


@pytest.mark.parametrize('age, level, message', [
    (None, Level.STALE, 'no value received'),
    (2.5, Level.STALE, 'stale: last value 2.5 s ago (timeout 2 s)'),
    (2.0, Level.OK, 'fresh'),
])
def test_stale_check(age, level, message):
    assert status.stale_check(age, 2.0) == (level, message)


def test_estimator_before_the_first_estimate_is_stale_with_counters():
    st = status.estimator_status(None, COUNTERS, DRUM_COUNTERS, 7, None, 2.0)
    assert st == (Level.STALE, 'no value received',
                  {'estimates': 12, 'measurements': 340, 'late_measurements': 2,
                   'reorder_buffer_measurements': 7, 'implausible_dropped': 0,
                   'brake_switch_disagreements': 0})


@pytest.mark.parametrize('changes, level, message', [
    ({}, Level.OK, 'estimating'),
    ({'grade_outage': True}, Level.WARN, 'grade sensors (altitude, pitch) silent'),
    ({'engine_brake_in_range': False}, Level.WARN,
     'engine speed outside Table 6 (1,100-2,200 rpm)'),
    ({'grade_outage': True, 'engine_brake_in_range': False}, Level.WARN,
     'grade sensors (altitude, pitch) silent'),
])
def test_estimator_level_follows_the_estimate(config, changes, level, message):
    st = status.estimator_status(estimate(config, **changes), COUNTERS, DRUM_COUNTERS, 0, 0.1, 2.0)
    assert (st.level, st.message) == (level, message)
    assert st.values['drum_drive_c'] == 90.0 and st.values['drum_drive_std_c'] == 5.0
    assert st.values['gear'] == 10 and st.values['thermocouple_thermocouple_updates'] == 5


def test_a_stale_estimate_stays_stale_whatever_its_state(config):
    e = estimate(config, grade_outage=True, gear=None)
    st = status.estimator_status(e, COUNTERS, DRUM_COUNTERS, 0, 3.0, 2.0)
    assert st.level == Level.STALE and st.message.startswith('stale: last value 3.0 s')
    assert st.values['gear'] == 'unknown' and st.values['grade_outage'] is True


def _advice(config, temps=(80.0, 90.0, 85.0), **changes):
    e = estimate(config, temps=temps)
    return dataclasses.replace(Advisor(config).advise(e), **changes), e


def test_advice_before_the_first_estimate_is_stale():
    assert status.advice_status(None, None, 0, None, 2.0) == (
        Level.STALE, 'no value received', {'advice': 0})


def test_cool_drums_far_from_fade_are_ok(config):
    advice, e = _advice(config, predicted_temperature_c=(100.0, 110.0, 105.0),
                        time_to_fade_s=math.inf, safe_distance_m=math.inf)
    st = status.advice_status(advice, e, 3, 0.1, 2.0)
    assert (st.level, st.message) == (Level.OK, 'drums within limits')
    assert st.values['advice'] == 3 and st.values['drum_max_c'] == 90.0
    assert st.values['drum_predicted_max_c'] == 110.0 and st.values['fade_temperature_c'] == 260.0


def test_the_advice_level_and_reasons_are_reported(config):
    """Fresh: the level and reasons the advisor core gave its advice (advice_level)."""
    advice, e = _advice(config, status_level=int(Level.WARN),
                        status_message='drive drums reach warning 200 degC within 5 min')
    st = status.advice_status(advice, e, 1, 0.1, 2.0)
    assert (st.level, st.message) == (Level.WARN,
                                      'drive drums reach warning 200 degC within 5 min')
    assert {'gear_advice', 'max_safe_speed_mps', 'gsrs_safe_speed_mps',
            'time_to_warning_s'} <= set(st.values)


def test_fade_predicted_within_the_horizon_is_an_error(config):
    """Hot drums on 6 %: the advisor predicts fade within the horizon, ERROR with the reason."""
    advice, e = _advice(config, temps=(230.0, 240.0, 235.0))
    st = status.advice_status(advice, e, 1, 0.1, 2.0)
    assert st.level == Level.ERROR and 'drums reach fade 260 degC within 5 min' in st.message


def test_a_drum_above_fade_now_is_an_error(config):
    advice, e = _advice(config, temps=(100.0, 260.0, 150.0), hottest_group='drive')
    st = status.advice_status(advice, e, 1, 0.1, 2.0)
    assert (st.level, st.message) == (Level.ERROR, 'drive drums 260 degC, above fade 260 degC')


def test_stale_advice_is_stale_even_above_fade(config):
    advice, e = _advice(config, temps=(100.0, 300.0, 150.0))
    assert status.advice_status(advice, e, 1, 5.0, 2.0).level == Level.STALE


@pytest.mark.parametrize('bus_state, error, level, message', [
    ('active', 'old error', Level.OK, 'bus active'),
    ('connecting', '', Level.WARN, 'bus connecting'),
    ('error_passive', 'CRC errors', Level.WARN, 'bus error_passive: CRC errors'),
    ('bus_off', 'bus off', Level.ERROR, 'bus bus_off: bus off'),
    ('disconnected', 'No such device', Level.ERROR, 'bus disconnected: No such device'),
    ('something new', '', Level.WARN, 'bus something new'),
])
def test_live_source_level_follows_the_bus_state(bus_state, error, level, message):
    assert status.source_level(bus_state, error, False, None, 0.1, 2.0) == (level, message)


@pytest.mark.parametrize('bus_state, ended, failure, age, level, message', [
    (None, False, None, 0.1, Level.OK, 'receiving'),
    (None, False, None, None, Level.WARN, 'no frame received yet'),
    ('active', False, None, None, Level.WARN, 'bus active'),
    ('bus_off', False, None, None, Level.ERROR, 'bus bus_off'),
    (None, False, None, 2.5, Level.ERROR, 'no frame for 2.5 s'),
    ('active', False, None, 2.5, Level.ERROR, 'no frame for 2.5 s'),
    (None, True, None, 30.0, Level.OK, 'end of file'),
    (None, True, 'x.mcap: cannot open bag', 0.1, Level.ERROR, 'x.mcap: cannot open bag'),
])
def test_source_level_failure_silence_and_end(bus_state, ended, failure, age, level, message):
    assert status.source_level(bus_state, '', ended, failure, age, 2.0) == (level, message)


# -- issue 8: signals a vehicle never sends, a dead bus, inputs a node dropped -----------------

@pytest.mark.parametrize('age, required, traffic, level, message', [
    (None, False, 59.0, Level.STALE, 'no value received'),  # still learning
    (None, False, 60.0, Level.OK, 'not sent by this vehicle'),
    (None, True, 60.0, Level.ERROR, 'required signal not received in 60.0 s of traffic'),
    (None, True, None, Level.STALE, 'no value received'),  # no traffic at all: no verdict
    (5.0, False, 600.0, Level.STALE, 'stale: last value 5.0 s ago (timeout 2 s)'),  # stopped
    (1.0, True, 600.0, Level.OK, 'fresh'),
])
def test_stale_check_learns_which_signals_the_vehicle_sends(age, required, traffic, level,
                                                            message):
    assert status.stale_check(age, 2.0, required=required, traffic_s=traffic,
                              learning_period_s=60.0) == (level, message)


@pytest.mark.parametrize('bus_state, waiting, level, message', [
    ('connecting', 1.5, Level.WARN, 'bus connecting'),
    ('connecting', 2.5, Level.ERROR, 'no frame in 2.5 s (bus connecting)'),
    ('active', 3.0, Level.ERROR, 'no frame in 3.0 s (bus active)'),
    ('bus_off', 3.0, Level.ERROR, 'bus bus_off'),
])
def test_dead_bus_is_error_after_source_stale_s(bus_state, waiting, level, message):
    assert status.source_level(bus_state, '', False, None, None, 2.0, waiting) == \
        (level, message)


def test_input_drops_warn_when_new_and_are_counted():
    ok = status.Status(Level.OK, 'estimating', {'estimates': 3})
    st = status.with_input_drops(ok, {'current_gear': 2, 'wheel_speed_mps': 1}, 4, True)
    assert st.level == Level.WARN and st.message == 'input dropped: 3 non-finite, 4 refused'
    assert st.values == {'estimates': 3, 'dropped_non_finite': 3, 'dropped_current_gear': 2,
                         'dropped_wheel_speed_mps': 1, 'rejected_inputs': 4}
    assert status.with_input_drops(ok, {'current_gear': 2}, 0, False).level == Level.OK
    warn = status.Status(Level.WARN, 'grade sensors (altitude, pitch) silent', {})
    assert status.with_input_drops(warn, {}, 1, True).message == \
        'grade sensors (altitude, pitch) silent; input dropped: 0 non-finite, 1 refused'
    stale = status.Status(Level.STALE, 'no value received', {})
    assert status.with_input_drops(stale, {'current_gear': 1}, 0, True).level == Level.STALE
