# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The truth truck: longitudinal dynamics on a road profile and a per-drum thermal model.

Dynamics (Eq. 2 with inertia): ``delta m dv/dt = -m g sin(theta) - F_f - F_w - F_eb - F_ret
- F_mb + F_drive`` with grade force and rolling resistance (Eq. 3-4) and air drag (Eq. 5) from
:mod:`brake_monitor.physics.resistances`, engine braking torque from Table 6 turned into a
wheel force by Eq. 14 (:mod:`brake_monitor.physics.engine_brake`), an optional driveline
retarder, and service brakes driven by brake pressure through a chamber lag.

The thermal truth is deliberately *not* the estimator's model (Eq. 7-11): every drum has its
own mass, area, emissivity, airflow exposure, heat partition and a +-10 % brake-factor spread
(seeded); it loses heat by forced convection (a Nusselt-type power law ``h = f (h_nat +
k v^0.8)``) *and* radiation (``eps sigma A_r (T^4 - T_inf^4)``); the specific heat of grey
iron rises with temperature. Its nominal values differ from ``config/vehicle.yaml``.

Energy is booked step by step so the balance ``potential + drive = rolling + air + engine
brake + retarder + service brake + kinetic change`` closes to rounding (trapezoidal distance).
"""

from __future__ import annotations

import bisect
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
import math
from typing import Any, NamedTuple, Optional, TYPE_CHECKING

from brake_monitor.errors import InputError
from brake_monitor.physics import engine_brake as eb
from brake_monitor.physics import resistances as res
from brake_monitor.physics.engine_torque import FrictionModel
from brake_monitor.physics.resistances import FloatOrArray
from brake_monitor.sim.driver import Ambient, Controls, Driver, DriverSettings
from brake_monitor.sim.thermal import OneNodeDrums
from brake_monitor.sim.truth import IndependentTruth, TRUTHS
import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from brake_monitor.physics.road_profile import RoadProfile
    from brake_monitor.settings.model import Config, Drums, Road

#: Per-drum values (one entry per drum).
Floats = NDArray[np.float64]

#: Stefan-Boltzmann constant (W/(m^2 K^4)).
SIGMA = 5.670374419e-8
#: Reference temperature of the stored-energy integral (deg C).
T_REF_C = 20.0


@dataclass(frozen=True)
class TruthDrumSettings:
    """
    How the truth drums differ from ``config/vehicle.yaml`` (all chosen, documented here).

    Factors multiply the configured group values; ``*_spread`` are per-drum relative standard
    deviations except ``brake_factor_spread`` (uniform +-) and the emissivity range.
    """

    mass_factor: float = 1.08            # real drums heavier than the catalogue value
    mass_spread: float = 0.02
    specific_heat_j_per_kg_k: float = 445.0   # grey iron at 20 deg C
    specific_heat_slope_per_k: float = 5.4e-4  # c(T) = c20 (1 + a (T - 20)): ~+15 % at 300 C
    area_factor: float = 1.15            # convective area incl. flange and fins
    area_spread: float = 0.03
    radiating_fraction: float = 0.6      # view factor of the outer surface to the open air
    emissivity_range: tuple[float, float] = (0.6, 0.8)  # oxidised cast iron
    natural_h_w_per_m2k: float = 6.0
    forced_h_coefficient: float = 4.0    # W/(m^2 K) per (m/s)^0.8
    airflow_factor_by_group: dict[str, float] = field(
        default_factory=lambda: {'steer': 1.15, 'drive': 1.0, 'trailer': 0.9})
    airflow_spread: float = 0.05
    brake_factor_spread: float = 0.10    # uniform +-10 % (the spread)
    heat_fraction: float = 0.90          # share of friction heat into the drum (rest: linings)
    heat_fraction_spread: float = 0.01
    share_factor_by_group: dict[str, float] = field(
        default_factory=lambda: {'steer': 1.12, 'drive': 1.0, 'trailer': 0.965})


@dataclass(frozen=True)
class TruckSettings:
    """Truth vehicle settings beyond the vehicle config (chosen unless stated)."""

    mass_kg: Optional[float] = None      # None: vehicle.mass_kg
    powered_vehicle_mass_kg: float = 8800.0   # Table 2: complete vehicle (tractor) mass
    rotating_mass_factor: float = 1.04
    engine_brake_scale: float = 1.0      # x Table 6
    engine_brake_idle_fraction: float = 0.3   # torque at idle / torque at 1,100 rpm
    brake_gain_n_per_kpa: float = 420.0  # total tyre force per kPa above push-out, all drums
    brake_threshold_kpa: float = 30.0    # push-out pressure of the chambers
    brake_lag_s: float = 0.3             # chamber pressure time constant
    retarder_max_torque_nm: float = 0.0  # driveline retarder at the propshaft; 0 = none
    retarder_full_speed_mps: float = 8.0  # full retarder torque above this speed
    initial_drum_rise_k: float = 10.0    # drums start this much above ambient
    drums: TruthDrumSettings = TruthDrumSettings()
    # 'paper': Table 6, Eq. 3-5, one node per drum; 'independent': sim.truth.IndependentTruth
    truth: str = 'paper'
    independent: IndependentTruth = field(default_factory=IndependentTruth)
    truck_seed: Optional[int] = None     # seed of the truck's own draws (None: the run's seed)
    # paper truth on the bus: the friction share of Table 6 (EEC3 SPN 514), T_f = c0 + c1 u +
    # c2 u^2 (N m, u = rpm / 1000), clamped to the Table 6 total; the rest is the compression
    # brake (ERC1 SPN 520). The estimator's default engine_torque.friction_nm (estimator.yaml).
    paper_friction_nm: tuple[float, float, float] = (40.0, 40.0, 15.0)


class EngineTorques(NamedTuple):
    """The engine's torques of one step (N m, at the flywheel)."""

    drive_nm: float        # net torque driving the truck (>= 0)
    brake_nm: float        # net torque braking it (>= 0): engine brake of Eq. 14 / the truth
    available_nm: float    # compression brake available (ERC1 SPN 1717)
    friction_nm: float     # basic engine friction (EEC3 SPN 514; paper: share of Table 6)
    parasitic_nm: float    # accessories (independent; EEC3 SPN 2978; paper: 0, in Table 6)
    compression_nm: float  # compression brake acting (ERC1 SPN 520; paper: Table 6 - friction)
    indicated_nm: float    # indicated torque while fuelled (EEC1 SPN 513): drive + friction


