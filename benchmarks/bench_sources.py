# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Benchmark: frame sources in frames/s (bags, logs), and bag replay end to end.

- bags: one bag per storage (sqlite3, MCAP) of ``--frames`` can_msgs/msg/Frame messages written
  by BagFrameWriter; read with the hand-written struct CDR decoder (default) and with rosbags'
  generic deserializer (``decoder='rosbags'``), and the bare rosbags message iteration (no
  decoding) as the floor;
- logs: the same frames as candump ``-l`` read by our parser and by python-can's
  CanutilsLogReader, and as candump console format;
- replay: bag -> PacedReplay(speed=0) -> J1939Decoder, i.e. what ``brake-monitor decode`` and
  as-fast-as-possible bag replay do, reported as multiples of real time for a bus of
  ``--bus-rate`` frames/s (target: >= 200x for 1,000 frames/s).

The frames are a J1939 mix (EEC1, CCVS1 from several sources, EBC1, ERC1, AMB, VDHR, 11-bit
noise) at ``--bus-rate`` frames/s. Each timing is the best of ``--repeat`` runs.

Usage: ``python benchmarks/bench_sources.py [--frames 360000] [--repeat 3] [--bus-rate 1000]``.
"""

import argparse
from pathlib import Path
import platform
import random
import tempfile

from bench_timing import best
from brake_monitor.frames import CanFrame
from brake_monitor.sources.bag import BagFrameReader, write_bag
from brake_monitor.sources.logfile import LogFrameReader, write_candump
from brake_monitor.sources.replay import PacedReplay

IDS = (0x0CF00400, 0x0CF00421, 0x18FEF100, 0x18FEF117, 0x14FEF121, 0x18F0010B, 0x0CF0000F,
       0x18FEF500, 0x18FEC100)


def make_frames(n, rate, seed=1):
    """Return ``n`` frames at ``rate`` frames/s: J1939 identifiers plus some 11-bit frames."""
    rnd = random.Random(seed)
    t0 = 1_700_000_000.0
    frames = []
    for i in range(n):
        data = rnd.randbytes(8)
        if i % 20 == 19:
            frames.append(CanFrame(t0 + i / rate, 0x301, False, data, 8, channel='can'))
        else:
            frames.append(CanFrame(t0 + i / rate, IDS[i % len(IDS)], True, data, 8,
                                   channel='can'))
    return frames


def count(iterable):
    n = 0
    for _ in iterable:
        n += 1
    return n


def raw_iteration(path):
    """Return the number of messages rosbags yields without any decoding."""
    from rosbags.rosbag2 import Reader
    with Reader(path) as reader:
        return count(reader.messages())


def replay_decode(path):
    from brake_monitor.j1939.decoder import J1939Decoder
    decoder = J1939Decoder()
    decode = decoder.decode
    n = 0
    for frame in PacedReplay(BagFrameReader(path), speed=0):
        decode(frame)
        n += 1
    return n


def main(argv=None):
    """Run the benchmark and print frames/s."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--frames', type=int, default=360_000)
    parser.add_argument('--repeat', type=int, default=3)
    parser.add_argument('--bus-rate', type=float, default=1000.0)
    args = parser.parse_args(argv)
    n = args.frames
    frames = make_frames(n, args.bus_rate)
    print(f'{platform.python_implementation()} {platform.python_version()} on '
          f'{platform.machine()}; {n} frames ({n / args.bus_rate:.0f} s at '
          f'{args.bus_rate:.0f} frames/s), best of {args.repeat}')
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for storage in ('sqlite3', 'mcap'):
            bag = tmp / f'bag_{storage}'
            t, _ = best(lambda: write_bag(bag, frames, storage=storage), 1)
            rows.append((f'bag write {storage}', n / t))
            t, got = best(lambda: raw_iteration(bag), args.repeat)
            assert got == n
            rows.append((f'bag {storage}: rosbags iteration only (floor)', n / t))
            for decoder in ('struct', 'rosbags'):
                t, got = best(lambda: count(BagFrameReader(bag, decoder=decoder)),
                              args.repeat)
                assert got == n
                rows.append((f'bag read {storage}, {decoder} CDR decoding', n / t))
            try:
                t, got = best(lambda: replay_decode(bag), args.repeat)
            except ImportError:
                continue
            assert got == n
            rows.append((f'bag {storage} -> replay(speed=0) -> J1939Decoder', n / t))
        log = tmp / 'frames.log'
        console = tmp / 'console.log'
        write_candump(log, frames)
        write_candump(console, frames, console=True)
        t, got = best(lambda: count(LogFrameReader(log)), args.repeat)
        assert got == n
        rows.append(('candump -l, ours', n / t))
        import can
        t, got = best(lambda: count(can.CanutilsLogReader(log)), args.repeat)
        assert got == n
        rows.append(('candump -l, python-can CanutilsLogReader', n / t))
        t, got = best(lambda: count(LogFrameReader(console)), args.repeat)
        assert got == n
        rows.append(('candump console, ours', n / t))
    width = max(len(r[0]) for r in rows)
    print(f'{"source":<{width}}  {"frames/s":>10}  {"x real time":>11}')
    for name, rate in rows:
        print(f'{name:<{width}}  {rate:>10,.0f}  {rate / args.bus_rate:>10.0f}x')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
