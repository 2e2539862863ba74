# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Issue 8, nodes: nothing a topic, a bus or a command line carries kills a node.

The nodes run as their own processes (as ``ros2 run`` starts them) and are watched over DDS;
the silent adapter runs can_ingest in this process, on python-can's ``virtual`` interface
(which connects buses of one process only).
"""

import math
import subprocess
import sys
import time

from brake_monitor.nodes.diagnostics import status_values
from brake_monitor.ros_messages import conversions
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistStamped
from helpers.can_ingest_helpers import node_command, ROOT
from helpers.descent_truth import default_config, road, simulate
from helpers.node_graph import by_timestamp, node_process, PublishingGraph, reliable_inputs, \
    run_can_ingest, stop_node, wait_until, watch_can_ingest
import pytest
from sensor_msgs.msg import JointState, Joy

pytestmark = pytest.mark.ros

RATE = 10.0  # replay speed of the test publisher, x real time


def _statuses(messages, name):
    return [s for a in messages.get('/diagnostics', []) for s in a.status
            if s.name == name]


def test_estimator_drops_and_counts_non_finite_inputs(tmp_path):
    """vehicle/gear with inf and a NaN speed from another node: counted, WARN, still running."""
    from rclpy.qos import QoSProfile
    cfg = default_config()
    truth = simulate(cfg, road((300.0, -0.01), (2000.0, -0.07)), speed_kmh=55.0,
                     gear=9, duration_s=20.0, seed=3)
    times = sorted(by_timestamp(truth.measurements))
    bad_at = times[len(times) // 2]
    types = conversions.topic_types()
    qos = reliable_inputs(tmp_path / 'estimator_qos.yaml', types, 'estimator')
    proc = node_process('estimator', '--params-file', qos, '-p', 'diagnostics.period_s:=0.2',
                        '-p', 'input_batch:=false')  # per-signal topics
    estimates, diagnostics = [], []
    n_before = 0
    try:
        with PublishingGraph('node_faults_publisher', types, listener=False) as graph:
            graph.node.create_subscription(JointState, 'brake/estimate', estimates.append,
                                           QoSProfile(depth=5000))
            graph.node.create_subscription(DiagnosticArray, '/diagnostics', diagnostics.append,
                                           QoSProfile(depth=1000))
            graph.wait_matched([], proc)
            pubs = graph.pubs

            def garbage(ts):
                nonlocal n_before
                if ts == bad_at:  # another node publishes garbage
                    gear = Joy(axes=[math.inf, math.inf, math.nan], buttons=[0])
                    gear.header.stamp = conversions.to_stamp(ts + 0.001)
                    speed = TwistStamped()
                    speed.header.stamp = conversions.to_stamp(ts + 0.002)
                    speed.twist.linear.x = math.nan
                    pubs['vehicle/gear'].publish(gear)
                    pubs['vehicle/velocity'].publish(speed)
                    n_before = len(estimates)
            graph.publish_paced(truth.measurements, RATE, t0=times[0], after=garbage)

            wait_until(lambda: proc.poll() is not None, 1.5)
            assert proc.poll() is None, stop_node(proc)  # still running

            def counted():
                return any('input dropped' in s.message for a in diagnostics for s in a.status)
            assert wait_until(counted, 10.0), 'no WARN for the dropped inputs'
    finally:
        out, err = stop_node(proc)
    assert 'Traceback' not in err, err
    assert len(estimates) > n_before + 10  # estimates go on after the garbage
    last = [s for a in diagnostics for s in a.status if s.name == 'estimator: estimator'][-1]
    values = status_values(last)
    assert values['dropped_current_gear'] == '1' and values['dropped_selected_gear'] == '1'
    assert values['dropped_wheel_speed_mps'] == '1' and values['dropped_non_finite'] == '3'
    warn = [s for a in diagnostics for s in a.status if 'input dropped' in s.message]
    assert warn[0].level == b'\x01'


@pytest.mark.parametrize('node, content, needle', [
    ('can_ingest', None, 'No such file or directory'),
    ('can_ingest', 'can_ingest:\n  ros__parameters: [\n', 'not valid YAML at line 3'),
    ('advisor', None, 'No such file or directory'),
])
def test_bad_params_file_is_one_fatal_line(tmp_path, node, content, needle):
    """A missing or malformed --params-file: exactly one FATAL line, exit 1 (was a traceback)."""
    path = tmp_path / 'params.yaml'
    if content is not None:
        path.write_text(content)
    cmd = [sys.executable, '-m', f'brake_monitor.nodes.{node}_node', '--ros-args',
           '--params-file', str(path)]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1
    lines = [ln for ln in (proc.stdout + proc.stderr).splitlines() if ln.strip()]
    assert len(lines) == 1, lines
    assert '[FATAL]' in lines[0] and str(path) in lines[0] and needle in lines[0]


def test_dead_bus_is_error_after_source_stale_s():
    """A bus that never delivers a frame: WARN while connecting, ERROR after source_stale_s."""
    def error(messages):
        return any(s.level == b'\x02' for s in _statuses(messages, 'can_ingest: source'))
    messages = watch_can_ingest(
        error, '-p', 'source.type:=live', '-p', 'source.interface:=socketcan',
        '-p', 'source.channel:=bm_dead0', '-p', 'diagnostics.period_s:=0.2',
        '-p', 'diagnostics.source_stale_s:=1.0', message='the dead bus never became ERROR',
        name='node_faults_dead_bus')
    source = _statuses(messages, 'can_ingest: source')
    error = [s for s in source if s.level == b'\x02'][0]
    assert error.message.startswith('no frame in ') and 'bus connecting' in error.message
    assert status_values(error)['frames'] == '0'


def test_silent_adapter_is_reopened_by_the_node():
    """A live bus that goes quiet: ERROR after source_stale_s, reopened after silence_reopen_s."""
    can = pytest.importorskip('can')
    import rclpy
    from rclpy.parameter import Parameter
    from brake_monitor.nodes.can_ingest_node import CanIngestNode
    channel = f'bm_silent_{time.monotonic_ns()}'
    context = rclpy.Context()
    rclpy.init(context=context)
    overrides = [Parameter('source.type', value='live'),
                 Parameter('source.interface', value='virtual'),
                 Parameter('source.channel', value=channel),
                 Parameter('source.reconnect_min_s', value=0.05),
                 Parameter('source.silence_reopen_s', value=0.5),
                 Parameter('diagnostics.source_stale_s', value=0.3)]
    node = CanIngestNode(context=context, parameter_overrides=overrides)
    try:
        with can.Bus(interface='virtual', channel=channel) as tx:
            assert wait_until(lambda: node.source.connected, 5.0)
            tx.send(can.Message(arbitration_id=0x18FEF100, data=bytes(8)))
            assert wait_until(lambda: node.source.state().frames == 1, 5.0)
            source = node.publish_diagnostics().status[0]
            assert source.level == b'\x00', source.message
            time.sleep(0.4)  # silent longer than source_stale_s
            source = node.publish_diagnostics().status[0]
            assert source.level == b'\x02' and source.message.startswith('no frame for')
            assert wait_until(lambda: node.source.state().reconnects >= 1, 5.0)
            values = status_values(node.publish_diagnostics().status[0])
            assert int(values['reconnects']) >= 1 and 'no frame for 0.5 s' in \
                values['last_error']
    finally:
        node.close()
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def test_signals_never_sent_are_learnt(tmp_path):
    """Pitch, brake temperature warning, tire temperature: not sent (OK); required: ERROR."""
    log = tmp_path / 'ok.log'
    subprocess.run([sys.executable, '-m', 'brake_monitor.cli', 'simulate', '--format',
                    'candump', '--duration', '20', '--out', str(log), '--quiet'],
                   cwd=ROOT, check=True, timeout=120)
    messages, _ = run_can_ingest(
        '-p', 'source.type:=log', '-p', f'source.log_path:={log}', '-p', 'replay.rate:=0.0',
        '-p', 'replay.exit_at_end:=true', '-p', 'use_sim_time:=true',
        '-p', 'replay.start_delay_s:=20.0', '-p', 'replay.wait_for_subscribers:=1',
        '-p', 'stale.learning_period_s:=10.0',
        '-p', 'stale.required_signals:=[wheel_speed_mps, tire_temperature_c]',
        timeout_s=60.0, name='node_faults_learning')
    last = {s.name: s for s in messages['/diagnostics'][-1].status}
    for name in ('pitch_rad', 'brake_temperature_warning'):
        signal = last[f'can_ingest: signal {name}']
        assert (signal.level, signal.message) == (b'\x00', 'not sent by this vehicle')
        assert status_values(signal)['required'] == 'false'
    tire = last['can_ingest: signal tire_temperature_c']
    assert tire.level == b'\x02' and tire.message.startswith('required signal not received')
    speed = last['can_ingest: signal wheel_speed_mps']
    assert speed.level == b'\x00' and status_values(speed)['required'] == 'true'


def test_unknown_required_signal_is_one_line():
    proc = subprocess.run(node_command('-p', 'stale.required_signals:=[wheel_speed]'),
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1
    lines = [ln for ln in (proc.stdout + proc.stderr).splitlines() if ln.strip()]
    assert len(lines) == 1 and "parameter 'stale.required_signals': unknown signal(s) " \
        'wheel_speed' in lines[0], lines