@dataclass(frozen=True)
class TruthDrums:
    """Per-drum truth parameters (arrays over drums, seeded)."""

    names: tuple[str, ...]
    group: tuple[str, ...]
    mass_kg: Floats
    specific_heat_j_per_kg_k: float
    specific_heat_slope_per_k: float
    conv_area_m2: Floats
    rad_area_m2: Floats
    emissivity: Floats
    airflow_factor: Floats
    brake_factor: Floats
    heat_fraction: Floats
    gain_n_per_kpa: Floats
    natural_h_w_per_m2k: float
    forced_h_coefficient: float

    @property
    def count(self) -> int:
        """Return the number of drums."""
        return len(self.names)

    def heat_capacity_j_per_k(self, temp_c: Floats) -> Floats:
        """Return m c(T) of each drum (J/K)."""
        return self.mass_kg * self.specific_heat_j_per_kg_k * (
            1.0 + self.specific_heat_slope_per_k * (temp_c - T_REF_C))

    def stored_energy_j(self, temp_c: Floats) -> Floats:
        """Return the heat stored in each drum above 20 deg C, the integral of m c(T) dT (J)."""
        d = temp_c - T_REF_C
        return self.mass_kg * self.specific_heat_j_per_kg_k * (
            d + 0.5 * self.specific_heat_slope_per_k * d * d)

    def convection_h(self, speed_mps: float) -> Floats:
        """Return the convective coefficient of each drum (W/(m^2 K))."""
        return self.airflow_factor * (self.natural_h_w_per_m2k
                                      + self.forced_h_coefficient * abs(speed_mps) ** 0.8)

    def losses_w(self, temp_c: Floats, speed_mps: float,
                 ambient_c: float) -> tuple[Floats, Floats]:
        """Return (convection, radiation) heat flow out of each drum (W)."""
        conv = self.convection_h(speed_mps) * self.conv_area_m2 * (temp_c - ambient_c)
        tk, ta = temp_c + 273.15, ambient_c + 273.15
        rad = self.emissivity * SIGMA * self.rad_area_m2 * (tk ** 4 - ta ** 4)
        return conv, rad

    def as_dict(self) -> dict[str, Any]:
        """Return the parameters as plain lists (for the bag's truth/parameters)."""
        out: dict[str, Any] = {}
        for k, v in asdict(self).items():
            out[k] = [round(float(x), 6) for x in v] if isinstance(v, np.ndarray) else (
                list(v) if isinstance(v, tuple) else v)
        return out


def drum_names(drums_config: Drums) -> tuple[str, ...]:
    """Return the drum names ``<group>_<k>`` (k = 1..count) of a Drums config."""
    return tuple(f'{g.name}_{k + 1}' for g in drums_config.groups for k in range(g.count))


def make_truth_drums(config: Config, settings: TruthDrumSettings, brake_gain_n_per_kpa: float,
                     rng: np.random.Generator) -> TruthDrums:
    """Draw per-drum truth parameters around ``config.drums`` (see TruthDrumSettings)."""
    s = settings
    names: list[str] = []
    group: list[str] = []
    mass: Any = []  # lists, then per-drum arrays
    area: Any = []
    airflow: Any = []
    share: list[float] = []
    shares = np.array([g.brake_force_share * s.share_factor_by_group.get(g.name, 1.0)
                       for g in config.drums.groups])
    shares /= shares.sum()
    for gi, g in enumerate(config.drums.groups):
        for k in range(g.count):
            names.append(f'{g.name}_{k + 1}')
            group.append(g.name)
            mass.append(g.mass_kg * s.mass_factor)
            area.append(g.outer_area_m2 * s.area_factor)
            airflow.append(s.airflow_factor_by_group.get(g.name, 1.0))
            share.append(shares[gi] / g.count)
    n = len(names)
    mass = np.array(mass) * (1.0 + s.mass_spread * rng.standard_normal(n))
    area = np.array(area) * (1.0 + s.area_spread * rng.standard_normal(n))
    airflow = np.array(airflow) * (1.0 + s.airflow_spread * rng.standard_normal(n))
    bf = 1.0 + rng.uniform(-s.brake_factor_spread, s.brake_factor_spread, n)
    emissivity = rng.uniform(*s.emissivity_range, n)
    heat = np.clip(s.heat_fraction + s.heat_fraction_spread * rng.standard_normal(n), 0.8, 0.98)
    gain = brake_gain_n_per_kpa * np.array(share) * bf
    return TruthDrums(tuple(names), tuple(group), mass, s.specific_heat_j_per_kg_k,
                      s.specific_heat_slope_per_k, area, area * s.radiating_fraction,
                      emissivity, airflow, bf, heat, gain, s.natural_h_w_per_m2k,
                      s.forced_h_coefficient)


