# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The fleet driver on Dask distributed: one task per drive, rows into the fleet table.

:func:`run_fleet` submits :func:`brake_monitor.fleet.drive.replay_drive` once per drive to a
Dask cluster, a ``LocalCluster`` of ``workers`` single-threaded worker processes by default or
the scheduler at ``scheduler`` (``tcp://host:8786``: ``dask scheduler`` there, ``dask worker
tcp://host:8786`` on each machine, with brake_monitor installed and the drives at the same
paths). Dask does the scheduling, load balancing and worker recovery; a worker that dies
(memory limit, crash) fails its drive with the reason in its row, and the others go on.

Finished rows go to :class:`~brake_monitor.fleet.table.FleetTable` as they arrive (a part file
each, the table merged every :data:`MERGE_EVERY_S`), so Ctrl-C leaves a valid partial table;
``resume`` skips drives whose row is there with the same size and modification time.
``distributed`` is imported only here, and only when a run starts.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
import hashlib
import logging
from pathlib import Path
import sys
import time
from typing import Any, Optional

from brake_monitor.errors import ConfigError, InputError
from brake_monitor.fleet.discovery import Drive
from brake_monitor.fleet.drive import base_row, FAILED, replay_drive
from brake_monitor.fleet.mapping import Mapping
from brake_monitor.fleet.table import FleetTable
from brake_monitor.sources.paths import printable

#: Merge the part files into drives.parquet / drives.csv at most this often (s).
MERGE_EVERY_S = 10.0
#: The figure of the fleet, beside the table.
PLOT = 'fleet.png'
#: Folder of the per-drive replay CSVs (``--csv-per-drive``).
CSV_DIR = 'drives'


@dataclass
class FleetResult:
    """What a fleet run did: counts, drive time replayed, wall time, outputs."""

    drives: int = 0
    skipped: int = 0  # already in the table (resume)
    replayed: int = 0
    failed: int = 0
    data_problems: int = 0
    drive_s: float = 0.0  # recording time of the drives replayed now
    wall_s: float = 0.0
    workers: int = 0
    outputs: dict[str, str] = field(default_factory=dict)
    failures: list[str] = field(default_factory=list)  # one line each

    @property
    def drive_hours_per_hour(self) -> float:
        """Return drive-hours replayed per wall-clock hour (recording time / wall time)."""
        return self.drive_s / self.wall_s if self.wall_s > 0 else float('nan')


def csv_name(drive: Drive) -> str:
    """Return the per-drive CSV name: the recording's name and a hash of its full path."""
    digest = hashlib.sha1(drive.path.encode('utf-8', 'surrogateescape')).hexdigest()[:8]
    stem = Path(drive.path).name.split('.')[0] or 'drive'
    return f'{stem}_{digest}.csv'


def check_parameters(param_sets: Sequence[tuple[str, ...]]) -> None:
    """Build the cores of every distinct parameter set once: a bad file stops the run here."""
    from brake_monitor.replay.pipeline import ReplayPipeline
    for params in dict.fromkeys(param_sets):
        ReplayPipeline(params)


def _client(workers: int, scheduler: Optional[str]) -> tuple[Any, Any]:
    """Return ``(client, cluster)``: a LocalCluster of processes, or the given scheduler."""
    try:
        from distributed import Client, LocalCluster
    except ImportError as err:  # pragma: no cover - a requirement
        raise InputError(f'brake-monitor fleet needs dask[distributed]: {err}') from None
    if scheduler:
        try:
            return Client(scheduler, timeout=30), None
        except (OSError, TimeoutError) as err:
            raise InputError(f'{scheduler}: cannot reach the Dask scheduler: {err}') from None
    if workers < 1:
        raise ConfigError('--workers', f'must be at least 1, not {workers}')
    # no dashboard; the scheduler's own HTTP routes on a free port (never a clash on 8787)
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           dashboard_address=None, silence_logs=logging.ERROR,
                           scheduler_kwargs={'dashboard': False, 'dashboard_address': ':0'})
    return Client(cluster), cluster


