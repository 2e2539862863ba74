# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The independent truth truck: the paper truck's gearbox and driver, laws of its own.

:class:`IndependentTruck` replaces what :class:`~brake_monitor.sim.truck.Truck` takes from the
package's models (Table 6, Eq. 3-5) by the truck's own engine (:mod:`brake_monitor.sim.engine`),
road loads with wind (:mod:`brake_monitor.sim.roadload`) and two thermal nodes per drum
(:mod:`brake_monitor.sim.thermal`); see :mod:`brake_monitor.sim.truth`.
"""

from __future__ import annotations

import math
from typing import Any, TYPE_CHECKING

from brake_monitor.physics.resistances import G
from brake_monitor.sim.engine import RHO_REF, TruthEngine
from brake_monitor.sim.roadload import air_force_n, rolling_coefficient, Wind
from brake_monitor.sim.thermal import make_hubs, TwoNodeDrums
from brake_monitor.sim.truck import EngineTorques, Truck, TruckSettings
from brake_monitor.sim.writer import Route
import numpy as np

if TYPE_CHECKING:
    from brake_monitor.physics.road_profile import RoadProfile
    from brake_monitor.settings.model import Config
    from brake_monitor.sim.driver import Ambient


class IndependentTruck(Truck):
    """The truth truck with its own engine, road loads and two-node drums."""

    def __init__(self, config: Config, settings: TruckSettings, ambient: Ambient,
                 rng: np.random.Generator, profile: RoadProfile, seed: int) -> None:
        truth = settings.independent
        truck_seed = seed if settings.truck_seed is None else settings.truck_seed
        own = np.random.default_rng([truck_seed, 11])
        v = config.vehicle
        self.truth = truth
        self.engine = TruthEngine(truth.engine, v.rated_power_kw, v.max_torque_nm,
                                  float(own.uniform(0.0, truth.engine.compressor_period_s)))
        self.t_now = 0.0
        self.rho_now = RHO_REF
        self.bearing = 0.0
        self.head_wind = self.cross_wind = 0.0
        self.yaw = 0.0
        self._cb = 0.0          # compression brake torque now (N m, lagged)
        self._cb_t = 0.0
        self._cb_start = True
        super().__init__(config, settings, ambient, rng)
        self.retarder_reference_torque_nm = float(
            100.0 * math.ceil(self.engine.max_compression_brake_nm() / 100.0))
        self.hubs = make_hubs(self.drums.group, truth.hubs, own)
        self._seed = seed
        self.wind = Wind(truth.road, np.random.default_rng([seed, 12]))
        route = Route(profile, np.random.default_rng([seed, 5]))  # the logger's alignment
        self._route_heading = route.heading.tolist()
        self._route_step = float(route.x[1] - route.x[0])
        self.drag_area_m2 = v.drag_coefficient * v.frontal_area_m2
        # issue 9: each drum's lining fade (sim/lining.py), the truck's own draw
        self.lining_fade = truth.lining.draw_fade(self.drums.count,
                                                  np.random.default_rng([truck_seed, 14]))

    # -- state of this step ------------------------------------------------------------------
    def advance(self, t_s: float, chainage_m: float, dt_s: float, air_density: float) -> None:
        """Set time, air density, road bearing and wind of the step starting at ``t_s``."""
        self.t_now, self.rho_now = t_s, air_density
        k = min(int(chainage_m / self._route_step), len(self._route_heading) - 1)
        self.bearing = self._route_heading[max(k, 0)]
        self.head_wind, self.cross_wind = self.wind.components(self.wind.step(dt_s),
                                                               self.bearing)

    # -- engine ------------------------------------------------------------------------------
    def engine_brake_torque_nm(self, rpm: float) -> float:
        """Return the engine braking torque at ``rpm`` now: friction, accessories, compression."""
        eng = getattr(self, 'engine', None)
        if eng is None:
            return 0.0
        return (eng.friction_nm(rpm, self.t_now) + eng.mean_parasitic_nm()
                + eng.compression_brake_nm(rpm, self.rho_now))

    def engine_torques(self, rpm: float, throttle: float, engine_brake: bool,
                       t_s: float) -> EngineTorques:
        """
        Return the engine's torques (N m) at ``rpm``: net drive or braking and their parts.

        Fuelled: indicated torque ``throttle x (full-load net + losses)``, net = indicated -
        friction - accessories. Fuel cut: friction and accessories brake, and the compression
        brake when switched on (first-order response ``compression_response_s``).
        """
        eng = self.engine
        fric = eng.friction_nm(rpm, t_s)
        para = eng.parasitic_nm(rpm, t_s)
        avail = eng.compression_brake_nm(rpm, self.rho_now)
        dt = max(t_s - self._cb_t, 0.0)
        self._cb_t = t_s
        target = avail if (engine_brake and throttle <= 0.0) else 0.0
        tau = eng.maps.compression_response_s
        if self._cb_start:  # the drive starts with the brake already working
            self._cb, self._cb_start = target, False
        self._cb = target + (self._cb - target) * (math.exp(-dt / tau) if tau > 0 else 0.0)
        if throttle > 0.0:
            indicated = throttle * (self.max_engine_torque_nm(rpm) + fric + para)
            net = indicated - fric - para - self._cb
        else:
            indicated = 0.0
            net = -(fric + para + self._cb)
        return EngineTorques(max(net, 0.0), max(-net, 0.0), avail, fric, para, self._cb,
                             indicated)

    # -- road --------------------------------------------------------------------------------
    def rolling_force_n(self, speed_mps: float, cos_theta: float) -> float:
        """Return the rolling resistance (N) of the truck's own law (roadload module)."""
        return rolling_coefficient(self.truth.road, speed_mps, self.t_now) * self.mass_kg * \
            G * cos_theta

    def air_force_n(self, speed_mps: float, air_density: float) -> float:
        """Return the air force along the truck (N) with the wind of this step."""
        force, self.yaw = air_force_n(self.truth.road, self.drag_area_m2, air_density,
                                      speed_mps, self.head_wind, self.cross_wind)
        return force

    def road_load_n(self, speed_mps: float, grade: float, elevation_m: float) -> float:
        """Return grade + rolling + air resistance as the driver feels it (N; mean wind)."""
        theta = math.atan(grade)
        w = self.truth.road.wind_speed_mps
        head, cross = self.wind.components(w, self.bearing)
        air, _ = air_force_n(self.truth.road, self.drag_area_m2, self.air_density(elevation_m),
                             speed_mps, head, cross)
        return self.mass_kg * G * math.sin(theta) + self.rolling_force_n(
            speed_mps, math.cos(theta)) + air

    # -- drums -------------------------------------------------------------------------------
    def lining_factor(self, temp_c: Any, speed_mps: float) -> Any:
        """Return each drum's brake-gain factor mu(T, v) / mu_cold (sim/lining.py: fade)."""
        return self.truth.lining.factor(temp_c, speed_mps, self.lining_fade)

    def thermal(self, ambient_c: float) -> TwoNodeDrums:
        """Return the two-node drums at their start temperatures (warm from earlier driving)."""
        h = self.truth.hubs
        n = self.drums.count
        drive = np.random.default_rng([self._seed, 13])  # this drive's earlier braking
        drum = ambient_c + h.initial_drum_rise_k + h.initial_drum_rise_spread_k * \
            drive.standard_normal(n)
        drum = np.maximum(drum, ambient_c)
        hub = np.minimum(ambient_c + h.initial_hub_rise_k + 0.0 * drum, drum)
        if h.initial_drum_c is not None:  # issue 9: carried over from the drive before
            drum = _per_drum(h.initial_drum_c, n, 'initial_drum_c')
            hub = _per_drum(h.initial_hub_c, n, 'initial_hub_c') \
                if h.initial_hub_c is not None else np.minimum(hub, drum)
        return TwoNodeDrums(self.drums, self.hubs, drum, hub)

    def parameters(self) -> dict[str, Any]:
        """Return the truck's own laws (engine, road, hubs) as plain values for the truth YAML."""
        eng = self.engine
        rpm = (800.0, 1000.0, 1200.0, 1400.0, 1600.0, 1800.0, 2000.0, 2200.0)
        return {
            'engine_reference_torque_nm': eng.reference_torque_nm,
            'retarder_reference_torque_nm': self.retarder_reference_torque_nm,
            'friction_nm_at_rpm_warm': {int(r): round(eng.maps.displacement_l * 1e-3 / (
                4.0 * math.pi) * 1e5 * sum(c * (r / 1000.0) ** i for i, c in enumerate(
                    eng.maps.fmep_bar)), 1) for r in rpm},
            'mean_parasitic_nm': eng.mean_parasitic_nm(),
            'compression_brake_nm_at_rpm_sea_level': {
                int(r): round(eng.compression_brake_nm(r), 1) for r in rpm},
            'wind_from_deg': round(math.degrees(self.wind.from_rad) % 360.0, 1),
            'hubs': self.hubs.as_dict(),
            'lining_fade_fraction': [round(float(x), 4) for x in self.lining_fade],
        }


def _per_drum(values: Any, n: int, name: str) -> Any:
    """Return ``values`` as an array of one temperature per drum (ValueError if not n)."""
    out = np.array(values, dtype=float)
    if out.shape != (n,):
        raise ValueError(f'HubSettings.{name} has {out.size} values for {n} drums')
    return out
