# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
``brake-monitor run``: the main job on its embedded default, the bundled field-test bag.

Replays the bag bundled in ``bags/`` (a simulated descent recorded as a field-test logger
records it: raw J1939 frames, thermocouples, truth) through ingest, estimator and advisor,
exactly as ``brake-monitor replay`` does, and writes ``replay.csv`` and ``replay.png`` into an
output folder (``./out`` by default), then prints a summary. ``--bag`` replays another
recording instead. The bag is found in the source tree (``<repo>/bags``), else in the installed
share folder (``share/brake_monitor/bags``).
"""

import os
from pathlib import Path
import sys

from brake_monitor.errors import InputError

HELP = 'Run the main job: replay the bundled field-test bag, write CSV and plot, summarise.'

#: The bag the main job replays (bags/README.md describes it).
DEFAULT_BAG = 'steep_short'
BAG_SUFFIXES = ('.mcap', '.db3')


def bags_dir():
    """
    Return the folder of the bundled bags.

    Order: ``$BRAKE_MONITOR_BAGS_DIR``; the source tree (``<repo>/bags``, a checkout or an
    editable install); the ament share folder of an installed package; ``<prefix>/share``.
    """
    env = os.environ.get('BRAKE_MONITOR_BAGS_DIR')
    if env:
        return Path(env)
    here = Path(__file__).resolve().parent.parent.parent / 'bags'
    if here.is_dir():
        return here
    try:
        from ament_index_python.packages import get_package_share_directory
        share = Path(get_package_share_directory('brake_monitor')) / 'bags'
        if share.is_dir():
            return share
    except Exception:  # noqa: BLE001 - not installed the ROS way
        pass
    return Path(sys.prefix) / 'share' / 'brake_monitor' / 'bags'


def bundled_bag(name=None):
    """Return the path of bundled bag ``name`` (default: the main job's); InputError if none."""
    folder = bags_dir()
    path = folder / (name or DEFAULT_BAG)
    if path.exists():
        return path
    found = sorted(p.name for p in folder.iterdir()
                   if p.suffix in BAG_SUFFIXES or (p / 'metadata.yaml').exists()) \
        if folder.is_dir() else []
    raise InputError(f'{path}: bundled bag not found (bags in {folder}: '
                     f'{", ".join(found) or "none"})')


def add_arguments(parser):
    """Add the main job's options."""
    parser.add_argument('--bag', metavar='BAG',
                        help=f'replay this bag or log instead of the bundled {DEFAULT_BAG}')
    parser.add_argument('--params', '--params-file', action='append', default=[], metavar='FILE',
                        help='ROS parameter file (vehicle, drums, node settings); repeatable')
    parser.add_argument('--topic',
                        help='can_msgs/msg/Frame topic of the bag, with or without the leading '
                             '/ (default: source.bag_topic of --params, from_can_bus)')
    parser.add_argument('--output-dir', '-o', default='out', metavar='DIR',
                        help='folder for replay.csv and replay.png (default: ./out)')
    parser.add_argument('--mcap', action='store_true',
                        help='also write replay.mcap (decoded signals, estimates, advice)')
    parser.add_argument('--progress', choices=('auto', 'always', 'never'), default='auto',
                        help='progress bar on stderr (default: auto, on a terminal)')
    from brake_monitor.commands.replay import add_state_arguments, add_thermocouple_argument
    add_thermocouple_argument(parser)
    add_state_arguments(parser)


def run(args):
    """Replay the bundled (or given) bag into the output folder and print the summary."""
    from brake_monitor.commands.replay import exit_status, format_summary, \
        print_state_messages, replay_to_outputs
    from brake_monitor.sources.paths import printable
    bag = Path(args.bag) if args.bag else bundled_bag()
    out = Path(args.output_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise InputError(f'{out}: cannot create the output folder: {err.strerror}') from None
    mcap = None
    if args.mcap:
        mcap = out / 'replay.mcap'
        if mcap.exists():
            mcap.unlink()  # the main job's own output of an earlier run
    summary, pipeline, rows = replay_to_outputs(
        bag, args.params, out / 'replay.csv', mcap, out / 'replay.png', topic=args.topic,
        progress=args.progress, thermocouples=args.thermocouples, state_in=args.state_in,
        state_out=args.state_out)
    print_state_messages(pipeline)
    print(f'brake-monitor run: replayed {printable(bag)}')
    for line in format_summary(summary, pipeline, rows):
        print(line)
    return exit_status('run', summary)
