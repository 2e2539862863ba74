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


def _available():
    found = {}
    for name, module in COMMANDS.items():
        try:
            found[name] = importlib.import_module(f'brake_monitor.commands.{module}')
        except ModuleNotFoundError as err:
            if err.name != f'brake_monitor.commands.{module}':
                raise
    return found


def build_parser():
    """Return the argument parser with every available subcommand."""
    parser = argparse.ArgumentParser(
        prog='brake-monitor',
        description='Drum brake temperature, safe distance and gear advice for heavy trucks.')
    sub = parser.add_subparsers(dest='command', metavar='COMMAND', required=True)
    for name, module in _available().items():
        p = sub.add_parser(name, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def main(argv=None):
    """Entry point of ``brake-monitor``."""
    parser = build_parser()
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
