# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Benchmark: the brake law learned from the pedal (issue 9, estimation/service_brake.py).

Simulates routes with the independent truth (fading linings, sim/lining.py), records them as
a data logger does (FieldLogger), replays them through J1939Ingest and the Estimator, and
prints per route: force-balance windows with the pedal applied, the learned gain kappa x K0
and push-out offset omega, the law's force at the truck's typical pedal against the truth's
force at that pedal (median over the steps within 1 % of it) with the law's claimed relative
std, the share of steps whose drum input came from the pedal, and the service-brake energy of
the drum input against the truth's.

    python benchmarks/bench_service_brake.py [--duration 420] [--set NAME=VALUE ...]
"""

import argparse
import time

from brake_monitor.estimation.estimator import Estimator
from brake_monitor.estimation.service_brake import law_relative_std
from brake_monitor.j1939.ingest import J1939Ingest
from brake_monitor.settings.files import load_parameters
from brake_monitor.settings.model import load_config
from brake_monitor.sim.profiles import builtin_profile
from brake_monitor.sim.truck import simulate, TruckSettings
from brake_monitor.sim.writer import FieldLogger
import numpy as np
import yaml

ROUTES = (('steep_short', 40.0), ('g4218_section1', 48.0))


def run(name, speed_kmh, duration_s, params):
    """Simulate, replay and print one route's figures."""
    config = load_config()
    t0 = time.perf_counter()
    result = simulate(builtin_profile(name), config, speed_kmh=speed_kmh,
                      duration_s=duration_s, seed=11, truck=TruckSettings(truth='independent'))
    est = Estimator(config, params)
    ingest = J1939Ingest()
    out = []
    for frame in FieldLogger(result).frames():
        for m in ingest.feed(frame):
            out.extend(est.update(m))
    out.extend(est.flush())
    a = result.arrays
    g = est.grade
    u = est.pedal_chamber.typical_applied
    demand = a['brake_demand_kpa'] / 800.0
    near = (a['service_brake_force_n'] > 1000.0) & (np.abs(demand - u) < 0.01)
    truth = float(np.median(a['service_brake_force_n'][near])) if np.any(near) else np.nan
    law = est.brake_gain_prior_n * (g.brake_gain * u - g.pedal_offset)
    rel = law_relative_std(g.brake_gain, g.pedal_offset, g.brake_law_covariance, u)
    dt = np.diff([e.timestamp for e in out], prepend=out[0].timestamp)
    energy = float(np.sum([e.service_brake_power_w for e in out] * dt)) / 1e6
    pedal_share = float(np.mean([e.service_brake_source == 1.0 for e in out]))
    lining = a.get('lining_factor')
    fade = f', lining factor {lining.min():.3f}-{lining.max():.3f}' if lining is not None else ''
    print(f'{name} {speed_kmh:.0f} km/h, {result.duration_s:.0f} s{fade} '
          f'({time.perf_counter() - t0:.1f} s)')
    print(f'  brake windows applied {g.brake_gain_updates} of '
          f'{est.balance_window.counters["brake_windows"]}; K0 {est.brake_gain_prior_n:.0f} N, '
          f'kappa {g.brake_gain:.3f} +- {g.brake_gain_std:.3f}, omega {g.pedal_offset:.4f} '
          f'(truth push-out 30/800 = 0.0375)')
    print(f'  force at the typical pedal {u:.3f}: law {law:.0f} N +- {100 * rel:.0f} %, truth '
          f'{truth:.0f} N ({100 * (law / truth - 1):+.1f} %)')
    print(f'  drum input from the pedal in {100 * pedal_share:.0f} % of steps; service energy '
          f'{energy:.1f} MJ vs truth {result.energy["service_brake"] / 1e6:.1f} MJ')


def main():
    """Run the routes (see the module docstring)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--duration', type=float, default=420.0)
    parser.add_argument('--set', action='append', default=[], metavar='NAME=VALUE')
    args = parser.parse_args()
    params = dict(load_parameters().for_node('estimator'))
    for item in args.set:
        key, _, value = item.partition('=')
        params[key] = yaml.safe_load(value)
    for name, speed in ROUTES:
        run(name, speed, args.duration, params)


if __name__ == '__main__':
    main()
