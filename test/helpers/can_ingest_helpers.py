# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Shared by the can_ingest tests: a J1939 drive scenario, and a ROS subscriber that records.

The scenario is a few seconds of a descending truck's J1939 traffic, encoded with the
package's encoder from known values (``INPUT``), plus one truncated frame and one error frame.
"""

import math
import os
from pathlib import Path
import socket
import subprocess
import sys
import time

from brake_monitor.frames import CanFrame
from brake_monitor.j1939.config import load_j1939_config
from brake_monitor.j1939.encoder import J1939Encoder

ROOT = Path(__file__).resolve().parents[2]
T0 = 1_700_000_000.25  # epoch seconds of the first frame (a receive time, like candump -l)
DURATION_S = 3.0
# Known inputs, in the SPNs' J1939 units; the node must publish them in SI (see EXPECTED_SI).
INPUT = {
    'engine_speed_rpm': 1500.0, 'actual_torque_pct': -20.0, 'demand_torque_pct': 0.0,
    'engine_reference_torque_nm': 2400.0, 'wheel_speed_kmh_start': 60.0,
    'wheel_speed_kmh_step': 0.5, 'current_gear': 10, 'selected_gear': 10, 'gear_ratio': 1.618,
    'brake_pedal_pct': 20.0, 'retarder_torque_pct': -40.0, 'retarder_reference_nm': 3000.0,
    'latitude_deg': 34.2567891, 'longitude_deg': 108.9412345, 'altitude_m': 1200.0,
    'pitch_deg': -3.0, 'bearing_deg': 90.0, 'pressure_kpa': 90.5, 'ambient_c': 18.5,
    'gcw_kg': 49000.0, 'distance_m': 123455.0, 'drum_c': (120.0, 150.0, 140.0),
}


def wheel_speed_kmh(i):
    """Return the wheel speed of the i-th CCVS1 frame (km/h)."""
    return INPUT['wheel_speed_kmh_start'] + INPUT['wheel_speed_kmh_step'] * i


def scenario_frames():
    """Return the scenario's CanFrames in time order."""
    cfg = load_j1939_config()
    enc = J1939Encoder(cfg.table())
    frames = []
    # EC1 and RC (BAM) first, so that torques have their references from the start
    frames += enc.encode(65251, {544: INPUT['engine_reference_torque_nm']}, 0, timestamp=T0)
    frames += enc.encode(65249, {556: INPUT['retarder_reference_nm']}, 15,
                         timestamp=T0 + 0.01)
    for i in range(int(DURATION_S / 0.1)):
        t = T0 + 0.3 + 0.1 * i
        frames += enc.encode(61444, {190: INPUT['engine_speed_rpm'],
                                     513: INPUT['actual_torque_pct'],
                                     512: INPUT['demand_torque_pct']}, 0, timestamp=t)
        frames += enc.encode(65265, {84: wheel_speed_kmh(i), 597: i % 2, 598: 0, 70: 0}, 0,
                             timestamp=t + 0.002)
        frames += enc.encode(61445, {523: INPUT['current_gear'], 524: INPUT['selected_gear'],
                                     526: INPUT['gear_ratio']}, 3, timestamp=t + 0.004)
        frames += enc.encode(61441, {521: INPUT['brake_pedal_pct'], 1121: 1}, 11,
                             timestamp=t + 0.006)
        frames += enc.encode(61440, {520: INPUT['retarder_torque_pct']}, 15,
                             timestamp=t + 0.008)
        if i % 10 == 0:
            s = t + 0.05
            frames += enc.encode(65267, {584: INPUT['latitude_deg'],
                                         585: INPUT['longitude_deg']}, 28, timestamp=s)
            frames += enc.encode(65256, {165: INPUT['bearing_deg'], 517: wheel_speed_kmh(i),
                                         583: INPUT['pitch_deg'], 580: INPUT['altitude_m']},
                                 28, timestamp=s + 0.001)
            frames += enc.encode(65269, {108: INPUT['pressure_kpa'], 171: INPUT['ambient_c']},
                                 0, timestamp=s + 0.002)
            frames += enc.encode(65136, {1760: INPUT['gcw_kg']}, 11, timestamp=s + 0.003)
            frames += enc.encode(65217, {917: INPUT['distance_m']}, 0, timestamp=s + 0.004)
            drums = dict(zip(('drum_temperature_c.steer', 'drum_temperature_c.drive',
                              'drum_temperature_c.trailer'), INPUT['drum_c']))
            frames += enc.encode(65296, drums, 128, timestamp=s + 0.005)
    # A truncated EEC1 (3 data bytes: engine speed missing -> malformed) and an error frame.
    frames.append(CanFrame(T0 + 1.333, 0x0CF00400, True, b'\xf1\x7d\x64', 3))
    frames.append(CanFrame(T0 + 1.444, 0x20000004, True, bytes(8), 8, is_error=True))
    frames.sort(key=lambda f: f.timestamp)
    return frames


