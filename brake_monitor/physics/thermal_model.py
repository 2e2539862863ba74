# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The drum thermal models by name: ``paper`` (Eq. 7-11), ``gsrs``, ``paper_radiation``, more.

``two_node`` (physics/two_node.py) is the drum with its hub/wheel as a second node.

A module of its own because :mod:`~brake_monitor.physics.gsrs` builds on
:mod:`~brake_monitor.physics.drum_model`; choosing between them belongs to neither. The names
are the schema's (``settings.schema.THERMAL_MODELS``), which checks the parameters that carry
them; a name reaching :func:`make_thermal_model` unchecked is a programming error.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from brake_monitor.physics.drum_model import DrumThermalModel, PaperDrumModel
from brake_monitor.physics.gsrs import GsrsDrumModel
from brake_monitor.physics.radiation import RadiationDrumModel
from brake_monitor.physics.two_node import TwoNodeDrumModel
from brake_monitor.settings.schema import THERMAL_MODELS

if TYPE_CHECKING:
    from brake_monitor.settings.model import Config

_MODELS = {'paper': PaperDrumModel, 'gsrs': GsrsDrumModel,
           'paper_radiation': RadiationDrumModel, 'two_node': TwoNodeDrumModel}


def make_thermal_model(name: str, config: Config) -> DrumThermalModel:
    """Return the DrumThermalModel called ``name`` (one of THERMAL_MODELS) for ``config``."""
    try:
        model = _MODELS[name]
    except KeyError:
        raise ValueError(f'unknown thermal model {name!r}; one of '
                         f'{", ".join(THERMAL_MODELS)}') from None
    return model(config)
