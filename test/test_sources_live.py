# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Live source over real python-can buses: ``virtual`` (in-process) and a failing ``socketcan``.

No mocks: the lost interface is the real bus shut down under the source; the failing reopen
is python-can's socketcan interface on a channel that does not exist (on this kernel AF_CAN
is missing altogether; on a host with SocketCAN the device is absent) — both real OSErrors.
"""

import itertools
import threading
import time

from brake_monitor.errors import ConfigError
from brake_monitor.sources import open_frame_source
from brake_monitor.sources.live import LiveFrameSource, ReceiveOnlyBus, SendForbiddenError
import can
import pytest

_counter = itertools.count()


@pytest.fixture
def channel():
    return f'bm_test_{next(_counter)}_{time.monotonic_ns()}'


class Collector:
    """Run a source's frames() in a thread and collect what comes out."""

    def __init__(self, source):
        self.source = source
        self.frames = []
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        for frame in self.source.frames(self.stop, timeout=0.02):
            self.frames.append(frame)

    def wait_for(self, n, timeout=3.0):
        end = time.monotonic() + timeout
        while len(self.frames) < n and time.monotonic() < end:
            time.sleep(0.005)
        return len(self.frames) >= n

    def close(self):
        self.stop.set()
        self.thread.join(2.0)
        self.source.close()


def wait_until(cond, timeout=3.0):
    end = time.monotonic() + timeout
    while not cond() and time.monotonic() < end:
        time.sleep(0.005)
    return cond()


def test_receives_frames_with_timestamps_and_rate(channel):
    source = open_frame_source({'interface': 'virtual', 'channel': channel})
    assert isinstance(source, LiveFrameSource)
    col = Collector(source)
    with can.Bus(interface='virtual', channel=channel) as tx:
        assert wait_until(lambda: source.connected)
        before = time.time()
        for i in range(100):
            tx.send(can.Message(arbitration_id=0x18FEF100, data=bytes([i] * 8)))
            time.sleep(0.002)
        assert col.wait_for(100)
        state = source.state()
    col.close()
    frames = col.frames
    assert [f.data[0] for f in frames] == list(range(100))
    assert all(f.is_extended and f.arbitration_id == 0x18FEF100 for f in frames)
    # python-can stamps at reception (virtual: at send); times are epoch, increasing
    assert before - 1 < frames[0].timestamp <= frames[-1].timestamp < time.time()
    assert state.frames == 100 and state.bus_state == 'active' and state.connected
    assert 50 < state.frames_per_s < 1000
    assert state.last_frame_age_s < 1.0
    assert source.state().bus_state == 'closed'


def test_error_frames_and_bus_off(channel):
    source = LiveFrameSource('virtual', channel=channel)
    col = Collector(source)
    with can.Bus(interface='virtual', channel=channel) as tx:
        assert wait_until(lambda: source.connected)
        # controller problem, data[1] = RX passive (linux/can/error.h CAN_ERR_CRTL_RX_PASSIVE)
        tx.send(can.Message(arbitration_id=0x004, is_error_frame=True,
                            data=bytes([0, 0x10, 0, 0, 0, 0, 0, 0])))
        assert col.wait_for(1)
        assert wait_until(lambda: source.state().bus_state == 'error_passive')
        tx.send(can.Message(arbitration_id=0x040, is_error_frame=True, data=bytes(8)))
        assert col.wait_for(2)
        state = source.state()
        assert state.bus_state == 'bus_off' and state.bus_off_count == 1
        assert state.error_frames == 2 and state.last_error_class == 0x40
        tx.send(can.Message(arbitration_id=0x100, is_error_frame=True, data=bytes(8)))
        assert col.wait_for(3)
        assert wait_until(lambda: source.state().bus_state == 'active')
        tx.send(can.Message(arbitration_id=0x040, is_error_frame=True, data=bytes(8)))
        tx.send(can.Message(arbitration_id=0x0CF00400, data=bytes(8)))
        assert col.wait_for(5)
        state = source.state()
    col.close()
    assert [f.is_error for f in col.frames] == [True, True, True, True, False]
    assert state.bus_off_count == 2 and state.bus_state == 'active'  # traffic again