class Truck:
    """The truth truck: forces and engine of ``config.vehicle`` under TruckSettings."""

    def __init__(self, config: Config, settings: TruckSettings, ambient: Ambient,
                 rng: np.random.Generator) -> None:
        self.config = config
        self.vehicle = config.vehicle
        self.road = config.road
        self.settings = settings
        self.ambient = ambient
        self.mass_kg = settings.mass_kg or self.vehicle.mass_kg
        self.drums = make_truth_drums(config, settings.drums, settings.brake_gain_n_per_kpa, rng)
        self.nominal_brake_gain_n_per_kpa = settings.brake_gain_n_per_kpa
        self.engine_brake_calibration = config.engine_brake
        self._eb_curve = self._engine_brake_curve()
        v = self.vehicle
        rpm = np.linspace(v.engine_idle_rpm, v.engine_max_rpm, 50)
        self.retarder_reference_torque_nm = float(
            100.0 * math.ceil(max(self.engine_brake_torque_nm(r) for r in rpm) / 100.0))
        self._wheel = {g: v.gear_ratio(g) * v.final_drive_ratio * v.driveline_efficiency
                       / v.tyre_rolling_radius_m for g in range(1, v.gear_count + 1)}

    # -- engine ------------------------------------------------------------------------------
    def engine_speed_rpm(self, speed_mps: float, gear: int) -> float:
        """Return the engine speed in ``gear`` (Eq. 15)."""
        # a scalar speed gives a scalar engine speed
        return eb.engine_speed_rpm(speed_mps, gear, self.vehicle)  # type: ignore[return-value]

    def _engine_brake_curve(self) -> tuple[float, list[float]]:
        """Tabulate the truth engine braking torque every 5 rpm (see engine_brake_torque_nm)."""
        s = self.settings
        v = self.vehicle
        lo = eb.TABLE6_RPM[0]
        rpm = np.arange(0.0, max(3000.0, v.engine_max_rpm + 500.0), 5.0)
        t = np.asarray(eb.engine_brake_torque_nm(np.maximum(rpm, lo), v.rated_power_kw,
                                                 self.engine_brake_calibration).torque_nm)
        idle = v.engine_idle_rpm
        frac = np.where(rpm <= idle, s.engine_brake_idle_fraction * rpm / idle,
                        s.engine_brake_idle_fraction + (1 - s.engine_brake_idle_fraction)
                        * (rpm - idle) / (lo - idle))
        t = t * np.where(rpm < lo, frac, 1.0) * s.engine_brake_scale
        return 5.0, t.tolist()

    def engine_brake_torque_nm(self, rpm: float) -> float:
        """
        Return the truth engine braking torque (N m) at ``rpm``.

        Table 6 at the rated power inside 1,100-2,200 rpm (times ``engine_brake_scale``),
        held above; below 1,100 rpm it falls linearly to ``engine_brake_idle_fraction`` of
        the 1,100 rpm value at idle, and to zero at standstill (the table's edge value is not
        held, as it is for the estimator). Tabulated every 5 rpm, interpolated linearly.
        """
        step, table = self._eb_curve
        k = rpm / step
        i = int(k)
        if i < 0:
            return 0.0
        if i >= len(table) - 1:
            return table[-1]
        f = k - i
        return table[i] * (1.0 - f) + table[i + 1] * f

    def engine_brake_force_n(self, speed_mps: float, gear: int) -> float:
        """Return the engine braking force at the wheels (Eq. 14)."""
        return self.engine_brake_torque_nm(self.engine_speed_rpm(speed_mps, gear)) * \
            self._wheel[gear]

    def engine_torques(self, rpm: float, throttle: float, engine_brake: bool,
                       t_s: float) -> EngineTorques:
        """
        Return the engine's torques at ``rpm``: throttle drives, else Table 6 brakes.

        The physics is Table 6 (its total brakes the truck); the parts are what a real ECU
        reports of it (:meth:`paper_friction_nm`): friction (EEC3 SPN 514), the compression
        brake remainder (ERC1 SPN 520, >= 0) and, fuelled, the indicated torque drive +
        friction (EEC1 SPN 513). With the engine brake off in fuel cut nothing brakes, so
        nothing is reported.
        """
        t_total = self.engine_brake_torque_nm(rpm)
        friction = self.paper_friction_nm(rpm)
        t_avail = t_total - friction
        if throttle > 0.0:
            t_drive = throttle * self.max_engine_torque_nm(rpm)
            return EngineTorques(t_drive, 0.0, t_avail, friction, 0.0, 0.0, t_drive + friction)
        if not engine_brake:
            return EngineTorques(0.0, 0.0, t_avail, 0.0, 0.0, 0.0, 0.0)
        return EngineTorques(0.0, t_total, t_avail, friction, 0.0, t_avail, 0.0)

    def paper_friction_nm(self, rpm: float) -> float:
        """
        Return the friction share of Table 6 at ``rpm`` (N m, 0 <= share <= Table 6 total).

        ``TruckSettings.paper_friction_nm``: the estimator's default friction model, so the
        bus's friction + compression brake (EEC3 + ERC1) and the estimator's model + ERC1 both
        add up to the Table 6 truth.
        """
        model = FrictionModel(self.settings.paper_friction_nm, 0.0)
        return min(model.torque_nm(rpm), self.engine_brake_torque_nm(rpm))

    def advance(self, t_s: float, chainage_m: float, dt_s: float, air_density: float) -> None:
        """Set the state of the step starting at ``t_s`` (nothing in the paper truth)."""

    def air_force_n(self, speed_mps: float, air_density: float) -> float:
        """Return the air drag (N; Eq. 5, still air)."""
        # a scalar speed gives a scalar air drag
        force = res.air_drag_force(speed_mps, self.vehicle, air_density)
        return force  # type: ignore[return-value]

    def lining_factor(self, temp_c: Floats, speed_mps: float) -> Optional[Floats]:
        """Return each drum's brake-gain factor mu(T, v) / mu_cold; None: constant (paper)."""
        return None

    def thermal(self, ambient_c: float) -> OneNodeDrums:
        """Return the drums' thermal model at the start (initial_drum_rise_k above ambient)."""
        return OneNodeDrums(self.drums, np.full(self.drums.count, ambient_c
                                                + self.settings.initial_drum_rise_k))

    def parameters(self) -> dict[str, Any]:
        """Return the truth parameters beyond the drums (none in the paper truth)."""
        return {}

    def max_engine_torque_nm(self, rpm: float) -> float:
        """Return the full-load torque (N m): flat to 1,400 rpm, then rated power."""
        v = self.vehicle
        if rpm <= 0.0:
            return 0.0
        flat = v.max_torque_nm
        power = v.rated_power_kw * 1000.0 / (rpm * 2.0 * math.pi / 60.0)
        t = min(flat, power) if rpm > 1400.0 else flat
        if rpm < 1000.0:
            t *= 0.6 + 0.4 * max(rpm - v.engine_idle_rpm, 0.0) / (1000.0 - v.engine_idle_rpm)
        return t

    def wheel_factor(self, gear: int) -> float:
        """Return i_g i_0 eta_T / r of ``gear`` (Eq. 14; wheel force per crank torque)."""
        return self._wheel[gear]

    # -- road --------------------------------------------------------------------------------
    def air_density(self, elevation_m: float) -> float:
        """Return the air density at ``elevation_m``."""
        a = self.ambient
        return res.air_density(a.temperature_at(elevation_m),  # type: ignore[return-value]
                               a.pressure_kpa_at(elevation_m))  # scalar in, scalar out

    def road_load_n(self, speed_mps: float, grade: float, elevation_m: float) -> float:
        """Return grade + rolling + air resistance (N; negative = the road pushes the truck)."""
        return float(res.total_resistance_n(self.vehicle, self.road, speed_mps, grade,
                                            self.air_density(elevation_m), self.mass_kg))

    def rolling_force_n(self, speed_mps: float, cos_theta: float) -> float:
        """Return the rolling resistance f(v) m g cos(theta) (N; Eq. 3-4)."""
        return float(res.rolling_resistance_coefficient(speed_mps, self.road)) * \
            self.mass_kg * res.G * cos_theta

    def retarder_torque_nm(self, force_n: float) -> float:
        """Return the propshaft torque (N m) giving retarder force ``force_n`` at the wheels."""
        v = self.vehicle
        return force_n * v.tyre_rolling_radius_m / (v.final_drive_ratio * v.driveline_efficiency)

    def retarder_force_max_n(self, speed_mps: float) -> float:
        """Return the largest retarder force at the wheels (N; 0 without a retarder)."""
        s = self.settings
        if s.retarder_max_torque_nm <= 0.0:
            return 0.0
        v = self.vehicle
        frac = min(1.0, max(speed_mps, 0.0) / s.retarder_full_speed_mps)
        return s.retarder_max_torque_nm * frac * v.final_drive_ratio * \
            v.driveline_efficiency / v.tyre_rolling_radius_m


