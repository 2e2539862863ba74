# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
One blind replay of a bag, kept as arrays: what ``calibrate`` fits and ``evaluate`` scores.

:func:`record_bag` replays a bag through :class:`~brake_monitor.replay.pipeline.ReplayPipeline`
with the thermocouples not fed (``drum.use_thermocouples`` off), and keeps per output step the
estimate (drum temperatures and sigma, grade) and the inputs of the drum model (speed, ambient,
engine braking force, the rest of the energy balance, the brake-switch gate), plus the bag's
thermocouples (test-rig topics of ``thermocouples.topic_pattern``; the proprietary CAN PGN's
``drum_temperature_c.*`` when the bag has no such topic) and its truth topics. One replay per
bag: the fit then runs the drum model alone
(:func:`brake_monitor.analysis.calibration.open_loop_temperatures`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
import math
import os
from pathlib import Path
from typing import Any, Optional, Union

from brake_monitor.analysis.calibration import FitInputs
from brake_monitor.analysis.calibration_vehicle import VehicleInputs
from brake_monitor.errors import ConfigError, InputError
from brake_monitor.estimation.estimator import Estimate
from brake_monitor.measurement import DRUM_TEMPERATURE_PREFIX, Measurement
from brake_monitor.physics.energy_balance import energy_balance
from brake_monitor.physics.resistances import air_drag_force, rolling_force
from brake_monitor.replay.pipeline import ESTIMATOR_NODE, ReplayPipeline, ReplaySummary
from brake_monitor.replay.pipeline import Step
from brake_monitor.settings.model import Config
import numpy as np
from numpy.typing import NDArray

StrPath = Union[str, 'os.PathLike[str]']
Floats = NDArray[np.float64]


@dataclass
class BagRecording:
    """
    A blind replay of one bag as arrays (step order), with its thermocouples and truth.

    ``step_time_s``: the N output steps; ``temperature_c``/``temperature_std_c``: N x G
    estimates (``inputs`` starts where the drum filter was initialised); ``thermocouples``:
    sensor -> (times, readings); ``thermocouple_source``: 'topics', 'can' or 'none';
    ``truth_drum``: group -> (times, group-mean truth); ``truth_grade``: (times, grade) or None.
    """

    name: str
    path: str
    groups: tuple[str, ...]
    inputs: FitInputs
    step_time_s: Floats
    temperature_c: Floats
    temperature_std_c: Floats
    grade: Floats
    thermocouples: dict[str, tuple[Floats, Floats]]
    thermocouple_source: str
    truth_drum: dict[str, tuple[Floats, Floats]] = field(default_factory=dict)
    truth_grade: Optional[tuple[Floats, Floats]] = None
    summary: Optional[ReplaySummary] = None
    #: scores count from here (s): after the fed readings of ``initial='thermocouples'``
    scored_from_s: float = -math.inf
    initial_state: str = ''  # issue 9: what the drum filter started from (one line)


class _Keeper:
    """Replay sink: keep every Estimate and the CAN thermocouple measurements."""

    def __init__(self) -> None:
        self.estimates: list[Estimate] = []
        self.can_thermocouples: list[Measurement] = []
        self.altitude: list[tuple[float, float]] = []  # GNSS fixes (calibrate stage 1)

    def measurements(self, measurements: Sequence[Measurement]) -> None:
        for m in measurements:
            if m.name.startswith(DRUM_TEMPERATURE_PREFIX):
                self.can_thermocouples.append(m)
            elif m.name == 'altitude_m':
                self.altitude.append((m.timestamp, m.value))

    def step(self, step: Step) -> None:
        self.estimates.append(step.estimate)


def thermocouple_pattern(pipeline: ReplayPipeline) -> str:
    """Return the estimator's ``thermocouples.topic_pattern`` (ConfigError if unusable)."""
    pattern = pipeline.parameters.for_node(ESTIMATOR_NODE)['thermocouples.topic_pattern']
    if '<group>' not in pattern:
        raise ConfigError('thermocouples.topic_pattern', f"'{pattern}' has no <group>",
                          ', '.join(pipeline.param_files) or None)
    return pattern


def add_bag_thermocouples(bag: StrPath, pipeline: ReplayPipeline) -> Optional[InputError]:
    """
    Feed the bag's thermocouple topics to the estimator; return an InputError or None.

    The one way ``replay``, ``run`` and ``fleet`` feed them (the same numbers for the same
    bag). Unreadable topics (a damaged bag) are returned, not raised, as the reference topics
    are: the frames are replayed as far as they can be read, and the damage reported after.
    """
    from brake_monitor.sources.bag import read_thermocouples
    try:
        pipeline.add_thermocouples(read_thermocouples(bag, thermocouple_pattern(pipeline)))
    except InputError as err:
        return err
    return None


#: ``record_bag(initial='thermocouples')``: the thermocouple readings of the first this many
#: seconds are fed (the drums' initial temperature), the rest not.
INITIAL_WINDOW_S = 10.0


def record_bag(bag: StrPath, params: Sequence[StrPath] = (), topic: Optional[str] = None,
               initial: str = 'ambient', state_in: Optional[str] = None,
               state_out: Optional[str] = None, use_state: bool = False) -> BagRecording:
    """
    Replay ``bag`` blind with parameter files ``params``; return its BagRecording.

    ``initial``: 'ambient' (the estimator's own start: ambient + ``drum.initial_offset_c``)
    or 'thermocouples' (the readings of the first :data:`INITIAL_WINDOW_S` s of the
    thermocouple topics are fed, the drums' temperature at the start of a test; then blind).
    ``use_state``: start from the drum state file ``state_in`` and write ``state_out`` at the
    end (None: ``drum_state.file`` of ``params``; issue 9); False: no state file at all.
    """
    from brake_monitor.replay.outputs import read_reference
    from brake_monitor.sources.bag import BagFrameReader, read_thermocouples
    if initial not in ('ambient', 'thermocouples'):
        raise ConfigError('initial', f"'{initial}' is neither ambient nor thermocouples")
    pipeline = ReplayPipeline(params, thermocouples=initial == 'thermocouples')
    if topic is None:
        topic = pipeline.parameters.for_node('can_ingest')['source.bag_topic']
    tcs = read_thermocouples(bag, thermocouple_pattern(pipeline))
    if initial == 'thermocouples':
        if not tcs:
            from brake_monitor.errors import InputError
            raise InputError(f'{bag}: no thermocouple topic to start the drums from')
        scored_from = tcs[0].timestamp + INITIAL_WINDOW_S
        pipeline.add_thermocouples(m for m in tcs if m.timestamp <= scored_from)
    else:
        scored_from = -math.inf
    if use_state:
        pipeline.use_state_file(state_in, state_out)
    keeper = _Keeper()
    with BagFrameReader(bag, topic=topic) as source:
        summary = pipeline.run_source(source, keeper)
    assert pipeline.estimator is not None and pipeline.config is not None
    kind = 'topics'
    if not tcs:
        tcs, kind = keeper.can_thermocouples, 'can' if keeper.can_thermocouples else 'none'
    series: dict[str, tuple[list[float], list[float]]] = {}
    for m in tcs:
        times, values = series.setdefault(m.name[len(DRUM_TEMPERATURE_PREFIX):], ([], []))
        times.append(m.timestamp)
        values.append(m.value)
    thermocouples = {k: (np.array(t), np.array(v)) for k, (t, v) in series.items()}
    ests = keeper.estimates
    if not ests:
        from brake_monitor.errors import InputError
        raise InputError(f'{bag}: no output step (no '
                         f'{pipeline.estimator.settings.speed_measurement} in the bag)')
    config = pipeline.config
    est_params = pipeline.parameters.for_node(ESTIMATOR_NODE)
    inputs = _fit_inputs(Path(bag).name, ests, config, est_params['drum.require_brake_switch'],
                         pipeline.estimator.engine_brake_scale)
    inputs.vehicle = _vehicle_inputs(inputs, ests, config, keeper.altitude,
                                     float(est_params['grade.rotating_mass_factor']))
    drum = pipeline.estimator.drum
    for sensor, (times_s, readings) in thermocouples.items():
        where = drum.group_of(sensor)
        if where is None:
            continue
        name = config.drums.groups[where[0]].name
        old = inputs.observations.get(name)
        if old is not None:
            times_s = np.concatenate([old[0], times_s])
            readings = np.concatenate([old[1], readings])
        order = np.argsort(times_s, kind='stable')
        inputs.observations[name] = (times_s[order], readings[order])
    ref = read_reference(bag)
    inputs.truth_power_w = _truth_power_w(ref, inputs.time_s)
    truth_drum = {}
    for g in config.drums.names:
        key = f'truth_drum_{g}_c'
        if key in ref.series:
            t, v = ref.series[key]
            truth_drum[g] = (np.array(t), np.array(v))
    truth_grade = None
    if 'truth_grade' in ref.series:
        t, v = ref.series['truth_grade']
        truth_grade = (np.array(t), np.array(v))
    return BagRecording(
        Path(bag).name, str(bag), config.drums.names, inputs,
        np.array([e.timestamp for e in ests]), np.array([e.drum_temperature_c for e in ests]),
        np.array([e.drum_temperature_std_c for e in ests]),
        np.array([e.grade for e in ests]), thermocouples, kind, truth_drum, truth_grade,
        summary, scored_from, _initial_state_line(pipeline))


def _initial_state_line(pipeline: ReplayPipeline) -> str:
    """Return what the drum filter started from, with any refused state (issue 9)."""
    est = pipeline.estimator
    if est is None:
        return ''
    return '; '.join([est.initial_state_note or est.initial_state, *est.state_messages])


def _truth_power_w(ref: Any, time_s: Floats) -> Optional[Floats]:
    """Return truth/brake_power (W) at each step's midpoint (held over it), or None."""
    if 'truth_brake_power_w' not in ref.series or len(time_s) == 0:
        return None
    t, v = ref.series['truth_brake_power_w']
    mid = time_s.copy()
    mid[:-1] = 0.5 * (time_s[:-1] + time_s[1:])
    return np.interp(mid, np.asarray(t, dtype=float), np.asarray(v, dtype=float))


def _fit_inputs(name: str, ests: Sequence[Estimate], config: Config, require_switch: bool,
                scale: float) -> FitInputs:
    """Return the drum model's per step inputs of a replay's Estimates (the energy balance)."""
    road = config.road

    def col(attr: str) -> Floats:
        return np.array([float(getattr(e, attr)) for e in ests])

    grade = np.nan_to_num(col('grade'), nan=0.0)
    grade = np.clip(grade, -road.max_abs_grade, road.max_abs_grade)
    f_eb = col('engine_brake_force_n')
    balance = energy_balance(config.vehicle, road, col('mass_kg'), col('speed_mps'), grade,
                             col('acceleration_mps2'), f_eb, col('retarder_force_n'),
                             col('air_density_kg_m3'))
    net = np.asarray(balance.net_force_n, dtype=float)
    switch_off = np.array([e.braking is False for e in ests])
    gated = switch_off & (col('service_brake_force_n') == 0.0) if require_switch else \
        np.zeros(len(ests), dtype=bool)
    start = next((k for k, e in enumerate(ests) if e.drum_initialised), len(ests))
    keep = slice(start, None)  # the drum filter starts at its initialisation
    return FitInputs(name, col('timestamp')[keep], col('speed_mps')[keep],
                     col('ambient_c')[keep], f_eb[keep], (net + f_eb)[keep], gated[keep],
                     scale)


def _vehicle_inputs(inputs: FitInputs, ests: Sequence[Estimate], config: Config,
                    altitude: Sequence[tuple[float, float]], rotating_mass_factor: float
                    ) -> VehicleInputs:
    """
    Return calibrate stage 1's force balance of the replay (analysis/calibration_vehicle.py).

    The steps of ``inputs`` (from the drum filter's start); ``inputs.rolling_force_n`` is set
    to the rolling resistance formed (Eq. 3-4) for a fitted rolling factor.
    """
    start = len(ests) - len(inputs.time_s)
    part = ests[start:]

    def col(attr: str) -> Floats:
        return np.array([float(getattr(e, attr)) for e in part])

    road = config.road
    speed = col('speed_mps')
    mass = col('mass_kg')
    grade = np.clip(np.nan_to_num(col('grade'), nan=0.0), -road.max_abs_grade,
                    road.max_abs_grade)
    roll = np.asarray(rolling_force(mass, speed, grade, road), dtype=float) * np.ones(len(part))
    air = np.asarray(air_drag_force(speed, config.vehicle, col('air_density_kg_m3')),
                     dtype=float) * np.ones(len(part))
    free = np.array([e.braking is False and e.service_brake_force_n == 0.0 for e in part],
                    dtype=bool)
    inputs.rolling_force_n = roll
    alt = np.array(altitude, dtype=float).reshape(-1, 2)
    return VehicleInputs(inputs.name, inputs.time_s, speed, mass, inputs.engine_brake_force_n,
                         np.nan_to_num(col('drive_force_n'), nan=0.0),
                         col('retarder_force_n'), roll, air, free, inputs.engine_brake_scale,
                         rotating_mass_factor, (alt[:, 0], alt[:, 1]),
                         np.array([bool(e.engine_brake_measured) for e in part]))
