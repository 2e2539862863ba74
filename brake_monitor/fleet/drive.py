# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
One drive replayed into its row: the task every fleet worker runs.

:func:`replay_drive` builds a :class:`~brake_monitor.replay.pipeline.ReplayPipeline` from the
drive's parameter files and runs the source through it exactly as ``brake-monitor replay``
does (``pipeline.read_source``: columnar chunks through the stamp checks, then
``run_arrays``), with a :class:`~brake_monitor.fleet.summary.DriveSummary` as the sink (and a
replay CSV with ``csv_path``). Bags are read in chunks straight from storage, so a worker holds
one chunk of frames and the running figures, never the drive.

It never raises for a bad drive: an expected failure (``BrakeMonitorError``) or any other
exception becomes a row with ``status = 'failed'`` and the one-line ``error``, so one bad bag
never stops a fleet run.
"""

from __future__ import annotations

from datetime import datetime, timezone
import itertools
import math
import os
import sys
import time
from typing import Any, Optional

from brake_monitor.errors import BrakeMonitorError, InputError
from brake_monitor.fleet.discovery import Drive
from brake_monitor.fleet.summary import DriveSummary, quality_row, vin_row
from brake_monitor.j1939.config import NODE as INGEST_NODE
from brake_monitor.replay.pipeline import ADVISOR_NODE, ReplayPipeline
from brake_monitor.sources.base import one_line
from brake_monitor.sources.paths import printable

#: Row status values.
OK, DATA_PROBLEMS, FAILED = 'ok', 'data problems', 'failed'
#: The advisor's warning limit (deg C), the default of ``warning_c`` where the schema has it.
WARNING_PARAMETER = 'warning_temperature_c'
#: Without it, the default warning limit lies this far below the fade temperature (K).
WARNING_MARGIN_K = 50.0


def warning_limit_c(pipeline: ReplayPipeline, warning_c: Optional[float]) -> float:
    """
    Return the warning limit of a drive (deg C).

    ``warning_c`` when given (``--warning-c``), else the advisor's ``warning_temperature_c``
    of the drive's parameters (the advisor's warning limit, where the schema has it), else the
    drive's own ``drums.fade_temperature_c`` less :data:`WARNING_MARGIN_K`.
    """
    if warning_c is not None:
        return float(warning_c)
    advisor = pipeline.parameters.for_node(ADVISOR_NODE)
    if WARNING_PARAMETER in advisor:
        return float(advisor[WARNING_PARAMETER])
    if pipeline.config is None:
        return math.nan
    return pipeline.config.drums.fade_temperature_c - WARNING_MARGIN_K


def base_row(drive: Drive, truck: str, params: tuple[str, ...]) -> dict[str, Any]:
    """Return the identifying columns of a drive's row (the same for success and failure)."""
    return {'source_path': drive.path, 'size_bytes': drive.size_bytes,
            'mtime_ns': drive.mtime_ns, 'truck_id': truck, 'params': ';'.join(params)}


def _open(path: str, pipeline: ReplayPipeline, topic: Optional[str]) -> tuple[Any, Any]:
    """Open the source and read its first chunk as ``replay`` does; return (source, chunks)."""
    from brake_monitor.sources import open_frame_source
    if topic is None:
        topic = pipeline.parameters.for_node(INGEST_NODE)['source.bag_topic']
    source = open_frame_source(path, bag_options={'topic': topic})
    chunks = pipeline.read_source(source)
    first = next(chunks, None)
    if first is None:
        damage = ''.join('; ' + printable(w) for w in source.warnings[:1])
        raise InputError(f'{printable(path)}: no CAN frames to replay{damage}')
    return source, itertools.chain([first], chunks)


