# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Replay the field set (field_set.py) with the package defaults and score it against the truth.

``python benchmarks/field_eval.py DIR [--params FILE ...] [--bags NAME ...] [--csv OUT]``
runs ``brake-monitor replay BAG --csv`` on each bag of ``DIR`` (default: the ``_blind``
variants, estimated without thermocouples), then prints per bag the hottest drum group's
MAE, RMSE and maximum error of the estimate against the truth (``truth/drum_temperature/
<group>``) and against the thermocouples where the bag has them (group mean of
``test_rig/drum_temperature/<group>_<k>``), the share of steps inside +- 2 sigma, and the grade
RMS against ``truth/grade`` (percentage points) while moving (above :data:`MOVING_MPS`).

A truck's day (issue 9: ``truth.yaml`` has ``day``): the blind bags are replayed in day order,
each starting from the drum state the replay of the one before wrote (``replay --state-in
/ --state-out``; the first drive of the day from the estimator's prior), and, for
comparison, each without a state (``--mode both``, the default; ``chain`` or ``none`` for one
of them). The ``state`` column says what each replay started from.

``--profiles also`` (the default; ``no``, ``only``; issue 9): each bag also replayed with its
road's surveyed profile as the grade measurement (``grade.profile.file``):
``DIR/profiles/<bag>.csv`` (with the bag's GNSS alignment and a survey's grade error,
field_set.py), else the route's ``DIR/profiles/<route>.csv`` (``truth.yaml`` names each bag's
route; no positions: matched by odometry from the start), a second set of tables (CSV
``profile`` column: yes / no).
"""

from __future__ import annotations

import argparse
import csv
import io
from pathlib import Path
import sys
import tempfile
import time
from typing import Any, Optional

from brake_monitor import cli
import numpy as np
import yaml

#: The grade RMS counts the steps above this speed (m/s): the truck moving.
MOVING_MPS = 1.0
#: The first minute of a recording (s): the grade filter converging (issue 9, a bag that
#: starts mid-descent), scored apart for the +-2 sigma coverage of the drums and the grade.
FIRST_MINUTE_S = 60.0


def read_csv(path: Path) -> dict[str, np.ndarray]:
    """Return the replay CSV's numeric columns (empty cells NaN)."""
    with open(path, newline='') as f:
        rows = list(csv.DictReader(f))
    out: dict[str, np.ndarray] = {}
    for name in rows[0]:
        try:
            out[name] = np.array([float(r[name]) if r[name] not in ('', None) else np.nan
                                  for r in rows])
        except ValueError:
            continue
    return out


def scores(est: np.ndarray, ref: np.ndarray, std: Optional[np.ndarray] = None
           ) -> dict[str, float]:
    """Return MAE, RMSE, max error (and +-2 sigma coverage) where both are known."""
    ok = np.isfinite(est) & np.isfinite(ref)
    err = est[ok] - ref[ok]
    out = {'mae': float(np.abs(err).mean()), 'rmse': float(np.sqrt((err ** 2).mean())),
           'max': float(np.abs(err).max()), 'bias': float(err.mean())}
    if std is not None:
        out['cover2s'] = float(np.mean(np.abs(err) <= 2.0 * std[ok]))
    return out


