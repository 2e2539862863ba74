# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Benchmark: offline bag replay of a 1-hour field-test bag at 1,000 frames/s (target >= 200x).

The bag is made by the package's simulator (``brake-monitor simulate``): the G4218 route of
paper Table 1 (both test sections and the 11.148 km between them) at 48 km/h for one hour,
the standard J1939 groups at their J1939-71 rates plus the other ECUs' background traffic up
to 1,000 frames/s (``--rate``), thermocouples and truth on their own topics, zstd-compressed
MCAP. It is cached (``--cache``) and reused.

Stages, each timed on the whole bag (best of ``--repeat``):

1. read: the bag's CAN frames in columns (``BagFrameReader.read_arrays``, what replay reads);
2. ingest: + J1939 decoding and source selection (``ReplayPipeline(estimate=False)``);
3. replay: + estimator and advisor, the whole offline pipeline (``ReplayPipeline``), what
   ``brake-monitor replay BAG`` runs without outputs: the benchmarked figure;
4. ``--outputs``: ``brake-monitor replay`` with CSV and plot (and ``--mcap``: MCAP too).

Real-time factor = recording time / wall time. ``--profile`` adds a cProfile of stage 3,
summed per module (whose code the time is spent in).

Usage: ``python benchmarks/bench_replay.py [--duration 3600] [--rate 1000] [--repeat 1]
[--profile] [--outputs] [--mcap]``.
"""

import argparse
import os
from pathlib import Path
import platform
import shutil
import tempfile
import time

from bench_timing import best
from brake_monitor import cli
from brake_monitor.replay.pipeline import ReplayPipeline
from brake_monitor.sources.bag import BagFrameReader

TARGET_X = 200.0


def make_bag(path, duration_s, rate_fps, speed_kmh=48.0):
    """Simulate the benchmark bag into ``path`` (unless it exists); return the seconds taken."""
    if Path(path).exists():
        return None
    start = time.perf_counter()
    status = cli.main(['simulate', '--profile', 'g4218', '--speed', str(speed_kmh),
                       '--duration', str(duration_s), '--rate', str(rate_fps),
                       '--out', str(path), '--quiet'])
    if status != 0:
        raise SystemExit(f'brake-monitor simulate failed ({status})')
    return time.perf_counter() - start


def read_only(bag):
    """Read every frame in columns (what replay reads); return (frames, first, last time)."""
    n, first, last = 0, None, None
    for arrays in BagFrameReader(bag).read_arrays():
        if len(arrays):
            first = float(arrays.timestamp[0]) if first is None else first
            last = float(arrays.timestamp[-1])
            n += len(arrays)
    return n, first, last


def profile_replay(bag, top=25):
    """Print a cProfile of the full pipeline, summed per module, and the top functions."""
    import cProfile
    import pstats
    prof = cProfile.Profile()
    pipeline = ReplayPipeline()
    prof.enable()
    pipeline.run_source(BagFrameReader(bag))
    prof.disable()
    stats = pstats.Stats(prof)
    per_module = {}
    for (filename, _, _), (_, _, tottime, _, _) in stats.stats.items():
        key = filename.split('site-packages/')[-1]
        key = key.split('brake_monitor/', 1)[-1] if 'brake_monitor/' in key else key
        per_module[key] = per_module.get(key, 0.0) + tottime
    total = sum(per_module.values())
    print(f'\nprofile (cProfile, {total:.1f} s with profiling overhead), time by module:')
    for key, t in sorted(per_module.items(), key=lambda kv: -kv[1])[:15]:
        print(f'  {t:7.2f} s  {100 * t / total:5.1f} %  {key}')
    print(f'\ntop {top} functions by own time:')
    stats.sort_stats('tottime').print_stats(top)


def main():
    """Run the benchmark and print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--duration', type=float, default=3600.0, help='bag length (s)')
    parser.add_argument('--rate', type=float, default=1000.0, help='bus load (frames/s)')
    parser.add_argument('--cache', default=os.path.join(tempfile.gettempdir(),
                                                        'brake_monitor_bench'),
                        help='folder of the generated bag (reused)')
    parser.add_argument('--bag', help='replay this bag instead of the generated one')
    parser.add_argument('--repeat', type=int, default=1, help='best of N runs per stage')
    parser.add_argument('--profile', action='store_true', help='cProfile the full replay')
    parser.add_argument('--outputs', action='store_true',
                        help='also time brake-monitor replay with --csv and --plot')
    parser.add_argument('--mcap', action='store_true', help='with --outputs: and --out MCAP')
    args = parser.parse_args()

    if args.bag:
        bag = Path(args.bag)
    else:
        Path(args.cache).mkdir(parents=True, exist_ok=True)
        bag = Path(args.cache) / f'g4218_{args.duration:.0f}s_{args.rate:.0f}fps'
        made = make_bag(bag, args.duration, args.rate)
        if made is not None:
            print(f'generated {bag} in {made:.1f} s')
    size = sum(p.stat().st_size for p in bag.rglob('*')) if bag.is_dir() else \
        bag.stat().st_size
    print(f'bag: {bag} ({size / 1e6:.0f} MB)')
    print(f'machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, '
          f'Python {platform.python_version()}')

    t_read, (frames, first, last) = best(lambda: read_only(bag), args.repeat)
    span = last - first
    print(f'recording: {frames} frames over {span:.1f} s ({frames / span:.0f} frames/s)\n')
    rows = [('read frames (BagFrameReader.read_arrays)', t_read)]
    t_ingest, s_ingest = best(
        lambda: ReplayPipeline(estimate=False).run_source(BagFrameReader(bag)), args.repeat)
    rows.append(('+ J1939 ingest (decode, source selection)', t_ingest))
    t_full, s_full = best(lambda: ReplayPipeline().run_source(BagFrameReader(bag)), args.repeat)
    rows.append(('+ estimator + advisor = replay', t_full))
    if args.outputs:
        out = Path(tempfile.mkdtemp(prefix='bench_replay_'))
        extra = ['--out', str(out / 'replay.mcap')] if args.mcap else []
        start = time.perf_counter()
        cli.main(['replay', str(bag), '--csv', str(out / 'replay.csv'), '--plot',
                  str(out / 'replay.png'), '--quiet', '--progress', 'never', *extra])
        label = 'brake-monitor replay --csv --plot' + (' --out' if args.mcap else '')
        rows.append((label, time.perf_counter() - start))
        shutil.rmtree(out, ignore_errors=True)

    print(f'{"stage":48s} {"wall s":>8s} {"frames/s":>10s} {"x real time":>12s}')
    for label, t in rows:
        print(f'{label:48s} {t:8.2f} {frames / t:10.0f} {span / t:12.0f}')
    print(f'\nmeasurements {s_ingest.measurements}, output steps {s_full.steps}, advice '
          f'{s_full.advice}')
    factor = span / t_full
    verdict = 'meets' if factor >= TARGET_X else 'MISSES'
    print(f'replay: {factor:.0f}x real time; {verdict} the {TARGET_X:.0f}x target')
    if args.profile:
        profile_replay(bag)


if __name__ == '__main__':
    main()
