# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The estimator core: Measurements in, time order; one :class:`Estimate` per speed sample out.

One object serves offline replay and the ``estimator`` node, so both produce the same
sequence. Semantics (deterministic whatever the order of measurements sharing a timestamp):

- Every input (gear, brake switch, engine speed, ...) is held at its latest value; a value
  older than ``input_timeout_s`` counts as not received.
- The output step is a sample of ``speed_measurement`` (CCVS SPN 84 wheel speed, 10 Hz). The
  measurements sharing a timestamp are applied together, in a canonical order (by name), when
  the first later measurement arrives (or at :meth:`Estimator.flush`); a step at time t thus
  sees every measurement stamped <= t, whatever the arrival order of those stamped t. Its
  Estimate is stamped t, the measurement time.
- Distance travelled integrates the speed held from the previous step (zero-order hold), so
  the distance at any instant is known and the grade filter can place each altitude fix.
- Altitude and pitch update the grade filter (:mod:`brake_monitor.estimation.grade`) at their
  own time; thermocouples update the drum filter (:mod:`brake_monitor.estimation.drums`) at
  theirs. An altitude equal to the previous one is not a new fix (VDS repeats the last GNSS
  altitude between updates).
- Measurements older than the last one processed are counted (``late``) and ignored: feed in
  time order (the node sorts within a reorder window).

At each step the service-brake force follows from the energy balance (Eq. 2, 6, 13): grade
force with the estimated grade, rolling and air resistance (Eq. 3-5, air density from AMB),
engine braking (Table 6 at the measured engine speed or Eq. 15, Eq. 14 to the wheels) while
the fuel is cut, retarder (ERC1), and m a with a from speed differences.

