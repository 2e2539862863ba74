# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The offline pipeline: CAN frames -> measurements -> estimates -> advice, in one process.

The same core objects the ROS nodes wrap, built from the same parameter files, on one code path:
:class:`~brake_monitor.j1939.ingest.J1939Ingest` (what ``can_ingest`` feeds),
the estimator core (what ``estimator`` feeds with the Measurements it converts back from
can_ingest's messages) and the advisor core (what ``advisor`` feeds with the estimates).
Nothing here imports rclpy; the frames may come from any source of
:mod:`brake_monitor.sources` (a bag, a log, a live bus).

``ReplayPipeline(param_files).feed(frame)`` returns the measurements of a frame and the
:class:`Step` s (estimate + advice) they completed; :meth:`ReplayPipeline.run_source` drives a
whole source into a sink (CSV, MCAP, plot: :mod:`brake_monitor.replay.outputs`) and returns a
:class:`ReplaySummary`. Sources are read in columns (:meth:`ReplayPipeline.run_arrays`:
``FrameReader.read_arrays`` -> ``J1939Ingest.feed_arrays``, the same measurements in the
same order as frame by frame; bags decode them straight from storage, other readers pack their
frames); a plain iterable of CanFrames goes frame by frame (:meth:`ReplayPipeline.run`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
import os
import time
from typing import NamedTuple, Optional, Protocol, TYPE_CHECKING, Union

from brake_monitor.frames import CanFrame, FrameArrays
from brake_monitor.j1939.config import J1939Config, NODE as INGEST_NODE
from brake_monitor.j1939.decoder import DecoderStats
from brake_monitor.j1939.identification import VehicleIdentification
from brake_monitor.j1939.ingest import J1939Ingest
from brake_monitor.measurement import DRUM_TEMPERATURE_PREFIX, Measurement
from brake_monitor.settings.files import COMPLETE_GROUPS, load_parameters
from brake_monitor.sources.base import FrameReader
from brake_monitor.sources.stamps import StampFilter, StampStats
from numpy.typing import NDArray

if TYPE_CHECKING:
    from brake_monitor.advice.advisor import Advice, Advisor
    from brake_monitor.estimation.estimator import Estimate, Estimator
    from brake_monitor.settings.model import Config
    import numpy as np

ESTIMATOR_NODE = 'estimator'
ADVISOR_NODE = 'advisor'

#: ``progress(frames done, timestamp of the last frame)``.
Progress = Callable[[int, float], object]
#: A batch of :meth:`ReplayPipeline._consume`: frames so far, last timestamp, measurements,
#: frame_index (None: all of one frame).
_Batch = tuple[int, float, Sequence[Measurement], Optional['NDArray[np.int64]']]


class Step(NamedTuple):
    """One output step: the estimate the estimator core produced and the advice on it."""

    timestamp: float
    estimate: Estimate
    advice: Optional[Advice]  # None without an advisor


@dataclass
class ReplaySummary:
    """What a replay did: counts, time span, speed, and the ingest's statistics."""

    frames: int = 0
    measurements: int = 0
    steps: int = 0
    advice: int = 0
    first_timestamp: Optional[float] = None
    last_timestamp: Optional[float] = None
    wall_s: float = 0.0
    measurement_counts: dict[str, int] = field(default_factory=dict)
    ingest_stats: Optional[DecoderStats] = None
    outputs: dict[str, str] = field(default_factory=dict)  # kind -> path written
    stamps: Optional[StampStats] = None  # the source's stamp checks, None if not checked
    gaps: int = 0  # gaps between speed samples longer than the estimator's input_timeout_s
    gap_s: float = 0.0  # their total length (s)
    implausible: int = 0  # measurements the plausibility table dropped
    speed_measurement: str = ''  # the estimator's step signal (none received: no steps)
    vin: str = ''  # the VIN the bus carried (VI, PGN 65260 / SPN 237), '' if none
    identification: Optional[VehicleIdentification] = None  # the ingest's VI record

    @property
    def duration_s(self) -> float:
        """Return the recording time replayed (first to last frame, s)."""
        if self.first_timestamp is None:
            return 0.0
        # the last timestamp is set whenever the first one is
        return max(0.0, self.last_timestamp - self.first_timestamp)  # type: ignore[operator]

    @property
    def real_time_factor(self) -> float:
        """Return recording time per wall-clock time (how many times faster than real time)."""
        return self.duration_s / self.wall_s if self.wall_s > 0 else float('inf')


class ReplaySink(Protocol):
    """What :meth:`ReplayPipeline.run` feeds: measurements per frame, and the Steps."""

    def measurements(self, measurements: Sequence[Measurement]) -> None:
        """Take the measurements one frame carried."""

    def step(self, step: Step) -> None:
        """Take one Step."""


class ReplayPipeline:
    """
    Frames in, Steps out, through the cores the nodes use.

    ``param_files``: ROS ``--params-file`` YAML files (later win over the package defaults),
    read exactly as the nodes read them: the ``can_ingest`` section configures the J1939 ingest,
    ``estimator`` the estimator, ``advisor`` the advisor, ``/**`` all of them.
    ``estimate=False`` stops after decoding (measurements only).
    """

    def __init__(self, param_files: Iterable[Union[str, os.PathLike[str]]] = (),
                 estimate: bool = True, thermocouples: bool = True) -> None:
        self.param_files = tuple(str(f) for f in param_files)
        # False: estimate blind (drum.use_thermocouples off: no thermocouple updates at all)
        self.use_thermocouples = thermocouples
        # measurements from other topics of the source (thermocouples), merged in time order
        self._extra: list[Measurement] = []
        self._extra_index = 0
        self._drop_can_thermocouples = False
        source = ', '.join(self.param_files) or None
        self.parameters = load_parameters(self.param_files, complete_groups=COMPLETE_GROUPS)
        self.ingest = J1939Ingest(J1939Config.from_params(
            self.parameters.for_node(INGEST_NODE), source=source))
        self.estimator: Optional[Estimator] = None
        self.advisor: Optional[Advisor] = None
        self.config: Optional[Config] = None
        if estimate:
            self._build_cores(source)
        self.frames = 0
        self.first_timestamp: Optional[float] = None
        self.last_timestamp: Optional[float] = None
        self.state_out: Optional[str] = None  # issue 9: drum state written at the end

    def _build_cores(self, source: Optional[str]) -> None:
        """Build the estimator and advisor cores as their nodes do (their own sections)."""
        from brake_monitor.advice.advisor import Advisor
        from brake_monitor.settings.model import config_from_params
        from brake_monitor.estimation.estimator import Estimator
        params = self.parameters.for_node(ESTIMATOR_NODE)
        if not self.use_thermocouples:
            params = {**params, 'drum.use_thermocouples': False}
        self.config = config_from_params(params, source)
        self.estimator = Estimator(self.config, params, source)
        params = self.parameters.for_node(ADVISOR_NODE)
        self.advisor = Advisor(config_from_params(params, source), params, source)

    def feed(self, frame: CanFrame) -> tuple[list[Measurement], Sequence[Step]]:
        """
        Feed one frame; return ``(measurements, steps)`` it produced (often both empty).

        ``measurements``: the Measurements the frame carried (what can_ingest publishes);
        ``steps``: the :class:`Step` s the estimator completed with them. :meth:`run` does the
        same for a whole source, faster.
        """
        ts = frame.timestamp
        if self.first_timestamp is None:
            self.first_timestamp = ts
        self.last_timestamp = ts
        self.frames += 1
        measurements = self.ingest.feed(frame)
        if not measurements or self.estimator is None:
            return measurements, ()
        steps: list[Step] = []
        update = self.estimator.update
        observe = self._observer()
        for m in measurements:
            if observe is not None:
                observe(m)
            for est in update(m):
                steps.append(self._step(est))
        return measurements, steps

    def _observer(self) -> Optional[Callable[[Measurement], None]]:
        """Return the advisor's GNSS input when it has a road profile (look-ahead), else None."""
        adv = self.advisor
        return adv.observe if adv is not None and adv.lookahead is not None else None

    def _step(self, est: Estimate) -> Step:
        advice = self.advisor.advise(est) if self.advisor is not None else None
        return Step(est.timestamp, est, advice)

    def finish(self) -> list[Step]:
        """End of input: close unfinished transport sessions; return the last Steps (if any)."""
        self.ingest.finish()
        if self.estimator is None:
            return []
        steps = [self._step(est) for est in self.estimator.flush()]
        self._finish_state()
        return steps

    # -- issue 9: the drum state file (estimation/drum_state_file.py) ---------------------------
    def use_state_file(self, state_in: Optional[str] = None,
                       state_out: Optional[str] = None) -> None:
        """
        Start the drums from ``state_in`` and write their state to ``state_out`` at the end.

        None: the estimator's ``drum_state.file`` for both (empty: off), a missing file there
        being the first start; a ``state_in`` given is required (InputError if unreadable).
        A state refused at the start (another model or vehicle, future, too old) is said in
        ``estimator.state_messages`` and the prior used.
        """
        est = self.estimator
        if est is None:
            return
        default = est.drum_start.file or None
        if state_in is not None:
            est.load_state(state_in, required=True)
        elif default:
            est.load_state(default, required=False)
        self.state_out = state_out if state_out is not None else default

    def _check_vehicle(self) -> None:
        """Give the estimator the VIN once the bus told it (the state's vehicle check)."""
        if self.estimator is not None:
            self.estimator.note_vehicle(self.ingest.identification.vin)

    def _finish_state(self) -> None:
        """End of input: note the VIN, write the drum state if asked (atomically)."""
        self._check_vehicle()
        if self.state_out and self.estimator is not None:
            self.estimator.save_state(self.state_out)

    @property
    def measurement_counts(self) -> dict[str, int]:
        """Return ``{measurement name: values emitted}`` so far (the ingest's own counters)."""
        return {name: st['emitted'] for name, st in self.ingest.mapper.stats().items()
                if st['emitted']}

    def run(self, frames: Iterable[CanFrame], sink: Optional[ReplaySink] = None,
            progress: Optional[Progress] = None) -> ReplaySummary:
        """
        Replay every frame of ``frames`` (CanFrames) as fast as possible; return a ReplaySummary.

        The same as :meth:`feed` for each frame then :meth:`finish`, in one tight loop.
        ``sink`` (optional) receives ``sink.measurements(list)`` for every frame that carried
        some and ``sink.step(step)`` for every Step; ``progress`` (optional) is called as
        ``progress(frames_done, frame_timestamp)`` every 4096 frames. Errors of the source
        (InputError) propagate unchanged.
        """
        ingest = self.ingest.feed

        def chunks() -> Iterator[_Batch]:
            frame = None
            n = self.frames
            for n, frame in enumerate(frames, self.frames + 1):
                measurements = ingest(frame)
                if self.first_timestamp is None:
                    self.first_timestamp = frame.timestamp
                if measurements:
                    yield n, frame.timestamp, measurements, None
                if progress is not None and not n & 4095:
                    progress(n, frame.timestamp)
            if frame is not None:
                yield n, frame.timestamp, (), None
        return self._consume(chunks(), sink)

    def run_arrays(self, chunks: Iterable[FrameArrays], sink: Optional[ReplaySink] = None,
                   progress: Optional[Progress] = None) -> ReplaySummary:
        """
        Replay columnar frames (an iterable of FrameArrays) as fast as possible.

        The bag hot path: ``BagFrameReader.read_arrays()`` chunks through
        :meth:`J1939Ingest.feed_arrays` (numpy decoding, the same Measurements in the same
        order as frame by frame), then the same estimator and advisor, one measurement at a
        time. Same sink, progress (once per chunk) and summary as :meth:`run`.
        """
        feed_arrays = self.ingest.feed_arrays
        per_frame = sink is not None

        def batches() -> Iterator[_Batch]:
            n = self.frames
            for arrays in chunks:
                k = len(arrays)
                if not k:
                    continue
                n += k
                last = float(arrays.timestamp[-1])
                if self.first_timestamp is None:
                    self.first_timestamp = float(arrays.timestamp[0])
                batch = feed_arrays(arrays)
                measurements = batch.to_list() if len(batch) else ()
                yield n, last, measurements, batch.frame_index if per_frame else None
                if progress is not None:
                    progress(n, last)
        return self._consume(batches(), sink)

    def stamp_filter(self) -> StampFilter:
        """Return a StampFilter of the ``source.*`` stamp settings of ``can_ingest``."""
        p = self.parameters.for_node(INGEST_NODE)
        return StampFilter(p['source.reorder_window_s'], p['source.clock_jump_s'],
                           p['source.clock_confirm_frames'])

    def read_source(self, source: FrameReader) -> Iterator[FrameArrays]:
        """Return the checked, time-ordered chunks of ``source`` (``read_checked_arrays``)."""
        return source.read_checked_arrays(self.stamp_filter())

    def run_source(self, source: FrameReader, sink: Optional[ReplaySink] = None,
                   progress: Optional[Progress] = None) -> ReplaySummary:
        """Replay a FrameReader in columns (:meth:`read_source`); see :meth:`run_arrays`."""
        summary = self.run_arrays(self.read_source(source), sink, progress)
        summary.stamps = source.stamps
        return summary

    def add_measurements(self, measurements: Iterable[Measurement]) -> None:
        """
        Add measurements of other topics (a bag's thermocouples) to the next replay.

        They reach the estimator merged in time order with the decoded frames' measurements
        (not the sinks: they are not what can_ingest publishes); those after the last frame
        before the end.
        """
        self._extra = sorted([*self._extra, *measurements], key=lambda m: m.timestamp)

    def add_thermocouples(self, measurements: Iterable[Measurement]) -> None:
        """
        Add a bag's thermocouple topics (``drum_temperature_c.*``) to the next replay.

        As :meth:`add_measurements`; they replace the drum temperatures of the proprietary
        CAN PGN (the same sensors relayed: never counted twice), when there are any.
        """
        measurements = list(measurements)
        self._drop_can_thermocouples = bool(measurements) or self._drop_can_thermocouples
        self.add_measurements(measurements)

    def _merged(self, measurements: Sequence[Measurement]) -> Iterator[Measurement]:
        """Yield ``measurements`` with the added ones stamped before each, in time order."""
        extra = self._extra
        i = self._extra_index
        n = len(extra)
        drop = DRUM_TEMPERATURE_PREFIX if self._drop_can_thermocouples else None
        for m in measurements:
            if drop is not None and m.name.startswith(drop):
                continue
            while i < n and extra[i].timestamp < m.timestamp:
                yield extra[i]
                i += 1
            self._extra_index = i
            yield m
        self._extra_index = i

    def _consume(self, batches: Iterable[_Batch], sink: Optional[ReplaySink]) -> ReplaySummary:
        """
        Run the estimator and advisor over batches of measurements; return the ReplaySummary.

        A batch is ``(frames so far, last timestamp, measurements, frame_index)``;
        ``frame_index`` (numpy, or None when the measurements are one frame's) splits a batch
        into the frames the measurements came from, for the sink.
        """
        summary = ReplaySummary()
        t0 = time.perf_counter()
        update = self.estimator.update if self.estimator is not None else None
        make_step = self._step
        on_measurements = sink.measurements if sink is not None else None
        on_step = sink.step if sink is not None else None
        observe = self._observer()
        n_meas = n_steps = n_advice = 0
        n, last = self.frames, self.last_timestamp

        def take(step: Step) -> None:
            """Count one Step (and its advice) and hand it to the sink."""
            nonlocal n_steps, n_advice
            n_steps += 1
            n_advice += step.advice is not None
            if on_step is not None:
                on_step(step)
        self._extra_index = 0
        merge = bool(self._extra) and update is not None
        try:
            for n, last, measurements, frame_index in batches:
                if not measurements:
                    continue
                if self.estimator is not None and self.estimator.wants_vin:
                    self._check_vehicle()  # a state waits for the VIN (issue 9)
                n_meas += len(measurements)
                if on_measurements is not None:
                    if frame_index is None:
                        on_measurements(measurements)
                    else:
                        for part in _split_by_frame(measurements, frame_index):
                            on_measurements(part)
                if update is not None:
                    for m in (self._merged(measurements) if merge else measurements):
                        if observe is not None:
                            observe(m)
                        for est in update(m):
                            take(make_step(est))
            self.frames, self.last_timestamp = n, last
            if merge and update is not None:
                for m in self._extra[self._extra_index:]:
                    for est in update(m):
                        take(make_step(est))
            for step in self.finish():
                take(step)
        finally:
            summary.wall_s = time.perf_counter() - t0
            summary.frames = n
            summary.measurements = n_meas
            summary.steps = n_steps
            summary.advice = n_advice
            summary.first_timestamp = self.first_timestamp
            summary.last_timestamp = last
        summary.ingest_stats = self.ingest.stats
        summary.identification = self.ingest.identification
        summary.vin = self.ingest.identification.vin
        summary.measurement_counts = self.measurement_counts
        if self.estimator is not None:
            summary.gaps = int(self.estimator.counters['gaps'])
            summary.gap_s = self.estimator.counters['gap_s']
            summary.implausible = int(self.estimator.counters['implausible'])
            summary.speed_measurement = self.estimator.settings.speed_measurement
        return summary


def _split_by_frame(measurements: Sequence[Measurement],
                    frame_index: NDArray[np.int64]) -> list[Sequence[Measurement]]:
    """Split a batch's measurements into one list per carrying frame (frame order)."""
    import numpy as np
    cuts = (np.flatnonzero(np.diff(frame_index)) + 1).tolist()
    return [measurements[a:b] for a, b in zip([0] + cuts, cuts + [len(measurements)])]


def replay(source: FrameReader, param_files: Iterable[Union[str, os.PathLike[str]]] = (),
           sink: Optional[ReplaySink] = None, progress: Optional[Progress] = None,
           estimate: bool = True) -> ReplaySummary:
    """Build a ReplayPipeline and replay ``source`` (see run_source); return the summary."""
    return ReplayPipeline(param_files, estimate=estimate).run_source(source, sink, progress)
