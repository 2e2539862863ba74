# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The drum thermal models by name: ``thermal_model: paper`` (Eq. 7-11) or ``gsrs``.

A module of its own because :mod:`~brake_monitor.physics.gsrs` builds on
:mod:`~brake_monitor.physics.drum_model`; choosing between them belongs to neither.
"""

from brake_monitor.errors import ConfigError
from brake_monitor.physics.drum_model import DrumThermalModel, PaperDrumModel
from brake_monitor.physics.gsrs import GsrsDrumModel

#: The names ``drum.thermal_model`` / ``thermal_model`` accept.
THERMAL_MODELS = ('paper', 'gsrs')


def make_thermal_model(name: str, config) -> DrumThermalModel:
    """Return the DrumThermalModel called ``name`` ('paper' or 'gsrs') for ``config``."""
    if name == 'paper':
        return PaperDrumModel(config)
    if name == 'gsrs':
        return GsrsDrumModel(config)
    raise ConfigError('drum.thermal_model', f'{name!r} is not one of {", ".join(THERMAL_MODELS)}')