With ``service_brake.use_pedal``, the brake pedal on the bus (EBC1 SPN 521) and its brake law
learned by the grade filter (issue 9, :mod:`brake_monitor.estimation.service_brake`), the
drum filter's service-brake force is the pedal's ``K0 max(kappa u - omega, 0)`` with the
law's error budget instead; the Estimate's ``service_brake_source`` says which
(``energy_balance`` or ``pedal``).
"""

from collections import deque
from dataclasses import dataclass
import math
from typing import Any, Iterable, NamedTuple, Optional, TYPE_CHECKING, Union

from brake_monitor.errors import InputError, ParameterSource
from brake_monitor.estimation.drum_state_file import DrumState, DrumStateParams, \
    INITIAL_STATES, read_state, refusal, write_state
from brake_monitor.estimation.drums import DrumEstimator, DrumFilterParams, DrumInputs
from brake_monitor.estimation.grade import GradeEstimator, GradeFilterParams
from brake_monitor.estimation.grade_force_balance import BalanceStep, ForceBalanceWindow
from brake_monitor.estimation.grade_profile import ProfileGrade
from brake_monitor.estimation.mass import CvwMass, mass_source, mass_source_label, \
    MASS_SOURCES
from brake_monitor.estimation.plausibility import Plausibility, PlausibilityLimits
from brake_monitor.estimation.service_brake import law_relative_std, pedal_force, \
    PedalChamber, PedalForce, pushed_out, service_source_label, ServiceBrakeParams
from brake_monitor.measurement import DRUM_TEMPERATURE_PREFIX, Measurement
from brake_monitor.physics.energy_balance import energy_balance
from brake_monitor.physics.engine_brake import engine_speed_rpm, EngineBrakeCurve, \
    torque_to_wheel_force_n
from brake_monitor.physics.engine_torque import compose_engine_torque, EngineTorque, \
    EngineTorqueParams, source_label, TorqueErrors, TorqueInputs
from brake_monitor.physics.resistances import air_density, air_drag_force, G, \
    rolling_resistance_coefficient
from brake_monitor.settings.typed import ParameterGroup

if TYPE_CHECKING:
    import os

    from brake_monitor.physics.road_profile import RoadProfile
    from brake_monitor.settings.model import Config

NODE = 'estimator'
RAD_S_TO_RPM = 60.0 / (2.0 * math.pi)
_BRAKE_SIGNALS = ('brake_switch', 'ebs_brake_switch', 'foundation_brake_in_use')


@dataclass(frozen=True)
class EstimatorSettings(ParameterGroup):
    """
    Top-level parameters of node ``estimator`` used by the core (defaults: config/).

    Types, ranges and choices are the schema's (:mod:`brake_monitor.settings.typed`); no rule
    spans two of these fields, so :meth:`validate` is the base class's.
    """

    NODE = NODE

    speed_measurement: str
    acceleration_window_s: float
    input_timeout_s: float
    fuel_cut_demand_fraction: float
    retarder_location: str


@dataclass(frozen=True)
class Estimate:
    """
    The state at one output step, SI units, stamped with the speed sample's time.

    Per-group tuples follow ``group_names`` (``drums.groups``). ``gear`` is None when unknown
    or neutral; ``braking`` None when no brake switch was received.
    """

    timestamp: float
    distance_m: float
    speed_mps: float
    acceleration_mps2: float
    grade: float
    grade_std: float
    altitude_m: float
    altitude_std_m: float
    grade_outage: bool
    group_names: tuple[str, ...]
    drum_temperature_c: tuple[float, ...]
    drum_temperature_std_c: tuple[float, ...]
    drum_initialised: bool
    ambient_c: float
    ambient_known: bool
    air_density_kg_m3: float
    mass_kg: float
    gear: Optional[int]
    engine_speed_rpm: float
    engine_braking: bool
    engine_brake_measured: bool
    engine_brake_force_n: float
    engine_brake_in_range: bool
    retarder_force_n: float
    braking: Optional[bool]
    service_brake_force_n: float
    service_brake_power_w: float
    drum_power_w: tuple[float, ...]
    force_std_n: float
    altitude_grade_cov: float = 0.0
    # issue 9: engine torque as the bus reports it (physics/engine_torque.py)
    engine_brake_source: float = 0.0  # code of ENGINE_BRAKE_SOURCES (0 none, 1 table6, ...)
    engine_brake_std_n: float = 0.0
    engine_friction_torque_nm: float = 0.0
    drive_force_n: float = 0.0
    drive_force_std_n: float = 0.0
    # issue 9: grade from the force balance and the mass (estimation/grade_force_balance.py)
    grade_force_balance: float = math.nan  # the last window's grade alone (NaN: none yet)
    grade_force_balance_std: float = math.nan
    mass_std_kg: float = 0.0
    mass_source: float = 0.0  # code of estimation.mass.MASS_SOURCES (0 prior, 1 cvw, 2 est.)
    # issue 9: the drum filter's start, code of drum_state_file.INITIAL_STATES (0 none yet,
    # 1 a state file, 2 the warm prior, 3 the cold prior)
    drum_initial_state: float = 0.0
    # issue 9: the service-brake force from the pedal (estimation/service_brake.py)
    service_brake_source: float = 0.0  # code of SERVICE_BRAKE_SOURCES (0 balance, 1 pedal)
    brake_gain_n: float = math.nan  # K0 kappa: tyre force at full pedal above threshold
    brake_gain_std_n: float = math.nan
    pedal_applied_fraction: float = math.nan  # u - omega / kappa, lagged pedal above the
    # learned threshold (NaN: no pedal)

    def temperature_of(self, group: str) -> tuple[float, float]:
        """Return ``(temperature_c, std_c)`` of drum group ``group``."""
        i = self.group_names.index(group)
        return self.drum_temperature_c[i], self.drum_temperature_std_c[i]

    def row(self) -> dict[str, float]:
        """Return the replay CSV columns (SI, units in the names) as an ordered dict."""
        out = {'time_s': self.timestamp, 'distance_m': self.distance_m,
               'speed_mps': self.speed_mps, 'acceleration_mps2': self.acceleration_mps2,
               'grade': self.grade, 'grade_std': self.grade_std, 'altitude_m': self.altitude_m}
        for name, t, s in zip(self.group_names, self.drum_temperature_c,
                              self.drum_temperature_std_c):
            out[f'drum_{name}_c'] = t
            out[f'drum_{name}_std_c'] = s
        for name, p in zip(self.group_names, self.drum_power_w):
            out[f'drum_{name}_power_w'] = p
        out.update({'ambient_c': self.ambient_c, 'mass_kg': self.mass_kg,
                    'gear': self.gear if self.gear is not None else 0,
                    'engine_speed_rpm': self.engine_speed_rpm,
                    'engine_brake_force_n': self.engine_brake_force_n,
                    'retarder_force_n': self.retarder_force_n,
                    'braking': -1 if self.braking is None else int(self.braking),
                    'service_brake_force_n': self.service_brake_force_n,
                    'service_brake_power_w': self.service_brake_power_w})
        return out


def _canonical(m: Measurement) -> tuple[str, float]:
    return (m.name, m.value)


class _Braking(NamedTuple):
    """Engine braking and retarder at one step: forces at the wheels (N), their provenance."""

    engine_n: float
    retarder_n: float
    engine_rpm: float
    engine_braking: bool
    in_range: bool
    measured: bool
    torque: EngineTorque  # the flywheel composition (source, stds, friction, drive)
    engine_std_n: float
    drive_n: float
    drive_std_n: float


class Estimator:
    """
    Grade and drum temperature estimation from Measurements (offline and in the node).

    ``update(measurement) -> list[Estimate]`` (0 or 1 items: the finished previous step);
    ``flush() -> list[Estimate]`` at the end of the input. ``config`` is a
    :class:`~brake_monitor.settings.model.Config` (vehicle, drums, road, thermal calibration);
    ``params`` the flat parameter dict of node ``estimator`` (defaults: ``config/``).
    """

    def __init__(self, config: 'Config', params: Optional[dict] = None,
                 source: ParameterSource = None) -> None:
        if params is None:
            from brake_monitor.settings.files import load_parameters
            params = load_parameters().for_node(NODE)
        self.config = config
        self.settings = EstimatorSettings.from_params(params, source)
        self.drum = DrumEstimator(config, DrumFilterParams.from_params(params, config.drums,
                                                                       source))
        # the mass is a state of the grade filter: prior vehicle.mass_kg, drum.mass_std_fraction
        grade_params = GradeFilterParams.from_params(params, source)
        # the service-brake gain is a state of the grade filter too (issue 9)
        self.service = ServiceBrakeParams.from_params(params, source)
        self.grade = GradeEstimator(grade_params, config.vehicle.mass_kg,
                                    self.drum.params.mass_std_fraction,
                                    self.service.gain_prior_std_fraction,
                                    self.service.gain_change_std_per_sqrt_km,
                                    self.service.pedal_threshold_fraction,
                                    self.service.threshold_std_fraction)
        self.pedal_chamber = PedalChamber(self.service)
        self.brake_gain_prior_n = self.service.prior_gain_n(config.vehicle.mass_kg)
        self.balance_window = ForceBalanceWindow(grade_params)
        self._init_drum_start(params, source)
        self.profile_grade = ProfileGrade(grade_params)  # a road profile's grade (issue 9)
        self.cvw = CvwMass(grade_params, config.vehicle.mass_kg)
        self._fb_grade = (math.nan, math.nan)  # last force-balance window: grade, std
        self.vehicle = config.vehicle
        self.road = config.road
        self.engine_curve = EngineBrakeCurve(config)
        self.engine_torque = EngineTorqueParams.from_params(params, source)
        self._friction_model = self.engine_torque.friction_model()
        self._torque_errors = TorqueErrors(
            self.engine_torque.reported_std_fraction,
            self.drum.params.retarder_std_fraction, self.drum.params.engine_brake_std_fraction)
        # calibrate's factor on the engine braking force (issue 9; 1 = the model as it is)
        self.engine_brake_scale = float(params.get('calibration.engine_brake_scale', 1.0))
        self._density_key: Optional[tuple[float, Optional[float]]] = None
        self._density: Optional[float] = None
        self._latest: dict[str, tuple[float, float]] = {}  # name -> (timestamp, value)
        self._speed_history: deque[tuple[float, float]] = deque()
        # (time, speed) of the step of the current batch
        self._pending: Optional[tuple[float, float]] = None
        self._batch: list[Measurement] = []  # measurements sharing the latest timestamp
        self._batch_time: Optional[float] = None
        self._step_time: Optional[float] = None
        # the last speed sample received, accepted or dropped as implausible, in an unbroken
        # chain from the last step: dropped samples are not a logger gap (see _in_gap)
        self._speed_seen = -math.inf
        self._step_speed = 0.0
        self._first_time: Optional[float] = None
        self.distance_m = 0.0
        self.last_time: Optional[float] = None
        self.last_estimate: Optional[Estimate] = None
        self._last_altitude: Optional[float] = None
        self.counters = {'measurements': 0, 'estimates': 0, 'late': 0,
                         'repeated_altitude': 0, 'gaps': 0, 'gap_s': 0.0,
                         'brake_switch_disagreements': 0, 'pedal_force_steps': 0}
        # Every measurement passes the plausibility table first (dropped ones are counted in
        # self.counters); the brake switches are checked against the energy balance.
        limits = PlausibilityLimits.from_params(params, config.vehicle.mass_kg, source)
        self.plausibility = Plausibility(limits, self.counters)
        self._plausible = self.plausibility.accept
        self._plausible_rows = self.plausibility.rows
        self._switch_sigma = limits.brake_switch_sigma
        self._switch_alarm = limits.brake_switch_sigma_s
        self._switch_evidence = 0.0  # sigma s of unexplained braking, switches off
        self._switch_time: Optional[float] = None
        self.brake_switch_distrusted = False

    @classmethod
    def from_files(cls, files: Iterable[Union[str, 'os.PathLike[str]']] = ()) -> 'Estimator':
        """Build from the default config plus parameter ``files`` (later files win)."""
        from brake_monitor.settings.model import config_from_params
        from brake_monitor.settings.files import COMPLETE_GROUPS, load_parameters
        pset = load_parameters(files, complete_groups=COMPLETE_GROUPS)
        params = pset.for_node(NODE)
        return cls(config_from_params(params), params)

    # -- input ------------------------------------------------------------------------------
    def update(self, m: Measurement) -> list[Estimate]:
        """Feed one Measurement (time order); return the Estimates finished by it."""
        t = m.timestamp
        # The plausibility table's common case inline (in range, no rate limit): one look-up.
        row = self._plausible_rows.get(m.name)
        if (row is None or row[2] or not row[0] <= m.value <= row[1]) and not self._plausible(
                t, m.name, m.value):
            if m.name == self.settings.speed_measurement:
                self._speed_received(t)
            return []
        batch = self._batch
        if batch and t == self._batch_time:
            batch.append(m)
            return []
        if self._batch_time is not None and t < self._batch_time:
            self.counters['late'] += 1
            return []
        out = self._process_batch() if batch else []
        self._batch = [m]
        self._batch_time = t
        self.last_time = t
        return out

    def update_all(self, measurements: Iterable[Measurement]) -> list[Estimate]:
        """Feed many Measurements; return all Estimates finished, flush included."""
        out: list[Estimate] = []
        for m in measurements:
            out.extend(self.update(m))
        out.extend(self.flush())
        return out

    def flush(self) -> list[Estimate]:
        """Finish what is buffered (end of input); return the Estimates it completes."""
        return self._process_batch() if self._batch else []

    def _process_batch(self) -> list[Estimate]:
        """Apply the measurements of one timestamp in a canonical order, then step."""
        batch = self._batch
        if len(batch) > 1:
            batch.sort(key=_canonical)
        self._batch = []
        for m in batch:
            self._apply(m)
        self.counters['measurements'] += len(batch)
        if self._pending is not None:
            return [self._finish_step()]
        return []

    def _apply(self, m: Measurement) -> None:
        t = m.timestamp
        name = m.name
        value = m.value
        if name == self.settings.speed_measurement:
            self._pending = (t, value)
        elif name == 'altitude_m':
            if value == self._last_altitude:
                self.counters['repeated_altitude'] += 1
            else:
                self._last_altitude = value
                self.grade.predict_to(self.distance_at(t))
                self.grade.update_altitude(value, t)
        elif name == 'pitch_rad':
            self.grade.predict_to(self.distance_at(t))
            self.grade.update_pitch(value, t)
        elif name == 'gross_combination_weight_kg':
            self._latest[name] = (t, value)
            self.grade.predict_to(self.distance_at(t))
            self.cvw.apply(value, self.grade)  # CVW SPN 1760: a mass measurement if plausible
        elif name.startswith(DRUM_TEMPERATURE_PREFIX):
            if self.drum.initialised:
                if self._in_gap(t):
                    self.drum.begin_gap()
                self.drum.update_thermocouple(name[len(DRUM_TEMPERATURE_PREFIX):], value, t)
        else:
            self._latest[name] = (t, value)

    def distance_at(self, t: float) -> float:
        """
        Return the distance travelled at time ``t`` (m; speed held since the last step).

        In a gap (no speed sample for more than ``input_timeout_s``) nothing is integrated.
        """
        if self._step_time is None or self._in_gap(t):
            return self.distance_m
        return self.distance_m + self._step_speed * max(t - self._step_time, 0.0)

    def _in_gap(self, t: float) -> bool:
        """
        Return True when no speed sample was received for more than ``input_timeout_s``.

        Received: the last step's, or one dropped as implausible since (the logger was
        recording; the speed is held over those, as over any step).
        """
        if self._step_time is None:
            return False
        return t - max(self._step_time, self._speed_seen) > self.settings.input_timeout_s

    def _speed_received(self, t: float) -> None:
        """Note a speed sample at ``t`` that was dropped: it extends an unbroken chain only."""
        if self._step_time is not None and not self._in_gap(t):
            self._speed_seen = max(self._speed_seen, t)

    def _start_after_gap(self, t: float) -> None:
        """Count a gap ending at ``t``; the drums cool at standstill over it, no distance."""
        assert self._step_time is not None  # a gap follows a step
        self.counters['gaps'] += 1
        self.counters['gap_s'] += t - self._step_time
        # standstill over the gap; its end widens the drum covariance (DrumEstimator.end_gap)
        self.drum.begin_gap()
        self._speed_history.clear()  # no speed difference across the gap
        self.balance_window.reset()

    def _fresh(self, name: str, now: float) -> Optional[float]:
        item = self._latest.get(name)
        if item is None or now - item[0] > self.settings.input_timeout_s:
            return None
        return item[1]

    def _held(self, name: str) -> Optional[float]:
        item = self._latest.get(name)
        return None if item is None else item[1]

    # -- the step ---------------------------------------------------------------------------
    def _finish_step(self) -> Estimate:
        t, speed = self._pending  # type: ignore[misc]  # _apply set it for this step
        self._pending = None
        speed = abs(speed)
        gap = self._in_gap(t)
        if gap:
            self._start_after_gap(t)
        elif self._step_time is not None:
            self.distance_m = self.distance_at(t)
        self.grade.predict_to(self.distance_m)
        self._profile_grade_step(t)
        accel = self._acceleration(t, speed)
        inputs, info = self._inputs(t, speed, accel)
        if self._first_time is None:
            self._first_time = t
            self._first_speed = speed
        if self.drum.initialised:
            self.drum.predict_to(t)
            if gap:
                self.drum.end_gap()
        elif info['ambient_known'] or t - self._first_time >= self.settings.input_timeout_s:
            # Start at the measured ambient (AMB, SPN 171) once known, else the road default:
            # from a state file, or the warm or cold prior (issue 9, _start_drums).
            self._start_drums(t, info['ambient_c'], inputs.force_std_n)
        self.drum.set_inputs(inputs)
        drum_view = self._drum_view(t, info['ambient_c'])
        self._step_time = t
        self._step_speed = speed
        est = Estimate(
            timestamp=t, distance_m=self.distance_m, speed_mps=speed, acceleration_mps2=accel,
            grade=self.grade.grade, grade_std=self.grade.grade_std,
            altitude_m=self.grade.altitude_m, altitude_std_m=self.grade.altitude_std_m,
            grade_outage=self.grade.outage(t), group_names=self.drum.names,
            drum_temperature_c=tuple(float(x) for x in drum_view[0]),
            drum_temperature_std_c=tuple(float(x) for x in drum_view[1]),
            drum_initialised=self.drum.initialised,
            drum_power_w=tuple(float(x) for x in self.drum.per_drum_power_w(inputs)),
            force_std_n=inputs.force_std_n,
            altitude_grade_cov=float(self.grade.covariance[0, 1]) if self.grade.initialised
            else 0.0, drum_initial_state=float(INITIAL_STATES.index(self.initial_state)),
            **info)
        self.counters['estimates'] += 1
        self.last_estimate = est
        return est

    def _acceleration(self, t: float, speed: float) -> float:
        hist = self._speed_history
        hist.append((t, speed))
        # 1 us slack: stamps rounded to ns (ROS) must give the same window as float times.
        window = self.settings.acceleration_window_s - 1e-6
        while len(hist) > 2 and t - hist[1][0] >= window:
            hist.popleft()
        t0, v0 = hist[0]
        return (speed - v0) / (t - t0) if t > t0 else 0.0

    def gear_at(self, now: float, speed: float) -> Optional[int]:
        """Return the engaged gear (1..N) or None: SPN 523, else engine/wheel speed ratio."""
        n_gears = self.vehicle.gear_count
        current = self._fresh('current_gear', now)
        if current is not None:
            g = int(round(current))
            return g if 1 <= g <= n_gears else None
        ratio = self._fresh('gear_ratio', now)
        engine = self._fresh('engine_speed_rad_s', now)
        if ratio is None and engine is not None and speed > 1.0:
            wheel_rad_s = speed / self.vehicle.tyre_rolling_radius_m
            ratio = engine / wheel_rad_s / self.vehicle.final_drive_ratio
        if ratio is None or not ratio > 0.0:
            return None
        best = min(range(1, n_gears + 1),
                   key=lambda g: abs(math.log(self.vehicle.gear_ratio(g) / ratio)))
        return best if abs(math.log(self.vehicle.gear_ratio(best) / ratio)) < 0.1 else None

    def _inputs(self, t: float, speed: float,
                accel: float) -> tuple[DrumInputs, dict[str, Any]]:
        """Return the drum filter's DrumInputs and the Estimate's other fields at one step."""
        road, p = self.road, self.drum.params
        mass = self.grade.mass_kg  # CVW SPN 1760 when plausible, else the force balance
        if not 0.0 < mass < math.inf:  # whatever the plausibility table lets through
            mass = self.vehicle.mass_kg
        ambient = self._fresh('ambient_temperature_c', t)
        ambient_known = ambient is not None
        ambient = road.ambient_temperature_c if ambient is None else ambient
        rho = self._air_density(ambient, self._fresh('barometric_pressure_pa', t))
        grade = min(max(self.grade.grade, -road.max_abs_grade), road.max_abs_grade)
        if grade != grade:  # NaN: check_grade would raise
            grade = 0.0
        gear = self.gear_at(t, speed)
        forces = self._braking_forces(t, speed, gear)
        # fuel on, the drive force (EEC1 SPN 513 - friction) enters as a negative engine brake
        balance = energy_balance(self.vehicle, road, mass, speed, grade, accel,
                                 forces.engine_n - forces.drive_n, forces.retarder_n, rho)
        # scalar inputs: the balance's parts are floats
        net: float = balance.net_force_n  # type: ignore[assignment]
        resist: float = balance.resistance_n  # type: ignore[assignment]
        f_raw = max(net, 0.0)
        braking = self._brake_switch(t)
        lagged = self._pedal_lagged(t)
        if self._force_balance(t, speed, gear, braking, forces, rho, mass, lagged):
            # a window with the pedal applied moved grade and mass: this step's balance
            # takes them, as the Estimate reports them (calibrate replays the balance)
            mass, grade, net, resist = self._balance_again(speed, accel, forces, rho, mass)
            f_raw = max(net, 0.0)
        force_std, white = self._force_errors(mass, grade, speed, accel, resist, forces)
        if p.require_brake_switch and braking is False and not self._switch_disagrees(
                t, f_raw, mass, grade, force_std):
            # While the balance disagrees, its force error stays coupled (uncertain heat).
            f_sb, coupled = 0.0, self._switch_evidence > 0.0
        else:
            f_sb = f_raw
            coupled = bool(braking) or f_raw > 0.0
        from_pedal = self._pedal_service_force(lagged)
        if from_pedal is not None:  # the learned gain x the pedal replaces the residual
            f_sb, force_std, white = from_pedal
            coupled = bool(braking) or f_sb > 0.0
            self.counters['pedal_force_steps'] += 1
        inputs = DrumInputs(speed_mps=speed, ambient_c=ambient, service_force_n=f_sb,
                            coupled=coupled, force_std_n=force_std, white_force_psd_n2s=white)
        info = {'ambient_c': ambient, 'ambient_known': ambient_known, 'air_density_kg_m3': rho,
                'mass_kg': mass, 'gear': gear,
                'engine_speed_rpm': forces.engine_rpm, 'engine_braking': forces.engine_braking,
                'engine_brake_measured': forces.measured,
                'engine_brake_force_n': forces.engine_n, 'engine_brake_in_range': forces.in_range,
                'retarder_force_n': forces.retarder_n, 'braking': braking,
                'service_brake_force_n': f_sb, 'service_brake_power_w': f_sb * speed,
                'engine_brake_source': float(forces.torque.code),
                'engine_brake_std_n': forces.engine_std_n,
                'engine_friction_torque_nm': forces.torque.friction_nm,
                'drive_force_n': forces.drive_n, 'drive_force_std_n': forces.drive_std_n,
                'grade_force_balance': self._fb_grade[0],
                'grade_force_balance_std': self._fb_grade[1],
                'mass_std_kg': self.grade.mass_std_kg,
                'mass_source': float(MASS_SOURCES.index(mass_source(self.grade))),
                **self._service_info(from_pedal is not None, lagged)}
        return inputs, info

    def _air_density(self, ambient_c: float, pressure_pa: Optional[float]) -> float:
        """
        Return the air density (kg/m^3) at AMB's temperature and pressure, cached.

        A value air_density cannot take (at or below 0 K or 0 Pa, whatever the plausibility
        table lets through) is replaced by the road default, as a value not received.
        """
        if (ambient_c, pressure_pa) != self._density_key:
            self._density_key = (ambient_c, pressure_pa)
            temp_c: Optional[float] = ambient_c if ambient_c > -273.15 else None
            if pressure_pa is not None and not pressure_pa > 0.0:
                pressure_pa = None
            self._density = air_density(temp_c, None if pressure_pa is None else
                                        pressure_pa / 1000.0, self.road)
        return self._density  # type: ignore[return-value]  # set above on the first call

    def _braking_forces(self, t: float, speed: float, gear: Optional[int]) -> _Braking:
        """
        Return the engine braking, drive and retarder forces at the wheels (a :class:`_Braking`).

        The flywheel torque is composed by :func:`~brake_monitor.physics.engine_torque.
        compose_engine_torque`: in fuel cut, friction (EEC3 SPN 514 x 544, else the friction
        model) + the engine retarder's ERC1 (|SPN 520| x 556), or Table 6 at the measured
        engine speed (or Eq. 15) without ERC1; with fuel on, the drive torque SPN 513 x 544
        minus friction. Both reach the wheels by Eq. 14. A driveline retarder's ERC1 torque
        acts after the gearbox (final drive only).
        """
        veh, s = self.vehicle, self.settings
        engine_rad_s = self._fresh('engine_speed_rad_s', t)
        engine_rpm = engine_rad_s * RAD_S_TO_RPM if engine_rad_s is not None else math.nan
        demand = self._fresh('driver_demand_torque_fraction', t)
        clutch = self._fresh('clutch_switch', t)
        coupled_engine = gear is not None and clutch != 1.0
        retarder = self._retarder_torque_nm(t)
        engine_retarder = retarder if s.retarder_location == 'engine' else None
        # fuel is cut: no driver demand, or the engine retarder brakes (it cuts the fuel)
        fuel_cut = (demand is None or demand <= s.fuel_cut_demand_fraction
                    or bool(engine_retarder))
        if coupled_engine and engine_rad_s is None:
            engine_rpm = engine_speed_rpm(  # type: ignore[assignment]  # Eq. 15, scalar
                speed, gear, veh)  # type: ignore[arg-type]  # coupled: gear is not None
        table6, in_range = 0.0, True
        if coupled_engine and fuel_cut and engine_retarder is None:
            table6, in_range = self.engine_curve.torque_nm(engine_rpm)
        torque = compose_engine_torque(self._torque_inputs(
            t, coupled_engine, fuel_cut, engine_rpm, engine_retarder, table6),
            self._friction_model, self._torque_errors, self.engine_torque.without_retarder)
        per_nm = self._wheel_force_per_nm(gear)
        f_eb = self._engine_brake_force_n(torque, gear)
        f_ret = 0.0
        if retarder is not None and s.retarder_location == 'driveline':  # after the gearbox
            f_ret = (retarder * veh.final_drive_ratio * veh.driveline_efficiency
                     / veh.tyre_rolling_radius_m)
        in_range = in_range or torque.source != 'table6'  # Table 6's fitted range only
        measured = torque.source in ('eec3', 'eec3+erc1', 'model+erc1')
        return _Braking(f_eb, f_ret, engine_rpm, coupled_engine and fuel_cut, in_range,
                        measured, torque, torque.braking_std_nm * per_nm,
                        torque.drive_nm * per_nm, torque.drive_std_nm * per_nm)

    def _torque_inputs(self, t: float, coupled: bool, fuel_cut: bool, engine_rpm: float,
                       engine_retarder_nm: Optional[float], table6_nm: float) -> TorqueInputs:
        """Return the bus values the flywheel torque is composed of (EEC1, EEC3, EC1, ERC1)."""
        reference = self._held('engine_reference_torque_nm') or self.vehicle.max_torque_nm
        friction = (self._fresh('nominal_friction_torque_fraction', t)
                    if self.engine_torque.use_eec3 else None)
        if friction is not None and self.engine_torque.add_parasitic_losses:
            friction += self._fresh('engine_parasitic_loss_fraction', t) or 0.0
        return TorqueInputs(coupled, fuel_cut, engine_rpm, reference, friction,
                            self._fresh('actual_engine_torque_fraction', t), engine_retarder_nm,
                            table6_nm)

    def _wheel_force_per_nm(self, gear: Optional[int]) -> float:
        """Return the wheel force of 1 N m at the flywheel in ``gear`` (Eq. 14; 0 uncoupled)."""
        if gear is None:
            return 0.0
        return float(torque_to_wheel_force_n(1.0, gear, self.vehicle))

    def _engine_brake_force_n(self, torque: EngineTorque, gear: Optional[int]) -> float:
        """
        Return the engine braking force at the wheels (N): the one place it is formed.

        Flywheel braking torque (friction + engine retarder, or Table 6) through gearbox,
        final drive and driveline efficiency to the tyre radius (Eq. 14). A calibration factor
        of the engine braking belongs here.
        """
        # calibration.engine_brake_scale (calibrate, issue 9; 1 = the model as it is)
        return (torque.braking_nm * self._wheel_force_per_nm(gear)
                * self.engine_brake_scale)

    def _brake_switch(self, t: float) -> Optional[bool]:
        """Return True when any brake switch is on, False when all are off, None: none known."""
        switches = [self._fresh(n, t) for n in _BRAKE_SIGNALS]
        known = [x for x in switches if x is not None]
        braking = any(x == 1.0 for x in known) if known else None
        if braking is not False:  # a switch that says on works: trust the switches again
            self.brake_switch_distrusted = False
            self._switch_evidence = 0.0
            self._switch_time = None
        return braking

    def _switch_disagrees(self, t: float, f_raw: float, mass: float, grade: float,
                          force_std: float) -> bool:
        """
        Return True while the brake switches, all off, are distrusted: the energy balance wins.

        The switches disagree with the balance (Eq. 2, 6, 13) when it requires a service-brake
        force, a deceleration that resistances, engine braking and retarder cannot explain.
        The evidence is a one-sided CUSUM of that force in standard deviations of its error
        (persistent force error, grade and acceleration errors) above
        ``plausibility.brake_switch_sigma``, integrated over time; at
        ``plausibility.brake_switch_sigma_s`` the switches are distrusted (counted in
        ``brake_switch_disagreements``) until one says on again. A released brake that the
        acceleration window still shows, or a persistent error below the drift, never gets
        there.
        """
        if self.brake_switch_distrusted:
            return True
        last, self._switch_time = self._switch_time, t
        if last is None:
            return False
        p = self.drum.params
        std = math.sqrt(force_std ** 2
                        + (mass * G * math.cos(math.atan(grade)) * self.grade.grade_std) ** 2
                        + (mass * p.acceleration_std_mps2) ** 2) or 1.0  # all errors 0
        dt = min(t - last, self.settings.input_timeout_s)
        self._switch_evidence = max(
            self._switch_evidence + (f_raw / std - self._switch_sigma) * dt, 0.0)
        if self._switch_evidence >= self._switch_alarm:
            self.brake_switch_distrusted = True
            self.counters['brake_switch_disagreements'] += 1
        return self.brake_switch_distrusted

    def _force_errors(self, mass: float, grade: float, speed: float, accel: float,
                      resist: float, forces: _Braking) -> tuple[float, float]:
        """
        Return the service-brake force's ``(persistent std N, white noise PSD N^2 s)``.

        Persistent: each force's error as a fraction of it; white: the grade filter's and the
        speed-difference acceleration's errors.
        """
        p, g = self.drum.params, self.grade
        theta = math.atan(grade)
        mass_sens = abs(G * math.sin(theta) + resist / mass + accel)
        # Persistent errors (the force-error state): mass, engine brake, retarder, resistances.
        force_var = ((self.grade.mass_std_kg * mass_sens) ** 2  # the mass state's std
                     + forces.engine_std_n ** 2 + forces.drive_std_n ** 2
                     + (p.retarder_std_fraction * forces.retarder_n) ** 2
                     + (p.resistance_std_fraction * resist) ** 2)
        # issue 9: the model's own error, which a well-known grade does not shrink
        force_var += self._model_force_var(mass, theta, accel, resist, forces)
        # The grade filter's error decorrelates over its memory, tau = P_gg / (q v) (a random
        # walk tracked by a Kalman filter); as white noise its density is 2 sigma^2 tau.
        grade_force_std = mass * G * math.cos(theta) * g.grade_std
        tau_grade = min(g.memory_s(speed), p.force_error_time_constant_s)
        white = (2.0 * grade_force_std ** 2 * tau_grade
                 + (mass * p.acceleration_std_mps2) ** 2 * self.settings.acceleration_window_s)
        return math.sqrt(force_var), white

    def _model_force_var(self, mass: float, theta: float, accel: float, resist: float,
                         forces: _Braking) -> float:
        """
        Return the variance (N^2) of the service-brake force the uncalibrated model adds.

        ``drum.model_force_std_fraction`` of the nominal service-brake force of the balance
        (Eq. 2, 6, 13: ``-m g sin(theta) - F_f - F_w - F_eb + F_drive - F_ret - m a``, >= 0):
        what the package defaults do not know of a truck they were not calibrated on -- the
        heat share into the drums (Eq. 11's eta), the total brake-force distribution and the
        road-load law beyond ``drum.resistance_std_fraction`` -- persistent, so it does not
        shrink with the grade's std when a road profile gives the grade (issue 9).
        """
        fraction = self.drum.params.model_force_std_fraction
        if fraction <= 0.0:
            return 0.0
        service = (-mass * G * math.sin(theta) - resist - forces.engine_n + forces.drive_n
                   - forces.retarder_n - mass * accel)
        return (fraction * service) ** 2 if service > 0.0 else 0.0  # NaN: nothing

    # -- issue 9: grade from the force balance ----------------------------------------------
    def _service_free(self, t: float, gear: Optional[int], braking: Optional[bool]) -> bool:
        """Return True when the service-brake force is known zero (grade_force_balance.py)."""
        # switches off while the balance has evidence of braking (issue 8): not known zero
        evidence_max = self.grade.params.force_balance_max_evidence_fraction * self._switch_alarm
        if (braking is not False or self.brake_switch_distrusted or gear is None
                or self._switch_evidence > evidence_max):
            return False
        pedal = self._fresh('brake_pedal_fraction', t)
        clutch = self._fresh('clutch_switch', t)
        selected = self._fresh('selected_gear', t)
        current = self._fresh('current_gear', t)
        shifting = selected is not None and current is not None and selected != current
        return (pedal is None or pedal <= 0.0) and clutch != 1.0 and not shifting

    def _force_balance(self, t: float, speed: float, gear: Optional[int],
                       braking: Optional[bool], forces: _Braking, rho: float,
                       mass: float, lagged: Optional[float] = None) -> bool:
        """
        Feed one step to the force-balance window; update grade and mass when it closes.

        Return True when a window with the pedal applied was accepted (grade and mass moved
        while braking).
        """
        p = self.drum.params
        engine_known = forces.engine_braking or (
            gear is not None and self._fresh('actual_engine_torque_fraction', t) is not None)
        air = float(air_drag_force(speed, self.vehicle, rho))
        f = float(rolling_resistance_coefficient(speed, self.road))
        gp = self.grade.params
        white2 = gp.force_balance_white_fraction ** 2  # the persistent rest: the bias state
        resist_var = white2 * (p.resistance_std_fraction * (air + mass * G * f)) ** 2
        wheel = forces.drive_n - forces.engine_n - forces.retarder_n
        wheel_var = white2 * (forces.drive_std_n ** 2 + forces.engine_std_n ** 2
                              + (p.retarder_std_fraction * forces.retarder_n) ** 2)
        wheel_var += self._torque_quantisation_var(t, gear, forces)
        pedal_known = engine_known and self._pedal_known(t, gear, lagged)
        pedal_n, offset_n, pedal_var = self._pedal_window_terms(lagged if pedal_known else None)
        step = BalanceStep(t, speed, wheel, wheel_var, air, f, resist_var,
                           engine_known and self._service_free(t, gear, braking), gear,
                           pedal_known, pedal_n, offset_n, pedal_var)
        sample = self.balance_window.push(step, mass)
        if sample is None:
            return False
        grade_alone = self.grade.force_balance_grade(sample.wheel_minus_air_n,
                                                     sample.accel_mps2,
                                                     sample.rolling_coefficient,
                                                     sample.pedal_force_n,
                                                     sample.pedal_offset_n)
        std_alone = math.sqrt(sample.variance_n2) / (mass * G)
        accepted = self.grade.update_force_balance(
            sample.wheel_minus_air_n, sample.accel_mps2, sample.rolling_coefficient,
            sample.variance_n2, t, sample.pedal_force_n, sample.pedal_offset_n)
        self._fb_grade = (grade_alone, std_alone)
        return accepted and sample.pedal_force_n > 0.0

    def _balance_again(self, speed: float, accel: float, forces: _Braking, rho: float,
                       mass: float) -> tuple[float, float, float, float]:
        """Return ``(mass, grade, net, resistance)`` of the balance at the updated states."""
        road = self.road
        updated = self.grade.mass_kg
        mass = updated if 0.0 < updated < math.inf else mass
        grade = min(max(self.grade.grade, -road.max_abs_grade), road.max_abs_grade)
        if grade != grade:  # NaN: check_grade would raise
            grade = 0.0
        balance = energy_balance(self.vehicle, road, mass, speed, grade, accel,
                                 forces.engine_n - forces.drive_n, forces.retarder_n, rho)
        return (mass, grade, float(balance.net_force_n),  # scalar inputs: floats
                float(balance.resistance_n))

    # -- issue 9: the service-brake force from the pedal (service_brake.py) -----------------
    def _pedal_lagged(self, t: float) -> Optional[float]:
        """Return this step's lagged pedal lag(u) (None: no pedal received / not used)."""
        if not self.service.use_pedal:
            return None
        return self.pedal_chamber.step(t, self._fresh('brake_pedal_fraction', t))

    def _pushed_out(self, lagged: Optional[float]) -> bool:
        """Return True when the learned law gives a force at ``lagged`` (kappa u > omega)."""
        g = self.grade
        return lagged is not None and pushed_out(g.brake_gain, g.pedal_offset, lagged)

    def _pedal_known(self, t: float, gear: Optional[int], lagged: Optional[float]) -> bool:
        """
        Return True when the service-brake force is the pedal's K0 (kappa u - omega) > 0.

        Not while the switches are distrusted (issue 8), the clutch is open, a shift is under
        way or the gear is unknown: as for the windows without braking.
        """
        if not self._pushed_out(lagged) or gear is None or self.brake_switch_distrusted:
            return False
        clutch = self._fresh('clutch_switch', t)
        selected = self._fresh('selected_gear', t)
        current = self._fresh('current_gear', t)
        shifting = selected is not None and current is not None and selected != current
        return clutch != 1.0 and not shifting

    def _pedal_window_terms(self, lagged: Optional[float]) -> tuple[float, float, float]:
        """Return ``(K0 u, K0, variance N^2)`` of one pushed-out step of a window."""
        if lagged is None:
            return 0.0, 0.0, 0.0
        s, k0, g = self.service, self.brake_gain_prior_n, self.grade
        force = k0 * max(g.brake_gain * lagged - g.pedal_offset, 0.0)
        var = (s.white_fraction * force) ** 2 + (k0 * s.pedal_resolution_fraction) ** 2 / 12.0
        return k0 * lagged, k0, var

    def _pedal_service_force(self, lagged: Optional[float]) -> Optional[PedalForce]:
        """Return the pedal's force for the drum filter once the gain is learned, else None."""
        g = self.grade
        if lagged is None or self.brake_switch_distrusted or g.brake_gain_updates == 0:
            return None
        typical = self.pedal_chamber.typical_applied
        if not law_relative_std(g.brake_gain, g.pedal_offset, g.brake_law_covariance,
                                typical) < self.service.learned_std_fraction:
            return None
        return pedal_force(self.service, self.brake_gain_prior_n, g.brake_gain, g.pedal_offset,
                           g.brake_law_covariance, lagged, self.pedal_chamber.typical_applied)

    def _service_info(self, from_pedal: bool, lagged: Optional[float]) -> dict[str, float]:
        """Return the Estimate's service-brake fields (source, gain and its std, u above)."""
        g = self.grade
        kappa = g.brake_gain
        above = math.nan
        if lagged is not None:
            above = max(lagged - g.pedal_offset / kappa, 0.0) if kappa > 0.0 else 0.0
        return {'service_brake_source': 1.0 if from_pedal else 0.0,
                'brake_gain_n': self.brake_gain_prior_n * kappa,
                'brake_gain_std_n': self.brake_gain_prior_n * g.brake_gain_std,
                'pedal_applied_fraction': above}

    # -- issue 9 part 2: a road profile's grade as a measurement ----------------------------
    def set_road_profile(self, profile: 'RoadProfile') -> None:
        """Use ``profile``'s grade at the matched chainage as a grade measurement."""
        self.profile_grade.set_profile(profile)

    def _profile_grade_step(self, t: float) -> None:
        """Match the profile (GNSS fix of this step, odometry) and update the grade if due."""
        lat = self._latest.get('latitude_deg')
        lon = self._latest.get('longitude_deg')
        if lat is not None and lon is not None and lat[0] == lon[0]:
            self.profile_grade.fix(lat[0], lat[1], lon[1])
        self.profile_grade.step(self.distance_m, self.grade, t)

    def _torque_quantisation_var(self, t: float, gear: Optional[int],
                                 forces: _Braking) -> float:
        """
        Return the variance (N^2 at the wheels) of the torque readings' 1 %/bit resolution.

        EEC1 SPN 513 and EEC3 SPN 514 are whole percent of EC1 SPN 544: uniform error
        res^2 / 12 each; fuel on both enter the drive torque, in fuel cut SPN 514 only.
        """
        res = self.grade.params.force_balance_torque_resolution_fraction
        if gear is None or res <= 0.0:
            return 0.0
        reference = self._held('engine_reference_torque_nm') or self.vehicle.max_torque_nm
        per_nm = self._wheel_force_per_nm(gear)
        readings = 1.0 if forces.engine_braking else 2.0
        return readings * (res * reference * per_nm) ** 2 / 12.0

    # -- issue 9: what the engine-torque composition used (diagnostics) ------------------------
    def model_diagnostics(self) -> dict[str, object]:
        """
        Return the key/values the estimator node adds to /diagnostics about its inputs' models.

        Engine braking source (``physics.engine_torque.ENGINE_BRAKE_SOURCES``) and its std,
        friction and drive force of the last estimate.
        """
        e = self.last_estimate
        if e is None:
            return {}
        return {'engine_brake_source': source_label(e.engine_brake_source),
                'engine_brake_std_n': e.engine_brake_std_n,
                'engine_friction_torque_nm': e.engine_friction_torque_nm,
                'drive_force_n': e.drive_force_n, 'drive_force_std_n': e.drive_force_std_n,
                'mass_kg': e.mass_kg, 'mass_std_kg': e.mass_std_kg,
                'mass_source': mass_source_label(e.mass_source),
                'grade_force_balance': e.grade_force_balance,
                'grade_force_balance_bias': self.grade.force_balance_bias,
                'force_balance_windows': self.balance_window.counters['windows'],
                'force_balance_updates': self.grade.force_balance_updates,
                'service_brake_source': service_source_label(e.service_brake_source),
                'brake_gain_n': e.brake_gain_n, 'brake_gain_std_n': e.brake_gain_std_n,
                'brake_gain_updates': self.grade.brake_gain_updates,
                'force_balance_brake_windows': self.balance_window.counters['brake_windows'],
                **self.cvw.counters}

    def _retarder_torque_nm(self, t: float) -> Optional[float]:
        """Return the retarder braking torque |SPN 520 x 556| (N m), None when not received."""
        fraction = self._fresh('retarder_torque_fraction', t)
        reference = self._held('retarder_reference_torque_nm')
        if fraction is None or not reference:
            return None
        return max(-fraction, 0.0) * reference

    # -- issue 9: drum state that survives restarts, the initial prior ---------------------------
    def _init_drum_start(self, params: dict, source: ParameterSource) -> None:
        """Read ``drum_state.*``; no state file loaded yet (:meth:`load_state`)."""
        self.drum_start = DrumStateParams.from_params(params, source)
        self._state_in: Optional[DrumState] = None
        self._state_path = ''
        self._first_speed = 0.0
        self.initial_state = 'none'  # of drum_state_file.INITIAL_STATES
        self.initial_state_note = ''  # one line: what the start used and why
        self.state_messages: list[str] = []  # one line per refused or unreadable state
        self.vehicle_vin = ''  # VIN (VI PGN 65260, SPN 237) when known: note_vehicle
        self._vin_to_confirm = ''  # VIN of the state used, while the vehicle's is unknown

    def load_state(self, path: Union[str, 'os.PathLike[str]'], required: bool = True) -> bool:
        """
        Take the drum state of file ``path`` for the start (checked then, :meth:`_start_drums`).

        ``required``: an unreadable or missing file is an InputError naming it; else (the node's
        ``drum_state.file``) one line in :attr:`state_messages` and the prior is used (a
        missing file is the first start: only noted). Return True when a state was read.
        """
        from pathlib import Path
        try:
            self._state_in = read_state(path)
        except InputError as err:
            if required:
                raise
            if Path(path).exists():
                self.state_messages.append(f'{err}; prior used')
            self.initial_state_note = f'{err}; prior used'
            return False
        self._state_path = str(path)
        return True

    @property
    def wants_vin(self) -> bool:
        """Return True while a state's vehicle waits to be confirmed (call note_vehicle)."""
        return bool(self._state_in is not None and not self.vehicle_vin)

    def note_vehicle(self, vin: str) -> None:
        """
        Note the vehicle's VIN (VI PGN 65260, SPN 237), written into the state file.

        A state used before the VIN was known that turns out to be of another vehicle is
        dropped: the drums start again from the prior, now (one line in state_messages).
        """
        if not vin or vin == self.vehicle_vin:
            return
        self.vehicle_vin = vin
        theirs, self._vin_to_confirm = self._vin_to_confirm, ''
        if theirs and theirs != vin and self.initial_state == 'state' and self.drum.initialised:
            reason = f'state of vehicle VIN {theirs}, this vehicle is VIN {vin}'
            self.state_messages.append(f'{self._state_path}: refused: {reason}; prior used '
                                       'from now')
            assert self.drum.time is not None  # initialised
            self._start_from_prior(self.drum.time, self.drum.inputs.ambient_c,
                                   self.drum.inputs.force_std_n, reason)

    def _start_drums(self, t: float, ambient_c: float, force_std_n: float) -> None:
        """
        Start the drum filter at ``t``: from the state file if usable, else from a prior.

        A state is propagated from its stamp to ``t`` at standstill and zero brake power
        with the current ambient (:meth:`DrumEstimator.restore`); a refused one is said in
        one line (:attr:`state_messages`) and the prior is used.
        """
        state = self._state_in
        if state is not None:
            reason = refusal(state, self.drum.params.thermal_model, self.drum.names,
                             self.vehicle_vin, t, self.drum_start.max_age_s)
            if reason is None:
                self.drum.restore(state.state_names, state.mean, state.covariance,
                                  state.stamp_s, t, ambient_c, force_std_n)
                self.initial_state = 'state'
                self._vin_to_confirm = '' if self.vehicle_vin else state.vin
                temps = ', '.join(f'{g} {x:.0f} +- {s:.0f}' for g, (x, s) in
                                  state.temperatures_c().items())
                self.initial_state_note = (
                    f'state file {self._state_path} ({temps} deg C, '
                    f'{max(t - state.stamp_s, 0.0):.0f} s before the first step)')
                return
            self.state_messages.append(f'{self._state_path}: refused: {reason}; prior used')
            self._start_from_prior(t, ambient_c, force_std_n, f'state refused: {reason}')
            return
        self._start_from_prior(t, ambient_c, force_std_n, self.initial_state_note)

    def _start_from_prior(self, t: float, ambient_c: float, force_std_n: float,
                          why: str = '') -> None:
        """
        Start from the cold or the warm prior (no usable state).

        Cold (the first speed sample at most ``drum_state.cold_max_speed_mps``: parked, the
        drums at ambient): ambient + ``drum.initial_offset_c``, ``drum.initial_temperature_
        std_c``. Warm (the recording starts with the truck moving: the drums may be hot from
        driving before it): ambient + ``drum_state.warm_prior_offset_c``, std
        ``drum_state.warm_prior_std_c``.
        """
        s = self.drum_start
        p = self.drum.params
        if self._first_speed <= s.cold_max_speed_mps:
            self.drum.initialise(t, ambient_c, force_std_n)
            self.initial_state = 'cold_prior'
            what = (f'cold prior (standstill at the start): ambient + {p.initial_offset_c:g} K, '
                    f'std {", ".join(f"{x:g}" for x in p.initial_temperature_std_c)} K')
        else:
            self.drum.initialise_prior(t, ambient_c, s.warm_prior_offset_c,
                                       (s.warm_prior_std_c,) * self.drum.n_groups, force_std_n)
            self.initial_state = 'warm_prior'
            what = (f'warm prior (moving at the start, {self._first_speed * 3.6:.0f} km/h): '
                    f'ambient + {s.warm_prior_offset_c:g} K, std {s.warm_prior_std_c:g} K')
        self.initial_state_note = what + (f' ({why})' if why else '')

    def drum_state(self) -> Optional[DrumState]:
        """Return the drum filter's state for a state file (None before it started)."""
        if not self.drum.initialised or self.drum.time is None:
            return None
        names, mean, cov = self.drum.export_state()
        vin = self.vehicle_vin or (self._state_in.vin if self.initial_state == 'state'
                                   and self._state_in is not None else '')
        return DrumState(model=self.drum.params.thermal_model, groups=tuple(self.drum.names),
                         state_names=names, mean=mean, covariance=cov,
                         ambient_c=float(self.drum.inputs.ambient_c),
                         stamp_s=float(self.drum.time), vin=vin)

    def save_state(self, path: Union[str, 'os.PathLike[str]']) -> bool:
        """Write the drum state to ``path`` atomically; False (nothing written) before start."""
        state = self.drum_state()
        if state is None:
            return False
        write_state(path, state)
        return True

    def start_diagnostics(self) -> dict[str, object]:
        """Return the /diagnostics key/values of the drum filter's start (issue 9)."""
        return {'drum_initial_state': self.initial_state,
                'drum_initial_state_note': self.initial_state_note,
                'drum_state_file': self.drum_start.file}

    def _drum_view(self, t: float, ambient_c: float) -> tuple[Any, Any]:
        """
        Return the drum temperatures and stds an estimate shows.

        Before the filter starts (ambient not known yet): what it will start from, the state
        file's drums (usable at ``t``, not yet propagated) or the prior the first speed selects.
        """
        if self.drum.initialised:
            return self.drum.temperatures_c, self.drum.stds_c
        state = self._state_in
        if state is not None and refusal(state, self.drum.params.thermal_model, self.drum.names,
                                         self.vehicle_vin, t, self.drum_start.max_age_s) is None:
            temps = state.temperatures_c()
            names = self.drum.names
            if all(g in temps for g in names):
                return [temps[g][0] for g in names], [temps[g][1] for g in names]
        s = self.drum_start
        if self._first_speed > s.cold_max_speed_mps:
            g = self.drum.n_groups
            return [ambient_c + s.warm_prior_offset_c] * g, [s.warm_prior_std_c] * g
        return self.drum.temperatures_c, self.drum.stds_c
