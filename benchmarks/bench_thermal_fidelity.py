# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Benchmark: the drum models' fidelity alone, fed the TRUE brake power (issue 9 part 4).

Each field-set bag is replayed once blind (``replay.recording.record_bag``); its steps get the
bag's ``truth/brake_power`` as the service-brake power (``FitInputs.power_override_w``, as
``brake-monitor calibrate --true-power``), so engine braking, grade and mass errors are out of
the picture. For each thermal model (``paper``, ``paper_radiation``, ``two_node``) the fit on
one bag (default ``descent7k_40``) is scored open loop on every bag: against the
thermocouples (what calibrate prints: a group's readings of several drums, so the drum spread
is in it) and against ``truth/drum_temperature/<group>`` (the group mean the estimator is
scored on; held-out bags start from their first thermocouple readings). The fit models the
thermocouples' lag (drum.thermocouple_lag_s, as ``calibrate --thermocouple-lag``). Prints per
bag the hottest group's (steer) MAE / max against the truth, per model, and the fits'
parameters.

Usage::

    python benchmarks/field_set.py --out /tmp/field
    python benchmarks/bench_thermal_fidelity.py /tmp/field [--fit descent7k_40]
        [--models paper paper_radiation two_node]
"""

import argparse
from dataclasses import replace
from pathlib import Path
import time

from brake_monitor.analysis import calibration as cal
from brake_monitor.replay.recording import record_bag
from brake_monitor.settings.files import load_parameters
from brake_monitor.settings.model import load_config

BAGS = ('descent7k_40', 'descent7k_50', 'pass_50', 'steep_short_35', 'g4218_s1_60')


def main() -> None:
    """Record the bags once, fit each model with the true power, print the tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('field', type=Path, help='field set directory (field_set.py --out)')
    parser.add_argument('--fit', default='descent7k_40', help='the bag fitted')
    parser.add_argument('--bags', nargs='+', default=list(BAGS))
    parser.add_argument('--models', nargs='+', default=['paper', 'paper_radiation', 'two_node'])
    parser.add_argument('--hottest', default='steer')
    args = parser.parse_args()
    lag_s = load_parameters().for_node('estimator')['drum.thermocouple_lag_s']
    config = load_config()
    recs = {}
    for bag in args.bags:
        t0 = time.process_time()
        rec = record_bag(args.field / bag)
        if rec.inputs.truth_power_w is None:
            raise SystemExit(f'{bag}: no truth/brake_power (not a simulated bag)')
        rec.inputs.power_override_w = rec.inputs.truth_power_w
        recs[bag] = rec
        print(f'{bag}: {len(rec.inputs.time_s)} steps, replay '
              f'{time.process_time() - t0:.1f} s CPU')
    fitted = [recs[args.fit].inputs]
    held = [recs[b].inputs for b in args.bags if b != args.fit]
    rows = {}
    for model in args.models:
        t0 = time.process_time()
        result = cal.fit(replace(config), fitted, held, model_name=model, lag_s=lag_s)
        cpu = time.process_time() - t0
        print(f'\n{model}: fit {cpu:.1f} s CPU, {result.nfev} iterations'
              + (f"; bad fit: {'; '.join(result.problems)}" if result.problems else ''))
        for name, value, std in zip(result.names, result.values, result.std_errors):
            print(f'  {name:<46} {value:12.5g} +- {std:.3g}')
        for bag in args.bags:
            rec = recs[bag]
            truth = cal.truth_errors(config, result, rec.inputs, rec.truth_drum, model)
            tcs = {g: st for (b, g), st in result.errors.items() if b == bag}
            rows[(model, bag)] = (truth, tcs)
    print(f'\ntrue brake power, fitted on {args.fit}; open loop, {args.hottest} (hottest) MAE / '
          'max against truth/drum_temperature (all groups: worst MAE / worst max); against '
          'the thermocouples in brackets:')
    print('| bag | ' + ' | '.join(args.models) + ' |')
    print('| --- |' + ' --- |' * len(args.models))
    for bag in args.bags:
        cells = []
        for model in args.models:
            truth, tcs = rows[(model, bag)]
            hot = truth.get(args.hottest)
            worst_mae = max(st.mae for st in truth.values())
            worst_max = max(st.max_abs for st in truth.values())
            tc = tcs.get(args.hottest)
            cells.append(f'{hot.mae:.2f} / {hot.max_abs:.2f} K (all {worst_mae:.2f} / '
                         f'{worst_max:.2f}) [{tc.mae:.2f} / {tc.max_abs:.2f}]'
                         if hot is not None and tc is not None else '-')
        kind = 'fit' if bag == args.fit else 'held out'
        print(f'| `{bag}` ({kind}) | ' + ' | '.join(cells) + ' |')


if __name__ == '__main__':
    main()
