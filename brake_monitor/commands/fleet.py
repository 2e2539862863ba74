# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
``brake-monitor fleet INPUT... --out DIR``: every drive replayed on Dask, one row per drive.

INPUTs are bags, CAN logs, folders of them or glob patterns
(:mod:`brake_monitor.fleet.discovery`). Each drive is one Dask task running the pipeline of
``brake-monitor replay`` (:func:`brake_monitor.fleet.drive.replay_drive`), on a LocalCluster of
``--workers`` processes or on the cluster of ``--scheduler``. Output: ``DIR/drives.parquet``,
``DIR/drives.csv`` (one row per drive, failed drives with their error), ``DIR/fleet.png``.
Exit status: 0 every drive replayed cleanly, 3 some failed or had data problems (named on
stderr), 1 refused (no input, a bad parameter or mapping file), 130 interrupted (the table
holds the drives finished so far; ``--resume`` continues).
"""

import os
import sys

HELP = 'Replay every drive of a fleet on Dask: one row per drive (Parquet, CSV), fleet plot.'


def add_arguments(parser):
    """Add the fleet options."""
    parser.add_argument('inputs', nargs='*', metavar='INPUT',
                        help='bags, CAN logs, folders of them or glob patterns (quoted)')
    parser.add_argument('--out', required=True, metavar='DIR',
                        help='output folder: drives.parquet, drives.csv, fleet.png')
    parser.add_argument('--params', '--params-file', action='append', default=[], metavar='FILE',
                        help='ROS parameter file for every drive; repeatable, later files win')
    parser.add_argument('--mapping', metavar='FILE',
                        help='YAML: drive path glob -> truck id and parameter files '
                             '(after --params)')
    parser.add_argument('--workers', type=int, default=min(4, os.cpu_count() or 1),
                        metavar='N',
                        help='worker processes of the local Dask cluster (default: '
                             'min(4, CPUs))')
    parser.add_argument('--scheduler', metavar='ADDRESS',
                        help='run on an existing Dask cluster (tcp://host:8786) instead')
    parser.add_argument('--csv-per-drive', action='store_true',
                        help="also write each drive's replay CSV to DIR/drives/")
    parser.add_argument('--resume', action='store_true',
                        help='skip drives already in DIR/drives.parquet (same path, size, '
                             'modification time); failed drives are tried again')
    parser.add_argument('--warning-c', type=float, metavar='DEGC',
                        help="warning limit of the drum temperature (default: the advisor's "
                             "warning_temperature_c, else each truck's drums.fade_temperature_c "
                             '- 50 K)')
    parser.add_argument('--topic',
                        help='can_msgs/msg/Frame topic of the bags (default: source.bag_topic '
                             'of the parameters, from_can_bus)')
    parser.add_argument('--no-plot', action='store_true', help='do not write fleet.png')
    parser.add_argument('--progress', choices=('auto', 'always', 'never'), default='auto',
                        help='progress bar on stderr (default: auto, on a terminal)')


def format_result(result):
    """Return the end-of-run summary lines."""
    from brake_monitor.sources.paths import printable
    lines = [f'drives: {result.drives} ({result.replayed} replayed, {result.failed} failed, '
             f'{result.skipped} already in the table), {result.data_problems} with data '
             'problems']
    if result.replayed:
        lines.append(f'replayed {result.drive_s / 3600.0:.2f} drive-hours in '
                     f'{result.wall_s:.1f} s on {result.workers} worker(s) '
                     f'({result.drive_hours_per_hour:.0f} drive-hours per hour)')
    for kind, path in result.outputs.items():
        lines.append(f'{kind}: {printable(path)}')
    return lines


def run(args):
    """Discover the drives, run them on Dask, print the summary; the exit status."""
    from brake_monitor.errors import EXIT_DATA_PROBLEMS
    from brake_monitor.fleet.dask_runner import run_fleet
    from brake_monitor.fleet.discovery import discover
    from brake_monitor.fleet.mapping import load_mapping
    mapping = load_mapping(args.mapping, args.params)
    drives = discover(args.inputs)
    result = run_fleet(drives, mapping, args.out, workers=args.workers,
                       scheduler=args.scheduler, csv_per_drive=args.csv_per_drive,
                       resume=args.resume, warning_c=args.warning_c, topic=args.topic,
                       progress=args.progress, plot=not args.no_plot)
    for line in format_result(result):
        print(line)
    for line in result.failures:
        print(f'brake-monitor fleet: warning: failed: {line}', file=sys.stderr)
    if result.data_problems:
        print(f'brake-monitor fleet: warning: {result.data_problems} drive(s) with data '
              'problems (status and first_warning in drives.parquet)', file=sys.stderr)
    return EXIT_DATA_PROBLEMS if result.failed or result.data_problems else 0
