# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The independent truth's engine: its own friction, accessory and compression-brake maps.

Not the package's Table 6 (:mod:`brake_monitor.physics.engine_brake`): a real engine brakes
with two parts that a J1939 ECU reports apart (``../shared/j1939/signals.md``, "Engine braking
as the bus reports it"):

- *friction* of the basic engine (mechanical friction, pumping, engine-driven oil, coolant and
  fuel pumps), a friction-mean-effective-pressure law ``FMEP = a + b n + c n^2`` (n in
  1,000 rpm; the Chen-Flynn form) over the displacement, ``T_f = FMEP V_d / (4 pi)``, a little
  higher while the oil is still warming up; reported in EEC3 SPN 514 (percent of EC1 SPN 544);
- *parasitic losses* of the accessories (alternator, fan, an air compressor that cycles),
  reported in EEC3 SPN 2978;
- the *compression (decompression-valve) brake*, a torque map per kW of rated power over engine
  speed, weaker in thin air (boost), reported by the engine retarder (SA 0x0F) in ERC1 SPN 520
  as a percent of its reference torque (RC SPN 556).

While fuelled, EEC1 SPN 513 (actual engine percent torque) is the *indicated* torque: the net
torque at the flywheel plus friction and parasitic losses; during fuel cut it reads 0 %.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math

import numpy as np

#: Air density the compression-brake map holds for (kg/m^3, ISA sea level at 15 deg C).
RHO_REF = 1.225


@dataclass(frozen=True)
class EngineMaps:
    """
    Maps of the independent truth engine (all chosen; typical of a 10-13 l truck diesel).

    ``compression_nm_per_kw`` is the compression-brake torque per kW of ``vehicle.rated_power_kw``
    at ``compression_rpm`` (linear between, zero at and below the first point).
    """

    displacement_l: float = 12.4
    # FMEP (bar) = a + b n + c n^2, n in 1,000 rpm
    fmep_bar: tuple[float, float, float] = (0.95, 0.32, 0.11)
    warmup_extra: float = 0.08           # friction +8 % at the start (oil not yet at 95 deg C)
    warmup_tau_s: float = 600.0
    accessory_nm: float = 28.0           # alternator and fan (clutch open)
    compressor_nm: float = 38.0          # air compressor while it loads
    compressor_period_s: float = 150.0   # governor cycle
    compressor_duty: float = 0.35
    compression_rpm: tuple[float, ...] = (600.0, 900.0, 1200.0, 1500.0, 1800.0, 2100.0,
                                          2400.0, 3000.0)
    compression_nm_per_kw: tuple[float, ...] = (0.0, 0.55, 1.75, 2.75, 3.35, 3.6, 3.55, 3.3)
    compression_density_exponent: float = 0.5   # torque ~ (rho / rho_ref)^x (boost in thin air)
    compression_response_s: float = 0.25        # valve actuation and boost build-up


@dataclass
class TruthEngine:
    """The truth engine of one truck: maps of :class:`EngineMaps` for its rated power."""

    maps: EngineMaps
    rated_power_kw: float
    reference_torque_nm: float       # EC1 SPN 544
    compression_phase_s: float = 0.0  # compressor cycle phase (seeded by the truck)
    _table: tuple[list[float], list[float]] = field(init=False)

    def __post_init__(self) -> None:
        """Tabulate the compression brake torque (N m) at its rpm points."""
        m = self.maps
        self._table = (list(m.compression_rpm),
                       [k * self.rated_power_kw for k in m.compression_nm_per_kw])

    def friction_nm(self, rpm: float, t_s: float) -> float:
        """Return the basic engine's friction torque (N m), FMEP law, at ``rpm`` and time t."""
        if rpm <= 0.0:
            return 0.0
        a, b, c = self.maps.fmep_bar
        n = rpm / 1000.0
        fmep_pa = (a + b * n + c * n * n) * 1e5
        torque = fmep_pa * self.maps.displacement_l * 1e-3 / (4.0 * math.pi)
        warm = 1.0 + self.maps.warmup_extra * math.exp(-t_s / self.maps.warmup_tau_s)
        # below idle (stopping, stalling) the torque fades to zero at standstill
        return torque * warm * min(1.0, rpm / 500.0)

    def parasitic_nm(self, rpm: float, t_s: float) -> float:
        """Return the accessories' torque (N m): alternator and fan, plus the compressor duty."""
        if rpm <= 0.0:
            return 0.0
        m = self.maps
        phase = ((t_s + self.compression_phase_s) % m.compressor_period_s) / m.compressor_period_s
        return m.accessory_nm + (m.compressor_nm if phase < m.compressor_duty else 0.0)

    def mean_parasitic_nm(self) -> float:
        """Return the accessories' torque averaged over a compressor cycle (N m)."""
        return self.maps.accessory_nm + self.maps.compressor_nm * self.maps.compressor_duty

    def compression_brake_nm(self, rpm: float, air_density: float = RHO_REF) -> float:
        """Return the compression-brake torque available at ``rpm`` (N m, >= 0)."""
        xs, ys = self._table
        if rpm <= xs[0]:
            return 0.0
        base = float(np.interp(rpm, xs, ys))
        return base * (air_density / RHO_REF) ** self.maps.compression_density_exponent

    def max_compression_brake_nm(self) -> float:
        """Return the largest compression-brake torque of the map (N m, at RHO_REF)."""
        return max(self._table[1])
