# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
``brake-monitor``: one command-line tool, one subcommand per module in ``commands/``.

Each command module defines ``HELP`` (one line), ``add_arguments(parser)`` and ``run(args)``
returning the exit status. Expected failures raise BrakeMonitorError: printed as one line on
stderr, exit status 1, no traceback. A replay that completed but lost data (frames dropped for
their time stamps, clock steps, gaps) says so on stderr and exits with EXIT_DATA_PROBLEMS (3).
Paths in messages go through :func:`brake_monitor.sources.paths.printable`, so a file name that
is not UTF-8 prints too.
"""

import argparse
import importlib
import importlib.util
import sys

from brake_monitor.errors import BrakeMonitorError, EXIT_DATA_PROBLEMS

__all__ = ['build_parser', 'EXIT_DATA_PROBLEMS', 'main']

# Subcommand name -> module in brake_monitor.commands (imported only when chosen).
COMMANDS = {
    'critical-length': 'critical_length',
    'assess': 'assess',
    'decode': 'decode',
    'simulate': 'simulate',
    'replay': 'replay',
    'run': 'run',
    'calibrate': 'calibrate',
    'evaluate': 'evaluate',
    'fleet': 'fleet',
}

#: One-line help of the commands above, for ``brake-monitor --help`` without importing every
#: command module (each module's ``HELP`` is the reference; test_decode_fast checks they agree).
#: A command missing here has its module imported for its HELP; one listed here whose module
#: is not installed is left out.
HELP = {
    'assess': "Road designer's assessment of a road profile (CSV/GPX): drum temperature with "
              'the paper model and GSRS, limits, critical length, gear and safe speed per '
              'section.',
    'critical-length': 'Critical slope length on engine braking alone (paper Eq. 16-19): table, '
                       'CSV, Figure 10 plot, Eq. 19 fit beside Table 9.',
    'decode': 'Decode the J1939 frames of a bag or CAN log file (CSV or summary).',
    'simulate': 'Simulate a truck descending a road profile and write a field-test bag or CAN '
                'log.',
    'replay': 'Replay a bag or CAN log through ingest, estimator and advisor (CSV, MCAP, plot).',
    'run': 'Run the main job: replay the bundled field-test bag, write CSV and plot, summarise.',
    'calibrate': 'Fit the drum model (shares, heat capacity, convection, engine brake) to a '
                 "truck's bags.",
    'evaluate': 'Score the blind drum and grade estimates of bags against their thermocouples '
                'or truth.',
    'fleet': 'Replay every drive of a fleet on Dask: one row per drive (Parquet, CSV), fleet '
             'plot.',
}


def _import(name):
    """Return the module of command ``name``, or None when it is not installed."""
    module = COMMANDS[name]
    try:
        return importlib.import_module(f'brake_monitor.commands.{module}')
    except ModuleNotFoundError as err:
        if err.name != f'brake_monitor.commands.{module}':
            raise
    return None


def _available():
    found = {}
    for name in COMMANDS:
        module = _import(name)
        if module is not None:
            found[name] = module
    return found


def _chosen(argv):
    """Return the subcommand named in ``argv`` (the first word not an option), or None."""
    for word in argv:
        if word == '--':
            return None
        if not word.startswith('-'):
            return word if word in COMMANDS else None
    return None


def _light_help(name):
    """Return the one-line help of ``name`` without importing its module when known."""
    if name in HELP:
        found = importlib.util.find_spec(f'brake_monitor.commands.{COMMANDS[name]}')
        return None if found is None else HELP[name]
    module = _import(name)
    return None if module is None else module.HELP


def build_parser(argv=None):
    """
    Return the argument parser with every available subcommand.

    With ``argv``, only the command it names is imported and given its options (start-up
    time: ``decode`` need not import the analysis, physics and simulation modules); the
    others are listed with their one-line help for ``--help``. Without it, every command
    module is imported.
    """
    parser = argparse.ArgumentParser(
        prog='brake-monitor',
        description='Drum brake temperature, safe distance and gear advice for heavy trucks.')
    sub = parser.add_subparsers(dest='command', metavar='COMMAND', required=True)
    chosen = None if argv is None else _chosen(argv)
    for name in COMMANDS:
        if argv is not None and name != chosen:
            text = _light_help(name)
            if text is not None:
                sub.add_parser(name, help=text, description=text)
            continue
        module = _import(name)
        if module is None:
            continue
        p = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def main(argv=None):
    """Entry point of ``brake-monitor``."""
    parser = build_parser(sys.argv[1:] if argv is None else list(argv))
    args = parser.parse_args(argv)
    try:
        status = args._run(args)
    except BrakeMonitorError as err:
        from brake_monitor.sources.paths import printable  # a path need not be UTF-8
        print(f'brake-monitor {args.command}: error: {printable(str(err))}', file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f'brake-monitor {args.command}: interrupted', file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    return int(status or 0)


if __name__ == '__main__':
    sys.exit(main())
