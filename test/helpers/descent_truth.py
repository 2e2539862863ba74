# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
A scripted ground-truth descent for the estimator tests, deliberately not the estimator's model.

Its purpose is neither the exact energy ledger (:func:`brake_monitor.analysis.energy.
simulate_descent`, the estimator's own model) nor the field-test truth
(:func:`brake_monitor.sim.truck.simulate`, a driver choosing gears, written as J1939 frames):
it scripts a scenario at the level of decoded Measurements (fixed gear, target speed steps,
GNSS outages by time, chosen thermocouples) so that a unit test controls each input.

Each drum is simulated separately with its own mass, area and brake factor (a spread around
the configured groups), convection with a different coefficient than Eq. 10's and radiation
(emissivity 0.6), integrated with RK4 substeps; the truck's mass, rolling resistance and
engine braking differ from the configuration too. The result is the truth and the
Measurements a J1939 logger would deliver (names of docs/architecture.md), with sensor noise,
quantisation and GNSS outages.
"""

from dataclasses import dataclass, field
import math

from brake_monitor.measurement import Measurement
from brake_monitor.physics.engine_brake import engine_brake_force_n, engine_speed_rpm
from brake_monitor.physics.resistances import air_density, air_drag_force, grade_force, \
    rolling_force
from brake_monitor.physics.road_profile import RoadProfile
from helpers.numerics import rk4
import numpy as np

SIGMA_SB = 5.670374419e-8  # Stefan-Boltzmann (W/(m^2 K^4))


@dataclass
class Truth:
    """Truth time series (10 Hz) and the measurements."""

    time: np.ndarray
    distance: np.ndarray
    speed: np.ndarray
    grade: np.ndarray
    group_temps: np.ndarray  # (steps, groups): mean of the drums of each group
    drum_temps: np.ndarray   # (steps, drums)
    brake_power: np.ndarray  # total friction power (W)
    measurements: list = field(default_factory=list)
    drum_names: tuple = ()


def simulate(config, profile, speed_kmh=60.0, gear=10, duration_s=None, seed=1,
             ambient_c=15.0, mass_factor=1.03, outages=(), thermocouples=(),
             thermocouple_period_s=1.0, altitude_std_m=1.5, pitch_std_rad=0.006,
             altitude=True, pitch=True, start_temp_c=None, speed_steps=None,
             engine_factor=1.05, rolling_factor=1.1, convection_factor=1.15, emissivity=0.6,
             spread=0.1):
    """
    Drive ``profile`` (a RoadProfile) at ``speed_kmh`` in ``gear``, holding speed by braking.

    ``outages``: ``((t0, t1), ...)`` without altitude/pitch. ``thermocouples``: drum names
    (``<group>_<k>``, k from 1) whose temperature is measured. ``speed_steps``: ``((t, kmh),
    ...)`` target speed changes (ramped at 0.3 m/s^2).
    """
    rng = np.random.default_rng(seed)
    veh, road, drums = config.vehicle, config.road, config.drums
    mass = veh.mass_kg * mass_factor
    rho = air_density(ambient_c, 95.0)
    truth = _truth_drums(drums.groups, rng, spread)
    dt = 0.1
    v = speed_kmh / 3.6
    target = v
    length = profile.path_length_m()
    steps = int((duration_s if duration_s else length / v) / dt)
    temps = np.full(len(truth.names), ambient_c if start_temp_c is None else start_temp_c,
                    dtype=float)
    out_t, out_x, out_v, out_g, out_tg, out_td, out_p = [], [], [], [], [], [], []
    meas = []
    x = 0.0
    speed_steps = list(speed_steps or ())
    tc_set = set(thermocouples)
    road_s, chainage = profile.path_distances_m, profile.distances_m
    for k in range(steps):
        t = k * dt
        while speed_steps and t >= speed_steps[0][0]:
            target = speed_steps.pop(0)[1] / 3.6
        accel = max(min((target - v) / 2.0, 0.3), -0.3)
        x_h = float(np.interp(x, road_s, chainage))  # x runs along the road
        grade = profile.grade_at(x_h)
        f_eb = engine_factor * engine_brake_force_n(v, gear, veh).force_n
        resist = (grade_force(mass, grade) + rolling_factor * rolling_force(mass, v, grade, road)
                  + air_drag_force(v, veh, rho))
        f_sb = max(-resist - f_eb - mass * accel, 0.0)
        demand = 0.0
        if f_sb == 0.0:
            # Engine braking alone is too strong: the driver gives some fuel (no fuel cut).
            demand = 0.05 + 0.1 * rng.random()
        out_t.append(t)
        out_x.append(x)
        out_v.append(v)
        out_g.append(grade)
        out_tg.append(truth.group_means(temps, len(drums.groups)))
        out_td.append(temps.copy())
        out_p.append(f_sb * v)
        temps = truth.rk4(temps, f_sb * v * truth.share * 0.95, _h_true(v, convection_factor),
                          ambient_c, emissivity, dt)
        # Measurements at t (CCVS, ETC2, EEC1, EBC1 at 10 Hz; VDS, AMB at 1 Hz).
        _bus_measurements(meas, t, v, f_sb, demand, gear, veh, rng)
        if k % 10 == 0:
            meas += _slow_measurements(t, k, any(a <= t < b for a, b in outages), x,
                                       profile.elevation_at(x_h), grade, rng,
                                       altitude_std_m if altitude else None,
                                       pitch_std_rad if pitch else None, ambient_c)
        if tc_set and k % max(int(round(thermocouple_period_s / dt)), 1) == 0:
            for i, name in enumerate(truth.names):
                if name in tc_set:
                    meas.append(Measurement(t + 0.009, 'drum_temperature_c.' + name,
                                            temps[i] + rng.normal(0, 1.0), 0x90))
        x += v * dt
        v = max(v + accel * dt, 0.0)
    meas.sort(key=lambda m: m.timestamp)
    return Truth(np.array(out_t), np.array(out_x), np.array(out_v), np.array(out_g),
                 np.array(out_tg), np.array(out_td), np.array(out_p), meas, truth.names)


@dataclass(frozen=True)
class _TruthDrums:
    """Per-drum truth: group index, name, mass, specific heat, area, brake-force share."""

    group: np.ndarray
    names: tuple
    mass_kg: np.ndarray
    specific_heat: np.ndarray
    area_m2: np.ndarray
    share: np.ndarray

    def group_means(self, temps, n_groups):
        """Return the mean temperature of the drums of each group."""
        return np.array([temps[self.group == i].mean() for i in range(n_groups)])

    def rk4(self, temps, power, h, ambient_c, emissivity, dt, sub=2):
        """
        Return ``temps`` after ``dt``, RK4 in ``sub`` substeps.

        m c dT/dt = P - h A (T - Tinf) - eps sigma A (T^4 - Tinf^4).
        """
        amb_k = ambient_c + 273.15

        def rate(temp):
            tk = temp + 273.15
            return (power - h * self.area_m2 * (temp - ambient_c)
                    - emissivity * SIGMA_SB * self.area_m2 * (tk ** 4 - amb_k ** 4)) / (
                        self.mass_kg * self.specific_heat)
        return rk4(rate, temps, dt, sub)


def _truth_drums(groups, rng, spread):
    """Draw the per-drum truth: mass +-5 %, area +-7 %, brake factor +-``spread`` (uniform)."""
    g_index = np.array([i for i, g in enumerate(groups) for _ in range(g.count)])
    names = tuple(f'{g.name}_{k + 1}' for g in groups for k in range(g.count))
    n = len(g_index)
    d_mass = np.array([groups[i].mass_kg for i in g_index]) * rng.uniform(0.95, 1.05, n)
    d_c = np.array([groups[i].specific_heat_j_per_kg_k for i in g_index])
    d_area = np.array([groups[i].outer_area_m2 for i in g_index]) * rng.uniform(0.93, 1.07, n)
    factor = rng.uniform(1.0 - spread, 1.0 + spread, n)
    share = np.array([groups[i].brake_force_share / groups[i].count for i in g_index]) * factor
    share /= share.sum()  # the brakes take all of the service-brake force
    return _TruthDrums(g_index, names, d_mass, d_c, d_area, share)


def _h_true(speed, convection_factor):
    """Return the truth convection coefficient (W/(m^2 K)); not Eq. 10's."""
    vk = speed * 3.6
    return convection_factor * (5.5 + 1.4 * vk * math.exp(-0.0025 * vk))


def _bus_measurements(meas, t, v, f_sb, demand, gear, veh, rng):
    """Append the 10 Hz measurements (CCVS1, ETC2, EEC1) at ``t``, quantised as on the bus."""
    vq = round((v + rng.normal(0, 0.02)) * 3.6 * 256) / 256 / 3.6
    meas.append(Measurement(t, 'wheel_speed_mps', vq, 0))
    meas.append(Measurement(t, 'brake_switch', 1.0 if f_sb > 50.0 else 0.0, 0))
    meas.append(Measurement(t, 'clutch_switch', 0.0, 0))
    meas.append(Measurement(t + 0.003, 'current_gear', float(gear), 3))
    rpm = engine_speed_rpm(v, gear, veh)
    meas.append(Measurement(t + 0.005, 'engine_speed_rad_s',
                            round(rpm * 8) / 8 * 2 * math.pi / 60, 0))
    meas.append(Measurement(t + 0.005, 'driver_demand_torque_fraction', demand, 0))


def _slow_measurements(t, k, outage, x, elevation_m, grade, rng, altitude_std_m,
                       pitch_std_rad, ambient_c):
    """
    Return the 1 Hz measurements at step ``k``: AMB, the engine reference torque, GNSS.

    No GNSS during an ``outage``; ``altitude_std_m`` / ``pitch_std_rad`` None: not sent.
    """
    out = [Measurement(t + 0.007, 'ambient_temperature_c', ambient_c, 0),
           Measurement(t + 0.007, 'barometric_pressure_pa', 95000.0, 0)]
    if k % 50 == 0:
        out.append(Measurement(t + 0.004, 'engine_reference_torque_nm', 2500.0, 0))
    if outage:
        return out
    out.append(Measurement(t + 0.008, 'latitude_deg', 29.9 + x * 9e-6, 28))
    out.append(Measurement(t + 0.008, 'longitude_deg', 102.2, 28))
    if altitude_std_m is not None:
        z = float(elevation_m) + rng.normal(0, altitude_std_m)
        out.append(Measurement(t + 0.008, 'altitude_m', round(z * 8) / 8, 28))
    if pitch_std_rad is not None:
        pr = math.atan(grade) + rng.normal(0, pitch_std_rad)
        out.append(Measurement(t + 0.008, 'pitch_rad', pr, 28))
    return out


def road(*segments, start_elevation_m=1500.0):
    """Return the RoadProfile of ``(length_m along the road, grade)`` segments."""
    return RoadProfile.from_grades(segments, start_elevation_m=start_elevation_m, name='test')


def default_config():
    """Return the package's default Config (Table 2 truck, config/*.yaml)."""
    from brake_monitor.settings.model import load_config
    return load_config()