def evaluate(bag: Path, params: list[str], truth: dict[str, Any],
             state_in: Optional[Path] = None, state_out: Optional[Path] = None
             ) -> dict[str, Any]:
    """Replay ``bag`` (from drum state ``state_in``, writing ``state_out``); return its scores."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / 'replay.csv'
        args = ['replay', str(bag), '--csv', str(out), '--quiet', '--progress', 'never']
        for p in params:
            args += ['--params', p]
        if state_in is not None:
            args += ['--state-in', str(state_in)]
        if state_out is not None:
            args += ['--state-out', str(state_out)]
        t0 = time.perf_counter()
        if cli.main(args) != 0:
            raise SystemExit(f'field_eval: replay of {bag} failed')
        wall = time.perf_counter() - t0
        cols = read_csv(out)
        with open(out, newline='') as f:
            last = list(csv.DictReader(f))[-1]
    name = bag.name[:-len('_blind')] if bag.name.endswith('_blind') else bag.name
    info = truth.get('bags', {}).get(name, {})
    groups = [c[len('drum_'):-len('_c')] for c in cols
              if c.startswith('drum_') and c.endswith('_c') and not c.endswith('_std_c')
              and c.count('_') == 2]
    peak = {g: np.nanmax(cols[f'truth_drum_{g}_c']) for g in groups
            if f'truth_drum_{g}_c' in cols}
    hot = info.get('hottest_group') or max(peak, key=peak.get)
    res: dict[str, Any] = {'bag': bag.name, 'group': hot, 'replay_s': wall,
                           'peak_truth_c': float(peak.get(hot, np.nan)),
                           'state': last.get('drum_initial_state', '')}
    res['truth'] = scores(cols[f'drum_{hot}_c'], cols[f'truth_drum_{hot}_c'],
                          cols.get(f'drum_{hot}_std_c'))
    tcs = [c for c in cols if c.startswith(f'thermocouple_{hot}_')]
    if tcs:
        tc = np.nanmean(np.stack([cols[c] for c in tcs]), axis=0)
        res['thermocouples'] = scores(cols[f'drum_{hot}_c'], tc)
    if 'truth_grade' in cols:
        # while moving: standing (a drive from rest) the distance-based grade filter learns
        # nothing, and the grade brings no brake power into the drums
        moving = cols['speed_mps'] > MOVING_MPS
        err = (cols['grade'] - cols['truth_grade'])[moving] * 100.0
        res['grade_rms_pct'] = float(np.sqrt(np.nanmean(err ** 2)))
    res.update(first_minute(cols, hot))
    return res


def first_minute(cols: dict[str, np.ndarray], hot: str) -> dict[str, float]:
    """
    Return the +-2 sigma coverage of the hottest drum and the grade in the first minute.

    Over the first :data:`FIRST_MINUTE_S` of the recording (the grade while moving); NaN where
    there is nothing to score.
    """
    early = cols['time_s'] - cols['time_s'][0] <= FIRST_MINUTE_S
    out = {'cover2s_1min': float('nan'), 'grade_cover2s_1min': float('nan')}
    est, ref = cols[f'drum_{hot}_c'], cols[f'truth_drum_{hot}_c']
    std = cols.get(f'drum_{hot}_std_c')
    ok = early & np.isfinite(est) & np.isfinite(ref)
    if std is not None and ok.any():
        out['cover2s_1min'] = float(np.mean(np.abs(est - ref)[ok] <= 2.0 * std[ok]))
    if 'truth_grade' in cols and 'grade_std' in cols:
        ok = (early & (cols['speed_mps'] > MOVING_MPS) & np.isfinite(cols['grade'])
              & np.isfinite(cols['truth_grade']))
        if ok.any():
            err = np.abs(cols['grade'] - cols['truth_grade'])[ok]
            out['grade_cover2s_1min'] = float(np.mean(err <= 2.0 * cols['grade_std'][ok]))
    return out


def profile_params(folder: Path, bag: str, truth: dict[str, Any], work: Path) -> Path:
    """
    Write a parameter file giving ``bag`` its road's profile (``grade.profile.file``).

    ``DIR/profiles/<bag>.csv`` (surveyed, with positions) where it exists, else the route's
    ``DIR/profiles/<route>.csv`` (``truth.yaml`` ``bags: <bag>: route``); SystemExit naming
    the file when neither is there.
    """
    name = bag[:-len('_blind')] if bag.endswith('_blind') else bag
    route = (truth.get('bags', {}).get(name) or {}).get('route')
    csv_path = folder / 'profiles' / f'{name}.csv'
    if not csv_path.is_file():
        csv_path = folder / 'profiles' / f'{route}.csv'
    if not csv_path.is_file():
        raise SystemExit(f'field_eval: {folder / "truth.yaml"}: no profile for bag {bag} '
                         f'({csv_path} missing)')
    out = work / f'profile_{name}.yaml'
    out.write_text(yaml.safe_dump({'estimator': {'ros__parameters': {
        'grade.profile.use': True, 'grade.profile.file': str(csv_path.resolve())}}}))
    return out


def day_order(folder: Path, truth: dict[str, Any]) -> list[str]:
    """Return the blind bags of the day in day order (empty: not a day set)."""
    order = (truth.get('day') or {}).get('order') or []
    return [f'{n}_blind' for n in order if (folder / f'{n}_blind').is_dir()]


def run_chain(folder: Path, names: list[str], params: list[str], truth: dict[str, Any],
              work: Path, profiles: bool = False) -> list[dict[str, Any]]:
    """Replay ``names`` in order, each from the drum state the one before wrote."""
    rows = []
    state: Optional[Path] = None
    work = work / ('chain_profile' if profiles else 'chain')
    work.mkdir(exist_ok=True)
    for k, n in enumerate(names):
        out = work / f'state_{k}_{n}.json'
        rows.append(evaluate(folder / n, bag_params(folder, n, params, truth, work, profiles),
                             truth, state, out))
        state = out if out.exists() else state
    return rows


def bag_params(folder: Path, bag: str, params: list[str], truth: dict[str, Any], work: Path,
               profiles: bool) -> list[str]:
    """Return the parameter files of one replay (``profiles``: with its route's profile)."""
    if not profiles:
        return params
    return [*params, str(profile_params(folder, bag, truth, work))]


def print_table(title: str, rows: list[dict[str, Any]], w: Any, mode: str,
                profiles: bool = False) -> None:
    """Print one table of rows (and add them to the CSV writer ``w``)."""
    print(title)
    print(f'{"bag":22} {"group":8} {"state":10} {"peak":>6} {"MAE":>6} {"RMSE":>6} '
          f'{"max":>6} {"bias":>6} {"2sig":>5} {"tcMAE":>6} {"grade%":>7} {"2s1m":>5} '
          f'{"g2s1m":>5}')
    for r in rows:
        t = r['truth']
        tc = r.get('thermocouples', {}).get('mae', float('nan'))
        print(f'{r["bag"]:22} {r["group"]:8} {r["state"]:10} {r["peak_truth_c"]:6.1f} '
              f'{t["mae"]:6.1f} {t["rmse"]:6.1f} {t["max"]:6.1f} {t["bias"]:+6.1f} '
              f'{t.get("cover2s", 0):5.2f} {tc:6.1f} {r.get("grade_rms_pct", float("nan")):7.2f} '
              f'{r.get("cover2s_1min", float("nan")):5.2f} '
              f'{r.get("grade_cover2s_1min", float("nan")):5.2f}')
        w.writerow([r['bag'], mode, r['state'], r['group'], f'{r["peak_truth_c"]:.2f}',
                    f'{t["mae"]:.3f}', f'{t["rmse"]:.3f}', f'{t["max"]:.3f}',
                    f'{t["bias"]:.3f}', f'{t.get("cover2s", 0):.4f}', f'{tc:.3f}',
                    f'{r.get("grade_rms_pct", float("nan")):.4f}',
                    'yes' if profiles else 'no',
                    f'{r.get("cover2s_1min", float("nan")):.4f}',
                    f'{r.get("grade_cover2s_1min", float("nan")):.4f}'])
    if rows:
        print(f'mean MAE {np.mean([r["truth"]["mae"] for r in rows]):.1f} K, worst max '
              f'{max(r["truth"]["max"] for r in rows):.1f} K, lowest coverage '
              f'{min(r["truth"].get("cover2s", 0) for r in rows) * 100:.0f} %')


def main(argv: Any = None) -> int:
    """Evaluate the bags; print a table (and write --csv)."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('folder', type=Path, help='field set folder (field_set.py --out)')
    ap.add_argument('--params', action='append', default=[], metavar='FILE',
                    help='parameter files for the replay (default: the package defaults)')
    ap.add_argument('--bags', nargs='*', metavar='NAME',
                    help='bag folders of DIR to evaluate (default: every *_blind, in day order '
                         'for a day set)')
    ap.add_argument('--mode', choices=('both', 'chain', 'none'), default='both',
                    help='a day set: bags from the state the one before wrote (chain), each '
                         'from the prior (none), or both (default)')
    ap.add_argument('--profiles', choices=('no', 'also', 'only'), default='also',
                    help="also (default), only or not replay each bag with its road's profile "
                         '(DIR/profiles/<bag>.csv, else <route>.csv, as grade.profile.file)')
    ap.add_argument('--csv', type=Path, metavar='OUT', help='also write the table as CSV')
    args = ap.parse_args(argv)
    truth_file = args.folder / 'truth.yaml'
    truth = yaml.safe_load(truth_file.read_text()) if truth_file.exists() else {}
    day = day_order(args.folder, truth)
    names = args.bags or day or sorted(p.name for p in args.folder.iterdir()
                                       if p.is_dir() and p.name.endswith('_blind'))
    table = io.StringIO()
    w = csv.writer(table)
    w.writerow(['bag', 'mode', 'initial_state', 'group', 'peak_truth_c', 'mae_c', 'rmse_c',
                'max_c', 'bias_c', 'coverage_2sigma', 'thermocouple_mae_c', 'grade_rms_pct',
                'profile', 'coverage_2sigma_first_minute',
                'grade_coverage_2sigma_first_minute'])
    modes = ['none'] if not day else (['chain', 'none'] if args.mode == 'both' else [args.mode])
    variants = {'no': [False], 'also': [False, True], 'only': [True]}[args.profiles]
    with tempfile.TemporaryDirectory(prefix='field_eval_') as tmp:
        work = Path(tmp)
        for profiles in variants:
            with_profile = ', with its route profile' if profiles else ''
            for mode in modes:
                if mode == 'chain':
                    rows = run_chain(args.folder, names, args.params, truth, work, profiles)
                    title = 'day order, each bag from the drum state the one before wrote'
                else:
                    rows = [evaluate(args.folder / n, bag_params(
                        args.folder, n, args.params, truth, work, profiles), truth)
                        for n in names]
                    title = 'each bag without a state (the prior)' if day else 'bags'
                print_table(f'{title}{with_profile}:', rows, w, mode, profiles)
    if args.csv:
        args.csv.write_text(table.getvalue())
    return 0


if __name__ == '__main__':
    sys.exit(main())