def expected_si():
    """Return the scenario's values in SI, derived from INPUT (not from the decoder)."""
    return {
        'engine_speed_rad_s': INPUT['engine_speed_rpm'] * 2 * math.pi / 60,
        'engine_torque_nm': INPUT['actual_torque_pct'] / 100 *
        INPUT['engine_reference_torque_nm'],
        'retarder_torque_nm': INPUT['retarder_torque_pct'] / 100 *
        INPUT['retarder_reference_nm'],
        'first_wheel_speed_mps': wheel_speed_kmh(0) / 3.6,
        'pitch_rad': math.radians(INPUT['pitch_deg']),
        'bearing_rad': math.radians(INPUT['bearing_deg']),
        'pressure_pa': INPUT['pressure_kpa'] * 1000.0,
    }


def write_log(path):
    """Write the scenario as a candump -l log; return the frames."""
    from brake_monitor.sources.logfile import write_candump
    frames = scenario_frames()
    write_candump(path, frames, channel='can0')
    return frames


def write_bag(path):
    """Write the scenario as an MCAP bag of can_msgs/msg/Frame; return the frames."""
    from brake_monitor.sources.bag import write_bag as _write_bag
    frames = scenario_frames()
    _write_bag(path, frames, storage='mcap')
    return frames


def node_command(*ros_args):
    """Return the command line that runs can_ingest with ``ros_args`` (-p name:=value ...)."""
    return [sys.executable, '-m', 'brake_monitor.nodes.can_ingest_node', '--ros-args',
            *ros_args]


