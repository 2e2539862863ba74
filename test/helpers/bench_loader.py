# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Load a script of benchmarks/ as a module (the folder is not a package), for the tests."""

import importlib.util
import sys

from helpers.bag_replay_helpers import ROOT

BENCHMARKS = ROOT / 'benchmarks'


def load_benchmark(name):
    """Return ``benchmarks/<name>.py`` imported as module ``name`` (in sys.modules)."""
    spec = importlib.util.spec_from_file_location(name, BENCHMARKS / f'{name}.py')
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # its dataclasses look their module up
    spec.loader.exec_module(module)
    return module