class _Bar:
    """tqdm bar over drives: done, failed, ETA (stderr; off when not wanted)."""

    def __init__(self, total: int, mode: str) -> None:
        self.bar: Any = None
        if mode == 'never' or (mode == 'auto' and not sys.stderr.isatty()):
            return
        from tqdm import tqdm
        self.bar = tqdm(total=total, unit='drive', file=sys.stderr, dynamic_ncols=True,
                        mininterval=0.5, smoothing=0.1)

    def update(self, failed: int) -> None:
        if self.bar is not None:
            self.bar.set_postfix(failed=failed, refresh=False)
            self.bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _failed_row(drive: Drive, truck: str, params: tuple[str, ...],
                err: BaseException) -> dict[str, Any]:
    """Return the row of a drive whose task failed outside replay_drive (a lost worker)."""
    row = base_row(drive, truck, params)
    text = str(err).splitlines()[0] if str(err) else ''
    why = f'{type(err).__name__}: {text}' if text else type(err).__name__
    row.update(status=FAILED, error=f'{printable(drive.path)}: worker failed: {why}')
    return row


def run_fleet(drives: Sequence[Drive], mapping: Mapping, out_dir: str | Path,
              workers: int = 2, scheduler: Optional[str] = None, csv_per_drive: bool = False,
              resume: bool = False, warning_c: Optional[float] = None,
              topic: Optional[str] = None, progress: str = 'never',
              on_row: Optional[Callable[[dict[str, Any]], object]] = None,
              plot: bool = True) -> FleetResult:
    """
    Replay ``drives`` on Dask into ``out_dir``; return the FleetResult.

    Writes ``drives.parquet``, ``drives.csv`` and ``fleet.png`` (``plot``) into ``out_dir``,
    and ``drives/<name>_<hash>.csv`` per drive with ``csv_per_drive``. ``on_row(row)`` is
    called for every finished row (tests, interruption). KeyboardInterrupt cancels the tasks,
    merges the rows finished so far and propagates.
    """
    out = Path(out_dir).absolute()
    table = FleetTable(out, resume=resume)
    result = FleetResult(drives=len(drives))
    todo = [d for d in drives if not table.done(d.key)]
    result.skipped = len(drives) - len(todo)
    plans = [(d, mapping.params_for(d.path), mapping.truck_for(d.path)) for d in todo]
    check_parameters([params for _, params, _ in plans])
    csv_dir = out / CSV_DIR
    if csv_per_drive:
        csv_dir.mkdir(exist_ok=True)
    t0 = time.perf_counter()
    client = cluster = None
    bar = _Bar(len(todo), progress)
    futures: list[Any] = []
    try:
        if todo:
            client, cluster = _client(workers, scheduler)
            result.workers = len(client.scheduler_info().get('workers', {}))
            futures = [client.submit(replay_drive, d, params, truck, warning_c,
                                     str(csv_dir / csv_name(d)) if csv_per_drive else None,
                                     topic, key=f'drive-{i}-{csv_name(d)}', pure=False,
                                     truck_from_rule=mapping.rule_truck(d.path) is not None)
                       for i, (d, params, truck) in enumerate(plans)]
            by_key = {f.key: plan for f, plan in zip(futures, plans)}
            _collect(futures, by_key, table, result, bar, on_row)
    finally:
        bar.close()
        if client is not None:
            for f in futures:
                if not f.done():
                    f.cancel()
        result.wall_s = time.perf_counter() - t0
        table.merge()
        result.outputs['parquet'] = str(out / 'drives.parquet')
        result.outputs['csv'] = str(out / 'drives.csv')
        if plot:
            from brake_monitor.fleet.plot import plot_fleet
            plot_fleet(table.sorted_rows(), out / PLOT,
                       title=f'brake-monitor fleet: {len(table.rows)} drives')
            result.outputs['plot'] = str(out / PLOT)
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    return result


def _collect(futures: Sequence[Any], by_key: dict[str, tuple[Drive, tuple[str, ...], str]],
             table: FleetTable, result: FleetResult, bar: _Bar,
             on_row: Optional[Callable[[dict[str, Any]], object]]) -> None:
    """Take the rows as tasks finish: table part, counts, bar, periodic merge."""
    from distributed import as_completed
    last_merge = time.monotonic()
    for fut in as_completed(futures):
        drive, params, truck = by_key[fut.key]
        try:
            row = fut.result()
        except Exception as err:  # noqa: BLE001 - a lost worker fails its drive only
            row = _failed_row(drive, truck, params, err)
        table.add(row)
        if row.get('status') == FAILED:
            result.failed += 1
            result.failures.append(str(row.get('error', '')))
        else:
            result.replayed += 1
            result.drive_s += float(row.get('duration_s') or 0.0)
            if row.get('status') != 'ok':
                result.data_problems += 1
        bar.update(result.failed)
        if on_row is not None:
            on_row(row)
        if time.monotonic() - last_merge >= MERGE_EVERY_S:
            table.merge()
            last_merge = time.monotonic()