def start_node(*ros_args, env=None):
    """Start can_ingest as its own process; return the Popen (stdout+stderr piped)."""
    return subprocess.Popen(node_command(*ros_args), cwd=ROOT, env=env or dict(os.environ),
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


class Recorder:
    """An rclpy node subscribing to the vehicle topics, /clock and /diagnostics."""

    def __init__(self, drums=('steer', 'drive', 'trailer'), name='can_ingest_test_recorder'):
        import rclpy
        from rclpy.node import Node
        from rclpy.qos import qos_profile_sensor_data, QoSProfile
        from diagnostic_msgs.msg import DiagnosticArray
        from rosgraph_msgs.msg import Clock
        from brake_monitor.ros_messages.conversions import topic_types
        self.rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = Node(name, context=self.context)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.messages = {}
        self.arrival = {}
        self.subs = []
        topics = dict(topic_types(drums))
        for topic, msg_type in topics.items():
            # consumers subscribe with qos_profile_sensor_data (REP 2003); test wants all, so
            # reliable with a deep history for the vehicle topics
            self.subs.append(self.node.create_subscription(
                msg_type, topic, self._cb(topic), QoSProfile(depth=1000)))
        self.subs.append(self.node.create_subscription(
            Clock, '/clock', self._cb('/clock'), QoSProfile(depth=1000)))
        self.subs.append(self.node.create_subscription(
            DiagnosticArray, '/diagnostics', self._cb('/diagnostics'), QoSProfile(depth=100)))
        from std_msgs.msg import String
        from brake_monitor.nodes.publishing import latched_qos, VIN_TOPIC
        self.subs.append(self.node.create_subscription(
            String, VIN_TOPIC, self._cb(VIN_TOPIC), latched_qos()))
        self.sensor_sub = self.node.create_subscription(
            topics['vehicle/velocity'], 'vehicle/velocity', self._cb('sensor_data_qos'),
            qos_profile_sensor_data)
        self.topics = list(topics)

    def _cb(self, topic):
        def callback(msg):
            self.messages.setdefault(topic, []).append(msg)
        return callback

    def spin_for(self, seconds, until=None):
        """Spin for ``seconds`` or until ``until()`` is true."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.05)
            if until is not None and until():
                return True
        return until() if until is not None else True

    def publishers_matched(self, topics):
        """Return True when every topic in ``topics`` has a publisher."""
        return all(self.node.count_publishers(t) > 0 for t in topics)

    def close(self):
        """Destroy the node and shut its context down."""
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.context)


# -- live buses: a sender process and the checks of what can_ingest publishes ----------------

def send_scenario(interface, channel, speedup=3.0):
    """
    Send the scenario on a python-can bus, paced (``speedup`` x real time).

    Return ``[(wall time just before the send, frame index)]``. Used in a process of its own.
    """
    import can
    frames = scenario_frames()
    sent = []
    with can.Bus(interface=interface, channel=channel) as bus:
        start = time.time()
        for i, f in enumerate(frames):
            due = start + (f.timestamp - frames[0].timestamp) / speedup
            wait = due - time.time()
            if wait > 0:
                time.sleep(wait)
            # python-can: an error frame's arbitration_id is the error class, without the
            # CAN_ERR_FLAG that candump writes
            ident = f.arbitration_id & 0x1FFFFFFF
            before = time.time()
            bus.send(can.Message(arbitration_id=ident, is_extended_id=f.is_extended,
                                 data=f.data, dlc=f.dlc, is_error_frame=f.is_error))
            sent.append((before, i))
    return sent


def sender_command(interface, channel, speedup=3.0):
    """Return the command line of a sender process (prints its send log as JSON)."""
    code = ('import json, sys; sys.path.insert(0, %r); import can_ingest_helpers as h; '
            'print(json.dumps(h.send_scenario(%r, %r, %r)))'
            % (str(Path(__file__).parent), interface, channel, speedup))
    return [sys.executable, '-c', code]


def run_live(interface, channel, speedup=3.0, timeout_s=60.0):
    """
    Run can_ingest on a live bus fed by a sender process; record what comes out.

    Returns a dict: ``messages`` (recorder), ``sent`` (send log), ``frames`` (scenario),
    ``bus_frames`` (frames a separate listener saw on the bus: the sender's and any the node
    might have sent), ``node_rc`` and ``node_output``.
    """
    import json
    import can
    rec = Recorder()
    node = start_node('-p', 'source.type:=live', '-p', f'source.interface:={interface}',
                      '-p', f'source.channel:={channel}', '-p', 'diagnostics.period_s:=0.2')
    listener = can.Bus(interface=interface, channel=channel)
    bus_frames = []
    try:
        def connected():
            for arr in rec.messages.get('/diagnostics', []):
                for st in arr.status:
                    if st.name == 'can_ingest: source' and \
                            {kv.key: kv.value for kv in st.values}.get('connected') == 'true':
                        return rec.publishers_matched(rec.topics)
            return False
        assert rec.spin_for(timeout_s, until=connected), 'can_ingest did not connect'
        sender = subprocess.Popen(sender_command(interface, channel, speedup),
                                  stdout=subprocess.PIPE, text=True)
        end = time.monotonic() + timeout_s
        while sender.poll() is None and time.monotonic() < end:
            rec.spin_for(0.05)
            msg = listener.recv(0)
            while msg is not None:
                bus_frames.append(msg)
                msg = listener.recv(0)
        sent = json.loads(sender.communicate(timeout=10)[0])
        rec.spin_for(1.0)  # in flight, and a few more diagnostics
        msg = listener.recv(0.2)
        while msg is not None:
            bus_frames.append(msg)
            msg = listener.recv(0.2)
    finally:
        listener.shutdown()
        if node.poll() is None:
            node.send_signal(__import__('signal').SIGINT)
        try:
            out = node.communicate(timeout=15)[0]
        except subprocess.TimeoutExpired:
            node.kill()
            out = node.communicate()[0]
        rec.close()
    return {'messages': rec.messages, 'sent': sent, 'frames': scenario_frames(),
            'bus_frames': bus_frames, 'node_rc': node.returncode, 'node_output': out}


def check_live_run(run):
    """Assert what a live run must show (shared by the udp_multicast and vcan tests)."""
    import pytest
    from brake_monitor.ros_messages.conversions import from_stamp
    from brake_monitor.nodes.diagnostics import status_values
    frames, sent, messages = run['frames'], run['sent'], run['messages']
    assert run['node_rc'] == 0, run['node_output']  # clean shutdown on SIGINT
    # the node never transmits: the listener saw exactly the sender's frames
    assert len(run['bus_frames']) == len(frames)
    # wheel speeds in order, in m/s (SPN 84), stamped with kernel receive times
    send_time = {i: t for t, i in sent}
    ccvs = [i for i, f in enumerate(frames) if (f.arbitration_id >> 8) & 0x3FFFF == 0xFEF1]
    vel = messages['vehicle/velocity']
    assert len(vel) == len(ccvs)
    for k, (msg, i) in enumerate(zip(vel, ccvs)):
        assert msg.twist.linear.x == pytest.approx(wheel_speed_kmh(k) / 3.6, abs=1 / 256 / 3.6)
        stamp = from_stamp(msg.header.stamp)
        assert 0.0 <= stamp - send_time[i] < 0.05, (stamp, send_time[i])  # just after sending
    exp = expected_si()
    engine = [m for m in messages['vehicle/engine'] if m.velocity[0] == m.velocity[0]]
    assert engine[-1].velocity[0] == pytest.approx(exp['engine_speed_rad_s'], abs=0.02)
    assert engine[-1].effort[0] == pytest.approx(exp['engine_torque_nm'])  # EC1 via BAM
    for name, value in zip(('steer', 'drive', 'trailer'), INPUT['drum_c']):
        assert messages[f'vehicle/drum_temperature/{name}'][-1].temperature == value
    fix = messages['vehicle/fix'][-1]
    assert fix.latitude == pytest.approx(INPUT['latitude_deg'], abs=1e-7)
    # diagnostics: the live source with its counters; the bus state from python-can
    last = {s.name: s for s in messages['/diagnostics'][-1].status}
    values = status_values(last['can_ingest: source'])
    assert int(values['frames']) == len(frames)
    assert int(values['error_frames']) == 1
    assert int(values['malformed_frames']) >= 1
    assert values['bus_state'] == 'active'
    ages = [float(status_values(a.status[0])['last_frame_age_s'])
            for a in messages['/diagnostics'] if a.status[0].name == 'can_ingest: source'
            and status_values(a.status[0])['last_frame_age_s'] != 'nan']
    assert ages and min(ages) < 0.5  # age on the node's (wall) clock


def vcan_missing(channel='vcan0'):
    """Return why a SocketCAN ``channel`` cannot be used here (a skip reason), None if it can."""
    if not hasattr(socket, 'AF_CAN'):
        return 'this Python has no AF_CAN (SocketCAN) support'
    try:
        socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW).close()
    except OSError as err:
        return f'the kernel refuses AF_CAN sockets ({err.strerror}): no SocketCAN here'
    link = Path('/sys/class/net') / channel
    if not link.exists():
        return (f'no {channel} (modprobe vcan && ip link add dev {channel} type vcan && '
                f'ip link set up {channel})')
    if (link / 'operstate').read_text().strip() == 'down':
        return f'{channel} is down (ip link set up {channel})'
    return None