@dataclass
class SimResult:
    """
    The recorded truth of one simulated descent: one row per physics step.

    Arrays (length N): ``time_s``, ``distance_m`` (along the road), ``chainage_m``
    (horizontal, from the start), ``elevation_m``, ``grade`` (dz/dx), ``speed_mps``,
    ``accel_mps2``, ``target_speed_mps``, ``gear`` (engaged; 0 while shifting),
    ``selected_gear``, ``gear_ratio`` (0 while shifting), ``clutch`` (1 = disengaged),
    ``engine_speed_rpm``, ``engine_torque_nm`` (drive), ``engine_brake_torque_nm``,
    ``throttle``, ``engine_brake_on``, ``brake_demand_kpa``, ``brake_pressure_kpa``,
    ``service_brake_force_n``, ``engine_brake_force_n``, ``retarder_force_n``,
    ``retarder_torque_nm``, ``drive_force_n``, ``grade_force_n``, ``rolling_force_n``,
    ``air_force_n``, ``ambient_c``, ``pressure_kpa``, ``engine_brake_available_nm``;
    ``drum_temp_c`` and ``drum_heat_w``
    are N x drums. ``energy`` holds the cumulative ledger in J (see :func:`simulate`).
    """

    profile: RoadProfile
    config: Config
    drums: TruthDrums
    truck_settings: TruckSettings
    driver_settings: DriverSettings
    ambient: Ambient
    seed: int
    dt_s: float
    mass_kg: float
    retarder_reference_torque_nm: float
    arrays: dict[str, NDArray[Any]]  # name -> recorded array (N, or N x drums)
    energy: dict[str, float]  # ledger term -> J
    truth_parameters: dict[str, Any] = field(default_factory=dict)  # the truck's own laws

    def __getattr__(self, name: str) -> NDArray[Any]:
        """Give the recorded arrays as attributes."""
        arrays = self.__dict__.get('arrays')
        if arrays is not None and name in arrays:
            return arrays[name]
        raise AttributeError(name)

    @property
    def duration_s(self) -> float:
        """Return the simulated time (s)."""
        return float(self.arrays['time_s'][-1])

    def at(self, name: str, times_s: FloatOrArray) -> Any:
        """Return recorded signal ``name`` linearly interpolated at ``times_s``."""
        # Any: a float or an array (N, or N x drums) as times_s and the signal are
        a = self.arrays[name]
        t = self.arrays['time_s']
        if a.ndim == 1:
            return np.interp(times_s, t, a)
        return np.stack([np.interp(times_s, t, a[:, j]) for j in range(a.shape[1])], axis=-1)

    def step_at(self, name: str, times_s: FloatOrArray) -> Any:
        """Return recorded signal ``name`` held from the last step at or before ``times_s``."""
        t = self.arrays['time_s']
        i = np.clip(np.searchsorted(t, times_s, side='right') - 1, 0, len(t) - 1)
        return self.arrays[name][i]

    def energy_residual_j(self) -> float:
        """Return potential + drive - (all sinks + kinetic change) (J; ~0)."""
        e = self.energy
        return (e['potential'] + e['drive'] - e['rolling'] - e['air'] - e['engine_brake']
                - e['retarder'] - e['service_brake'] - e['kinetic_change'])

    def drum_energy_residual_j(self) -> float:
        """Return heat into drums - (stored + convected + radiated) (J; ~0)."""
        e = self.energy
        return e['drum_heat_in'] - e['drum_stored'] - e['drum_convection'] - \
            e['drum_radiation']


