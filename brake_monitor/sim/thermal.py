# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Drum thermal truth: one node per drum (the paper truth) or two (drum and hub/wheel).

One node (:class:`OneNodeDrums`): ``m c(T) dT/dt = q - h A (T - T_inf) - eps sigma A_r (T^4 -
T_inf^4)`` per drum, the truth of :mod:`brake_monitor.sim.truck` since it was written.

Two nodes (:class:`TwoNodeDrums`, the independent truth): the drum as above, and the hub with
the wheel disc it is bolted to, which the drum heats by conduction through the flange and which
loses heat to the air (shielded, a smaller coefficient)::

    C_d(T_d) dT_d/dt = q - h A (T_d - T_inf) - eps sigma A_r (T_d^4 - T_inf^4) - G (T_d - T_h)
    C_h      dT_h/dt = G (T_d - T_h) - h_h A_h (T_h - T_inf)

Each drum's hub has its own mass, conductance and area (seeded spread), and both nodes start
at their own temperatures (a drive that starts with warm drums). Explicit Euler per step.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Optional

import numpy as np
from numpy.typing import NDArray

Floats = NDArray[np.float64]


@dataclass(frozen=True)
class HubSettings:
    """Hub/wheel node and start temperatures of the two-node drums (chosen values)."""

    mass_kg_by_group: dict[str, float] = field(
        default_factory=lambda: {'steer': 45.0, 'drive': 62.0, 'trailer': 52.0})
    specific_heat_j_per_kg_k: float = 490.0       # cast steel hub, steel wheel disc
    conductance_w_per_k_by_group: dict[str, float] = field(
        default_factory=lambda: {'steer': 6.0, 'drive': 8.0, 'trailer': 7.0})
    area_m2_by_group: dict[str, float] = field(
        default_factory=lambda: {'steer': 0.30, 'drive': 0.42, 'trailer': 0.36})
    natural_h_w_per_m2k: float = 5.0
    forced_h_coefficient: float = 1.6             # W/(m^2 K) per (m/s)^0.8; inside the rim
    spread: float = 0.08                          # relative sd of mass, conductance, area
    initial_drum_rise_k: float = 55.0             # drums above ambient at the start
    initial_drum_rise_spread_k: float = 8.0       # sd over the drums
    initial_hub_rise_k: float = 30.0              # hubs above ambient at the start
    # issue 9 (a truck's day): each drum's and hub's temperature at the start (deg C, in
    # drum order), carried over from the drive before; None: the rises above
    initial_drum_c: Optional[tuple[float, ...]] = None
    initial_hub_c: Optional[tuple[float, ...]] = None


@dataclass(frozen=True)
class TruthHubs:
    """Per-drum hub parameters (arrays over drums, seeded)."""

    mass_kg: Floats
    specific_heat_j_per_kg_k: float
    conductance_w_per_k: Floats
    area_m2: Floats
    natural_h_w_per_m2k: float
    forced_h_coefficient: float

    def as_dict(self) -> dict[str, Any]:
        """Return the parameters as plain values (for the truth YAML)."""
        return {k: ([round(float(x), 6) for x in v] if isinstance(v, np.ndarray) else v)
                for k, v in self.__dict__.items()}


def make_hubs(groups: tuple[str, ...], settings: HubSettings,
              rng: np.random.Generator) -> TruthHubs:
    """Draw each drum's hub around the group values of ``settings``."""
    s = settings
    n = len(groups)

    def per_drum(by_group: dict[str, float]) -> Floats:
        base = np.array([by_group.get(g, float(np.mean(list(by_group.values()))))
                         for g in groups])
        return base * np.clip(1.0 + s.spread * rng.standard_normal(n), 0.5, 1.5)

    return TruthHubs(per_drum(s.mass_kg_by_group), s.specific_heat_j_per_kg_k,
                     per_drum(s.conductance_w_per_k_by_group), per_drum(s.area_m2_by_group),
                     s.natural_h_w_per_m2k, s.forced_h_coefficient)


class OneNodeDrums:
    """The paper truth's drums: one node each, convection and radiation (see module doc)."""

    def __init__(self, drums: Any, temps_c: Floats) -> None:
        self.drums = drums
        self.temp_c = temps_c

    def step(self, f_drums: Floats, v_mean: float, ambient_c: float,
             dt_s: float) -> tuple[Floats, Floats, Floats]:
        """Advance ``dt_s``; return (heat in, convection, radiation) of each drum (W)."""
        d = self.drums
        q = d.heat_fraction * f_drums * v_mean
        conv, rad = d.losses_w(self.temp_c, v_mean, ambient_c)
        self.temp_c = self.temp_c + dt_s * (q - conv - rad) / d.heat_capacity_j_per_k(
            self.temp_c)
        return q, conv, rad

    def book(self, ledger: dict[str, float], dt_s: float) -> None:
        """Add this node model's extra ledger terms (none)."""

    def finish(self, ledger: dict[str, float], stored0: float) -> None:
        """Set the stored-energy term of the ledger (J)."""
        ledger['drum_stored'] = float(self.drums.stored_energy_j(self.temp_c).sum() - stored0)

    def stored_j(self) -> float:
        """Return the heat stored above 20 deg C (J)."""
        return float(self.drums.stored_energy_j(self.temp_c).sum())


