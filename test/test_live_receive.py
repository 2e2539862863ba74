# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Issue 11: the receive path at bus load, and what a live-bus process imports.

Real things only: python-can's ``virtual`` bus (two buses on one channel in this process),
real UDP sockets on localhost for the receive-buffer size and the kernel's drop counter.
"""

import socket
import subprocess
import sys
import threading
import time

from brake_monitor.measurement import Measurement
from brake_monitor.ros_messages.batch import batch_message, measurements_from_batch
from brake_monitor.ros_messages.conversions import to_stamp
from brake_monitor.sources import live
import pytest


def _virtual_pair(channel):
    import can
    sender = can.Bus(interface='virtual', channel=channel, receive_own_messages=False)
    source = live.LiveFrameSource('virtual', channel=channel)
    return can, sender, source


def test_the_receive_thread_only_queues_and_take_returns_frames_in_order():
    can, sender, source = _virtual_pair('h11live_queue')
    stop = threading.Event()
    try:
        source.start(stop, timeout=0.05)
        deadline = time.monotonic() + 5.0
        while not source.connected and time.monotonic() < deadline:
            time.sleep(0.01)
        for k in range(500):
            sender.send(can.Message(arbitration_id=0x18FEF100 | (k % 8), data=[k % 256] * 8))
        frames = []
        while len(frames) < 500 and time.monotonic() < deadline:
            frames += source.take(limit=64)
            time.sleep(0.005)
        assert [f.data[0] for f in frames] == [k % 256 for k in range(500)]
        state = source.state()
        assert state.frames == 500 and state.queued == 0 and state.frames_lost == 0
    finally:
        stop.set()
        sender.shutdown()
        source.close()


def test_a_full_queue_counts_frames_lost_instead_of_growing():
    can, sender, source = _virtual_pair('h11live_full')
    source.queue_limit = 100
    stop = threading.Event()
    try:
        source.start(stop, timeout=0.05)
        deadline = time.monotonic() + 5.0
        while not source.connected and time.monotonic() < deadline:
            time.sleep(0.01)
        for k in range(300):  # nobody takes: the decoder stalls
            sender.send(can.Message(arbitration_id=0x18FEF100, data=[k % 256] * 8))
        while source.frames_lost < 200 and time.monotonic() < deadline:
            time.sleep(0.01)
        assert source.frames_lost == 200
        assert [f.data[0] for f in source.take()] == list(range(100))  # the oldest kept
    finally:
        stop.set()
        sender.shutdown()
        source.close()


def test_receive_buffer_holds_one_second_of_a_full_bus():
    """1 Mbit/s: 7,634 frames/s of 131 bits (29-bit id, 8 bytes, before stuffing)."""
    assert live.frames_per_s(1_000_000) == pytest.approx(1_000_000 / 131)
    assert live.frames_per_s(250_000) == pytest.approx(1908.4, abs=0.1)  # J1939-11
    want = int(live.frames_per_s(1_000_000) * live.SKB_BYTES_PER_FRAME)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        granted = live.size_receive_buffer(sock, want)
        rmem_max = int(open('/proc/sys/net/core/rmem_max').read())
        # root: SO_RCVBUFFORCE gives it all; otherwise the kernel's cap (2 x rmem_max)
        assert granted >= min(want - 2, 2 * rmem_max)


def test_kernel_drops_of_a_udp_socket_are_counted():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as rx, \
            socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
        rx.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)  # a few datagrams
        rx.bind(('127.0.0.1', 0))
        assert live.udp_drops(rx) == 0
        for _ in range(2000):
            tx.sendto(b'x' * 64, rx.getsockname())
        time.sleep(0.1)
        assert live.udp_drops(rx) > 1000


def test_batch_message_round_trip_is_exact():
    ms = [Measurement(1700000000.123456789, 'wheel_speed_mps', 12.5, None),
          Measurement(1700000000.1248, 'engine_speed_rad_s', 150.25, None),
          Measurement(1700000000.125, 'altitude_m', 812.0, 0x1C)]
    msg = batch_message(ms, 'base_link')
    assert msg.header.stamp.sec == 1700000000 and msg.header.stamp.nanosec == 125000000
    assert measurements_from_batch(msg) == ms  # floats carried as float64: bit-exact
    assert batch_message([]) is None
    empty = batch_message([], watermark=1700000000.5)  # frames without measurements
    assert empty.name == [] and empty.header.stamp.nanosec == 500000000
    assert batch_message(ms, watermark=1700000000.2).header.stamp == to_stamp(1700000000.2)


def test_batch_with_bad_columns_or_values():
    ms = [Measurement(1.0, 'wheel_speed_mps', 1.0, None),
          Measurement(2.0, 'wheel_speed_mps', float('inf'), None)]
    msg = batch_message(ms)
    dropped = {}
    assert measurements_from_batch(msg, dropped) == ms[:1]
    assert dropped == {'wheel_speed_mps': 1}
    msg.velocity = [1.0]
    with pytest.raises(ValueError, match='vehicle/measurements: 2 names but 2 values, 1 times'):
        measurements_from_batch(msg)


@pytest.mark.ros  # imports the node modules (rclpy) in a subprocess: the guard's rule
def test_a_live_bus_process_does_not_import_asammdf_pandas_or_scipy():
    """python-can's ``import can`` pulls asammdf and pandas (+50 MB); only .mf4 needs them."""
    code = ('import sys\n'
            'import brake_monitor.nodes.suite\n'
            'from brake_monitor.sources.live import LiveFrameSource\n'
            "LiveFrameSource('virtual', channel='x').receive(0.01)\n"
            "print(sorted(m for m in ('asammdf', 'pandas', 'scipy', 'filterpy') "
            'if m in sys.modules))\n'
            'from brake_monitor.sources.can_import import import_can\n'
            'can = import_can(mf4=True)\n'
            "print(can.io.mf4.asammdf is not None, 'asammdf' in sys.modules)\n")
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.split('\n')
    assert lines[0] == '[]'
    pytest.importorskip('asammdf')
    assert lines[1] == 'True True'  # MF4 logs still read in the same process
