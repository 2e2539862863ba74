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


#: extra calibrate options (main: --one-stage, --vehicle-bags)
CALIBRATE_EXTRA: list = []


def day_jobs(field: Path, work: Path, model: str, fit: str, order: list) -> list:
    """Return the (name, command) jobs of one model on a day set: calibrate, four evaluations."""
    model_yaml = work / f'model_{model}.yaml'
    model_yaml.write_text(MODEL_FILE.format(model=model), encoding='utf-8')
    fitted = work / f'fit_{model}.yaml'
    blind = [str(field / f'{b}_blind') for b in order]
    calibrate = [*cli(), 'calibrate', str(field / fit), '--params', str(model_yaml),
                 '--out', str(fitted), '--force', *CALIBRATE_EXTRA]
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


def _fitted_values(path: Path) -> dict:
    """Return name -> (value, std) and 'energy <bag>' -> MJ of a fit file's header."""
    out: dict = {}
    for line in path.read_text(encoding='utf-8').splitlines():
        if not line.startswith('# '):
            continue
        text = line[2:]
        if text.startswith('service-brake energy of '):
            bag, mj = text[len('service-brake energy of '):].rsplit(': ', 1)
            out[f'energy {bag}'] = float(mj.split()[0])
        elif ': ' in text and ' +- ' in text:
            name, rest = text.rsplit(': ', 1)
            value, std = rest.split(' +- ')
            try:
                out[name] = (float(value), float(std))
            except ValueError:
                continue
    return out


def trade_table(field: Path, work: Path, models: list, fit: str) -> list:
    """
    Return markdown lines: the fit's heat capacities against the prior and the truth.

    Per group the fitted heat capacity of one drum over the package default (the prior,
    +-15 %: calibration.PRIORS), and the truth's at 20 degC scaled to the estimator's heat
    fraction (0.95 of the friction power into the drum: C_true x 0.95 / f_true); the
    engine-brake scale and the fit bag's service-brake energy against truth.yaml's.
    """
    import yaml

    from brake_monitor.analysis.calibration import PRIORS
    from brake_monitor.settings.model import load_config
    truth = yaml.safe_load((field / 'truth.yaml').read_text(encoding='utf-8'))
    groups = truth['truck']['groups']
    true_mj = truth['bags'][fit]['energy_mj']['service_brake']
    config = load_config([])
    heat = config.thermal.heat_fraction if config.thermal is not None else 0.95
    names = config.drums.names
    head = ('| model | ' + ' | '.join(f'C {g} kJ/K (fit / prior / truth)' for g in names)
            + ' | engine-brake scale | service energy (fit / truth) |')
    lines = [f'the heat-capacity / energy trade on {fit} (prior sigma '
             f'{100 * PRIORS["heat_capacity"]:.0f} %):', head,
             '| --- |' + ' --- |' * (len(names) + 2)]
    for m in models:
        vals = _fitted_values(work / f'fit_{m}.yaml')
        cells = []
        for grp in config.drums.groups:
            fitted = vals.get(f'heat capacity of one {grp.name} drum (J/K)', (float('nan'),))[0]
            g = groups[grp.name]
            true_c = g['heat_capacity_j_per_k_at_20c_mean'] * heat \
                / g['heat_into_drum_fraction_mean']
            prior = grp.heat_capacity_j_per_k
            cells.append(f'{fitted / 1e3:.1f} / {prior / 1e3:.1f} / {true_c / 1e3:.1f} '
                         f'({(fitted / prior - 1) / PRIORS["heat_capacity"]:+.1f} sigma)')
        s, s_std = vals.get('calibration.engine_brake_scale', (float('nan'), float('nan')))
        energy = vals.get(f'energy {fit}', float('nan'))
        lines.append(f'| {m} | ' + ' | '.join(cells) + f' | {s:.3f} +- {s_std:.3f} | '
                     f'{energy:.1f} / {true_mj:.1f} MJ |')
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
    parser.add_argument('--one-stage', action='store_true',
                        help='calibrate --fit-engine-brake: the engine-brake scale fitted '
                             'against the thermocouples too (as before the two stages)')
    parser.add_argument('--vehicle-bags', nargs='+', default=[], metavar='NAME',
                        help="bags of the set for calibrate's stage 1 (their _blind "
                             'variants: no thermocouples needed), e.g. pass_50')
    args = parser.parse_args()
    args.work.mkdir(parents=True, exist_ok=True)
    CALIBRATE_EXTRA.extend(['--fit-engine-brake'] if args.one_stage else [])
    if args.vehicle_bags:
        CALIBRATE_EXTRA.extend(['--vehicle-bags',
                                *[str(args.field / f'{b}_blind') for b in args.vehicle_bags]])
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
    if order:
        print('\n' + '\n'.join(trade_table(args.field, args.work, models, args.fit)))
    for m in models:
        print(f'\nfitted ({m}):')
        for line in (args.work / f'fit_{m}.yaml').read_text(encoding='utf-8').splitlines():
            if line.startswith('# ') and '+-' in line:
                print(' ', line[2:])


if __name__ == '__main__':
    main()