def test_sending_is_impossible(channel):
    source = LiveFrameSource('virtual', channel=channel)
    with can.Bus(interface='virtual', channel=channel) as listener:
        assert source.receive(0.05) is None  # opens the bus
        bus = source._bus
        assert isinstance(bus, ReceiveOnlyBus)
        msg = can.Message(arbitration_id=0x18FEF100, data=bytes(8))
        with pytest.raises(SendForbiddenError):
            bus.send(msg)
        with pytest.raises(SendForbiddenError):
            bus.send_periodic(msg, 0.01)
        with pytest.raises(AttributeError):
            bus.bus  # noqa: B018 - the raw bus is not exposed
        assert not hasattr(source, 'send')
        assert listener.recv(0.2) is None  # nothing reached the bus
    assert source.state().listen_only is False  # virtual has no silent mode: reported honestly
    source.close()


def test_lost_interface_reconnects(channel):
    source = LiveFrameSource('virtual', channel=channel, reconnect_initial_s=0.05)
    col = Collector(source)
    with can.Bus(interface='virtual', channel=channel) as tx:
        assert wait_until(lambda: source.connected)
        tx.send(can.Message(arbitration_id=0x18FEF100, data=b'\x01'))
        assert col.wait_for(1)
        source._bus.shutdown()  # the interface goes away under the source
        assert wait_until(lambda: source.state().reconnects == 1)
        state = source.state()
        assert 'closed bus' in state.last_error
        assert state.connected and state.bus_state == 'active'
        tx.send(can.Message(arbitration_id=0x18FEF100, data=b'\x02'))
        assert col.wait_for(2)
    col.close()
    assert [f.data for f in col.frames] == [b'\x01', b'\x02']


def test_reopen_backs_off_exponentially():
    """A socketcan channel that does not exist: every open fails with a real OSError."""
    source = LiveFrameSource('socketcan', channel='bm_absent0', reconnect_initial_s=0.04,
                             reconnect_max_s=0.16)
    times = []
    start = time.monotonic()
    while time.monotonic() - start < 0.6:
        attempts = source.state().connect_attempts
        source.receive(0.01)
        if source.state().connect_attempts > attempts:
            times.append(time.monotonic())
    state = source.state()
    source.close()
    assert not state.connected and state.bus_state == 'connecting'
    assert state.last_error  # the OSError text, for diagnostics
    assert source.open_delays_s[:5] == [0.04, 0.08, 0.16, 0.16, 0.16]
    gaps = [b - a for a, b in zip(times, times[1:])]
    for gap, delay in zip(gaps, source.open_delays_s):
        assert delay - 0.005 <= gap <= delay + 0.05
    assert 3 <= len(times) <= 7  # 0.6 s with 40, 80, 160, 160 ms pauses


def test_bad_parameters():
    with pytest.raises(ConfigError, match='interface'):
        LiveFrameSource('no_such_interface', channel='x')
    with pytest.raises(ConfigError, match='reconnect_initial_s'):
        LiveFrameSource('virtual', reconnect_initial_s=5.0, reconnect_max_s=1.0)
    with pytest.raises(ConfigError, match='bitrate'):
        LiveFrameSource('virtual', bitrate=-1)


def test_silent_interface_is_reopened(channel):
    """An adapter that goes quiet instead of failing: reopened after silence_reopen_s."""
    source = LiveFrameSource('virtual', channel=channel, silence_reopen_s=0.1,
                             reconnect_initial_s=0.02)
    col = Collector(source)
    with can.Bus(interface='virtual', channel=channel) as tx:
        assert wait_until(lambda: source.connected)
        tx.send(can.Message(arbitration_id=0x18FEF100, data=b'\x01'))
        assert col.wait_for(1)
        assert wait_until(lambda: source.state().reconnects >= 1, timeout=2.0)
        assert 'no frame for 0.1 s' in source.state().last_error
        # the reopened bus receives again (resent: the source reopens every 0.1 s of silence,
        # and a virtual bus only delivers to buses open at the time)
        for _ in range(50):
            tx.send(can.Message(arbitration_id=0x18FEF100, data=b'\x02'))
            if col.wait_for(2, timeout=0.02):
                break
        assert col.frames[1].data == b'\x02'
    col.close()
    with pytest.raises(ConfigError, match='silence_reopen_s'):
        LiveFrameSource('virtual', silence_reopen_s=0)
