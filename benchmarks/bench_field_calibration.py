# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Benchmark: the paper drum model and ``paper_radiation`` on the field set, calibrated and not.

Issue 9 part 4: after ``brake-monitor calibrate`` on one bag with thermocouples (the fit bag,
default ``descent7k_40``, the day's second drive), ``brake-monitor evaluate`` on the blind
bags in day order, each starting from the drum state the one before ended with
(``evaluate --chain-state``: the truck's day, the first drive from the prior) and, for
comparison, each without a state (the estimator's prior); calibrated and with the
uncalibrated package defaults. For each thermal model (``paper``, ``paper_radiation``, and
``two_node`` where the package has it) prints the hottest group's MAE, maximum error, +-2
sigma coverage against the truth topics and the grade RMS, per bag, and the targets
(calibrated MAE <= 3 K and max <= 10 K; uncalibrated MAE <= 10 K, coverage >= 90 %).

Usage::

    python benchmarks/field_set.py --out /tmp/field
    python benchmarks/bench_field_calibration.py /tmp/field [--fit descent7k_40]
        [--models paper paper_radiation] [--work /tmp/field_cal] [--jobs 2]

Each evaluate replays the bags through the whole pipeline: about 10-20 s of CPU per bag.
``--legacy`` evaluates the earlier set (field_set.py --legacy) as before: calibrated from the
thermocouples of the first 10 s (``evaluate --initial thermocouples``).
"""

import argparse
from concurrent.futures import ThreadPoolExecutor
import csv
from pathlib import Path
import subprocess
import sys

BAGS = ('descent7k_40', 'descent7k_50', 'pass_50', 'steep_short_35', 'g4218_s1_60')
#: the truck's day (field_set.DAY; truth.yaml day.order wins)
DAY = ('pass_50', 'descent7k_40', 'g4218_s1_60', 'descent7k_50', 'steep_short_35')
MODEL_FILE = """estimator:
  ros__parameters:
    drum:
      thermal_model: "{model}"
advisor:
  ros__parameters:
    thermal_model: "{model}"
"""


def cli() -> list:
    """Return the brake-monitor command of this interpreter's environment."""
    exe = Path(sys.executable).with_name('brake-monitor')
    return [str(exe)] if exe.exists() else [sys.executable, '-m', 'brake_monitor.cli']


def run(cmd: list, log: Path) -> None:
    """Run ``cmd``, its output to ``log``; exit with its message when it fails."""
    with open(log, 'w', encoding='utf-8') as out:
        out.write(' '.join(cmd) + '\n')
        out.flush()
        rc = subprocess.call(cmd, stdout=out, stderr=subprocess.STDOUT)
    if rc != 0:
        sys.exit(f'bench_field_calibration: {" ".join(cmd)} failed ({rc}); see {log}')


def hottest_rows(path: Path) -> dict:
    """Return bag -> the hottest group's row of an evaluate --csv."""
    with open(path, newline='', encoding='utf-8') as f:
        return {r['bag']: r for r in csv.DictReader(f) if r['hottest'] in ('1', 'True', 'yes')}


def day_jobs(field: Path, work: Path, model: str, fit: str, order: list) -> list:
    """Return the (name, command) jobs of one model on a day set: calibrate, four evaluations."""
    model_yaml = work / f'model_{model}.yaml'
    model_yaml.write_text(MODEL_FILE.format(model=model), encoding='utf-8')
    fitted = work / f'fit_{model}.yaml'
    blind = [str(field / f'{b}_blind') for b in order]
    calibrate = [*cli(), 'calibrate', str(field / fit), '--params', str(model_yaml),
                 '--out', str(fitted), '--force']
    jobs = [(f'calibrate_{model}', calibrate)]
    for kind, extra in (('calibrated', ['--params', str(fitted)]), ('defaults', [])):
        for mode, flag in (('chain', ['--chain-state']), ('none', [])):
            jobs.append((f'{kind}_{mode}_{model}', [
                *cli(), 'evaluate', *blind, '--params', str(model_yaml), *extra, *flag,
                '--csv', str(work / f'{kind}_{mode}_{model}.csv')]))
    return jobs


def model_jobs(field: Path, work: Path, model: str, fit: str) -> list:
    """Return the (name, command) jobs of one model: calibrate, then the two evaluations."""
    model_yaml = work / f'model_{model}.yaml'
    model_yaml.write_text(MODEL_FILE.format(model=model), encoding='utf-8')
    fitted = work / f'fit_{model}.yaml'
    others = [b for b in BAGS if b != fit]
    calibrate = [*cli(), 'calibrate', str(field / fit), '--params', str(model_yaml),
                 '--out', str(fitted), '--force', '--holdout', *[str(field / b) for b in others]]
    calibrated = [*cli(), 'evaluate', *[str(field / b) for b in others],
                  '--params', str(model_yaml), '--params', str(fitted),
                  '--initial', 'thermocouples', '--csv', str(work / f'calibrated_{model}.csv')]
    defaults = [*cli(), 'evaluate', *[str(field / f'{b}_blind') for b in BAGS],
                '--params', str(model_yaml), '--csv', str(work / f'defaults_{model}.csv')]
    return [(f'calibrate_{model}', calibrate), (f'calibrated_{model}', calibrated),
            (f'defaults_{model}', defaults)]


def table(work: Path, models: list, kind: str, fit: str = '') -> list:
    """Return markdown lines: per bag, MAE / max / coverage (/ grade, start) of each model."""
    rows = {m: hottest_rows(work / f'{kind}_{m}.csv') for m in models}
    day = 'initial_state' in next(iter(next(iter(rows.values())).values()), {})
    what = 'MAE / max / +-2 sigma' + (' / grade RMS / start' if day else '')
    head = '| bag | ' + ' | '.join(f'{m}: {what}' for m in models) + ' |'
    lines = [head, '| --- |' + ' --- |' * len(models)]
    bags = list(rows[models[0]])
    for bag in bags:
        cells = []
        for m in models:
            r = rows[m].get(bag)
            cell = '-' if r is None else (
                f"{float(r['mae_k']):.1f} K / {float(r['max_abs_k']):.1f} K / "
                f"{100 * float(r['coverage_2sigma']):.0f} %")
            if r is not None and day:
                start = (r.get('initial_state') or '').split(' ')[0]
                cell += f" / {float(r['grade_rms_percent']):.2f} % / {start}"
            cells.append(cell)
        mark = ' (fitted bag)' if fit and bag.startswith(fit + '_blind') else ''
        lines.append(f'| `{bag}`{mark} | ' + ' | '.join(cells) + ' |')
    for m in models:
        maes = [float(r['mae_k']) for r in rows[m].values()]
        worst = max(float(r['max_abs_k']) for r in rows[m].values())
        cover = min(float(r['coverage_2sigma']) for r in rows[m].values())
        lines.append(f'mean of the bags, {m}: MAE {sum(maes) / len(maes):.1f} K, worst max '
                     f'{worst:.1f} K, lowest coverage {100 * cover:.0f} %')
    return lines


def available_models() -> list:
    """Return the thermal models of the installed package (two_node where it exists)."""
    from brake_monitor.settings.schema import THERMAL_MODELS
    return [m for m in ('paper', 'paper_radiation', 'two_node') if m in THERMAL_MODELS]


def day_of(field: Path) -> list:
    """Return the day order of a field set (truth.yaml day.order), or [] (legacy set)."""
    import yaml
    truth = field / 'truth.yaml'
    doc = yaml.safe_load(truth.read_text(encoding='utf-8')) if truth.exists() else {}
    return list((doc or {}).get('day', {}).get('order') or [])


def main() -> None:
    """Run calibrate and evaluate per model; print the tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('field', type=Path, help='field set directory (field_set.py --out)')
    parser.add_argument('--fit', default='descent7k_40', choices=BAGS,
                        help='the bag calibrate fits (default descent7k_40)')
    parser.add_argument('--models', nargs='+', default=None,
                        help='thermal models (default: paper, paper_radiation, two_node if any)')
    parser.add_argument('--work', type=Path, default=Path('/tmp/field_calibration'))
    parser.add_argument('--jobs', type=int, default=2, help='evaluations run at once')
    parser.add_argument('--legacy', action='store_true',
                        help='the earlier set: no day, calibrated from the first thermocouples')
    args = parser.parse_args()
    args.work.mkdir(parents=True, exist_ok=True)
    models = args.models or available_models()
    order = [] if args.legacy else day_of(args.field)
    if order:
        jobs = {m: day_jobs(args.field, args.work, m, args.fit, order) for m in models}
    else:
        jobs = {m: model_jobs(args.field, args.work, m, args.fit) for m in models}

    def one_model(model: str) -> None:
        for name, cmd in jobs[model]:
            run(cmd, args.work / f'{name}.log')

    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        list(pool.map(one_model, models))
    if order:
        for kind, what in (('calibrated', f'calibrated on {args.fit}'),
                           ('defaults', 'uncalibrated package defaults')):
            for mode, how in (('chain', 'day order, each bag from the state the one before '
                               'ended with'), ('none', 'each bag without a state (the prior)')):
                print(f'\n{what}, blind, {how} (hottest group against truth):')
                fitted = args.fit if kind == 'calibrated' else ''
                print('\n'.join(table(args.work, models, f'{kind}_{mode}', fitted)))
    else:
        print(f'calibrated on {args.fit}, evaluated blind from the thermocouples of the first '
              '10 s (hottest group against truth):')
        print('\n'.join(table(args.work, models, 'calibrated')))
        print('\nuncalibrated package defaults on the _blind bags (hottest group against '
              'truth):')
        print('\n'.join(table(args.work, models, 'defaults')))
    for m in models:
        print(f'\nfitted ({m}):')
        for line in (args.work / f'fit_{m}.yaml').read_text(encoding='utf-8').splitlines():
            if line.startswith('# ') and '+-' in line:
                print(' ', line[2:])


if __name__ == '__main__':
    main()
