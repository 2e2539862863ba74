# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
``brake-monitor run``: the main job on its embedded default.

Until bag replay exists this runs the critical-length analysis (issue 2); the bag-replay issue
switches it to replaying the bundled field-test bag.
"""

from brake_monitor.commands import critical_length

HELP = 'Run the main job on its embedded default (now: the critical-length analysis).'


def add_arguments(parser):
    """Add the same options as critical-length."""
    critical_length.add_arguments(parser)


def run(args):
    """Delegate to critical-length."""
    return critical_length.run(args)
