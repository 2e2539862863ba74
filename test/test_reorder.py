# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""ReorderBuffer: measurements of several topics back in time order, wall time as an argument."""

import random

from brake_monitor.estimation.reorder import BURST_GAP_S, IDLE_FLUSH_S, JITTER_S, \
    ReorderBuffer, SILENT_WALL_S, TopicClock
from brake_monitor.measurement import Measurement
import pytest

WINDOW = 0.5


def meas(t, name='wheel_speed_mps'):
    """Return a Measurement at time ``t``."""
    return Measurement(t, name, 1.0, 0)


def stamps(measurements):
    """Return the timestamps of ``measurements``."""
    return [m.timestamp for m in measurements]


def push_series(buf, topic, times, now, name='wheel_speed_mps'):
    """Push one message per time of ``times`` on ``topic``, all at wall time ``now``."""
    for t in times:
        buf.push(topic, [meas(t, name)], now)


def test_one_ordered_stream_waits_for_nothing():
    """All inputs from one ordered stream (can_ingest's batch): released as they come."""
    buf = ReorderBuffer(WINDOW)
    batch = [meas(0.0), meas(0.0, 'engine_speed_rad_s'), meas(0.0014, 'altitude_m'),
             meas(0.01)]
    buf.push('vehicle/measurements', batch, now=5.0, ordered=True)
    assert buf.pop_ready(5.0) == batch
    buf.push('vehicle/measurements', [meas(0.02), meas(0.03)], now=5.01, ordered=True)
    assert stamps(buf.pop_ready(5.01)) == [0.02, 0.03] and len(buf) == 0


def test_an_ordered_stream_is_complete_up_to_its_watermark():
    """A batch stamped with its last frame's time: nothing older can come on that stream."""
    buf = ReorderBuffer(WINDOW)
    buf.push('vehicle/measurements', [meas(1.0)], now=5.0, ordered=True, watermark=1.004)
    assert buf.release_point(5.0) == pytest.approx(1.004)
    buf.push('vehicle/drum_temperature/steer', [meas(0.5, 'drum_temperature_c.steer')], 5.0)
    buf.push('vehicle/drum_temperature/steer', [meas(1.5, 'drum_temperature_c.steer')], 5.0)
    buf.push('vehicle/measurements', [], now=5.01, ordered=True, watermark=1.014)
    assert buf.release_point(5.01) == pytest.approx(1.014)  # the thermocouple is due at 2.5


def test_the_period_is_measured_between_bursts():
    """vehicle/fix: VP and VDS 1.4 ms apart twice a second is a 0.5 s period, bursty."""
    clock = TopicClock()
    for burst in range(4):
        clock.update(0.5 * burst)
        clock.update(0.5 * burst + 0.0014)
    assert clock.bursty
    assert clock.period == pytest.approx(0.5 - 0.0014)
    # within BURST_GAP_S of stream time after the burst, a second message may still come
    assert clock.bound(1.5014 + BURST_GAP_S / 2) == pytest.approx(1.5014)
    assert clock.bound(1.6) == pytest.approx(1.5014 + 0.4986 - JITTER_S)


def test_periodic_topics_hold_until_their_next_period():
    buf = ReorderBuffer(WINDOW)
    push_series(buf, 'speed', [0.0, 0.1, 0.2], now=10.0)  # 10 Hz
    push_series(buf, 'pitch', [0.05, 0.25, 0.45], now=10.0, name='pitch_rad')  # 5 Hz
    # speed's next stamp is not due before 0.3 - jitter margin; pitch's before 0.65
    assert buf.release_point(10.0) == pytest.approx(0.2 + 0.1 - min(JITTER_S, 0.1 / 4))
    assert stamps(buf.pop_ready(10.0)) == [0.0, 0.05, 0.1, 0.2, 0.25]
    assert stamps(buf.pop_all()) == [0.45]


def test_out_of_order_across_topics_is_sorted():
    buf = ReorderBuffer(WINDOW)
    push_series(buf, 'speed', [1.0, 1.1], now=10.0, name='wheel_speed_mps')
    push_series(buf, 'pitch', [0.95, 1.05], now=10.0, name='pitch_rad')  # older, later
    push_series(buf, 'speed', [1.2, 1.3, 1.4, 1.5, 1.6, 1.7], now=10.0)
    push_series(buf, 'pitch', [1.15, 1.25, 1.35, 1.45, 1.55, 1.65], now=10.0, name='pitch_rad')
    out = buf.pop_ready(10.0)
    assert stamps(out) == sorted(stamps(out)) and max(stamps(out)) == pytest.approx(1.7)
    assert len(out) == 16 and len(buf) == 0


