# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Outputs of an offline replay: CSV table, MCAP bag, PNG plot; reference signals of a bag.

All three are sinks of :meth:`brake_monitor.replay.pipeline.ReplayPipeline.run`
(``measurements(list)`` and ``step(step)``); :class:`Outputs` fans out to the ones requested.

- :class:`CsvOutput`: one row per output step (estimate + advice), SI units in the column
  names (``time_s, distance_m, speed_mps, grade, grade_std, drum_<group>_c,
  drum_<group>_std_c, ..., safe_distance_m, recommended_gear``), then the bag's reference
  signals at the step time (``truth_*`` from the simulator, ``thermocouple_<drum>_c``).
- MCAP: :class:`brake_monitor.ros_messages.mcap_output.McapOutput`, kept beside the nodes because
  it builds and serialises their rclpy messages; this module never imports rclpy.
- :func:`plot_replay`: speed, grade, drum temperatures (estimate +- 2 sigma against truth or
  thermocouples), safe distance and recommended gear against distance travelled (Agg, PNG).
"""

from __future__ import annotations

import bisect
from collections.abc import Iterable, Sequence
import csv
import math
import os
from pathlib import Path
from typing import Any, Optional, Protocol, TYPE_CHECKING, Union
import warnings

from brake_monitor.errors import InputError
from brake_monitor.estimation.mass import mass_source_label
from brake_monitor.measurement import Measurement
from brake_monitor.physics.engine_torque import source_label
from brake_monitor.replay.pipeline import ReplaySink, Step
from brake_monitor.sources.paths import atomic_output, PendingOutput, printable
from brake_monitor.sources.topics import topic_key

if TYPE_CHECKING:
    from brake_monitor.advice.advisor import Advice
    from matplotlib.axes import Axes
    from matplotlib.lines import Line2D
    import numpy as np
    from numpy.typing import NDArray

StrPath = Union[str, 'os.PathLike[str]']
#: One CSV row: column name -> value (float, int, str; None when missing).
Row = dict[str, Any]
#: A reference topic: (topic or prefix, column name, message field, interpolate).
ReferenceTopic = tuple[str, str, str, bool]

#: Reference signals a bag may hold (simulator truth, test-rig thermocouples): topic (a prefix
#: when it ends with ``/``), column name (``{}`` = the rest of the topic), message field,
#: and whether to interpolate between samples (else the last sample is held).
REFERENCE_TOPICS: tuple[ReferenceTopic, ...] = (
    ('test_rig/drum_temperature/', 'thermocouple_{}_c', 'temperature', False),
    ('truth/drum_temperature/', 'truth_drum_{}_c', 'temperature', True),
    ('truth/speed', 'truth_speed_mps', 'data', True),
    ('truth/distance', 'truth_distance_m', 'data', True),
    ('truth/elevation', 'truth_elevation_m', 'data', True),
    ('truth/grade', 'truth_grade', 'data', False),
    ('truth/gear', 'truth_gear', 'data', False),
    ('truth/engine_speed', 'truth_engine_speed_rad_s', 'data', True),
    ('truth/brake_power', 'truth_brake_power_w', 'data', True),
    ('truth/ambient_temperature', 'truth_ambient_c', 'temperature', True),
)
#: A reference sample older than this (s) is not carried into a step (sensor outage).
REFERENCE_MAX_AGE_S = 5.0


# ---------------------------------------------------------------------------------------------
# Reference signals (truth, thermocouples) of a bag
# ---------------------------------------------------------------------------------------------

class Reference:
    """
    Time series of reference signals: ``series[name] = (times, values)``, both sorted lists.

    ``at(name, t)``: linear interpolation between the samples around ``t`` for interpolated
    signals, else the last sample at or before ``t``; None when there is no sample within
    ``max_age_s``.
    """

    def __init__(self, max_age_s: float = REFERENCE_MAX_AGE_S) -> None:
        self.series: dict[str, tuple[list[float], list[float]]] = {}
        self.interpolate: dict[str, bool] = {}
        self.max_age_s = max_age_s
        # name -> index of the last lookup (steps come in time order)
        self._hint: dict[str, int] = {}
        self._names: Optional[list[str]] = None

    def __bool__(self) -> bool:
        """Return True when there is at least one reference signal."""
        return bool(self.series)

    @property
    def names(self) -> list[str]:
        """Return the reference signal names, sorted."""
        if self._names is None:
            self._names = sorted(self.series)
        return self._names

    def _index(self, name: str, times: list[float], t: float) -> int:
        """Return the index of the last sample at or before ``t`` (-1: none)."""
        i = self._hint.get(name, 0)
        n = len(times)
        if 0 <= i < n and times[i] <= t:
            while i + 1 < n and times[i + 1] <= t:  # a step or two forward in time order
                i += 1
        else:
            i = bisect.bisect_right(times, t) - 1
        self._hint[name] = i
        return i

    def at(self, name: str, t: float) -> Optional[float]:
        """Return the value of ``name`` at time ``t`` (None when too old or absent)."""
        times, values = self.series[name]
        i = self._index(name, times, t)
        if i < 0 or t - times[i] > self.max_age_s:
            return None
        if self.interpolate.get(name) and i + 1 < len(times):
            t0, t1 = times[i], times[i + 1]
            if t1 - t0 <= self.max_age_s and t1 > t0:
                w = (t - t0) / (t1 - t0)
                return values[i] + w * (values[i + 1] - values[i])
        return values[i]

    def add(self, name: str, t: float, value: float, interpolate: bool = False) -> None:
        """Append one sample (sorted by :meth:`sort` afterwards)."""
        times, values = self.series.setdefault(name, ([], []))
        times.append(t)
        values.append(value)
        self.interpolate[name] = interpolate
        self._names = None

    def sort(self) -> None:
        """Sort every series by time."""
        for times, values in self.series.values():
            if any(b < a for a, b in zip(times, times[1:])):
                order = sorted(range(len(times)), key=times.__getitem__)
                times[:] = [times[i] for i in order]
                values[:] = [values[i] for i in order]


def reference_name(topic: str, topics: Iterable[ReferenceTopic] = REFERENCE_TOPICS
                   ) -> Optional[tuple[str, str, bool]]:
    """
    Return ``(column name, field, interpolate)`` for a reference topic, or None.

    Names match with or without the leading slash (``/truth/speed`` is ``truth/speed``).
    """
    topic = topic_key(topic)
    for pattern, name, fld, interp in topics:
        pattern = topic_key(pattern)
        if pattern.endswith('/'):
            if topic.startswith(pattern) and len(topic) > len(pattern):
                return name.format(topic[len(pattern):].replace('/', '_')), fld, interp
        elif topic == pattern:
            return name, fld, interp
    return None


def read_reference(bag_path: StrPath,
                   topics: Iterable[ReferenceTopic] = REFERENCE_TOPICS) -> Reference:
    """
    Return the :class:`Reference` signals recorded in the bag at ``bag_path``.

    Reads only the topics of ``topics``; a bag without any gives an empty Reference. Time is
    the header stamp where the message has one, else the bag's log time.
    """
    from rosbags.highlevel import AnyReader
    path = Path(bag_path)
    ref = Reference()
    paths = [path]
    if path.is_dir() and not (path / 'metadata.yaml').exists():
        paths = sorted(p for p in path.iterdir() if p.suffix in ('.mcap', '.db3'))
    try:
        with AnyReader(paths) as reader:
            wanted: dict[int, tuple[str, str, bool]] = {}
            for conn in reader.connections:
                found = reference_name(conn.topic, topics)
                if found is not None:
                    wanted[conn.id] = found
            conns = [c for c in reader.connections if c.id in wanted]
            if not conns:
                return ref
            for conn, t_ns, raw in reader.messages(connections=conns):
                msg = reader.deserialize(raw, conn.msgtype)
                name, fld, interp = wanted[conn.id]
                stamp = getattr(getattr(msg, 'header', None), 'stamp', None)
                t = stamp.sec + stamp.nanosec * 1e-9 if stamp is not None and (
                    stamp.sec or stamp.nanosec) else t_ns * 1e-9
                ref.add(name, t, float(getattr(msg, fld)), interp)
    except Exception as err:  # rosbags / storage errors: reported after the frames' own
        text = str(err).strip().splitlines()
        raise InputError(f'{path}: cannot read reference topics: {type(err).__name__}'
                         f'{": " + text[0] if text else ""}') from None
    ref.sort()
    return ref


#: Topics of a source bag that ``replay --out`` carries into its MCAP as they were recorded
#: (prefixes, with or without the leading slash): test-rig thermocouples and simulator truth.
CARRIED_PREFIXES = ('test_rig/', 'truth/')
#: One message carried over: (topic, message type, log time in ns, CDR bytes).
CarriedMessage = tuple[str, str, int, bytes]


def carried_topics(bag_path: StrPath,
                   prefixes: Sequence[str] = CARRIED_PREFIXES) -> Iterable[CarriedMessage]:
    """
    Yield the messages of the bag's reference topics (``prefixes``), raw, in log-time order.

    What the MCAP of ``replay --out`` copies through unchanged (thermocouples, truth), so a
    viewer shows them beside the estimates. A bag that is not a ROS 2 bag yields nothing;
    an unreadable one raises InputError naming it.
    """
    from rosbags.highlevel import AnyReader
    path = Path(bag_path)
    wanted = tuple(topic_key(p) for p in prefixes)
    paths = [path]
    if path.is_dir() and not (path / 'metadata.yaml').exists():
        paths = sorted(p for p in path.iterdir() if p.suffix in ('.mcap', '.db3'))
    try:
        with AnyReader(paths) as reader:
            conns = [c for c in reader.connections if topic_key(c.topic).startswith(wanted)]
            if not conns:
                return
            for conn, t_ns, raw in reader.messages(connections=conns):
                yield conn.topic, conn.msgtype, t_ns, bytes(raw)
    except InputError:
        raise
    except Exception as err:  # rosbags / storage errors
        text = str(err).strip().splitlines()
        raise InputError(f'{path}: cannot read reference topics: {type(err).__name__}'
                         f'{": " + text[0] if text else ""}') from None


# ---------------------------------------------------------------------------------------------
# Rows
# ---------------------------------------------------------------------------------------------

def advice_row(advice: Optional[Advice]) -> Row:
    """Return the CSV columns of one advice (empty when there is none)."""
    if advice is None:
        return {}
    row = getattr(advice, 'row', None)
    if row is not None:
        return row()
    return {}


#: The columns a replay CSV starts with, in this order (the drum columns follow ``grade_std``).
LEADING_COLUMNS = ('time_s', 'distance_m', 'speed_mps', 'grade', 'grade_std')
ADVICE_COLUMNS = ('safe_distance_m', 'recommended_gear')


def step_row(step: Step, reference: Optional[Reference] = None) -> Row:
    """
    Return the CSV row of one pipeline Step as an ordered dict.

    Order: :data:`LEADING_COLUMNS`, ``drum_<group>_c, drum_<group>_std_c`` per group, safe
    distance and recommended gear, the estimate's other columns, the advice's other columns,
    then the reference signals.
    """
    est = step.estimate.row()
    adv = advice_row(step.advice)
    row: Row = {k: est[k] for k in LEADING_COLUMNS if k in est}
    for g in step.estimate.group_names:
        for k in (f'drum_{g}_c', f'drum_{g}_std_c'):
            if k in est:
                row[k] = est[k]
    row.update((k, adv[k]) for k in ADVICE_COLUMNS if k in adv)
    row.update((k, v) for k, v in est.items() if k not in row)
    row.update(model_columns(step.estimate))
    row.update(drum_start_columns(step.estimate))
    row.update(service_brake_columns(step.estimate))
    row.update((k, v) for k, v in adv.items() if k not in row)
    if reference:
        t = step.timestamp
        for name in reference.names:
            row[name] = reference.at(name, t)
    return row


def drum_start_columns(estimate: Any) -> Row:
    """
    Return the CSV column of the drum filter's start (issue 9): ``drum_initial_state``.

    A label of :data:`~brake_monitor.estimation.drum_state_file.INITIAL_STATES`: ``state``
    (a state file), ``warm_prior``, ``cold_prior`` (``none`` before the filter started).
    """
    code = getattr(estimate, 'drum_initial_state', None)
    if code is None:
        return {}
    from brake_monitor.estimation.drum_state_file import INITIAL_STATES
    return {'drum_initial_state': INITIAL_STATES[int(code)]}


def model_columns(estimate: Any) -> Row:
    """
    Return the CSV columns of issue 9 (engine braking, force-balance grade, mass).

    Engine braking source and std, friction, drive force, the force-balance grade of the last
    window and the mass std and source.

    ``engine_brake_source`` is the label of :data:`~brake_monitor.physics.engine_torque.
    ENGINE_BRAKE_SOURCES` (``table6``, ``eec3+erc1``, ``model+erc1``, ...).
    """
    if not hasattr(estimate, 'engine_brake_source'):
        return {}
    return {'engine_brake_source': source_label(estimate.engine_brake_source),
            'engine_brake_std_n': estimate.engine_brake_std_n,
            'engine_friction_torque_nm': estimate.engine_friction_torque_nm,
            'drive_force_n': estimate.drive_force_n,
            'drive_force_std_n': estimate.drive_force_std_n,
            'grade_force_balance': estimate.grade_force_balance,
            'grade_force_balance_std': estimate.grade_force_balance_std,
            'mass_std_kg': estimate.mass_std_kg,
            'mass_source': mass_source_label(estimate.mass_source)}


def service_brake_columns(estimate: Any) -> Row:
    """
    Return the CSV columns of the service-brake force's source (issue 9, service_brake.py).

    ``service_brake_source``: ``pedal`` (the learned gain x the lagged pedal) or
    ``energy_balance`` (the residual); the gain K0 kappa and its std (N at full pedal above
    the threshold), the lagged above-threshold pedal u~ (empty: no pedal).
    """
    if not hasattr(estimate, 'service_brake_source'):
        return {}
    from brake_monitor.estimation.service_brake import service_source_label
    return {'service_brake_source': service_source_label(estimate.service_brake_source),
            'brake_gain_n': estimate.brake_gain_n,
            'brake_gain_std_n': estimate.brake_gain_std_n,
            'pedal_applied_fraction': estimate.pedal_applied_fraction}


def _format(value: Any) -> str:
    """Return the CSV cell of one value: 9 significant digits, '' when missing (None, NaN)."""
    if value.__class__ is float:
        if value != value:
            return ''
        if value == math.inf or value == -math.inf:
            return 'inf' if value > 0 else '-inf'
        return '%.9g' % value
    if value is None:
        return ''
    if isinstance(value, bool):
        return str(int(value))
    if isinstance(value, float):
        return _format(float(value))
    return str(value)


class OutputSink(ReplaySink, Protocol):
    """A replay output: a :class:`ReplaySink` that can be closed, or discarded on failure."""

    def close(self) -> None:
        """Finish the output."""

    def discard(self) -> None:
        """Delete the output (the replay failed)."""


class CsvOutput:
    """
    Write one CSV row per Step; columns fixed by the first row (SI units in the names).

    ``time_s`` keeps microseconds; other numbers 9 significant digits; a missing value
    (NaN, None) is an empty cell; an unlimited safe distance is ``inf``. The rows go to a
    temporary file beside ``path``, renamed to ``path`` by :meth:`close`
    (:class:`~brake_monitor.sources.paths.PendingOutput`).
    """

    def __init__(self, path: StrPath, reference: Optional[Reference] = None) -> None:
        self.path = Path(path)
        self.reference = reference
        self.rows = 0
        self.columns: Optional[list[str]] = None
        self._file: Any  # the open text file; None once closed
        self._pending = PendingOutput(self.path)
        try:
            self._file = open(self._pending.temp, 'w', newline='')
        except OSError as err:
            raise InputError(f'{printable(self.path)}: cannot write CSV: {err.strerror}') \
                from None
        self._writer = csv.writer(self._file)

    def measurements(self, measurements: Sequence[Measurement]) -> None:
        """Ignore decoded signals (the CSV has one row per output step)."""

    def step(self, step: Step) -> None:
        """Write the row of one Step."""
        row = step_row(step, self.reference)
        if self.columns is None:
            self.columns = list(row)
            self._writer.writerow(self.columns)
        cells = []
        for name in self.columns:
            value = row.get(name)
            if name == 'time_s' and isinstance(value, float):
                cells.append(f'{value:.6f}')
            else:
                cells.append(_format(value))
        self._writer.writerow(cells)
        self.rows += 1

    def close(self) -> None:
        """Finish the file and rename it to ``path`` (no step: a header-less empty file)."""
        if self._file is not None:
            try:
                self._file.close()
            except OSError as err:
                self._file = None
                self._pending.discard()
                raise InputError(f'{printable(self.path)}: cannot write CSV: '
                                 f'{err.strerror}') from None
            self._file = None
            self._pending.commit()

    def discard(self) -> None:
        """Close and delete the file (the replay failed)."""
        if self._file is not None:
            try:
                self._file.close()
            except OSError:
                pass
            self._file = None
        self._pending.discard()


# ---------------------------------------------------------------------------------------------
# Plot
# ---------------------------------------------------------------------------------------------

class StepRecorder:
    """Keep every Step's row (for the plot and the summary); ``rows`` is a list of dicts."""

    def __init__(self, reference: Optional[Reference] = None) -> None:
        self.reference = reference
        self.rows: list[Row] = []

    def measurements(self, measurements: Sequence[Measurement]) -> None:
        """Ignore decoded signals."""

    def step(self, step: Step) -> None:
        """Keep the row of one Step."""
        self.rows.append(step_row(step, self.reference))

    def close(self) -> None:
        """Nothing to close."""

    def discard(self) -> None:
        """Forget the rows."""
        self.rows = []