_SCALARS = ('time_s', 'distance_m', 'chainage_m', 'elevation_m', 'grade', 'speed_mps',
            'accel_mps2', 'target_speed_mps', 'gear', 'selected_gear', 'gear_ratio', 'clutch',
            'engine_speed_rpm', 'engine_torque_nm', 'engine_brake_torque_nm', 'throttle',
            'engine_brake_on', 'brake_demand_kpa', 'brake_pressure_kpa',
            'service_brake_force_n', 'engine_brake_force_n', 'retarder_force_n',
            'retarder_torque_nm', 'drive_force_n', 'grade_force_n', 'rolling_force_n',
            'air_force_n', 'ambient_c', 'pressure_kpa', 'engine_brake_available_nm',
            'friction_torque_nm', 'parasitic_torque_nm', 'compression_brake_torque_nm',
            'indicated_torque_nm', 'head_wind_mps', 'yaw_rad')


def simulate(profile: RoadProfile, config: Config, speed_kmh: Optional[float] = None,
             driver: Optional[DriverSettings] = None, truck: Optional[TruckSettings] = None,
             ambient: Optional[Ambient] = None, seed: int = 1, dt_s: float = 0.05,
             duration_s: Optional[float] = None,
             progress: Optional[Callable[[float], object]] = None) -> SimResult:
    """
    Drive ``profile`` (a RoadProfile) with the truck of ``config`` and return the SimResult.

    This is the *field-test truth*: a driver choosing gears and a truck whose drums are
    deliberately not the estimator's model (see the module docstring); FieldLogger records it
    as J1939 frames. For the estimator's own model with an exact ledger see
    ``analysis.energy.simulate_descent``.

    ``speed_kmh`` overrides the driver's target (default: the profile's). The run ends at the
    end of the profile or after ``duration_s``. ``progress(fraction)`` is called now and then.
    Energy ledger (J): potential (m g sin(theta) ds released), drive, rolling, air,
    engine_brake, retarder, service_brake (friction work), kinetic_change (1/2 delta m dv^2),
    drum_heat_in, lining_heat, drum_stored, drum_convection, drum_radiation.
    """
    driver_settings, truck_settings, ambient = _run_settings(profile, speed_kmh, driver, truck,
                                                             ambient)
    tr = make_truck(config, truck_settings, ambient, profile, seed)
    drv = Driver(driver_settings, tr, profile, np.random.default_rng([seed, 2]))
    drums, vehicle = tr.drums, tr.vehicle
    m = tr.mass_kg
    m_eff = m * truck_settings.rotating_mass_factor
    road = _RoadTable(profile, config.road, ambient, m)
    gearbox = _Gearbox(drv.initial_gear(), driver_settings.shift_time_s)
    chamber = _BrakeChamber(truck_settings, drums)
    stall = _StallWatch(profile.source)
    report = _Progress(progress, profile.length_m)

    t, s, x = 0.0, 0.0, 0.0
    # from rest (issue 9: the first drive of the day) or at the target speed
    v = 0.0 if driver_settings.start_from_rest else driver_settings.target_speed_mps
    # the clutch slips below launch_rpm only in a drive from rest (a stalling climb stalls)
    launch_rpm = driver_settings.launch_rpm if driver_settings.start_from_rest else 0.0
    thermal = tr.thermal(float(ambient.temperature_at(road.z0)))
    stored0 = thermal.stored_j()
    ke0 = 0.5 * m_eff * v * v
    ledger = dict.fromkeys(_LEDGER_TERMS, 0.0)
    rows: list[tuple[float, ...]] = []
    drum_t: list[Floats] = []
    drum_q: list[Floats] = []
    hub_t: list[Floats] = []
    lining_f: list[Floats] = []
    length = profile.length_m
    while x < length and (duration_s is None or t < duration_s):
        i, grade, z, amb, pres, rho = road.at(x)
        tr.advance(t, x, dt_s, rho)
        ctl = drv.step(t, dt_s, s, v, gearbox.gear, gearbox.shifting)
        gearbox.request(tr, t, v, ctl.shift_to)
        standing = drv.standing(t)
        rpm, engaged, t_drive, t_eb, t_avail, f_drive, f_eb = gearbox.engine(
            tr, ctl, t, v, standing, launch_rpm)
        lining = tr.lining_factor(thermal.temp_c, v)  # issue 9: fade (independent truth)
        f_ret, t_ret, f_drums, f_sb, f_roll, f_air, f_g = _resisting_forces(
            tr, road, i, v, rho, ctl, chamber, dt_s, lining)
        if lining is not None:
            lining_f.append(lining)
        f_net = f_drive - f_g - f_roll - f_air - f_eb - f_ret - f_sb
        a = 0.0 if standing else f_net / m_eff  # the parking brake holds the truck
        v_new = max(v + a * dt_s, 0.0)
        ds = 0.5 * (v + v_new) * dt_s
        v_mean = ds / dt_s

        drum_t.append(thermal.temp_c)
        hub_t.append(getattr(thermal, 'hub_c', _NO_HUBS))
        q, conv, rad = thermal.step(f_drums, v_mean, amb, dt_s)
        thermal.book(ledger, dt_s)
        drum_q.append(q)
        e = gearbox.parts
        shifting = gearbox.shifting
        rows.append((t, s, x, z, grade, v, a, drv.s.target_speed_mps + drv.wander, engaged,
                     gearbox.selected, vehicle.gear_ratio(gearbox.gear) if engaged else 0.0,
                     1.0 if (shifting or gearbox.slipping) else 0.0, rpm, t_drive, t_eb,
                     ctl.throttle,
                     1.0 if (ctl.engine_brake and not shifting) else 0.0,
                     ctl.brake_demand_kpa, chamber.pressure_kpa, f_sb, f_eb, f_ret, t_ret,
                     f_drive, f_g, f_roll, f_air, amb, pres, t_avail, e.friction_nm,
                     e.parasitic_nm, e.compression_nm, e.indicated_nm,
                     getattr(tr, 'head_wind', 0.0), getattr(tr, 'yaw', 0.0)))
        _book_step(ledger, ds, dt_s, (f_g, f_drive, f_roll, f_air, f_eb, f_ret, f_sb),
                   drums, f_drums, q, conv, rad)

        t += dt_s
        s += ds
        x += ds * road.cos_t[i]
        v = v_new
        stall.check(t, v, x, grade, standing)
        gearbox.finish(t)
        report(x)
    ledger['kinetic_change'] = 0.5 * m_eff * v * v - ke0
    thermal.finish(ledger, stored0)
    ledger['potential_profile'] = m * res.G * (road.z0 - float(profile.elevation_at(x)))
    arrays = _arrays(rows, drum_t, drum_q)
    if hub_t and len(hub_t[0]):
        arrays['hub_temp_c'] = np.array(hub_t)
    if lining_f:  # N x drums: mu(T, v) / mu_cold of each drum (sim/lining.py)
        arrays['lining_factor'] = np.array(lining_f)
    result = SimResult(profile, config, drums, truck_settings, driver_settings, ambient, seed,
                       dt_s, m, tr.retarder_reference_torque_nm, arrays, ledger)
    result.truth_parameters = tr.parameters()
    return result


