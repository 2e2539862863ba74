# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Benchmark: how fast the simulator makes a field-test bag (the replay benchmark's 1-hour bag).

Times the three stages of ``brake-monitor simulate`` separately, in one process: the physics
(truck, driver, drums at ``--dt``), the frame schedule (J1939 encoding, jitter, bus
serialisation, background traffic up to ``--rate``) and writing the MCAP bag (zstd chunks).
Prints frames, frames/s of the bag, wall time per stage, the bag size and the peak memory.

Usage: ``python benchmarks/bench_simulate.py [--profile g4218] [--speed 48] [--duration 3600]
[--rate 1000] [--out DIR]`` (default: a temporary folder, removed afterwards).
"""

import argparse
from pathlib import Path
import platform
import resource
import shutil
import tempfile
import time

from brake_monitor.settings.model import load_config
from brake_monitor.sim.profiles import get_profile
from brake_monitor.sim.truck import simulate
from brake_monitor.sim.writer import FieldLogger, LoggerSettings


def main():
    """Run the benchmark and print its figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--profile', default='g4218')
    parser.add_argument('--speed', type=float, default=48.0)
    parser.add_argument('--duration', type=float, default=3600.0)
    parser.add_argument('--rate', type=float, default=1000.0)
    parser.add_argument('--dt', type=float, default=0.05)
    parser.add_argument('--out', help='keep the bag here (default: temporary)')
    args = parser.parse_args()
    tmp = None
    if args.out:
        out = Path(args.out)
    else:
        tmp = Path(tempfile.mkdtemp(prefix='bench_simulate_'))
        out = tmp / 'bag'
    config = load_config()
    profile = get_profile(args.profile)
    t0 = time.perf_counter()
    result = simulate(profile, config, speed_kmh=args.speed, duration_s=args.duration,
                      dt_s=args.dt)
    t1 = time.perf_counter()
    logger = FieldLogger(result, LoggerSettings(extra_rate_fps=args.rate))
    frames = logger.frames()
    t2 = time.perf_counter()
    logger.write_bag(out)
    t3 = time.perf_counter()
    size = sum(f.stat().st_size for f in out.iterdir())
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    n = len(frames)
    print(f'python {platform.python_version()}, {platform.machine()}')
    print(f'profile {profile.name} at {args.speed:g} km/h: {result.duration_s:.0f} s simulated, '
          f'{len(result.time_s)} physics steps of {args.dt:g} s')
    print(f'frames: {n} ({n / result.duration_s:.0f} frames/s of bag time)')
    print(f'physics   {t1 - t0:7.2f} s wall')
    print(f'schedule  {t2 - t1:7.2f} s wall')
    print(f'write     {t3 - t2:7.2f} s wall ({n / (t3 - t2):,.0f} frames/s)')
    print(f'total     {t3 - t0:7.2f} s wall, {result.duration_s / (t3 - t0):.0f}x real time')
    print(f'bag {size / 1e6:.1f} MB, peak memory {peak_mb:.0f} MB')
    if tmp is not None:
        shutil.rmtree(tmp)


if __name__ == '__main__':
    main()
