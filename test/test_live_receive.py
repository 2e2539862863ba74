# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Issue 11: the receive path at bus load, and what a live-bus process imports.

Real things only: python-can's ``virtual`` bus (two buses on one channel in this process),
real UDP sockets on localhost for the receive-buffer size and the kernel's drop counter, and a
real vcan0 where the kernel has one (skipped here, with the reason).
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
from helpers.can_ingest_helpers import vcan_missing
import pytest


def _virtual_pair(channel):
    import can
    sender = can.Bus(interface='virtual', channel=channel, receive_own_messages=False)
    source = live.LiveFrameSource('virtual', channel=channel)
    return can, sender, source


def _started(source, stop, timeout_s=5.0):
    """Start the receive thread; wait until the bus is open; return the test's deadline."""
    source.start(stop, timeout=0.05)
    deadline = time.monotonic() + timeout_s
    while not source.connected and time.monotonic() < deadline:
        time.sleep(0.01)
    return deadline


def test_the_receive_thread_only_queues_and_take_returns_frames_in_order():
    can, sender, source = _virtual_pair('h11live_queue')
    stop = threading.Event()
    try:
        deadline = _started(source, stop)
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
        deadline = _started(source, stop)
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


def _flood(rx, tx, send, n):
    """Send ``n`` datagrams/frames with ``send`` into ``rx`` (a receive buffer of a few)."""
    for _ in range(n):
        send(tx)
    time.sleep(0.1)


def _drain(sock, ancillary_size):
    """Receive everything queued on ``sock``; return how many and the last control messages."""
    sock.setblocking(False)
    n, last = 0, []
    while True:
        try:
            _, last, _, _ = sock.recvmsg(128, ancillary_size)
        except BlockingIOError:
            return n, last
        n += 1


def test_socket_drops_is_the_kernel_counter_so_rxq_ovfl_reports():
    """
    sk_drops three ways on a real UDP socket: SO_MEMINFO, /proc/net/udp and SO_RXQ_OVFL.

    SocketCAN's raw sockets keep the same counter (linux net/can/raw.c: sock_queue_rcv_skb
    counts into sk_drops, and SO_RXQ_OVFL reports it); python-can does not pass SO_RXQ_OVFL
    on, so LiveFrameSource reads it with SO_MEMINFO (the vcan test below, on a kernel with vcan).
    """
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as rx, \
            socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
        rx.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
        rx.setsockopt(socket.SOL_SOCKET, live.SO_RXQ_OVFL, 1)
        rx.bind(('127.0.0.1', 0))
        assert live.socket_drops(rx) == 0
        _flood(rx, tx, lambda t: t.sendto(b'x' * 64, rx.getsockname()), 2000)
        drops = live.socket_drops(rx)
        assert drops > 1000 and drops == live.udp_drops(rx)
        received, _ = _drain(rx, socket.CMSG_SPACE(4))
        assert received + drops == 2000
        tx.sendto(b'y', rx.getsockname())  # queued after the drops: carries the counter
        time.sleep(0.05)
        rx.setblocking(True)
        _, ancillary, _, _ = rx.recvmsg(128, socket.CMSG_SPACE(4))
        assert live.rxq_ovfl_drops(ancillary) == drops
    assert live.socket_drops(rx) is None  # closed
    assert live.rxq_ovfl_drops([]) is None


def test_socketcan_kernel_drops_are_frames_lost():
    """
    A real vcan0: frames the full socket buffer refused are LiveFrameSource.frames_lost.

    Skipped where the kernel has no SocketCAN (this machine); runs on a Linux host with vcan.
    """
    reason = vcan_missing()
    if reason:
        pytest.skip(reason)
    import struct
    source = live.LiveFrameSource('socketcan', channel='vcan0')
    assert source.receive(0.05) is None  # opens the bus; nothing is read after this
    sock = source._socket
    assert sock is not None and sock.family == socket.AF_CAN
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)  # room for a few frames
    frame = struct.pack('=IB3x8s', 0x98FEF100, 8, bytes(8))  # CCVS1, 29-bit id
    with socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW) as tx:
        tx.bind(('vcan0',))
        try:
            _flood(sock, tx, lambda t: t.send(frame), 2000)
            lost = source.frames_lost
            assert lost > 1000 and lost == live.socket_drops(sock)
            assert source.state().frames_lost == lost
        finally:
            source.close()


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