#: Steps drawn at most per line of the plot (longer replays are thinned evenly).
MAX_PLOT_POINTS = 6000


def _column(rows: Sequence[Row], name: str) -> list[float]:
    return [math.nan if r.get(name) is None else float(r[name]) for r in rows]


def thermocouples_of(group: str, names: Iterable[str]) -> list[str]:
    """Return the thermocouple columns of drum group ``group`` (``thermocouple_<drum>_c``)."""
    out = []
    for n in names:
        if not (n.startswith('thermocouple_') and n.endswith('_c')):
            continue
        drum = n[len('thermocouple_'):-2]
        if drum == group or (drum.startswith(group) and not drum[len(group)].isalpha()):
            out.append(n)
    return out


def _robust_limits(lo: NDArray[np.float64], hi: NDArray[np.float64],
                   pad: float = 0.1) -> Optional[tuple[float, float]]:
    """Return y limits covering the 1st..99th percentile of a band (ignores start-up spread)."""
    import numpy as np
    both = np.concatenate([lo[np.isfinite(lo)], hi[np.isfinite(hi)]])
    if both.size == 0:
        return None
    a, b = np.percentile(both, [1.0, 99.0])
    span = max(b - a, 1e-6)
    return a - pad * span, b + pad * span


def plot_replay(rows: list[Row], path: StrPath, groups: Sequence[str],
                title: Optional[str] = None, fade_temperature_c: Optional[float] = None,
                unlimited_m: float = 100000.0) -> Path:
    """
    Write the replay plot (PNG) of ``rows`` (Step rows) to ``path``; return ``path``.

    Panels against distance travelled (km): speed (km/h, with the truth); grade (%) with its
    +- 2 sigma band and the truth; each drum group's temperature with its +- 2 sigma band, the
    group's true mean temperature and its thermocouples' mean; safe distance (km) with
    recommended and engaged gear and the gear advice; the maximum safe speed and GSRS's
    weight-specific speed on the speed panel. An unlimited safe distance (the drums never
    reach the fade temperature) is drawn at ``unlimited_m``.
    """
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    import numpy as np

    path = Path(path)
    if not rows:
        raise InputError(f'{printable(path)}: nothing to plot (the replay produced no output '
                         'step)')
    rows = _thinned(rows, MAX_PLOT_POINTS)
    names = list(rows[0])
    x = np.array(_column(rows, 'distance_m')) / 1000.0
    colours = plt.rcParams['axes.prop_cycle'].by_key()['color']
    has_advice = 'safe_distance_m' in names or 'recommended_gear' in names
    n_panels = 4 if has_advice else 3
    fig, axes = plt.subplots(n_panels, 1, sharex=True, figsize=(11, 2.4 * n_panels + 1),
                             constrained_layout=True)
    _speed_panel(axes[0], x, rows, names)
    _grade_panel(axes[1], x, rows, names)
    _drum_panel(axes[2], x, rows, names, groups, colours, fade_temperature_c)
    if has_advice:
        _advice_panel(axes[3], x, rows, names, colours, unlimited_m)
    for ax in axes[:3]:
        ax.legend(loc='best', fontsize=7, ncol=2)
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel('distance travelled (km)')
    if title:
        fig.suptitle(title, fontsize=10)
    try:
        save_figure(fig, path, dpi=100)
    finally:
        plt.close(fig)
    return path


