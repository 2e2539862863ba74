# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The simulated driver and the ambient conditions of a descent.

The driver holds a target speed as the paper's Simulink driver does (Figure 6: zero throttle,
a PID on brake pressure from the speed error), with two things a field-test driver adds: a gear
choice that lets the engine brake carry as much of the load as it can at the target speed
(with look-ahead, hysteresis and shift time), and a little throttle where the road is too flat
for the truck to keep its speed.

A drive may start from rest (``DriverSettings.start_from_rest``, issue 9: the first drive of
the day): the truck stands ``standstill_s`` with the engine idling in neutral (key on, air
pressure building up), then pulls away in ``pull_away_gear`` with a slipping clutch up to
``launch_rpm``, following a speed ramp of ``pull_away_accel_mps2`` to the target speed and
shifting up at ``pull_away_shift_rpm``; from the target speed on the usual rules hold.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Optional, TYPE_CHECKING

from brake_monitor.physics.resistances import FloatOrArray
import numpy as np

if TYPE_CHECKING:
    from brake_monitor.physics.road_profile import RoadProfile
    from brake_monitor.sim.truck import Truck


@dataclass(frozen=True)
class Ambient:
    """
    Ambient air along the road: temperature at the start, ISA lapse rate, sea-level pressure.

    ``temperature_c(z)`` and ``pressure_kpa(z)`` follow the ICAO standard atmosphere shape
    (lapse 6.5 K/km, barometric formula) anchored at the start of the road.
    """

    temperature_c: float = 18.0
    start_elevation_m: float = 0.0
    lapse_k_per_m: float = 0.0065
    sea_level_pressure_kpa: float = 101.325

    def temperature_at(self, elevation_m: FloatOrArray) -> FloatOrArray:
        """Return the air temperature (deg C) at ``elevation_m``."""
        return self.temperature_c - self.lapse_k_per_m * (elevation_m - self.start_elevation_m)

    def pressure_kpa_at(self, elevation_m: FloatOrArray) -> FloatOrArray:
        """Return the barometric pressure (kPa) at ``elevation_m`` (ISA barometric formula)."""
        return self.sea_level_pressure_kpa * (1.0 - 2.25577e-5 * elevation_m) ** 5.25588


@dataclass(frozen=True)
class DriverSettings:
    """
    How the driver drives (all values chosen; the paper gives the controller structure only).

    Brake PID gains are in kPa of brake pressure demand per m/s of overspeed (and its integral
    and derivative). Below ``target - throttle_below_mps`` the driver switches the engine
    brake off and drives with a PI on the throttle until the truck is ``throttle_until_mps``
    too fast. The gear rule looks ``lookahead_m`` ahead and keeps the engine between
    ``min_engine_rpm`` and ``max_engine_rpm_fraction`` of ``vehicle.engine_max_rpm`` at the
    target speed.
    """

    target_speed_kmh: float = 60.0
    kp_kpa_per_mps: float = 40.0
    ki_kpa_per_m: float = 8.0
    kd_kpa_s_per_m: float = 5.0
    max_pressure_kpa: float = 800.0
    throttle_below_mps: float = 0.4
    throttle_until_mps: float = 0.3
    throttle_kp_per_mps: float = 0.6
    throttle_ki_per_m: float = 0.15
    lookahead_m: float = 300.0
    min_engine_rpm: float = 1000.0
    max_engine_rpm_fraction: float = 0.9
    engine_brake_margin: float = 0.05
    decision_period_s: float = 1.0
    shift_dwell_s: float = 3.0
    min_shift_interval_s: float = 10.0
    shift_time_s: float = 1.0
    max_gear_step: int = 2
    speed_wander_kmh: float = 0.8
    speed_wander_tau_s: float = 60.0
    # issue 9: start from rest (the first drive of the day); chosen for a loaded 44 t truck
    start_from_rest: bool = False
    standstill_s: float = 0.0            # idling in neutral before pulling away
    pull_away_accel_mps2: float = 0.5    # the speed ramp of the pull-away (0-50 km/h: 28 s)
    pull_away_gear: int = 2              # a loaded truck starts in 1st-2nd (crawler 1st)
    pull_away_shift_rpm: float = 1600.0  # shift up here while pulling away
    launch_rpm: float = 1000.0           # clutch slips until the wheels turn the engine here

    @property
    def target_speed_mps(self) -> float:
        """Return the target speed in m/s."""
        return self.target_speed_kmh / 3.6


class Pid:
    """A PID controller with output limits and conditional-integration anti-windup."""

    def __init__(self, kp: float, ki: float, kd: float, lo: float, hi: float) -> None:
        self.kp, self.ki, self.kd, self.lo, self.hi = kp, ki, kd, lo, hi
        self.integral = 0.0
        self.previous: Optional[float] = None

    def update(self, error: float, dt: float) -> float:
        """Return the clipped output for ``error`` after a step of ``dt`` s."""
        de = 0.0 if self.previous is None else (error - self.previous) / dt
        self.previous = error
        trial = self.integral + error * dt
        out = self.kp * error + self.ki * trial + self.kd * de
        if self.lo < out < self.hi or (out >= self.hi and error < 0) or (
                out <= self.lo and error > 0):
            self.integral = trial
        self.integral = max(self.integral, self.lo / self.ki if self.ki else 0.0)
        return min(max(self.kp * error + self.ki * self.integral + self.kd * de, self.lo),
                   self.hi)