def test_equal_stamps_leave_in_arrival_order():
    buf = ReorderBuffer(WINDOW)
    first, second = Measurement(1.0, 'a', 1.0, 0), Measurement(1.0, 'b', 2.0, 0)
    buf.push('x', [first], 0.0)
    buf.push('y', [second], 0.0)
    assert buf.pop_all() == [first, second]


def _live(topics, until_s, delay_s=0.0005):
    """Return ``[(wall, topic, stamp)]`` of periodic topics sent live (wall = stamp + delay)."""
    events = []
    for topic, (period, offsets) in topics.items():
        k = 0
        while k * period <= until_s:
            events += [(k * period + o + delay_s, topic, k * period + o) for o in offsets]
            k += 1
    return sorted(events)


def test_a_bursty_topic_does_not_hold_live_steps():
    """
    The issue 11 case: vehicle/fix (VP + VDS, 1.4 ms apart, twice a second) held steps.

    Live (every message arrives 0.5 ms after its stamp), once every topic has shown its
    period (the first second: a topic heard once holds at its stamp until it is overdue), no
    speed sample waits longer than the fastest topic's period (EEC1, 20 ms here).
    """
    topics = {'vehicle/velocity': (0.1, (0.0,)), 'vehicle/engine': (0.02, (0.003,)),
              'vehicle/fix': (0.5, (0.007, 0.0084))}
    buf = ReorderBuffer(0.05)
    arrived, waits = {}, []
    for wall, topic, t in _live(topics, 20.0):
        name = 'wheel_speed_mps' if topic == 'vehicle/velocity' else 'x'
        buf.push(topic, [meas(t, name)], wall)
        if name == 'wheel_speed_mps':
            arrived[t] = wall
        waits += [wall - arrived[m.timestamp] for m in buf.pop_ready(wall)
                  if m.name == 'wheel_speed_mps' and m.timestamp >= 1.0]
    assert len(waits) >= 185
    assert max(waits) <= 0.02 + 1e-9


def test_a_fast_topic_still_delivering_holds_the_release_point():
    """A fast replay serving a backlog topic by topic: nothing is released too early."""
    buf = ReorderBuffer(WINDOW)
    push_series(buf, 'pitch', [0.0, 0.1, 0.2, 0.3], now=10.0)  # 10 Hz, backlog not served yet
    push_series(buf, 'speed', [k / 20 for k in range(41)], now=10.1)  # up to 2.0 s
    assert buf.release_point(10.1) == pytest.approx(0.3 + 0.1 - 0.01)  # not 2.0
    assert max(stamps(buf.pop_ready(10.1))) == pytest.approx(0.35)
    push_series(buf, 'pitch', [0.4, 0.5, 0.6], now=10.2)  # the backlog arrives: nothing late
    assert stamps(buf.pop_ready(10.2)) == pytest.approx([0.4, 0.4, 0.45, 0.5, 0.5, 0.55,
                                                         0.6, 0.6, 0.65])
    assert buf.late == 0


def test_an_overdue_silent_topic_stops_holding_the_release_point():
    buf = ReorderBuffer(WINDOW)
    push_series(buf, 'pitch', [0.0, 0.1, 0.2], now=10.0)
    push_series(buf, 'speed', [k / 10 for k in range(31)], now=10.0)  # up to 3.0 s
    assert buf.release_point(10.0 + SILENT_WALL_S - 0.01) == pytest.approx(0.29)
    assert buf.release_point(10.0 + SILENT_WALL_S) == pytest.approx(3.09)
    assert max(stamps(buf.pop_ready(10.0 + SILENT_WALL_S))) == pytest.approx(3.0)
    buf.push('pitch', [meas(0.3, 'pitch_rad')], 10.6)  # it comes back: late, still released
    assert buf.late == 1 and stamps(buf.pop_all()) == [0.3]