class TwoNodeDrums(OneNodeDrums):
    """Drum and hub/wheel nodes per drum, conduction between them (see module doc)."""

    def __init__(self, drums: Any, hubs: TruthHubs, drum_c: Floats, hub_c: Floats) -> None:
        super().__init__(drums, drum_c)
        self.hubs = hubs
        self.hub_c = hub_c
        self._flows = (0.0, 0.0)  # (conduction, hub convection) of the last step, W

    def step(self, f_drums: Floats, v_mean: float, ambient_c: float,
             dt_s: float) -> tuple[Floats, Floats, Floats]:
        """Advance ``dt_s``; return (heat in, drum convection, radiation) of each drum (W)."""
        d, h = self.drums, self.hubs
        q = d.heat_fraction * f_drums * v_mean
        conv, rad = d.losses_w(self.temp_c, v_mean, ambient_c)
        cond = h.conductance_w_per_k * (self.temp_c - self.hub_c)
        h_hub = h.natural_h_w_per_m2k + h.forced_h_coefficient * abs(v_mean) ** 0.8
        hub_conv = h_hub * h.area_m2 * (self.hub_c - ambient_c)
        self.temp_c = self.temp_c + dt_s * (q - conv - rad - cond) / d.heat_capacity_j_per_k(
            self.temp_c)
        self.hub_c = self.hub_c + dt_s * (cond - hub_conv) / (
            h.mass_kg * h.specific_heat_j_per_kg_k)
        self._flows = (float(cond.sum()), float(hub_conv.sum()))
        return q, conv, rad

    def book(self, ledger: dict[str, float], dt_s: float) -> None:
        """Add the step's conduction into the hubs and their convection (J)."""
        ledger['hub_conduction'] = ledger.get('hub_conduction', 0.0) + self._flows[0] * dt_s
        ledger['hub_convection'] = ledger.get('hub_convection', 0.0) + self._flows[1] * dt_s

    def hub_stored_j(self) -> float:
        """Return the heat the hubs hold above 20 deg C (J; constant specific heat)."""
        h = self.hubs
        return float((h.mass_kg * h.specific_heat_j_per_kg_k * (self.hub_c - 20.0)).sum())

    def stored_j(self) -> float:
        """Return the heat stored in drums and hubs above 20 deg C (J)."""
        return super().stored_j() + self.hub_stored_j()

    def finish(self, ledger: dict[str, float], stored0: float) -> None:
        """Set the stored term (drums and hubs, J); convection counts the hubs' too."""
        ledger['drum_stored'] = self.stored_j() - stored0
        ledger['drum_convection'] += ledger.get('hub_convection', 0.0)


def cool_parked(drums: Any, hubs: Optional[TruthHubs], drum_c: Floats, hub_c: Optional[Floats],
                ambient_c: float, duration_s: float,
                dt_s: float = 2.0) -> tuple[Floats, Optional[Floats]]:
    """
    Return the drum (and hub) temperatures after ``duration_s`` parked (issue 9, a stop).

    The truth's own model at standstill with no brake heat: natural convection and
    radiation from the drums, conduction into the hubs, the hubs' natural convection
    (:class:`TwoNodeDrums`, or :class:`OneNodeDrums` when ``hubs`` is None), explicit Euler in
    steps of ``dt_s`` (far below the parked time constants of 30-60 min).
    """
    n = len(drum_c)
    zero = np.zeros(n)
    if hubs is not None and hub_c is not None:
        model: OneNodeDrums = TwoNodeDrums(drums, hubs, np.array(drum_c, dtype=float),
                                           np.array(hub_c, dtype=float))
    else:
        model = OneNodeDrums(drums, np.array(drum_c, dtype=float))
    steps = int(max(duration_s, 0.0) // dt_s)
    for _ in range(steps):
        model.step(zero, 0.0, ambient_c, dt_s)
    rest = max(duration_s, 0.0) - steps * dt_s
    if rest > 0.0:
        model.step(zero, 0.0, ambient_c, rest)
    return model.temp_c, getattr(model, 'hub_c', None)
