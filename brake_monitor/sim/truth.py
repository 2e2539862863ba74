# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Which truth the simulator drives: ``paper`` (the package's own laws) or ``independent``.

``paper``: engine braking from Table 6 and Eq. 14, road loads from Eq. 3-5 (the estimator's
own modules), one thermal node per drum with radiation and a spread; ERC1 carries the whole
engine braking torque. Kept for the unit tests that were written against it.

``independent``: a truck of its own (:mod:`brake_monitor.sim.engine`,
:mod:`brake_monitor.sim.roadload`, :mod:`brake_monitor.sim.thermal`): engine friction and
accessory losses reported in EEC3, a compression brake reported by the engine retarder in ERC1,
indicated torque in EEC1, its own rolling and wind-dependent drag laws, drum and hub nodes per
drum, drums that start warm, and linings whose friction fades with temperature
(:mod:`brake_monitor.sim.lining`), so the brake gain is not constant.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from brake_monitor.sim.engine import EngineMaps
from brake_monitor.sim.lining import LiningFriction
from brake_monitor.sim.roadload import RoadLoadLaw
from brake_monitor.sim.thermal import HubSettings

#: The truths ``simulate --truth`` offers.
TRUTHS = ('paper', 'independent')


@dataclass(frozen=True)
class IndependentTruth:
    """Everything the independent truth truck has of its own (see the module docstring)."""

    engine: EngineMaps = field(default_factory=EngineMaps)
    road: RoadLoadLaw = field(default_factory=RoadLoadLaw)
    hubs: HubSettings = field(default_factory=HubSettings)
    # issue 9: the linings' friction falls with temperature (fade) and speed (sim/lining.py)
    lining: LiningFriction = field(default_factory=LiningFriction)
