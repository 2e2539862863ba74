# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
``fleet.png``: the fleet at a glance, from the rows of ``drives.parquet``.

Two histograms, peak drum temperature (hottest group of each drive, with the warning and fade
limits) and shortest safe distance (drives whose safe distance was never limited are counted
in the title), and beside them the worst drives by name: the hottest and the shortest safe
distances, with their truck ids. Agg backend, written whole or not at all.
"""

from __future__ import annotations

from collections.abc import Sequence
import math
from pathlib import Path
from typing import Any

from brake_monitor.replay.outputs import save_figure

#: How many worst drives the figure names in each list.
WORST = 5


def _finite(values: Sequence[Any]) -> list[float]:
    return [float(v) for v in values
            if isinstance(v, (int, float)) and math.isfinite(float(v))]


def worst_drives(rows: Sequence[dict[str, Any]], n: int = WORST) -> tuple[list[Any], list[Any]]:
    """Return the ``n`` hottest drives and the ``n`` of shortest safe distance (rows)."""
    ok = [r for r in rows if r.get('status') != 'failed']
    hot = sorted((r for r in ok if _finite([r.get('peak_temperature_c')])),
                 key=lambda r: -float(r['peak_temperature_c']))[:n]
    short = sorted((r for r in ok if _finite([r.get('min_safe_distance_m')])),
                   key=lambda r: float(r['min_safe_distance_m']))[:n]
    return hot, short


def _bins(values: Sequence[float], width: float) -> list[float]:
    """Return histogram edges ``width`` apart over ``values`` (at most 60 bins)."""
    if not values:
        return [0.0, width]
    lo, hi = min(values), max(values)
    width = max(width, (hi - lo) / 60.0)
    start = math.floor(lo / width) * width
    n = max(1, math.ceil((hi - start) / width + 1e-9))
    return [start + i * width for i in range(n + 1)]


def _label(row: dict[str, Any]) -> str:
    name = Path(str(row.get('source_path', ''))).name
    return f'{row.get("truck_id", "")} {name}'[:48]


def plot_fleet(rows: Sequence[dict[str, Any]], path: str | Path, title: str = '') -> None:
    """Write the fleet figure of ``rows`` to ``path`` (PNG)."""
    import matplotlib
    matplotlib.use('Agg')
    from matplotlib.figure import Figure
    done = [r for r in rows if r.get('status') != 'failed']
    failed = len(rows) - len(done)
    fig = Figure(figsize=(13.0, 8.0))
    grid = fig.add_gridspec(2, 2, width_ratios=(1.4, 1.0))
    ax_t = fig.add_subplot(grid[0, 0])
    ax_s = fig.add_subplot(grid[1, 0])
    ax_txt = fig.add_subplot(grid[:, 1])
    peaks = _finite([r.get('peak_temperature_c') for r in done])
    ax_t.hist(peaks, bins=_bins(peaks, 10.0), color='tab:red', alpha=0.8, edgecolor='white')
    warn = _finite([r.get('warning_c') for r in done])
    if warn:
        ax_t.axvline(min(warn), color='tab:orange', ls='--', label=f'warning {min(warn):.0f}')
    ax_t.set_xlabel('peak drum temperature, hottest group (deg C)')
    ax_t.set_ylabel('drives')
    if warn:
        ax_t.legend(loc='upper left')
    safe_all = [r.get('min_safe_distance_m') for r in done]
    safe = [s / 1000.0 for s in _finite(safe_all)]
    unlimited = sum(1 for s in safe_all if s == math.inf)
    ax_s.hist(safe, bins=_bins(safe, 0.5), color='tab:blue', alpha=0.8, edgecolor='white')
    ax_s.set_xlabel('shortest safe distance before fade (km)')
    ax_s.set_ylabel('drives')
    ax_s.set_title(f'{unlimited} drive(s) never limited (not shown)', fontsize=9)
    hot, short = worst_drives(rows)
    lines = [f'{len(rows)} drives: {len(done)} replayed, {failed} failed', '',
             'hottest drives:']
    lines += [f'  {float(r["peak_temperature_c"]):6.0f} C  {r.get("peak_group", "")}  '
              f'{_label(r)}' for r in hot]
    lines += ['', 'shortest safe distance:']
    lines += [f'  {float(r["min_safe_distance_m"]) / 1000.0:6.2f} km  {_label(r)}'
              for r in short]
    if failed:
        lines += ['', 'failed (error in drives.parquet):']
        lines += [f'  {_label(r)}' for r in rows if r.get('status') == 'failed'][:WORST]
    ax_txt.axis('off')
    ax_txt.text(0.0, 1.0, '\n'.join(lines), va='top', ha='left', family='monospace',
                fontsize=8.5, transform=ax_txt.transAxes)
    fig.suptitle(title or 'brake-monitor fleet')
    fig.tight_layout()
    save_figure(fig, path, dpi=100)