@dataclass
class Controls:
    """What the driver does in one step."""

    throttle: float = 0.0           # 0..1 of the full-load torque
    brake_demand_kpa: float = 0.0   # brake pressure demand (PID output)
    retarder_demand_n: float = 0.0  # braking force asked of a retarder (N at the wheels)
    engine_brake: bool = True       # fuel cut, engine (compression) brake engaged
    shift_to: Optional[int] = None  # start a shift to this gear


class Driver:
    """
    A driver holding a target speed on a descent (Figure 6 of the paper plus gear choice).

    ``truck`` provides ``engine_brake_force_n(speed, gear)``, ``road_load_n(speed, grade,
    elevation)``, ``engine_speed_rpm(speed, gear)``, ``vehicle`` and ``retarder_force_max_n``.
    """

    def __init__(self, settings: DriverSettings, truck: Truck, profile: RoadProfile,
                 rng: np.random.Generator) -> None:
        self.s = settings
        self.truck = truck
        self.profile = profile
        self.rng = rng
        v = truck.vehicle
        self.brake_pid = Pid(settings.kp_kpa_per_mps, settings.ki_kpa_per_m,
                             settings.kd_kpa_s_per_m, 0.0, settings.max_pressure_kpa)
        self.throttle_pid = Pid(settings.throttle_kp_per_mps, settings.throttle_ki_per_m, 0.0,
                                0.0, 1.0)
        self.driving = False
        self.wander = 0.0
        self.next_decision = 0.0
        self.wanted: Optional[int] = None
        self.wanted_since = 0.0
        self.last_shift = -1e9
        self.max_rpm = settings.max_engine_rpm_fraction * v.engine_max_rpm
        self.pulling_away = settings.start_from_rest  # until the target speed is reached

    def target_mps(self, t: float, dt: float) -> float:
        """Return the speed the driver aims at now (target plus a slow human wander)."""
        s = self.s
        if s.speed_wander_kmh > 0.0:
            a = math.exp(-dt / s.speed_wander_tau_s)
            self.wander = a * self.wander + math.sqrt(1 - a * a) * float(
                self.rng.normal(0.0, s.speed_wander_kmh / 3.6))
        if self.pulling_away:  # the pull-away ramp from rest (no wander yet)
            return min(s.pull_away_accel_mps2 * max(t - s.standstill_s, 0.0),
                       s.target_speed_mps)
        return s.target_speed_mps + self.wander

    def standing(self, t: float) -> bool:
        """Return True while the truck stands before pulling away (start from rest)."""
        return self.s.start_from_rest and t < self.s.standstill_s

    def preferred_gear(self, distance_m: float, speed_mps: Optional[float] = None) -> int:
        """
        Return the gear whose engine brake carries most of the load without exceeding it.

        The load is the braking force needed to hold the target speed on the mean grade of the
        next ``lookahead_m``; candidates keep the engine between ``min_engine_rpm`` and the
        driver's maximum at the target speed. When every candidate brakes more than needed the
        highest candidate is chosen (the truck then needs some throttle); where the road needs
        traction, the highest gear with 20 % torque in reserve.
        """
        v = self.s.target_speed_mps if speed_mps is None else speed_mps
        p = self.profile
        end = min(distance_m + self.s.lookahead_m, p.length_m)
        start = min(distance_m, end - 1.0)
        z0, z1 = p.elevation_at(start), p.elevation_at(end)
        grade = (z1 - z0) / (end - start)
        need = -self.truck.road_load_n(v, grade, z0)  # type: ignore[arg-type]  # scalars
        vehicle = self.truck.vehicle
        candidates = [g for g in range(1, vehicle.gear_count + 1)
                      if self.s.min_engine_rpm <= self.truck.engine_speed_rpm(v, g)
                      <= self.max_rpm]
        if not candidates:
            rpm_gap = [abs(self.truck.engine_speed_rpm(v, g) - self.max_rpm)
                       for g in range(1, vehicle.gear_count + 1)]
            return int(np.argmin(rpm_gap)) + 1
        if need < 0.0:
            # Uphill or flat: the road takes more than it gives; the highest gear that can
            # still pull the load with a 20 % reserve.
            for g in reversed(candidates):
                rpm = self.truck.engine_speed_rpm(v, g)
                if self.truck.max_engine_torque_nm(rpm) * self.truck.wheel_factor(g) >= \
                        -1.2 * need:
                    return g
            return candidates[0]
        for g in candidates:  # lowest gear (most engine braking) first
            if self.truck.engine_brake_force_n(v, g) <= need * (1.0 + self.s.engine_brake_margin):
                return g
        return candidates[-1]

    def initial_gear(self) -> int:
        """Return the gear the truck starts in (from rest: ``pull_away_gear``)."""
        if self.s.start_from_rest:
            return min(max(self.s.pull_away_gear, 1), self.truck.vehicle.gear_count)
        return self.preferred_gear(0.0)

    def _pull_away_shift(self, t: float, speed_mps: float, gear: int) -> Optional[int]:
        """
        Return the gear to shift to while pulling away (None: stay), and end the pull-away.

        Up at ``pull_away_shift_rpm`` by at most ``max_gear_step``, to the highest gear that
        keeps the engine 10 % above ``launch_rpm`` (the speed lost in the shift) and not above
        the gear the target speed wants; the pull-away ends at the target speed or in that
        gear.
        """
        s = self.s
        top = self.preferred_gear(0.0) if speed_mps < s.target_speed_mps else gear
        if gear >= top or speed_mps >= s.target_speed_mps - s.throttle_below_mps:
            self.pulling_away = False
            return None
        if (self.truck.engine_speed_rpm(speed_mps, gear) < s.pull_away_shift_rpm
                or t - self.last_shift < 2.0 * s.shift_time_s):
            return None
        new = gear + 1
        for g in range(min(gear + s.max_gear_step, top), gear, -1):
            if self.truck.engine_speed_rpm(speed_mps, g) >= 1.1 * s.launch_rpm:
                new = g
                break
        self.last_shift = t
        return new

    def _gear_decision(self, t: float, distance_m: float, speed_mps: float, gear: int,
                       shifting: bool) -> Optional[int]:
        s = self.s
        if shifting:
            return None
        if self.pulling_away:
            return self._pull_away_shift(t, speed_mps, gear)
        rpm = self.truck.engine_speed_rpm(speed_mps, gear)
        top = self.truck.vehicle.gear_count
        if rpm > self.truck.vehicle.engine_max_rpm and gear < top:
            self.last_shift = t
            return gear + 1  # over-revving: up a gear now
        if rpm < s.min_engine_rpm and gear > 1 and t - self.last_shift > s.shift_time_s:
            lower = [g for g in range(gear - 1, max(gear - 1 - s.max_gear_step, 0), -1)
                     if self.truck.engine_speed_rpm(speed_mps, g) <= self.max_rpm]
            if lower:  # lugging (a climb the truck cannot take at the target speed): down now
                self.last_shift = t
                return lower[-1]
        if t < self.next_decision:
            return None
        self.next_decision = t + s.decision_period_s
        want = self.preferred_gear(distance_m)
        if want != self.wanted:
            self.wanted, self.wanted_since = want, t
        if want == gear or t - self.wanted_since < s.shift_dwell_s or \
                t - self.last_shift < s.min_shift_interval_s:
            return None
        step = max(-s.max_gear_step, min(s.max_gear_step, want - gear))
        new = gear + step
        if self.truck.engine_speed_rpm(speed_mps, new) > self.truck.vehicle.engine_max_rpm:
            return None
        self.last_shift = t
        return new

    def step(self, t: float, dt: float, distance_m: float, speed_mps: float, gear: int,
             shifting: bool) -> Controls:
        """Return the Controls for this step."""
        target = self.target_mps(t, dt)
        error = speed_mps - target
        c = Controls()
        if self.standing(t):  # idling in neutral, parking brake on
            c.engine_brake = False
            return c
        if not self.driving and error < -self.s.throttle_below_mps:
            self.driving = True
            self.throttle_pid.integral = 0.0
        if self.driving and error > self.s.throttle_until_mps:
            self.driving = False
        if self.driving:
            # Off the brakes: throttle (or coast, engine brake switched off) until too fast.
            c.throttle = self.throttle_pid.update(-error, dt)
            c.engine_brake = False
            self.brake_pid.integral, self.brake_pid.previous = 0.0, None
            c.shift_to = self._gear_decision(t, distance_m, speed_mps, gear, shifting)
            return c
        self.throttle_pid.previous = None
        demand = self.brake_pid.update(error, dt)
        cap = self.truck.retarder_force_max_n(speed_mps)
        if cap > 0.0:
            # The retarder takes the first share of what the PID asks for (kPa -> N by the
            # driver's feel of the brake: its nominal gain).
            force = demand * self.truck.nominal_brake_gain_n_per_kpa
            c.retarder_demand_n = min(force, cap)
            demand = (force - c.retarder_demand_n) / self.truck.nominal_brake_gain_n_per_kpa
        if demand > 0.0:
            demand += self.truck.settings.brake_threshold_kpa  # push-out pressure first
        c.brake_demand_kpa = min(demand, self.s.max_pressure_kpa)
        c.shift_to = self._gear_decision(t, distance_m, speed_mps, gear, shifting)
        return c
