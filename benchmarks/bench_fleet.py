# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Benchmark: ``brake-monitor fleet`` on 1 and 2 Dask workers over the same drives.

The drives are simulated by the package's simulator (``brake-monitor simulate``, the
``steep_short`` profile, a different seed and start each, ``--duration`` s each) and cached
(``--cache``). Each run is :func:`brake_monitor.fleet.dask_runner.run_fleet` into a fresh
output folder, timed from the call to the merged table (the LocalCluster's start and stop
included, as a user waits for them); the figure is drive-hours replayed per wall-clock hour.
The speed-up is the 2-worker figure over the 1-worker one. The machine's other load is not
controlled: the CPU count and load average are printed beside the figures.

``--memory`` also replays a drive of ``D`` and one of ``4 D`` seconds (the long G4218 route
of paper Table 1, with background traffic to 1,000 frames/s, so that the long one spans
many 65,536-frame chunks), each in a fresh
process, and prints their peak RSS: a pipeline that streams holds the same memory whatever
the length of the drive.

Usage: ``python benchmarks/bench_fleet.py [--drives 4] [--duration 240] [--memory]``.
"""

import argparse
import os
from pathlib import Path
import subprocess
import sys
import tempfile
import time

from brake_monitor import cli
from brake_monitor.fleet.dask_runner import run_fleet
from brake_monitor.fleet.discovery import discover
from brake_monitor.fleet.mapping import load_mapping


def make_drives(folder, count, duration_s, profile='steep_short', rate_fps=0.0):
    """Simulate ``count`` drives of ``duration_s`` into ``folder`` (cached); return it."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for i in range(count):
        path = folder / f'{profile}_{i:02d}_{int(duration_s)}s'
        if path.exists():
            continue
        status = cli.main(['simulate', '--profile', profile, '--seed', str(10 + i),
                           '--duration', str(duration_s), '--start-time',
                           str(1747706400 + 86400 * i), '--rate', str(rate_fps),
                           '--out', str(path), '--quiet'])
        if status != 0:
            raise SystemExit(f'brake-monitor simulate failed ({status})')
    return folder


def one_run(drives, out, workers):
    """Run the fleet on ``workers`` workers; return (wall s, FleetResult)."""
    start = time.perf_counter()
    result = run_fleet(drives, load_mapping(None), out, workers=workers, plot=False)
    return time.perf_counter() - start, result


def memory_of_one_drive(path):
    """
    Replay ``path`` with replay_drive in a fresh process.

    Return ``(peak RSS MB, frames, duration s, peak of the Python heap MB)``; the last is
    tracemalloc's peak of traced allocations during the replay (numpy arrays included).
    """
    code = ('import sys, tracemalloc; from brake_monitor.fleet.drive import replay_drive; '
            'from brake_monitor.fleet.discovery import drive_of; '
            'tracemalloc.start(); '
            'row = replay_drive(drive_of(sys.argv[1])); '
            'assert row["status"] != "failed", row["error"]; '
            'print(row["worker_peak_rss_mb"], row["frames"], row["duration_s"], '
            'tracemalloc.get_traced_memory()[1] / 1e6)')
    out = subprocess.run([sys.executable, '-c', code, str(path)], check=True,
                         capture_output=True, text=True).stdout.split()
    return float(out[0]), int(out[1]), float(out[2]), float(out[3])


def main():
    """Run the benchmark and print its figures."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--drives', type=int, default=4, help='drives (default 4)')
    ap.add_argument('--duration', type=float, default=240.0, help='s per drive (default 240)')
    ap.add_argument('--cache', default=os.path.join(tempfile.gettempdir(),
                                                    'brake_monitor_bench_fleet'),
                    help='folder of the simulated drives (reused)')
    ap.add_argument('--memory', action='store_true',
                    help='also: peak RSS of a drive of D and of 4 D seconds')
    args = ap.parse_args()
    folder = make_drives(args.cache, args.drives, args.duration)
    drives = [d for d in discover([folder])
              if Path(d.path).name.startswith('steep_short')
              and d.path.endswith(f'_{int(args.duration)}s')]
    print(f'{len(drives)} drives x {args.duration:.0f} s, {os.cpu_count()} CPUs, load '
          f'average {os.getloadavg()[0]:.1f}')
    figures = {}
    with tempfile.TemporaryDirectory() as tmp:
        for workers in (1, 2):
            wall, result = one_run(drives, Path(tmp) / f'w{workers}', workers)
            if result.failed:
                raise SystemExit(f'{result.failed} drives failed: {result.failures}')
            drive_h = result.drive_s / 3600.0
            figures[workers] = drive_h / (wall / 3600.0)
            print(f'{workers} worker(s): {drive_h:.2f} drive-hours in {wall:.1f} s wall = '
                  f'{figures[workers]:.0f} drive-hours per hour')
    print(f'speed-up 2 workers / 1 worker: {figures[2] / figures[1]:.2f}x')
    if args.memory:
        for seconds in (args.duration, 4 * args.duration):
            folder = make_drives(args.cache, 1, seconds, 'g4218', 1000.0)
            path = folder / f'g4218_00_{int(seconds)}s'
            rss, frames, dur, heap = memory_of_one_drive(path)
            print(f'one drive of {dur:.0f} s ({frames} frames, '
                  f'{sum(p.stat().st_size for p in path.iterdir()) / 1e6:.1f} MB): peak RSS '
                  f'{rss:.0f} MB, peak traced heap during the replay {heap:.1f} MB')


if __name__ == '__main__':
    main()
