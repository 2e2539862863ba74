# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The fleet table: ``drives.parquet`` and ``drives.csv``, written incrementally and atomically.

Every finished drive is written at once as a one-row Parquet part in ``DIR/.drives.parts/``
(under a temporary name, then renamed), so a run stopped in any way, even killed, loses at most
the drives in flight. :meth:`FleetTable.merge` folds the parts into ``drives.parquet`` and
``drives.csv`` (each written under a ``.partial`` name and renamed,
:class:`~brake_monitor.sources.paths.PendingOutput`) and then deletes the merged parts; the
fleet driver merges every few seconds, at the end, and on Ctrl-C. A later ``--resume`` reads
the table and any parts left behind.

The table holds one row per source path; a drive counts as done when its row has the same
``(source_path, size_bytes, mtime_ns)`` key: a drive whose file changed is replayed again, and
its new row replaces the old one. Columns differ between trucks (one set of
``peak_<group>_*`` per drum group); the table holds their union (empty where a truck has no
such group).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
import os
from pathlib import Path
import time
from typing import Any, Optional
import uuid

from brake_monitor.errors import InputError
from brake_monitor.sources.paths import atomic_output, printable

PARQUET = 'drives.parquet'
CSV = 'drives.csv'
PARTS = '.drives.parts'
#: The first columns of the table, in this order; the others follow in order of appearance.
LEADING = ('source_path', 'truck_id', 'vin', 'status', 'error', 'start_time_utc', 'start_time_s',
           'duration_s', 'distance_m', 'descent_m', 'peak_temperature_c', 'peak_group',
           'min_safe_distance_m')
Row = dict[str, Any]
Key = tuple[str, int, int]


def row_key(row: Row) -> Key:
    """Return the resume key of a row: ``(source_path, size_bytes, mtime_ns)``."""
    return (str(row['source_path']), int(row['size_bytes']), int(row['mtime_ns']))


def columns_of(rows: Sequence[Row]) -> list[str]:
    """Return the union of the rows' columns: :data:`LEADING` first, then by appearance."""
    seen = dict.fromkeys(c for c in LEADING if any(c in r for r in rows))
    for r in rows:
        seen.update(dict.fromkeys(r))
    return list(seen)


def _arrow_type(values: Iterable[Any]) -> Any:
    import pyarrow as pa
    kinds = {type(v) for v in values if v is not None}
    if kinds & {str}:
        return pa.string()
    if kinds & {float}:
        return pa.float64()
    if kinds == {bool}:
        return pa.bool_()
    if kinds:
        return pa.int64()
    return pa.string()  # a column of nulls only


def to_arrow(rows: Sequence[Row]) -> Any:
    """Return the rows as a pyarrow Table (union of columns, nulls where a row has none)."""
    import pyarrow as pa
    cols = columns_of(rows)
    arrays = []
    for c in cols:
        values = [r.get(c) for r in rows]
        kind = _arrow_type(values)
        if kind == pa.string():
            values = [None if v is None else str(v) for v in values]
        elif kind == pa.float64():
            values = [None if v is None else float(v) for v in values]
        arrays.append(pa.array(values, type=kind))
    return pa.Table.from_arrays(arrays, names=cols)


def read_rows(path: Path) -> list[Row]:
    """Return the rows of a Parquet file; InputError naming it when it cannot be read."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    try:
        table = pq.read_table(path)
    except (OSError, pa.ArrowException) as err:
        raise InputError(f'{printable(path)}: not a readable drives table: '
                         f'{str(err).splitlines()[0] if str(err) else type(err).__name__}') \
            from None
    return [{k: v for k, v in r.items() if v is not None} for r in table.to_pylist()]


def _write(table: Any, path: Path, kind: str) -> None:
    """Write ``table`` to ``path`` as Parquet or CSV under a temporary name, then rename."""
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq
    with atomic_output(path) as temp:
        if kind == 'parquet':
            pq.write_table(table, temp)
        else:
            pacsv.write_csv(table, temp)


class FleetTable:
    """
    The drives table of an output folder: rows done so far, parts, merge.

    ``resume=False`` starts a new table: parts left by an earlier run are deleted (the old
    ``drives.parquet`` is replaced at the first merge).
    """

    def __init__(self, out_dir: str | os.PathLike[str], resume: bool = False) -> None:
        self.out = Path(out_dir)
        try:
            self.out.mkdir(parents=True, exist_ok=True)
            self.parts = self.out / PARTS
            self.parts.mkdir(exist_ok=True)
        except OSError as err:
            raise InputError(f'{printable(self.out)}: cannot create the output folder: '
                             f'{err.strerror}') from None
        self.rows: dict[str, Row] = {}  # source path -> row
        if resume:
            if (self.out / PARQUET).exists():
                for r in read_rows(self.out / PARQUET):
                    self.rows[str(r['source_path'])] = r
            for part in self._part_files():
                for r in read_rows(part):
                    self.rows[str(r['source_path'])] = r
        else:
            for part in self._part_files():
                part.unlink(missing_ok=True)
        self._pending: list[Path] = list(self._part_files())
        self.dirty = bool(self._pending)

    def _part_files(self) -> list[Path]:
        return sorted(p for p in self.parts.glob('part-*.parquet'))

    def done(self, key: Key) -> bool:
        """Return True when the drive of ``key`` has a row that is not a failure."""
        row = self.rows.get(key[0])
        return row is not None and row_key(row) == key and row.get('status') != 'failed'

    def add(self, row: Row) -> None:
        """Record a finished drive: a one-row part on disk now, the table at the next merge."""
        self.rows[str(row['source_path'])] = row
        name = f'part-{time.time_ns():020d}-{uuid.uuid4().hex[:8]}.parquet'  # sorts in time
        import pyarrow.parquet as pq
        temp = self.parts / f'.{name}.partial'
        pq.write_table(to_arrow([row]), temp)
        os.replace(temp, self.parts / name)
        self._pending.append(self.parts / name)
        self.dirty = True

    def sorted_rows(self) -> list[Row]:
        """Return every row, ordered by source path."""
        return [self.rows[k] for k in sorted(self.rows)]

    def merge(self) -> Optional[Path]:
        """Write drives.parquet and drives.csv from every row, drop merged parts; the path."""
        if not self.dirty and (self.out / PARQUET).exists():
            return self.out / PARQUET
        table = to_arrow(self.sorted_rows())
        _write(table, self.out / PARQUET, 'parquet')
        _write(table, self.out / CSV, 'csv')
        for part in self._pending:
            part.unlink(missing_ok=True)
        self._pending = []
        self.dirty = False
        return self.out / PARQUET