def save_figure(fig: Any, path: StrPath, dpi: int) -> None:
    """
    Save matplotlib figure ``fig`` to ``path`` whole or not at all (InputError on failure).

    Written under a temporary name and renamed (``atomic_output``); the format follows
    ``path`` as ``savefig`` chooses it (no suffix: PNG, ``.png`` added).
    """
    import matplotlib
    path = Path(path)
    fmt = path.suffix[1:].lower() or matplotlib.rcParams['savefig.format']
    if not path.suffix:
        path = path.with_name(f'{path.name}.{fmt}')
    try:
        with atomic_output(path) as temp:
            fig.savefig(temp, dpi=dpi, format=fmt)
    except OSError as err:
        raise InputError(f'{printable(path)}: cannot write plot: {err.strerror}') from None
    except ValueError as err:  # a suffix that is no image format matplotlib writes
        raise InputError(f'{printable(path)}: cannot write plot: {err}') from None


def _thinned(rows: list[Row], most: int) -> list[Row]:
    """Return every k-th row (and the last) so that about ``most`` rows remain."""
    if len(rows) <= most:  # an hour at 10 Hz: every k-th step is plenty on paper
        return rows
    k = -(-len(rows) // most)
    return rows[::k] + ([rows[-1]] if (len(rows) - 1) % k else [])


def _speed_panel(ax: Axes, x: NDArray[np.float64], rows: Sequence[Row],
                 names: Sequence[str]) -> None:
    """Draw speed (km/h) from CCVS1 and the truth."""
    import numpy as np
    ax.plot(x, np.array(_column(rows, 'speed_mps')) * 3.6, lw=1.0, label='speed (CCVS1)')
    if 'truth_speed_mps' in names:
        ax.plot(x, np.array(_column(rows, 'truth_speed_mps')) * 3.6, lw=0.8, ls='--',
                color='k', label='truth')
    _max_speed_lines(ax, x, rows, names)
    ax.set_ylabel('speed (km/h)')


def _max_speed_lines(ax: Axes, x: NDArray[np.float64], rows: Sequence[Row],
                     names: Sequence[str]) -> None:
    """Draw the advisor's maximum safe speed (km/h) and GSRS's weight-specific speed."""
    import numpy as np
    if 'max_safe_speed_mps' in names:
        ax.step(x, np.array(_column(rows, 'max_safe_speed_mps')) * 3.6, where='post', lw=0.8,
                color='tab:red', label='maximum safe speed (+2 sigma)')
    if 'max_safe_speed_horizon_mps' in names:  # a road profile loaded: the current-grade one
        ax.step(x, np.array(_column(rows, 'max_safe_speed_horizon_mps')) * 3.6, where='post',
                lw=0.8, ls='--', color='tab:red', alpha=0.5,
                label='maximum safe speed, current grade held')
    if 'gsrs_safe_speed_mps' in names:
        ax.step(x, np.array(_column(rows, 'gsrs_safe_speed_mps')) * 3.6, where='post', lw=0.8,
                ls=':', color='tab:purple', label='GSRS weight-specific speed')


def _grade_panel(ax: Axes, x: NDArray[np.float64], rows: Sequence[Row],
                 names: Sequence[str]) -> None:
    """Draw the grade estimate (%) with its +- 2 sigma band and the truth."""
    import numpy as np
    g = np.array(_column(rows, 'grade')) * 100.0
    gs = np.array(_column(rows, 'grade_std')) * 100.0
    ax.fill_between(x, g - 2 * gs, g + 2 * gs, alpha=0.25, lw=0, label='+- 2 sigma')
    ax.plot(x, g, lw=1.0, label='grade estimate')
    limits = _robust_limits(g - 2 * gs, g + 2 * gs)
    if 'truth_grade' in names:
        truth = np.array(_column(rows, 'truth_grade')) * 100.0
        ax.plot(x, truth, lw=0.8, ls='--', color='k', label='truth')
        limits = _robust_limits(np.minimum(g - 2 * gs, truth), np.maximum(g + 2 * gs, truth))
    if limits is not None:
        ax.set_ylim(*limits)
    ax.set_ylabel('grade (%)')


def _drum_panel(ax: Axes, x: NDArray[np.float64], rows: Sequence[Row], names: Sequence[str],
                groups: Sequence[str], colours: Sequence[str],
                fade_temperature_c: Optional[float]) -> None:
    """Draw each drum group: estimate +- 2 sigma, true mean, thermocouple mean; fade limit."""
    import numpy as np
    for i, group in enumerate(groups):
        c = colours[i % len(colours)]
        t = np.array(_column(rows, f'drum_{group}_c'))
        sd = np.array(_column(rows, f'drum_{group}_std_c'))
        ax.fill_between(x, t - 2 * sd, t + 2 * sd, color=c, alpha=0.2, lw=0)
        ax.plot(x, t, color=c, lw=1.3, label=f'{group}: estimate +- 2 sigma')
        if f'truth_drum_{group}_c' in names:
            ax.plot(x, _column(rows, f'truth_drum_{group}_c'), color=c, lw=0.8, ls='--',
                    label=f'{group}: truth (mean)')
        tcs = thermocouples_of(group, names)
        if tcs:
            with warnings.catch_warnings():  # all thermocouples of a group out: NaN
                warnings.simplefilter('ignore', RuntimeWarning)
                mean = np.nanmean(np.array([_column(rows, n) for n in tcs]), axis=0)
            ax.plot(x, mean, color=c, lw=0.8, ls=':',
                    label=f'{group}: thermocouples (mean of {len(tcs)})')
    if fade_temperature_c is not None:
        ax.axhline(fade_temperature_c, color='r', lw=0.8, ls='-.', label='fade limit')
    ax.set_ylabel('drum temperature (deg C)')


def _advice_panel(ax: Axes, x: NDArray[np.float64], rows: Sequence[Row], names: Sequence[str],
                  colours: Sequence[str], unlimited_m: float) -> None:
    """Draw the safe distance (km, log scale) and, on a twin axis, recommended and engaged gear."""
    lines = _safe_distance_lines(ax, x, rows, names, colours[0], unlimited_m)
    lines += _gear_lines(ax.twinx(), x, rows, names, colours)
    # Line2D.get_label() is typed object; these labels are the str given to plot()
    ax.legend(lines, [ln.get_label() for ln in lines], loc='best',  # type: ignore[call-overload]
              fontsize=8)


def _safe_distance_lines(ax: Axes, x: NDArray[np.float64], rows: Sequence[Row],
                         names: Sequence[str], colour: str, unlimited_m: float) -> list[Line2D]:
    """Draw the safe distance and its conservative variant (capped at ``unlimited_m``)."""
    import numpy as np
    if 'safe_distance_m' not in names:
        return []
    safe = np.minimum(np.array(_column(rows, 'safe_distance_m')), unlimited_m)
    lines = ax.plot(x, safe / 1000.0, lw=1.0, color=colour,
                    label=f'safe distance (unlimited at {unlimited_m / 1000:g} km)')
    if 'safe_distance_conservative_m' in names:
        cons = np.minimum(np.array(_column(rows, 'safe_distance_conservative_m')),
                          unlimited_m)
        lines += ax.plot(x, cons / 1000.0, lw=0.8, ls='--', color=colour,
                         label='conservative (+2 sigma)')
    ax.set_ylabel('safe distance (km)')
    ax.set_yscale('log')
    ax.set_ylim(0.05, unlimited_m / 1000.0 * 1.5)
    return lines


def _gear_lines(ax: Axes, x: NDArray[np.float64], rows: Sequence[Row], names: Sequence[str],
                colours: Sequence[str]) -> list[Line2D]:
    """Draw the recommended and the engaged gear as steps (integer axis)."""
    import matplotlib.ticker
    lines: list[Line2D] = []
    if 'recommended_gear' in names:
        lines += ax.step(x, _column(rows, 'recommended_gear'), where='post', lw=1.0,
                         color=colours[1], label='recommended gear')
    if 'gear' in names:
        lines += ax.step(x, _column(rows, 'gear'), where='post', lw=0.8, ls='--',
                         color=colours[2], label='engaged gear')
    if 'gear_advice' in names:
        advice = [(xi, g) for xi, g in zip(x.tolist(), _column(rows, 'gear_advice')) if g > 0]
        if advice:
            lines += ax.plot([a[0] for a in advice], [a[1] for a in advice], ls='none',
                             marker='v', ms=3, color='tab:red', label='gear advice (shift to)')
    ax.set_ylabel('gear')
    ax.yaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    gears = [v for n in ('recommended_gear', 'gear') if n in names
             for v in _column(rows, n) if v > 0]
    if gears:
        ax.set_ylim(min(gears) - 1.5, max(gears) + 1.5)
    return lines


# ---------------------------------------------------------------------------------------------
# Fan-out
# ---------------------------------------------------------------------------------------------

class Outputs:
    """Send the pipeline's output to several sinks; ``close()`` closes them all."""

    def __init__(self, sinks: Iterable[Optional[OutputSink]]) -> None:
        self.sinks = [s for s in sinks if s is not None]
        self._measurement_sinks = [s.measurements for s in self.sinks
                                   if not isinstance(s, (CsvOutput, StepRecorder))]

    def measurements(self, measurements: Sequence[Measurement]) -> None:
        """Pass one frame's measurements on."""
        for f in self._measurement_sinks:
            f(measurements)

    def step(self, step: Step) -> None:
        """Pass one Step on."""
        for s in self.sinks:
            s.step(step)

    def discard(self) -> None:
        """Delete every sink's output (the replay failed); never raises."""
        for s in self.sinks:
            try:
                s.discard()
            except Exception:  # noqa: BLE001 - best effort, the replay's error matters
                pass

    def close(self) -> None:
        """Close every sink, even if one fails; re-raise the first failure."""
        first: Optional[Exception] = None
        for s in self.sinks:
            try:
                s.close()
            except Exception as err:  # noqa: BLE001 - re-raised below
                first = first or err
        if first is not None:
            raise first
