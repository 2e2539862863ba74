# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Benchmark: grade and mass from the force balance, fused with GNSS (issue 9, part 2).

Simulated routes (``sim.truck.simulate`` + ``sim.writer.FieldLogger``, the frames a logger
records, decoded by ``J1939Ingest`` and fed to the ``Estimator``): a rolling route (climbs and
descents of +-3 % around -0.5 %, driving and engine braking without service brakes) and the
first G4218 test section (descents, service brakes). The truck's mass differs from
``vehicle.mass_kg`` (``--mass``); by default the simulator's independent truth (its own
engine friction, compression brake and road loads, reported in EEC1/EEC3/ERC1 as an ECU
reports them; ``--truth paper`` for the paper truth, whose ERC1 carries the whole Table 6
engine brake and whose SPN 513 is the net torque). Each route is replayed three ways:

- ``gnss``: all streams (GNSS altitude with Gauss-Markov errors, tunnels, CVW);
- ``no_gnss``: VP and VDS dropped (no altitude at all);
- ``no_cvw``: CVW dropped (the mass from the force balance alone), GNSS kept.

Prints per route and case: grade RMS against the truth (after ``--warmup`` s), the mass and
its error after 5 minutes of driving, the force-balance windows made and applied, and
the targets: grade RMS <= 0.2 % with GNSS, <= 0.5 % without; mass within 3 % after 5 min.

Usage: ``python benchmarks/bench_grade_mass.py [--duration 600] [--mass 43000] [--seed 1]``
"""

import argparse
import math
import time

from brake_monitor.estimation.estimator import Estimator
from brake_monitor.j1939.ingest import J1939Ingest
from brake_monitor.physics.road_profile import RoadProfile
from brake_monitor.settings.model import load_config
from brake_monitor.sim.profiles import Block, get_profile, synthetic_profile
from brake_monitor.sim.truck import simulate, TruckSettings
from brake_monitor.sim.writer import FieldLogger, LoggerSettings, PGN
import numpy as np

GNSS_PGNS = (PGN['VP'], PGN['VDS'])
CVW_PGNS = (PGN['CVW'],)
CASES = {'gnss': (), 'no_gnss': GNSS_PGNS, 'no_cvw': CVW_PGNS, 'no_gnss_no_cvw':
         GNSS_PGNS + CVW_PGNS}


def rolling_profile(seed: int = 1) -> RoadProfile:
    """Return an 8 km rolling route: +-3 % grades around -0.5 % (40 m drop)."""
    return synthetic_profile('rolling', (Block('rolling', 8000.0, 40.0, 0.03,
                                               (300.0, 900.0)),), 600.0, seed)


def pgn_of(can_id: int) -> int:
    """Return the PGN of a 29-bit J1939 identifier (PDU1: destination dropped)."""
    pf = (can_id >> 16) & 0xFF
    pgn = (can_id >> 8) & 0x3FFFF
    return pgn & 0x3FF00 if pf < 240 else pgn


def replay(frames, drop_pgns, config, params=None):
    """Return the Estimates of ``frames`` without the PGNs ``drop_pgns`` (and the Estimator)."""
    ingest = J1939Ingest()
    est = Estimator(config, params)
    drop = set(drop_pgns)
    out = []
    for f in frames:
        if drop and pgn_of(f.arbitration_id) in drop:
            continue
        for m in ingest.feed(f):
            out.extend(est.update(m))
    out.extend(est.flush())
    return out, est


def figures(result, estimates, start_s, warmup_s):
    """Return (grade RMS, force-balance share, mass at 5 min, its std) against the truth."""
    t = np.array([e.timestamp for e in estimates]) - start_s
    grade = np.array([e.grade for e in estimates])
    truth = result.at('grade', t)
    keep = t >= warmup_s
    rms = float(np.sqrt(np.mean((grade[keep] - truth[keep]) ** 2)))
    fb = np.array([e.grade_force_balance == e.grade_force_balance for e in estimates])
    k5 = int(np.searchsorted(t, 300.0))
    k5 = min(k5, len(estimates) - 1)
    return rms, float(np.mean(fb)), estimates[k5].mass_kg, estimates[k5].mass_std_kg


def run_route(name, profile, speed_kmh, mass_kg, duration_s, seed, warmup_s,
              truth='independent', params=None):
    """Simulate one route and print its figures per case."""
    config = load_config()
    t0 = time.perf_counter()
    result = simulate(profile, config, speed_kmh=speed_kmh, duration_s=duration_s, seed=seed,
                      truck=TruckSettings(mass_kg=mass_kg, truth=truth))
    settings = LoggerSettings()
    frames = list(FieldLogger(result, settings).frames())
    drive_s = float(np.sum(np.asarray(result.arrays['throttle']) > 0) * result.dt_s)
    print(f'{name}: {result.duration_s:.0f} s, {len(frames)} frames, truth mass '
          f'{result.mass_kg:.0f} kg (prior {config.vehicle.mass_kg:.0f}), fuel on '
          f'{drive_s:.0f} s, simulated in {time.perf_counter() - t0:.1f} s')
    rows = {}
    for case, drop in CASES.items():
        estimates, est = replay(frames, drop, config, params)
        rms, _, mass, mass_std = figures(result, estimates, settings.start_time_s, warmup_s)
        err = mass / result.mass_kg - 1.0
        rows[case] = (rms, err)
        windows = est.balance_window.counters['windows']
        print(f'  {case:15s} grade RMS {100 * rms:5.2f} %  mass at 5 min {mass:7.0f} +- '
              f'{mass_std:5.0f} kg ({100 * err:+5.1f} %)  force-balance windows '
              f'{windows}, applied '
              f'{est.grade.force_balance_updates}')
    return rows


def main():
    """Run the benchmark and print its figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--duration', type=float, default=600.0)
    parser.add_argument('--mass', type=float, default=46000.0,
                        help='truth mass (kg); vehicle.mass_kg is the estimator prior')
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--warmup', type=float, default=30.0)
    parser.add_argument('--truth', default='independent', choices=('independent', 'paper'),
                        help="simulator truth: a truck of its own (default) or the paper's")
    args = parser.parse_args()
    print(f'truth: {args.truth}')
    routes = (('rolling 60 km/h', rolling_profile(args.seed), 60.0),
              ('g4218_section1 48 km/h', get_profile('g4218_section1', args.seed), 48.0))
    results = {}
    for name, profile, speed in routes:
        results[name] = run_route(name, profile, speed, args.mass, args.duration, args.seed,
                                  args.warmup, args.truth)
    print('targets: grade RMS <= 0.20 % with GNSS, <= 0.50 % without; |mass error| <= 3 % '
          'after 5 min')
    for name, rows in results.items():
        g, n, m = rows['gnss'][0], rows['no_gnss'][0], rows['no_cvw'][1]
        print(f'  {name:24s} gnss {"ok" if g <= 0.002 else "MISSED"}, no GNSS '
              f'{"ok" if n <= 0.005 else "MISSED"}, mass (no CVW) '
              f'{"ok" if abs(m) <= 0.03 else "MISSED"}' + (' ' if math.isfinite(m) else ''))


if __name__ == '__main__':
    main()