def make_truck(config: Config, settings: TruckSettings, ambient: Ambient,
               profile: RoadProfile, seed: int) -> Truck:
    """Return the truth truck of ``settings.truth`` ('paper' or 'independent')."""
    if settings.truth not in TRUTHS:
        raise InputError(f'truth {settings.truth!r}: not one of {", ".join(TRUTHS)}')
    truck_seed = seed if settings.truck_seed is None else settings.truck_seed
    rng = np.random.default_rng([truck_seed, 1])
    if settings.truth == 'paper':
        return Truck(config, settings, ambient, rng)
    from brake_monitor.sim.independent import IndependentTruck
    return IndependentTruck(config, settings, ambient, rng, profile, seed)


def _run_settings(profile: RoadProfile, speed_kmh: Optional[float],
                  driver: Optional[DriverSettings], truck: Optional[TruckSettings],
                  ambient: Optional[Ambient]) -> tuple[DriverSettings, TruckSettings, Ambient]:
    """Return (DriverSettings, TruckSettings, Ambient) of a run; the air starts at the road."""
    if speed_kmh is None:
        speed_kmh = driver.target_speed_kmh if driver else profile.default_speed_kmh
    driver_settings = DriverSettings(**{**(asdict(driver) if driver else {}),
                                        'target_speed_kmh': float(speed_kmh)})
    truck_settings = truck or TruckSettings()
    z0 = float(profile.elevation_m[0])
    ambient = ambient or Ambient(start_elevation_m=z0)
    if ambient.start_elevation_m != z0:
        ambient = Ambient(**{**asdict(ambient), 'start_elevation_m': z0})
    return driver_settings, truck_settings, ambient


