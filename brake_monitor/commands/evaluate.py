# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
``brake-monitor evaluate BAG... [--params FILE]``: score the estimates on these bags.

Each bag is replayed blind (thermocouples not fed: :func:`brake_monitor.replay.recording.
record_bag`) with the package defaults plus ``--params`` (e.g. the file ``calibrate`` wrote);
per bag and drum group the estimate is scored against the truth topics
(``truth/drum_temperature/<group>``) or the mean of the group's thermocouples
(:mod:`brake_monitor.analysis.evaluation`): MAE, RMSE, maximum error and +- 2 sigma coverage;
grade RMS against ``truth/grade`` where the bag has it. A table on stdout, ``--csv`` one row per
bag and group, ``--plot`` the estimates against the references.
"""

import math

HELP = 'Score the blind drum and grade estimates of bags against their thermocouples or truth.'

REFERENCES = ('auto', 'truth', 'thermocouples')
CSV_COLUMNS = ('bag', 'group', 'reference', 'hottest', 'mae_k', 'rmse_k', 'max_abs_k',
               'coverage_2sigma', 'samples', 'reference_peak_c', 'grade_rms_percent',
               'initial_state')


def add_arguments(parser):
    """Add the evaluate options."""
    parser.add_argument('bags', nargs='+', metavar='BAG',
                        help='ROS 2 bags with CAN frames and thermocouple or truth topics')
    parser.add_argument('--params', '--params-file', action='append', default=[], metavar='FILE',
                        help='ROS parameter file (the truck, the calibration); repeatable')
    parser.add_argument('--topic',
                        help='can_msgs/msg/Frame topic of the bags, with or without the '
                             'leading / (default: source.bag_topic of --params, from_can_bus)')
    parser.add_argument('--reference', choices=REFERENCES, default='auto',
                        help='what the drum estimate is scored against: truth topics, the '
                             'thermocouples, or auto (truth where the bag has it; default)')
    parser.add_argument('--initial', choices=('ambient', 'thermocouples'), default='ambient',
                        help="initial drum temperature: the estimator's own (ambient, "
                             'default) or the thermocouples of the first 10 s (then blind; '
                             'scored after them)')
    parser.add_argument('--csv', metavar='OUT', help='write one row per bag and group')
    from brake_monitor.commands.replay import add_state_arguments
    add_state_arguments(parser)
    parser.add_argument('--chain-state', action='store_true',
                        help="the bags are one truck's day in this order: each starts from "
                             'the drum state at the end of the one before (the first from '
                             '--state-in, else the prior); --state-out gets the last state')
    parser.add_argument('--plot', metavar='OUT.png',
                        help='plot each bag: estimates +- 2 sigma against the references')


def references(rec, choice):
    """Return group -> (kind, (times, values)) of a BagRecording for ``choice``."""
    from brake_monitor.analysis.evaluation import group_mean
    out = {}
    for g in rec.groups:
        if choice in ('auto', 'truth') and g in rec.truth_drum:
            out[g] = ('truth', rec.truth_drum[g])
            continue
        if choice == 'truth':
            continue
        times, values = rec.inputs.observations.get(g, (None, None))
        if times is None:
            continue
        per_sensor = [rec.thermocouples[s] for s in rec.thermocouples
                      if _sensor_group(s, rec.groups) == g]
        mean = group_mean(per_sensor)
        if mean is not None:
            out[g] = ('thermocouples', mean)
    return out


def _sensor_group(sensor, groups):
    """Return the group a thermocouple name belongs to (``<group>`` or ``<group>_<k>``)."""
    for g in sorted(groups, key=len, reverse=True):
        if sensor == g or (sensor.startswith(g) and not sensor[len(g)].isalpha()):
            return g
    return None


def score_recording(rec, choice):
    """Return ``(rows, grade_rms)`` of one BagRecording: one row dict per scored group."""
    from brake_monitor.analysis.evaluation import drum_score, grade_rms
    t = rec.step_time_s
    refs = references(rec, choice)
    rows = []
    for j, g in enumerate(rec.groups):
        if g not in refs:
            continue
        kind, series = refs[g]
        s = drum_score(t, rec.temperature_c[:, j], rec.temperature_std_c[:, j], series,
                       rec.scored_from_s)
        rows.append({'bag': rec.name, 'group': g, 'reference': kind, 'hottest': 0,
                     'mae_k': s.mae, 'rmse_k': s.rmse, 'max_abs_k': s.max_abs,
                     'coverage_2sigma': s.coverage, 'samples': s.samples,
                     'reference_peak_c': s.reference_peak_c,
                     'initial_state': rec.initial_state})
    peaks = [r['reference_peak_c'] for r in rows if not math.isnan(r['reference_peak_c'])]
    for r in rows:
        r['hottest'] = int(bool(peaks) and r['reference_peak_c'] == max(peaks))
    grms = grade_rms(t, rec.grade, rec.truth_grade) if rec.truth_grade is not None \
        else math.nan
    for r in rows:
        r['grade_rms_percent'] = 100.0 * grms
    return rows, grms


def format_table(rows, grades):
    """Return the table lines: one per bag and group, hottest groups marked, grade per bag."""
    lines = [f'{"bag":<28} {"group":<10} {"reference":<13} {"MAE":>6} {"RMSE":>6} '
             f'{"max":>6} {"2sigma":>7} {"n":>6}  (K; * hottest group)']
    for r in rows:
        mark = '*' if r['hottest'] else ' '
        lines.append(f'{r["bag"]:<28} {r["group"] + mark:<10} {r["reference"]:<13} '
                     f'{r["mae_k"]:6.2f} {r["rmse_k"]:6.2f} {r["max_abs_k"]:6.2f} '
                     f'{100 * r["coverage_2sigma"]:6.1f}% {r["samples"]:6d}')
    hot = [r for r in rows if r['hottest']]
    if hot:
        worst_mae = max(r['mae_k'] for r in hot)
        worst = max(r['max_abs_k'] for r in hot)
        cover = min(r['coverage_2sigma'] for r in hot)
        lines.append(f'hottest group over {len(hot)} bag(s): MAE up to {worst_mae:.2f} K, '
                     f'maximum error {worst:.2f} K, +- 2 sigma coverage at least '
                     f'{100 * cover:.1f} %')
    for bag, g in grades.items():
        if not math.isnan(g):
            lines.append(f'{bag}: grade RMS {100 * g:.2f} % against truth/grade')
    return lines


def write_csv(path, rows):
    """Write the rows (CSV_COLUMNS) whole or not at all."""
    import csv
    from pathlib import Path

    from brake_monitor.sources.paths import atomic_output
    with atomic_output(Path(path)) as tmp:
        with open(tmp, 'w', newline='', encoding='utf-8') as f:
            w = csv.DictWriter(f, CSV_COLUMNS)
            w.writeheader()
            for r in rows:
                w.writerow({k: (f'{v:.4f}' if isinstance(v, float) else v)
                            for k, v in r.items()})


def plot(path, recordings, choice):
    """Plot each bag (a row of panels): drum estimates +- 2 sigma against the references."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    import numpy as np

    from brake_monitor.replay.outputs import save_figure
    fig, axes = plt.subplots(len(recordings), 1, figsize=(10, 3.2 * len(recordings)),
                             squeeze=False)
    colors = plt.rcParams['axes.prop_cycle'].by_key()['color']
    for ax, rec in zip(axes[:, 0], recordings):
        t0 = rec.step_time_s[0]
        x = (rec.step_time_s - t0) / 60.0
        refs = references(rec, choice)
        for j, g in enumerate(rec.groups):
            c = colors[j % len(colors)]
            est, std = rec.temperature_c[:, j], rec.temperature_std_c[:, j]
            ax.plot(x, est, color=c, lw=1.0, label=f'{g}: estimate')
            ax.fill_between(x, est - 2 * std, est + 2 * std, color=c, alpha=0.15, lw=0)
            if g in refs:
                kind, (rt, rv) = refs[g]
                ax.plot((np.asarray(rt) - t0) / 60.0, rv, color=c, lw=0.8, ls='--',
                        label=f'{g}: {kind}')
        ax.set_title(f'{rec.name}: drum estimate (blind) +- 2 sigma against the references',
                     fontsize=9)
        ax.set_ylabel('deg C')
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=3)
    axes[-1, 0].set_xlabel('time (min)')
    fig.tight_layout()
    save_figure(fig, path, 110)
    plt.close(fig)