def replay_drive(drive: Drive, params: tuple[str, ...] = (), truck: str = '',
                 warning_c: Optional[float] = None, csv_path: Optional[str] = None,
                 topic: Optional[str] = None,
                 truck_from_rule: bool = False) -> dict[str, Any]:
    """
    Replay one drive; return its row (``status`` ok / data problems / failed, ``error``).

    ``params``: the drive's parameter files (later win); ``truck``: its truck id;
    ``warning_c``: the warning limit (None: see :func:`warning_limit_c`); ``csv_path``: also
    write the replay CSV there (the same file ``brake-monitor replay --csv`` writes).
    The VIN the bus carries (column ``vin``) replaces ``truck`` unless ``truck_from_rule``
    (a mapping rule named the truck); see :func:`apply_vin`.
    """
    row = base_row(drive, truck, params)
    row['vin'] = ''
    t0 = time.perf_counter()
    try:
        row.update(_replay(drive.path, params, warning_c, csv_path, topic))
        apply_vin(row, truck_from_rule)
    except BrakeMonitorError as err:  # names the file, frame or parameter already
        lines = str(err).strip().splitlines()
        row.update(status=FAILED, error=lines[0] if lines else one_line(err))
    except Exception as err:  # noqa: BLE001 - one bad drive never stops the fleet
        row.update(status=FAILED, error=f'{printable(drive.path)}: {one_line(err)}')
    row['wall_s'] = time.perf_counter() - t0
    row['worker_pid'] = os.getpid()
    row['worker_peak_rss_mb'] = peak_rss_mb()
    return row


def apply_vin(row: dict[str, Any], truck_from_rule: bool) -> None:
    """
    Set ``truck_id`` (and ``truck_id_from``) of a replayed row from its ``vin``.

    Order: a mapping rule's ``truck`` > the VIN (VI, PGN 65260) > ``truck_pattern`` > the
    folder name; the first is marked ``rule``, the last two ``path``.
    """
    if truck_from_rule:
        row['truck_id_from'] = 'rule'
    elif row.get('vin'):
        row['truck_id'] = row['vin']
        row['truck_id_from'] = 'vin'
    else:
        row['truck_id_from'] = 'path'


def peak_rss_mb() -> float:
    """Return this process's peak resident memory so far (MB; NaN where unknown)."""
    try:
        import resource
    except ImportError:  # not POSIX
        return math.nan
    kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return kb / (1 << 20) if sys.platform == 'darwin' else kb / 1024.0  # bytes on macOS


def _replay(path: str, params: tuple[str, ...], warning_c: Optional[float],
            csv_path: Optional[str], topic: Optional[str]) -> dict[str, Any]:
    """Replay ``path``; return the summary columns (raises for a drive that cannot be read)."""
    from brake_monitor.replay.outputs import CsvOutput, Outputs, read_reference
    from brake_monitor.replay.recording import add_bag_thermocouples
    from brake_monitor.sources.bag import BagFrameReader
    pipeline = ReplayPipeline(params, thermocouples=True)
    summary_sink = DriveSummary(warning_limit_c(pipeline, warning_c))
    source, chunks = _open(path, pipeline, topic)
    # as replay does: the test rig's thermocouples are fed (an unreadable topic of a damaged
    # bag fails the drive unless the frames were damaged too, then it is one more warning)
    thermocouple_error = add_bag_thermocouples(path, pipeline) \
        if isinstance(source, BagFrameReader) else None
    sinks: list[Any] = [summary_sink]
    if csv_path:
        reference = read_reference(path) if isinstance(source, BagFrameReader) else None
        sinks.append(CsvOutput(csv_path, reference))
    outputs = Outputs(sinks)
    try:
        summary = pipeline.run_arrays(chunks, outputs)
        if thermocouple_error is not None and not source.warnings:
            raise thermocouple_error
        outputs.close()
    except BaseException:
        outputs.discard()
        raise
    summary.stamps = source.stamps
    warnings = [printable(w) for w in source.warnings]
    if thermocouple_error is not None:
        warnings.append(printable(str(thermocouple_error)))
    out: dict[str, Any] = {}
    start = summary.first_timestamp
    out['start_time_s'] = start if start is not None else math.nan
    out['start_time_utc'] = (datetime.fromtimestamp(start, timezone.utc).isoformat()
                             if start is not None else '')
    out['duration_s'] = summary.duration_s
    out.update(vin_row(summary))
    out.update(summary_sink.row())
    out.update(quality_row(summary, warnings))
    problems = bool(warnings or summary.implausible or summary.gaps
                    or (summary.stamps is not None and summary.stamps.problems)
                    or (summary.frames and not summary.steps))
    out['status'] = DATA_PROBLEMS if problems else OK
    out['error'] = ''
    out['replay_wall_s'] = summary.wall_s
    if csv_path:
        out['csv_path'] = str(csv_path)
    return out
