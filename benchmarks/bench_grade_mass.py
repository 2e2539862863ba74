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

``--split`` adds per case where the grade error comes from: RMS and share of the squared
error per phase of the truth (GNSS outage, gear shift, service braking, fuel cut, driving),
with and without a force-balance window in the last 2 s, the window alone against the truth
(bias, RMS, claimed std) and the grade NEES. ``--gnss-model two_component`` records the GNSS
with the two-component vertical error (sim/writer.py LoggerSettings.gnss_error_model; the
default is the old Gauss-Markov one), ``--profile`` gives the estimator a surveyed profile of
the route (truth + 0.1 % grade error) as a grade measurement, ``--set NAME=VALUE`` overrides
an estimator parameter.

Usage: ``python benchmarks/bench_grade_mass.py [--duration 600] [--mass 43000] [--seed 1]
[--truth paper] [--gnss-model two_component] [--profile] [--split] [--set NAME=VALUE]``
"""

import argparse
import math
import time

from brake_monitor.estimation.estimator import Estimator
from brake_monitor.j1939.ingest import J1939Ingest
from brake_monitor.physics.road_profile import RoadProfile
from brake_monitor.settings.model import load_config
from brake_monitor.sim.profiles import Block, get_profile, surveyed_elevation_m, \
    synthetic_profile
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


def replay(frames, drop_pgns, config, params=None, road_profile=None):
    """
    Return the Estimates of ``frames`` without the PGNs ``drop_pgns`` (and the Estimator).

    ``est.fb_counts`` holds, per Estimate, the force-balance updates applied so far;
    ``road_profile``: given to the estimator as a grade measurement (set_road_profile).
    """
    ingest = J1939Ingest()
    est = Estimator(config, params)
    if road_profile is not None:
        est.set_road_profile(road_profile)
    drop = set(drop_pgns)
    out = []
    counts = []
    for f in frames:
        if drop and pgn_of(f.arbitration_id) in drop:
            continue
        for m in ingest.feed(f):
            new = est.update(m)
            out.extend(new)
            counts.extend([est.grade.force_balance_updates] * len(new))
    new = est.flush()
    out.extend(new)
    counts.extend([est.grade.force_balance_updates] * len(new))
    est.fb_counts = np.array(counts)
    return out, est


#: Phases of the error split, in priority order (a sample is in the first that applies).
PHASES = ('gnss_outage', 'gear_shift', 'service_brake', 'fuel_cut', 'driving')


def phase_labels(result, logger, t):
    """
    Return each time's phase (index in PHASES) from the truth.

    GNSS outage (tunnel or re-acquiring), gear shift (clutch open or selected != engaged
    within 1 s), service braking (truth service-brake force > 0), fuel cut (no throttle:
    engine braking) or driving.
    """
    tt = result.arrays['time_s']
    shifting = (np.asarray(result.arrays['clutch']) > 0) | (
        np.asarray(result.arrays['selected_gear']) != np.asarray(result.arrays['gear']))
    near = np.convolve(shifting.astype(float), np.ones(41), mode='same') > 0  # +-1 s at 20 Hz
    idx = np.clip(np.searchsorted(tt, t), 0, len(tt) - 1)
    outage = logger.gnss(np.asarray(t, dtype=float))['outage']
    service = np.asarray(result.arrays['service_brake_force_n'])[idx] > 1.0
    throttle = np.asarray(result.arrays['throttle'])[idx] > 0.0
    labels = np.where(outage, 0, np.where(near[idx], 1, np.where(
        service, 2, np.where(throttle, 4, 3))))
    return labels


def phase_split(err, labels, fb_recent):
    """Return a text line per phase: share of time, RMS and share of the squared error."""
    total = float(np.sum(err ** 2)) or 1.0
    lines = []
    for k, name in enumerate(PHASES):
        sel = labels == k
        if np.any(sel):
            lines.append(f'{name} {100 * np.mean(sel):.0f}% t: {100 * _rms(err[sel]):.2f} % '
                         f'({100 * np.sum(err[sel] ** 2) / total:.0f} % of MSE)')
    for name, sel in (('fb<=2s', fb_recent), ('no fb', ~fb_recent)):
        if np.any(sel):
            lines.append(f'{name} {100 * np.mean(sel):.0f}% t: {100 * _rms(err[sel]):.2f} %')
    return lines


def _rms(x):
    return float(np.sqrt(np.mean(np.asarray(x) ** 2))) if len(x) else math.nan


def figures(result, estimates, start_s, warmup_s, logger=None, fb_counts=None):
    """
    Return (grade RMS, split lines, mass at 5 min, its std) against the truth.

    The split (with ``logger`` and ``fb_counts``): RMS per phase, the force-balance window
    alone against the truth (bias, RMS, mean claimed std), and the grade's NEES.
    """
    t = np.array([e.timestamp for e in estimates]) - start_s
    grade = np.array([e.grade for e in estimates])
    truth = result.at('grade', t)
    keep = t >= warmup_s
    err = grade - truth
    rms = float(np.sqrt(np.mean(err[keep] ** 2)))
    k5 = int(np.searchsorted(t, 300.0))
    k5 = min(k5, len(estimates) - 1)
    lines = []
    if logger is not None and fb_counts is not None:
        changed = np.concatenate(([False], np.diff(fb_counts) > 0))
        last = np.maximum.accumulate(np.where(changed, t, -np.inf))
        fb_recent = (t - last) <= 2.0
        labels = phase_labels(result, logger, t)
        lines = phase_split(err[keep], labels[keep], fb_recent[keep])
        fbg = np.array([e.grade_force_balance for e in estimates])
        fbs = np.array([e.grade_force_balance_std for e in estimates])
        sel = changed & keep & np.isfinite(fbg)
        if np.any(sel):
            e_fb = fbg[sel] - truth[sel]
            lines.append(f'window alone: bias {100 * np.mean(e_fb):+.2f} %, RMS '
                         f'{100 * _rms(e_fb):.2f} %, claimed std {100 * np.mean(fbs[sel]):.2f} %')
        std = np.array([e.grade_std for e in estimates])
        nees = float(np.mean((err[keep] / std[keep]) ** 2))
        lines.append(f'grade NEES {nees:.2f} (mean claimed std {100 * np.mean(std[keep]):.2f} %)')
    return rms, lines, estimates[k5].mass_kg, estimates[k5].mass_std_kg


def run_route(name, profile, speed_kmh, mass_kg, duration_s, seed, warmup_s,
              truth='independent', params=None, gnss_model='', split=False,
              use_profile=False):
    """Simulate one route and print its figures per case."""
    config = load_config()
    t0 = time.perf_counter()
    result = simulate(profile, config, speed_kmh=speed_kmh, duration_s=duration_s, seed=seed,
                      truck=TruckSettings(mass_kg=mass_kg, truth=truth))
    settings = LoggerSettings(gnss_error_model=gnss_model) if gnss_model else LoggerSettings()
    logger = FieldLogger(result, settings)
    frames = list(logger.frames())
    drive_s = float(np.sum(np.asarray(result.arrays['throttle']) > 0) * result.dt_s)
    print(f'{name}: {result.duration_s:.0f} s, {len(frames)} frames, truth mass '
          f'{result.mass_kg:.0f} kg (prior {config.vehicle.mass_kg:.0f}), fuel on '
          f'{drive_s:.0f} s, simulated in {time.perf_counter() - t0:.1f} s')
    rows = {}
    for case, drop in CASES.items():
        road = None
        if use_profile:
            road = surveyed_profile(result, logger, positions=PGN['VP'] not in drop)
        estimates, est = replay(frames, drop, config, params, road)
        rms, lines, mass, mass_std = figures(result, estimates, settings.start_time_s,
                                             warmup_s, logger, est.fb_counts)
        err = mass / result.mass_kg - 1.0
        rows[case] = (rms, err)
        windows = est.balance_window.counters['windows']
        print(f'  {case:15s} grade RMS {100 * rms:5.2f} %  mass at 5 min {mass:7.0f} +- '
              f'{mass_std:5.0f} kg ({100 * err:+5.1f} %)  force-balance windows '
              f'{windows}, applied '
              f'{est.grade.force_balance_updates}')
        if split:
            for line in lines:
                print(f'      {line}')
    return rows


def overrides(items):
    """Return the estimator parameters with the ``NAME=VALUE`` items set (None: no item)."""
    if not items:
        return None
    import yaml
    from brake_monitor.settings.files import load_parameters
    params = dict(load_parameters().for_node('estimator'))
    for item in items:
        name, _, value = item.partition('=')
        value = yaml.safe_load(value)
        params[name] = float(value) if isinstance(params.get(name), float) else value
    return params


def surveyed_profile(result, logger, positions, grade_std=0.001, distance_m=200.0,
                     seed=1):
    """
    Return the route as a surveyed profile would give it.

    The truth from the truck's start, its grade off by a Gauss-Markov error (``grade_std``,
    correlated over ``distance_m``), with the logger's WGS 84 positions (``positions``) or
    without (then matched from its start).
    """
    truth = result.profile
    x0 = float(result.arrays['chainage_m'][0])
    prof = truth.between(x0, truth.length_m) if x0 > 0.0 else truth
    x = prof.distances_m + x0
    z = surveyed_elevation_m(x, prof.grades, prof.elevation_m[0], grade_std, distance_m, seed)
    lat = lon = None
    if positions:
        lat, lon, _ = logger.route.at(x)
    return RoadProfile(truth.name + ' (surveyed)', x - x0, z, source='bench_grade_mass',
                       lat_deg=lat, lon_deg=lon)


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
    parser.add_argument('--gnss-model', default='',
                        help="sim GNSS error model (LoggerSettings.gnss_error_model; '' default)")
    parser.add_argument('--profile', action='store_true',
                        help='give the estimator a surveyed profile of the route (truth grade '
                        '+ 0.1 %% Gauss-Markov error over 200 m) as a grade measurement')
    parser.add_argument('--split', action='store_true',
                        help='print the grade error per phase and the window-alone error')
    parser.add_argument('--set', action='append', default=[], metavar='NAME=VALUE',
                        help='override an estimator parameter (YAML value), e.g. '
                        'grade.force_balance.bias_std=0.005')
    args = parser.parse_args()
    params = overrides(args.set)
    print(f'truth: {args.truth}, GNSS model: {args.gnss_model or "default"}, profile: '
          f'{"surveyed" if args.profile else "none"}')
    routes = (('rolling 60 km/h', rolling_profile(args.seed), 60.0),
              ('g4218_section1 48 km/h', get_profile('g4218_section1', args.seed), 48.0))
    results = {}
    for name, profile, speed in routes:
        results[name] = run_route(name, profile, speed, args.mass, args.duration, args.seed,
                                  args.warmup, args.truth, params, args.gnss_model,
                                  args.split, args.profile)
    print('targets: grade RMS <= 0.20 % with GNSS, <= 0.50 % without; |mass error| <= 3 % '
          'after 5 min')
    for name, rows in results.items():
        g, n, m = rows['gnss'][0], rows['no_gnss'][0], rows['no_cvw'][1]
        print(f'  {name:24s} gnss {"ok" if g <= 0.002 else "MISSED"}, no GNSS '
              f'{"ok" if n <= 0.005 else "MISSED"}, mass (no CVW) '
              f'{"ok" if abs(m) <= 0.03 else "MISSED"}' + (' ' if math.isfinite(m) else ''))


if __name__ == '__main__':
    main()