def record_with_states(args):
    """
    Replay the bags blind with drum state files (issue 9); return their BagRecordings.

    Without ``--chain-state`` every bag starts from ``--state-in`` (or the prior) and the last
    one's state goes to ``--state-out``; with it, each bag starts from the state the one
    before ended with (a temporary file), as a truck's day.
    """
    import os
    import tempfile

    from brake_monitor.replay.recording import record_bag
    from brake_monitor.sources.paths import printable
    out = []
    with tempfile.TemporaryDirectory(prefix='brake_monitor_state_') as tmp:
        state = args.state_in
        for k, bag in enumerate(args.bags):
            last = k == len(args.bags) - 1
            write = args.state_out if last else (os.path.join(tmp, f'state_{k}.json')
                                                 if args.chain_state else None)
            rec = record_bag(bag, args.params, args.topic, args.initial, state_in=state,
                             state_out=write or '', use_state=True)
            print(f'evaluate {printable(bag)}: {len(rec.inputs.time_s)} steps; initial drum '
                  f'state: {rec.initial_state}')
            out.append(rec)
            if args.chain_state and write and os.path.exists(write):
                state = write
    return out


def run(args):
    """Replay each bag blind, score, print the table; write CSV and plot when asked."""
    from brake_monitor.commands.calibrate import _unique_names, record_all
    from brake_monitor.sources.paths import printable
    if args.state_in or args.state_out or args.chain_state:
        recordings = record_with_states(args)
    else:
        recordings = record_all(args.bags, args.params, args.topic, 'evaluate', args.initial)
    _unique_names(recordings)
    rows, grades = [], {}
    for rec in recordings:
        r, g = score_recording(rec, args.reference)
        if not r:
            print(f'evaluate {rec.name}: no {args.reference} reference of any drum group '
                  '(no truth or thermocouple topics)')
        rows.extend(r)
        grades[rec.name] = g
    for line in format_table(rows, grades):
        print(line)
    if args.csv:
        write_csv(args.csv, rows)
        print(f'csv: {printable(args.csv)}')
    if args.plot:
        plot(args.plot, recordings, args.reference)
        print(f'plot: {printable(args.plot)}')
    if not rows:
        from brake_monitor.errors import InputError
        raise InputError('evaluate: nothing to score: no bag has a reference of a drum group')
    return 0