class _RoadTable:
    """The profile's intervals as lists: grade, grade force and cos(theta) (Eq. 3), air."""

    def __init__(self, profile: RoadProfile, road: Road, ambient: Ambient,
                 mass_kg: float) -> None:
        grades = profile.grades
        self.z0 = float(profile.elevation_m[0])
        self.grade_force = np.asarray(res.grade_force(mass_kg, grades, road)).tolist()
        self.cos_t = np.cos(res.road_angle_rad(grades, road)).tolist()
        self.xs = profile.distances_m.tolist()
        self.n = len(grades)
        self.zs = profile.elevation_m.tolist()
        self.grades = grades.tolist()
        amb = ambient.temperature_at(profile.elevation_m)
        pres = ambient.pressure_kpa_at(profile.elevation_m)
        self.rho = np.asarray(res.air_density(amb, pres)).tolist()
        # arrays: one value per profile point
        self.amb, self.pres = amb.tolist(), pres.tolist()  # type: ignore[union-attr]
        self.i = 0

    def at(self, x: float) -> tuple[int, float, float, float, float, float]:
        """Return (interval, grade, elevation, ambient deg C, pressure kPa, air density) at x."""
        xs, i = self.xs, self.i
        if x >= xs[min(i + 1, self.n)] or x < xs[i]:
            i = self.i = min(max(bisect.bisect_right(xs, x) - 1, 0), self.n - 1)
        f = (x - xs[i]) / (xs[i + 1] - xs[i])
        zs, amb, pres, rho = self.zs, self.amb, self.pres, self.rho
        return (i, self.grades[i], zs[i] + (zs[i + 1] - zs[i]) * f,
                amb[i] + (amb[i + 1] - amb[i]) * f, pres[i] + (pres[i + 1] - pres[i]) * f,
                rho[i] + (rho[i + 1] - rho[i]) * f)


