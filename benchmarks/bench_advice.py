# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Figures of the advice (issue 10): how often it speaks, how often it changes, what speed it allows.

Drives, each replayed with the default configuration (Table 2 truck) through
:class:`~brake_monitor.replay.pipeline.ReplayPipeline` (what ``brake-monitor replay`` runs):

- the bundled bag ``bags/steep_short`` (4 km at 6-8 %, 40 km/h);
- a simulated level road (a 6 km flat CSV profile at 50 km/h: throttle, no braking);
- a simulated drive over the G4218 route of Table 1 (both sections and the 11 km between,
  60 km/h; ``brake-monitor simulate --profile g4218``; ``--sections`` for section 1 only);
- the real recordings in ``../shared/data/j1939_real`` (fractions of a second each).

Per drive: steps; the share of steps with gear advice on level stretches (|grade| < 1 %) and on
descending ones (grade <= -1 %; the truth's grade when the recording has it, else the
estimate's); the share where the recommended gear differs from the engaged one (what the
advisor before issue 10 told the driver at every step); changes of the gear advice per km;
the range of the maximum safe speed and of GSRS's weight-specific speed; the status levels;
the advisor's time per estimate.

Usage: ``python benchmarks/bench_advice.py [--quick] [--keep DIR]``.
"""

import argparse
import math
from pathlib import Path
import shutil
import tempfile
import time

from brake_monitor import cli
from brake_monitor.errors import BrakeMonitorError
from brake_monitor.replay.pipeline import ReplayPipeline
from brake_monitor.sources import open_frame_source

ROOT = Path(__file__).resolve().parent.parent
REAL = ROOT.parent / 'shared' / 'data' / 'j1939_real'
LEVEL_GRADE = 0.01
LEVELS = ('OK', 'WARN', 'ERROR', 'STALE')


class Keep:
    """Replay sink keeping the steps."""

    def __init__(self):
        self.steps = []

    def measurements(self, ms):
        """Ignore decoded measurements."""

    def step(self, step):
        """Keep one Step."""
        self.steps.append(step)


def replay(path):
    """Return the Steps of replaying ``path`` and the advisor's seconds per estimate."""
    keep = Keep()
    pipeline = ReplayPipeline()
    pipeline.run_source(open_frame_source(path), keep)
    advisor = pipeline.advisor
    estimates = [s.estimate for s in keep.steps]
    fresh = type(advisor)(advisor.config, {**_advisor_params()})
    start = time.perf_counter()
    for e in estimates:
        fresh.advise(e)
    per_step = (time.perf_counter() - start) / max(len(estimates), 1)
    return keep.steps, per_step


def _advisor_params():
    from brake_monitor.settings.files import load_parameters
    return load_parameters().for_node('advisor')


def figures(steps, truth_grades=None):
    """Return the figures of one drive as a dict."""
    n = len(steps)
    if n == 0:
        return {'steps': 0}
    grades = truth_grades or [s.estimate.grade for s in steps]
    advice = [s.advice.gear_advice for s in steps]
    differ = [bool(s.advice.recommended_gear and s.estimate.gear and
                   s.advice.recommended_gear != s.estimate.gear) for s in steps]
    level = [i for i, g in enumerate(grades) if abs(g) < LEVEL_GRADE]
    down = [i for i, g in enumerate(grades) if g <= -LEVEL_GRADE]
    changes = sum(1 for a, b in zip(advice, advice[1:]) if a != b)
    km = (steps[-1].estimate.distance_m - steps[0].estimate.distance_m) / 1000.0

    def share(idx, flags):
        return 100.0 * sum(1 for i in idx if flags[i]) / len(idx) if idx else math.nan

    speeds = [s.advice.max_safe_speed_mps * 3.6 for s in steps]
    gsrs = [s.advice.gsrs_safe_speed_mps * 3.6 for s in steps
            if math.isfinite(s.advice.gsrs_safe_speed_mps)]
    levels = [s.advice.status_level for s in steps]
    return {'steps': n, 'km': km, 'level_steps': len(level), 'down_steps': len(down),
            'advice_level_pct': share(level, advice), 'advice_down_pct': share(down, advice),
            'differ_level_pct': share(level, differ), 'differ_down_pct': share(down, differ),
            'changes': changes, 'changes_per_km': changes / km if km > 0 else math.nan,
            'max_speed_kmh': (min(speeds), max(speeds)),
            'gsrs_kmh': (min(gsrs), max(gsrs)) if gsrs else (math.nan, math.nan),
            'status': {LEVELS[lv]: 100.0 * levels.count(lv) / n for lv in set(levels)},
            'gearbox_disagrees': steps[-1].advice.gearbox_disagrees}


