# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""ReorderBuffer: measurements of several topics back in time order, wall time as an argument."""

import random

from brake_monitor.estimation.reorder import IDLE_FLUSH_S, ReorderBuffer, SILENT_WALL_S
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


def test_in_order_input_leaves_once_older_than_the_window():
    buf = ReorderBuffer(WINDOW)
    push_series(buf, 'speed', [0.0, 0.1, 0.2, 0.3, 0.4, 0.5], now=10.0)
    assert buf.pop_ready(10.0) == [meas(0.0)]  # newest 0.5 - window 0.5
    push_series(buf, 'speed', [0.6, 0.7, 0.8], now=10.1)
    assert buf.release_point(10.1) == pytest.approx(0.3)
    assert stamps(buf.pop_ready(10.1)) == [0.1, 0.2, 0.3]
    assert len(buf) == 5


def test_out_of_order_within_the_window_is_sorted():
    buf = ReorderBuffer(WINDOW)
    push_series(buf, 'speed', [1.0, 1.1], now=10.0, name='wheel_speed_mps')
    push_series(buf, 'pitch', [0.95, 1.05], now=10.0, name='pitch_rad')  # older, later
    push_series(buf, 'speed', [1.2, 1.3, 1.4, 1.5, 1.6, 1.7], now=10.0)
    push_series(buf, 'pitch', [1.15, 1.25, 1.35, 1.45, 1.55, 1.65], now=10.0, name='pitch_rad')
    assert stamps(buf.pop_ready(10.0)) == [0.95, 1.0, 1.05, 1.1, 1.15, 1.2]  # to 1.7 - 0.5
    assert stamps(buf.pop_all()) == [1.25, 1.3, 1.35, 1.4, 1.45, 1.5, 1.55, 1.6, 1.65, 1.7]


def test_equal_stamps_leave_in_arrival_order():
    buf = ReorderBuffer(WINDOW)
    first, second = Measurement(1.0, 'a', 1.0, 0), Measurement(1.0, 'b', 2.0, 0)
    buf.push('x', [first], 0.0)
    buf.push('y', [second], 0.0)
    assert buf.pop_all() == [first, second]


def test_a_fast_topic_still_delivering_holds_the_release_point():
    buf = ReorderBuffer(WINDOW)
    push_series(buf, 'pitch', [0.0, 0.1, 0.2, 0.3], now=10.0)  # 10 Hz, backlog not served yet
    push_series(buf, 'speed', [k / 20 for k in range(41)], now=10.1)  # up to 2.0 s
    assert buf.release_point(10.1) == pytest.approx(0.3)  # not 2.0 - 0.5
    assert max(stamps(buf.pop_ready(10.1))) == pytest.approx(0.3)
    push_series(buf, 'pitch', [0.4, 0.5, 0.6], now=10.2)  # the backlog arrives: nothing late
    assert stamps(buf.pop_ready(10.2)) == pytest.approx([0.35, 0.4, 0.4, 0.45, 0.5, 0.5, 0.55,
                                                         0.6, 0.6])


def test_a_slow_topic_does_not_hold_the_release_point():
    buf = ReorderBuffer(WINDOW)
    push_series(buf, 'ambient', [0.0, 1.0], now=10.0)  # 1 Hz: period longer than the window
    push_series(buf, 'speed', [1.0 + k / 10 for k in range(21)], now=10.0)  # up to 3.0 s
    assert buf.release_point(10.0) == pytest.approx(2.5)


def test_a_silent_topic_stops_holding_the_release_point():
    buf = ReorderBuffer(WINDOW)
    push_series(buf, 'pitch', [0.0, 0.1, 0.2], now=10.0)
    push_series(buf, 'speed', [k / 10 for k in range(31)], now=10.0)  # up to 3.0 s
    assert buf.release_point(10.0 + SILENT_WALL_S - 0.01) == pytest.approx(0.2)
    assert buf.release_point(10.0 + SILENT_WALL_S) == pytest.approx(2.5)
    assert max(stamps(buf.pop_ready(10.0 + SILENT_WALL_S))) == pytest.approx(2.5)


def test_a_topic_never_heard_does_not_hold_the_release_point():
    buf = ReorderBuffer(WINDOW)
    push_series(buf, 'speed', [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6], now=0.0)  # wall time 0
    assert buf.release_point(0.0) == pytest.approx(0.1)


def test_idle_flush_drains_everything_once():
    buf = ReorderBuffer(WINDOW)
    assert not buf.idle_due(100.0)  # nothing received yet
    push_series(buf, 'speed', [0.3, 0.1, 0.2], now=5.0)
    assert buf.pop_ready(5.0) == []
    assert not buf.idle_due(5.0 + IDLE_FLUSH_S - 0.01)
    assert buf.idle_due(5.0 + IDLE_FLUSH_S)
    assert stamps(buf.pop_all()) == [0.1, 0.2, 0.3]
    assert len(buf) == 0 and not buf.idle_due(100.0)


def test_topics_served_in_bursts_come_out_in_time_order():
    """An executor serving a backlog topic by topic still yields the offline order."""
    rng = random.Random(7)
    periods = {'speed': 0.05, 'engine': 0.1, 'pitch': 0.2, 'altitude': 0.4}  # all <= window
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
    assert stamps(out) == expected