class _Gearbox:
    """The engaged and selected gear; during a shift the clutch is open for shift_time_s."""

    def __init__(self, gear: int, shift_time_s: float) -> None:
        self.gear = self.selected = gear
        self.shift_time_s = shift_time_s
        self.shift_end: Optional[float] = None  # time the shift ends; None: not shifting
        self.shift_from_rpm = 0.0
        self.parts = EngineTorques(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # of the last step
        self.slipping = False  # the clutch slips (pull-away from rest) or is held open

    @property
    def shifting(self) -> bool:
        """Return True while a shift is under way."""
        return self.shift_end is not None

    def request(self, truck: Truck, t: float, v: float, shift_to: Optional[int]) -> None:
        """Start a shift to ``shift_to`` (None or the engaged gear: no shift)."""
        if shift_to is not None and shift_to != self.gear:
            self.shift_from_rpm = truck.engine_speed_rpm(v, self.gear)
            self.selected = shift_to
            self.shift_end = t + self.shift_time_s

    def engine(self, truck: Truck, ctl: Controls, t: float, v: float, standing: bool = False,
               launch_rpm: float = 0.0) -> tuple[float, int, float, float, float, float, float]:
        """
        Return (rpm, engaged gear, drive, engine brake, available torque, drive, eb force).

        While shifting the engine speed moves linearly to the new gear's, with no torque;
        otherwise throttle drives (Eq. 14 wheel factor) or the engine brake holds. Standing
        before a pull-away the engine idles in neutral; below ``launch_rpm`` the clutch slips
        (:meth:`_slipping`).
        """
        self.slipping = False
        if standing:
            idle = truck.vehicle.engine_idle_rpm
            e = truck.engine_torques(idle, 0.0, False, t)
            self.parts = e._replace(brake_nm=0.0, compression_nm=0.0)
            self.slipping = True
            return idle, 0, 0.0, 0.0, 0.0, 0.0, 0.0
        if not self.shifting and truck.engine_speed_rpm(v, self.gear) < launch_rpm:
            return self._slipping(truck, ctl, t, launch_rpm)
        if self.shifting:
            # shifting: shift_end is set
            frac = 1.0 - (self.shift_end - t) / self.shift_time_s  # type: ignore[operator]
            rpm = self.shift_from_rpm + (truck.engine_speed_rpm(v, self.selected)
                                         - self.shift_from_rpm) * frac
            e = truck.engine_torques(rpm, 0.0, False, t)  # decoupled: nothing reaches the wheels
            self.parts = e._replace(brake_nm=0.0, compression_nm=0.0) if \
                e.friction_nm > 0.0 else EngineTorques(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
            return rpm, 0, 0.0, 0.0, 0.0, 0.0, 0.0
        rpm = truck.engine_speed_rpm(v, self.gear)
        e = self.parts = truck.engine_torques(rpm, ctl.throttle, ctl.engine_brake, t)
        wf = truck.wheel_factor(self.gear)
        return (rpm, self.gear, e.drive_nm, e.brake_nm, e.available_nm, e.drive_nm * wf,
                e.brake_nm * wf)

    def _slipping(self, truck: Truck, ctl: Controls, t: float,
                  launch_rpm: float) -> tuple[float, int, float, float, float, float, float]:
        """
        Return the engine's step with the clutch slipping (pull-away below ``launch_rpm``).

        The engine runs at ``launch_rpm`` and the clutch passes its torque to the gearbox
        (throttle), or the driver holds the clutch open (no throttle: idle, nothing at the
        wheels); the clutch switch reads pressed (SPN 598).
        """
        self.slipping = True
        if ctl.throttle <= 0.0:
            idle = truck.vehicle.engine_idle_rpm
            e = truck.engine_torques(idle, 0.0, False, t)
            self.parts = e._replace(brake_nm=0.0, compression_nm=0.0)
            return idle, 0, 0.0, 0.0, 0.0, 0.0, 0.0
        e = self.parts = truck.engine_torques(launch_rpm, ctl.throttle, False, t)
        wf = truck.wheel_factor(self.gear)
        return (launch_rpm, self.gear, e.drive_nm, 0.0, e.available_nm, e.drive_nm * wf, 0.0)

    def finish(self, t: float) -> None:
        """Engage the selected gear once the shift time is over."""
        # shifting: shift_end is set
        if self.shifting and t >= self.shift_end - 1e-9:  # type: ignore[operator]
            self.gear, self.shift_end = self.selected, None


class _BrakeChamber:
    """Brake chamber pressure (first-order lag to the demand) and the force at each drum."""

    def __init__(self, truck_settings: TruckSettings, drums: TruthDrums) -> None:
        self.pressure_kpa = 0.0
        self.lag_s = truck_settings.brake_lag_s
        self.threshold_kpa = truck_settings.brake_threshold_kpa
        self.gain_n_per_kpa = drums.gain_n_per_kpa

    def step(self, demand_kpa: float, dt_s: float) -> Floats:
        """Return the tyre force of each drum (N) after ``dt_s`` (exact for a constant demand)."""
        p = demand_kpa + (self.pressure_kpa - demand_kpa) * math.exp(-dt_s / self.lag_s)
        self.pressure_kpa = p
        return self.gain_n_per_kpa * max(p - self.threshold_kpa, 0.0)


def _resisting_forces(truck: Truck, road: _RoadTable, i: int, v: float, rho: float,
                      ctl: Controls, chamber: _BrakeChamber, dt_s: float,
                      lining: Optional[Floats] = None
                      ) -> tuple[float, float, Floats, float, float, float, float]:
    """
    Return the forces against the motion in road interval ``i`` at speed ``v`` (N).

    ``(retarder, retarder propshaft torque N m, service brake at each drum, service brake,
    rolling (Eq. 3-4), air (Eq. 5), grade (Eq. 3))``; the brake chamber advances ``dt_s``.
    ``lining``: each drum's friction factor (fade, sim/lining.py); None: the cold gains.
    """
    f_ret = min(ctl.retarder_demand_n, truck.retarder_force_max_n(v))
    t_ret = truck.retarder_torque_nm(f_ret)
    f_drums = chamber.step(ctl.brake_demand_kpa, dt_s)
    if lining is not None:
        f_drums = f_drums * lining
    f_sb = float(f_drums.sum())
    f_roll = truck.rolling_force_n(v, road.cos_t[i])
    f_air = truck.air_force_n(v, rho)
    return (f_ret, t_ret, f_drums, f_sb, f_roll, f_air, road.grade_force[i])


_NO_HUBS: Floats = np.zeros(0)  # the hub temperatures of a one-node model

_LEDGER_TERMS = ('potential', 'drive', 'rolling', 'air', 'engine_brake', 'retarder',
                 'service_brake', 'drum_heat_in', 'lining_heat', 'drum_convection',
                 'drum_radiation')


def _book_step(ledger: dict[str, float], ds: float, dt_s: float, forces: Sequence[float],
               drums: TruthDrums, f_drums: Floats, q: Floats, conv: Floats,
               rad: Floats) -> None:
    """Add one step's work (F ds) and heat flows (W dt) to ``ledger`` (J)."""
    f_g, f_drive, f_roll, f_air, f_eb, f_ret, f_sb = forces
    ledger['potential'] -= f_g * ds
    ledger['drive'] += f_drive * ds
    ledger['rolling'] += f_roll * ds
    ledger['air'] += f_air * ds
    ledger['engine_brake'] += f_eb * ds
    ledger['retarder'] += f_ret * ds
    ledger['service_brake'] += f_sb * ds
    ledger['drum_heat_in'] += float(q.sum()) * dt_s
    ledger['lining_heat'] += float(((1.0 - drums.heat_fraction) * f_drums).sum()) * ds
    ledger['drum_convection'] += float(conv.sum()) * dt_s
    ledger['drum_radiation'] += float(rad.sum()) * dt_s


class _StallWatch:
    """InputError once the truck has been below 0.5 m/s for 30 s (it cannot climb this)."""

    def __init__(self, source: str) -> None:
        self.source = source
        self.since: Optional[float] = None

    def check(self, t: float, v: float, x: float, grade: float,
              standing: bool = False) -> None:
        """Watch the speed ``v`` at time ``t``, chainage ``x`` on ``grade`` (not ``standing``)."""
        if standing or not v < 0.5:
            self.since = None
            return
        self.since = t if self.since is None else self.since
        if t - self.since > 30.0:
            raise InputError(f'{self.source}: the truck stalls at {x:.0f} m (grade '
                             f'{grade * 100:.1f} %); the simulator drives descents')


class _Progress:
    """Call ``progress(fraction)`` each time another 1 % of the road is behind the truck."""

    def __init__(self, progress: Optional[Callable[[float], object]], length_m: float) -> None:
        self.progress, self.length_m = progress, length_m
        self.next_m = 0.0

    def __call__(self, x: float) -> None:
        """Report chainage ``x``."""
        if self.progress is not None and x >= self.next_m:
            self.progress(min(x / self.length_m, 1.0))
            self.next_m = x + self.length_m / 100.0


def _arrays(rows: list[tuple[float, ...]], drum_t: list[Floats],
            drum_q: list[Floats]) -> dict[str, NDArray[Any]]:
    """Return the SimResult arrays of the recorded rows and drum states."""
    cols = list(zip(*rows))
    arrays = {name: np.array(col, dtype=float) for name, col in zip(_SCALARS, cols)}
    for name in ('gear', 'selected_gear'):
        arrays[name] = arrays[name].astype(int)
    arrays['drum_temp_c'] = np.array(drum_t)
    arrays['drum_heat_w'] = np.array(drum_q)
    return arrays
