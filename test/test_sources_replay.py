# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Paced replay: real time and multiples of it (timing within tolerance), fastest, loop."""

import threading
import time

from brake_monitor.errors import ConfigError
from brake_monitor.frames import CanFrame
from brake_monitor.sources.bag import BagFrameReader, write_bag
from brake_monitor.sources.replay import PacedReplay
import pytest


def frames(n, period, t0=1_700_000_000.0):
    return [CanFrame(t0 + i * period, 0x18FEF100, True, bytes([i & 0xFF]), 1) for i in range(n)]


def emission_times(replay):
    start = time.monotonic()
    out = []
    for frame in replay:
        out.append((time.monotonic() - start, frame))
    return out


@pytest.mark.parametrize('speed', [1.0, 4.0])
def test_real_time_and_multiples(speed):
    recorded = frames(31, 0.02)  # 0.6 s of recording
    got = emission_times(PacedReplay(recorded, speed=speed))
    t0 = recorded[0].timestamp
    for elapsed, frame in got:
        due = (frame.timestamp - t0) / speed
        assert due - 0.002 <= elapsed <= due + 0.03  # never early, at most 30 ms late
    assert got[-1][0] == pytest.approx(0.6 / speed, abs=0.03)
    assert [f for _, f in got] == recorded


def test_as_fast_as_possible():
    recorded = frames(50_000, 0.072)  # one hour of recording
    start = time.monotonic()
    replay = PacedReplay(recorded, speed=0)
    assert sum(1 for _ in replay) == 50_000
    assert time.monotonic() - start < 2.0
    assert replay.frames == 50_000


def test_loop_over_a_bag_restamps_passes(tmp_path):
    bag = tmp_path / 'bag'
    write_bag(bag, frames(10, 0.01))
    stop = threading.Event()
    replay = PacedReplay(BagFrameReader(bag), speed=0, loop=True, stop=stop)
    out = []
    for frame in replay:
        out.append(frame)
        if len(out) == 35:
            stop.set()
    stamps = [f.timestamp for f in out]
    assert len(out) == 35 and replay.loops == 3
    assert all(b - a == pytest.approx(0.01, abs=1e-6) for a, b in zip(stamps, stamps[1:]))
    assert [f.data for f in out[:10]] == [f.data for f in out[10:20]]


def test_loop_without_restamp_repeats_times_in_real_time():
    recorded = frames(6, 0.02)  # 0.1 s span
    stop = threading.Event()
    replay = PacedReplay(recorded, speed=1.0, loop=True, restamp_loops=False, stop=stop)
    got = []
    start = time.monotonic()
    for frame in replay:
        got.append((time.monotonic() - start, frame))
        if len(got) == 18:
            stop.set()
    assert [f.timestamp for _, f in got] == [f.timestamp for f in recorded] * 3
    assert got[-1][0] == pytest.approx(0.3, abs=0.04)  # three passes of 0.1 s, no gaps


def test_max_gap_and_stop():
    recorded = frames(3, 0.01) + frames(3, 0.01, t0=1_700_003_600.0)  # one-hour hole
    start = time.monotonic()
    assert len(list(PacedReplay(recorded, speed=1.0, max_gap_s=0.05))) == 6
    assert time.monotonic() - start < 0.2
    stop = threading.Event()
    replay = PacedReplay(recorded, speed=1.0, stop=stop)
    threading.Timer(0.1, stop.set).start()
    start = time.monotonic()
    assert len(list(replay)) == 3  # the wait through the hole is interrupted
    assert time.monotonic() - start < 0.5


def test_bad_speed():
    with pytest.raises(ConfigError, match='speed'):
        PacedReplay([], speed=-1)