def truth_grades_of(path, steps):
    """Return the truth grade at each step from the simulator's truth CSV (None if absent)."""
    import csv
    import numpy as np
    csv_path = Path(str(path) + '.truth.csv')
    if not csv_path.exists():
        return None
    with open(csv_path, newline='') as f:
        rows = list(csv.DictReader(f))
    t = np.array([float(r['time_s']) for r in rows])
    g = np.array([float(r['grade']) for r in rows])
    return np.interp([s.timestamp for s in steps], t, g).tolist()


def simulate(path, *options):
    """Run ``brake-monitor simulate`` with a truth CSV; return the seconds taken."""
    start = time.perf_counter()
    status = cli.main(['simulate', '--out', str(path), '--truth-csv', str(path) + '.truth.csv',
                       '--quiet', *options])
    if status != 0:
        raise SystemExit(f'brake-monitor simulate {options} failed ({status})')
    return time.perf_counter() - start


def show(name, f, per_step_s=None):
    """Print one drive's figures."""
    if f['steps'] == 0:
        print(f'{name}: no output step (no speed)')
        return
    lo, hi = f['max_speed_kmh']
    glo, ghi = f['gsrs_kmh']
    status = ', '.join(f'{k} {v:.0f} %' for k, v in sorted(f['status'].items()))
    print(f'{name}: {f["steps"]} steps, {f["km"]:.2f} km '
          f'({f["level_steps"]} level, {f["down_steps"]} descending)')
    print(f'  gear advice: level {f["advice_level_pct"]:.1f} %, descending '
          f'{f["advice_down_pct"]:.1f} % of steps; {f["changes"]} changes '
          f'({f["changes_per_km"]:.2f} per km)')
    print(f'  before issue 10 (recommended != engaged at every step): level '
          f'{f["differ_level_pct"]:.1f} %, descending {f["differ_down_pct"]:.1f} %')
    print(f'  maximum safe speed {lo:.1f}-{hi:.1f} km/h; GSRS weight-specific speed '
          f'{glo:.1f}-{ghi:.1f} km/h; status {status}'
          + ('; gearbox differs from the configured one' if f['gearbox_disagrees'] else ''))
    if per_step_s is not None:
        print(f'  advisor: {per_step_s * 1e6:.0f} us per estimate')


def main():
    """Run the drives and print their figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--quick', action='store_true',
                        help='G4218 section 1 only (18 km) instead of the whole route')
    parser.add_argument('--keep', type=Path, help='keep the simulated drives in this folder')
    args = parser.parse_args()
    tmp = Path(args.keep or tempfile.mkdtemp(prefix='bench_advice_'))
    tmp.mkdir(parents=True, exist_ok=True)
    try:
        steps, per = replay(ROOT / 'bags' / 'steep_short')
        show('bundled bag steep_short', figures(steps), per)
        flat = tmp / 'level.csv'
        flat.write_text('chainage_m,elevation_m\n0,500\n6000,500\n')
        level = tmp / 'level_bag'
        if not level.exists():
            simulate(level, '--profile', str(flat), '--speed', '50')
        steps, per = replay(level)
        truth = truth_grades_of(level, steps)
        show('simulated level road (6 km, 50 km/h)', figures(steps, truth), per)
        profile = 'g4218_section1' if args.quick else 'g4218'
        g4218 = tmp / f'{profile}_bag'
        if not g4218.exists():
            took = simulate(g4218, '--profile', profile, '--speed', '60')
            print(f'(simulated {profile} in {took:.0f} s)')
        steps, per = replay(g4218)
        show(f'simulated {profile} at 60 km/h', figures(steps, truth_grades_of(g4218, steps)),
             per)
        for path in sorted(REAL.glob('*')) if REAL.is_dir() else []:
            if path.name == 'README.md':
                continue
            try:
                steps, per = replay(path)
            except BrakeMonitorError as err:
                print(f'{path.name}: {err}')
                continue
            show(f'real recording {path.name}', figures(steps), per)
    finally:
        if args.keep is None:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == '__main__':
    main()
