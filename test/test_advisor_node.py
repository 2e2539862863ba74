# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The ``advisor`` node over DDS: STALE within 1 s of the last estimate, one log line per level.

The node runs as its own process (its console script); this process publishes
``brake/estimate`` (what the estimator node publishes) and records ``/diagnostics`` and
``advice/*``. DDS isolation: test/conftest.py.
"""

import time

from brake_monitor.ros_messages import estimate_messages as em
from diagnostic_msgs.msg import DiagnosticArray
from helpers.advice_helpers import estimate
from helpers.graph_processes import start_process, stop_process
import pytest
from sensor_msgs.msg import JointState
from test_replay_vs_ros_graph import Recorder

pytestmark = pytest.mark.ros

STATUS = 'advisor: brake advice'


def _levels(recorder):
    """Return ``[(arrival s, level int, message)]`` of the advisor's /diagnostics statuses."""
    out = []
    for t, msg in recorder.timed:
        for st in msg.status:
            if st.name == STATUS:
                out.append((t, st.level[0], st.message))
    return out


def test_stale_within_one_second_and_one_log_line_per_change(config):
    topics = {'/diagnostics': DiagnosticArray, em.STATUS_TOPIC: DiagnosticArray,
              em.GEAR_TOPIC: em.advice_topics(config.drums.names)[em.GEAR_TOPIC]}
    recorder = Recorder(topics)
    recorder.timed = []
    recorder.node.create_subscription(DiagnosticArray, '/diagnostics',
                                      lambda m: recorder.timed.append((time.monotonic(), m)),
                                      10)
    pub = recorder.node.create_publisher(JointState, em.ESTIMATE_TOPIC, 10)
    proc = start_process('advisor', '-p', 'diagnostics.period_s:=5.0')
    try:
        assert recorder.spin_until(lambda: pub.get_subscription_count() > 0, 60.0), \
            'advisor did not subscribe'
        # before any estimate: STALE (published at once, perhaps before /diagnostics matched
        # this subscription; then with the next period, 5 s)
        assert recorder.spin_until(lambda: any(lv == 3 for _, lv, _ in _levels(recorder)),
                                   8.0)
        # 10 Hz estimates on a level road for 2 s: OK
        stamp = 1000.0
        end = time.monotonic() + 2.0
        while time.monotonic() < end:
            stamp += 0.1
            pub.publish(em.estimate_to_joint_state(estimate(config, grade=0.0,
                                                            timestamp=stamp)))
            recorder.spin_until(lambda: False, 0.1)
        assert _levels(recorder)[-1][1] == 0, _levels(recorder)[-3:]
        assert len(recorder.messages[em.STATUS_TOPIC]) >= 10
        assert {m.data for m in recorder.messages[em.GEAR_TOPIC]} == {0}  # no change
        stopped = time.monotonic()
        assert recorder.spin_until(lambda: _levels(recorder)[-1][1] == 3, 3.0)
        t_stale = next(t for t, lv, _ in _levels(recorder) if t > stopped and lv == 3)
        assert t_stale - stopped <= 1.0, t_stale - stopped
        assert _levels(recorder)[-1][2].startswith('stale: last value')
        recorder.spin_until(lambda: False, 0.5)  # the node logs the change after publishing
    finally:
        out = stop_process(proc, 10.0)
        recorder.close()
    # one console line per change of level: none -> STALE, STALE -> OK, OK -> STALE
    changes = [ln for ln in out.splitlines() if f'{STATUS}: ' in ln and ' -> ' in ln]
    assert [ln.split(f'{STATUS}: ')[1].split(':')[0] for ln in changes] == [
        'none -> STALE', 'STALE -> OK', 'OK -> STALE'], out