def test_a_live_topic_that_stops_delays_the_others_once_by_about_the_window():
    topics = {'speed': (0.1, (0.0,)), 'pitch': (0.1, (0.05,))}
    buf = ReorderBuffer(WINDOW)
    released = {}
    for wall, topic, t in _live(topics, 5.0):
        if topic == 'pitch' and t > 1.0:
            continue  # pitch stops after 1.0 s
        buf.push(topic, [meas(t)], wall)
        released.update({m.timestamp: wall for m in buf.pop_ready(wall)})
    waits = {t: wall - t for t, wall in released.items()}
    assert max(waits.values()) <= 1.05 + 0.1 + WINDOW - 1.1 + 0.01 + 0.0005 + 1e-9
    assert all(w <= 0.001 for t, w in waits.items() if t >= 1.7)  # then no wait again


def test_a_topic_never_heard_does_not_hold_the_release_point():
    buf = ReorderBuffer(WINDOW)
    push_series(buf, 'speed', [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6], now=0.0)  # wall time 0
    assert buf.release_point(0.0) == pytest.approx(0.69)
    assert len(buf.pop_ready(0.0)) == 7


def test_idle_flush_drains_everything_once():
    buf = ReorderBuffer(WINDOW)
    assert not buf.idle_due(100.0)  # nothing received yet
    push_series(buf, 'pitch', [0.05], now=5.0)  # one message: holds at its stamp
    push_series(buf, 'speed', [0.1, 0.2, 0.3], now=5.0)
    assert stamps(buf.pop_ready(5.0)) == [0.05]
    assert not buf.idle_due(5.0 + IDLE_FLUSH_S - 0.01)
    assert buf.idle_due(5.0 + IDLE_FLUSH_S)
    assert stamps(buf.pop_all()) == [0.1, 0.2, 0.3]
    assert len(buf) == 0 and not buf.idle_due(100.0)


def test_topics_served_in_bursts_come_out_in_time_order():
    """An executor serving a backlog topic by topic still yields the offline order."""
    rng = random.Random(7)
    periods = {'speed': 0.05, 'engine': 0.1, 'pitch': 0.2, 'altitude': 0.4}
    queues = {topic: [round(k * period + 0.001 * i, 6) for k in range(1, int(20 / period))]
              for i, (topic, period) in enumerate(periods.items())}
    expected = sorted(t for q in queues.values() for t in q)
    buf = ReorderBuffer(WINDOW)
    out, now = [], 0.0
    for topic, queue in queues.items():  # every topic heard once, as once discovery is done
        buf.push(topic, [meas(queue.pop(0))], now)
    while any(queues.values()):
        topic = rng.choice([t for t, q in queues.items() if q])
        for _ in range(rng.randint(1, 40)):  # a burst of this topic's backlog
            if queues[topic]:
                buf.push(topic, [meas(queues[topic].pop(0))], now)
                out += buf.pop_ready(now)
        now += 0.01
    out += buf.pop_all()
    assert stamps(out) == expected and buf.late == 0


def test_an_expected_stream_holds_everything_until_its_first_message():
    """
    The estimator expects vehicle/measurements: a thermocouple message taken first waits.

    Before, a drum temperature at 0.45 s taken by the executor before the first batch left at
    once, and the batch's measurements 0.0-0.4 s arrived late: the first 5 steps were lost.
    """
    buf = ReorderBuffer(WINDOW)
    buf.expect('vehicle/measurements', ordered=True)
    assert buf.pop_ready(0.0) == []  # nothing pushed: nothing to hold yet
    buf.push('vehicle/drum_temperature/drive', [meas(0.45, 'drum_temperature_c.drive')], 9.0)
    assert buf.pop_ready(9.0) == [] and buf.release_point(9.0) == -float('inf')
    batch = [meas(t) for t in (0.0, 0.1, 0.2, 0.3, 0.4)]
    buf.push('vehicle/measurements', batch, 9.001, ordered=True, watermark=0.5)
    assert stamps(buf.pop_ready(9.001)) == [0.0, 0.1, 0.2, 0.3, 0.4, 0.45]
    assert buf.late == 0


def test_an_expected_stream_never_heard_stops_holding_after_the_silent_wall_time():
    """No can_ingest (test-rig thermocouples only): one wait of SILENT_WALL_S, then released."""
    buf = ReorderBuffer(WINDOW)
    buf.expect('vehicle/measurements', ordered=True)
    buf.push('test_rig/drive_1', [meas(1.0, 'drum_temperature_c.drive_1')], 3.0)
    assert buf.pop_ready(3.0 + SILENT_WALL_S * 0.9) == []
    assert stamps(buf.pop_ready(3.0 + SILENT_WALL_S)) == [1.0]
