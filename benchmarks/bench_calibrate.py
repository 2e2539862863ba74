# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Benchmark: how long ``brake-monitor calibrate`` takes, and where the time goes.

The fit replays each bag once (blind, the whole pipeline) and then runs the drum model alone
for every parameter vector the least-squares solver tries. Printed: the replay of a bag, one
open-loop model evaluation (closed-form linear recurrence over the steps) against the same
recurrence stepped in Python, and the fit, each the best of ``--repeat`` rounds.

Usage: ``python benchmarks/bench_calibrate.py [BAG ...] [--repeat 3]`` (default: the bundled
``bags/steep_short``).
"""

import argparse
from pathlib import Path

from bench_timing import best
from brake_monitor.analysis import calibration as cal
from brake_monitor.replay.recording import record_bag
from brake_monitor.settings.model import load_config
import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def stepped(config, inputs, initial):
    """Return the same model stepped one step at a time in Python (the reference)."""
    from brake_monitor.physics.drum_model import drum_power_split_w
    from brake_monitor.physics.thermal_model import make_thermal_model
    model = make_thermal_model('paper', config)
    force = inputs.service_force_n(1.0)
    power = drum_power_split_w(force * np.abs(inputs.speed_mps), config.drums)
    dt = np.diff(inputs.time_s)
    f, u = model.transition(power[:-1], np.abs(inputs.speed_mps[:-1, None]),
                            inputs.ambient_c[:-1, None], dt[:, None], list(config.drums.groups))
    temps = np.array(initial, dtype=float)
    out = [temps]
    for k in range(len(dt)):
        temps = f[k] * temps + u[k]
        out.append(temps)
    return np.array(out)


def main():
    """Run the benchmark and print its figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('bags', nargs='*', default=[str(ROOT / 'bags' / 'steep_short')])
    parser.add_argument('--repeat', type=int, default=3)
    args = parser.parse_args()
    config = load_config()
    recordings = []
    for bag in args.bags:
        t, rec = best(lambda: record_bag(bag), 1)
        print(f'replay (blind, whole pipeline) {Path(bag).name}: {t:.2f} s, '
              f'{len(rec.inputs.time_s)} steps')
        recordings.append(rec)
    inputs = recordings[0].inputs
    init = [30.0] * len(config.drums.groups)
    t_fast, fast = best(lambda: cal.open_loop_temperatures(config, inputs, 1.0, init),
                        args.repeat * 10)
    t_slow, slow = best(lambda: stepped(config, inputs, init), args.repeat)
    print(f'one model evaluation ({len(inputs.time_s)} steps x {len(init)} groups): '
          f'{1e3 * t_fast:.2f} ms closed form, {1e3 * t_slow:.2f} ms stepped in Python '
          f'(max difference {np.max(np.abs(fast - slow)):.2e} K)')
    t_fit, result = best(lambda: cal.fit(config, [r.inputs for r in recordings]), args.repeat)
    print(f'fit of {len(recordings)} bag(s): {t_fit:.2f} s, {result.nfev} solver iterations '
          f'(each a Jacobian of {len(result.names) + len(init) * len(recordings)} model '
          f'evaluations), problems: {result.problems or "none"}')


if __name__ == '__main__':
    main()
