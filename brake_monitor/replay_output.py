# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Outputs of an offline replay: CSV table, MCAP bag, PNG plot; reference signals of a bag.

All three are sinks of :meth:`brake_monitor.pipeline.ReplayPipeline.run` (``measurements(list)``
and ``step(step)``); :class:`Outputs` fans out to the ones requested.

- :class:`CsvOutput`: one row per output step (estimate + advice), SI units in the column
  names (``time_s, distance_m, speed_mps, grade, grade_std, drum_<group>_c,
  drum_<group>_std_c, ..., safe_distance_m, recommended_gear``), then the bag's reference
  signals held at the step time (``ref_<name>``: simulator truth, test-rig thermocouples).
- :class:`McapOutput`: the decoded signals as the standard messages ``can_ingest`` publishes
  (same topics, :mod:`brake_monitor.nodes.conversions`), every estimate and every advice as the
  ``estimator`` and ``advisor`` nodes publish them; log time = header stamp = measurement time.
  Written with rosbags; readable by Foxglove, PlotJuggler and ``ros2 bag``.
- :func:`plot_replay`: speed, grade, drum temperatures (estimate +- 2 sigma against truth or
  thermocouples), safe distance and recommended gear against distance travelled (Agg, PNG).

Messages are built with rclpy's message classes (the nodes' own conversions) and serialised
with ``rclpy.serialization``; rclpy is imported only when an MCAP is written.
"""

import bisect
import csv
import math
from pathlib import Path
import shutil

from brake_monitor.errors import InputError

#: Where a bag keeps reference signals: (topic prefix, reference name prefix, message field).
REFERENCE_TOPICS = (
    ('test_rig/drum_temperature/', 'thermocouple_', 'temperature'),
)
#: A reference sample older than this (s) is not held into a step (sensor outage).
REFERENCE_MAX_AGE_S = 5.0


# ---------------------------------------------------------------------------------------------
# Reference signals (truth, thermocouples) of a bag
# ---------------------------------------------------------------------------------------------

class Reference:
    """
    Time series of reference signals: ``series[name] = (times, values)``, both sorted lists.

    ``at(name, t)`` holds the last sample at or before ``t`` (None when there is none, or it is
    older than ``max_age_s``).
    """

    def __init__(self, series=None, max_age_s=REFERENCE_MAX_AGE_S):
        self.series = dict(series or {})
        self.max_age_s = max_age_s

    def __bool__(self):
        """Return True when there is at least one reference signal."""
        return bool(self.series)

    @property
    def names(self):
        """Return the reference signal names, sorted."""
        return sorted(self.series)

    def at(self, name, t):
        """Return the value of ``name`` held at time ``t`` (None when too old or absent)."""
        times, values = self.series[name]
        i = bisect.bisect_right(times, t) - 1
        if i < 0 or t - times[i] > self.max_age_s:
            return None
        return values[i]

    def add(self, name, t, value):
        """Append one sample (times must not decrease)."""
        times, values = self.series.setdefault(name, ([], []))
        times.append(t)
        values.append(value)


def _field(msg, path):
    for part in path.split('.'):
        msg = getattr(msg, part)
    return float(msg)


def read_reference(bag_path, topics=REFERENCE_TOPICS):
    """
    Return the :class:`Reference` signals recorded in the bag at ``bag_path``.

    Reads only the topics matching ``topics`` (prefix, name prefix, field); a bag without any
    gives an empty Reference. Time is the header stamp (else the log time).
    """
    from rosbags.highlevel import AnyReader
    path = Path(bag_path)
    ref = Reference()
    paths = [path]
    if path.is_dir() and not (path / 'metadata.yaml').exists():
        paths = sorted(p for p in path.iterdir() if p.suffix in ('.mcap', '.db3'))
    try:
        with AnyReader(paths) as reader:
            wanted = {}
            for conn in reader.connections:
                for prefix, name_prefix, fld in topics:
                    if conn.topic.startswith(prefix):
                        wanted[conn.id] = (name_prefix + conn.topic[len(prefix):]
                                           .replace('/', '_'), fld)
            conns = [c for c in reader.connections if c.id in wanted]
            if not conns:
                return ref
            for conn, t_ns, raw in reader.messages(connections=conns):
                msg = reader.deserialize(raw, conn.msgtype)
                name, fld = wanted[conn.id]
                stamp = getattr(getattr(msg, 'header', None), 'stamp', None)
                t = stamp.sec + stamp.nanosec * 1e-9 if stamp is not None and (
                    stamp.sec or stamp.nanosec) else t_ns * 1e-9
                ref.add(name, t, _field(msg, fld))
    except Exception as err:  # rosbags / storage errors: the frames were readable already
        raise InputError(f'{path}: cannot read reference topics: '
                         f'{type(err).__name__}: {str(err).splitlines()[0] if str(err) else ""}'
                         ) from None
    for times, values in ref.series.values():
        order = sorted(range(len(times)), key=times.__getitem__)
        times[:] = [times[i] for i in order]
        values[:] = [values[i] for i in order]
    return ref


# ---------------------------------------------------------------------------------------------
# Rows
# ---------------------------------------------------------------------------------------------

def advice_row(advice):
    """Return the CSV columns of one advice (empty when there is none)."""
    if advice is None:
        return {}
    row = getattr(advice, 'row', None)
    if row is not None:
        return row()
    return {}


def step_row(step, reference=None):
    """Return the CSV row of one pipeline Step: estimate, advice, then reference columns."""
    row = step.estimate.row()
    row.update(advice_row(step.advice))
    if reference:
        t = step.timestamp
        for name in reference.names:
            row['ref_' + name] = reference.at(name, t)
    return row


def _format(value):
    if value is None:
        return ''
    if isinstance(value, bool):
        return str(int(value))
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return ''
        return repr(value) if value == int(value) and abs(value) < 1e15 else f'{value:.9g}'
    return str(value)


class CsvOutput:
    """
    Write one CSV row per Step; columns fixed by the first row (SI units in the names).

    ``time_s`` keeps microseconds; other numbers 9 significant digits; a missing value
    (NaN, None) is an empty cell.
    """

    def __init__(self, path, reference=None):
        self.path = Path(path)
        self.reference = reference
        self.rows = 0
        self.columns = None
        try:
            self._file = open(self.path, 'w', newline='')
        except OSError as err:
            raise InputError(f'{self.path}: cannot write CSV: {err.strerror}') from None
        self._writer = csv.writer(self._file)

    def measurements(self, measurements):
        """Ignore decoded signals (the CSV has one row per output step)."""

    def step(self, step):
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

    def close(self):
        """Close the file (a replay without any step leaves a header-less empty file)."""
        if self._file is not None:
            self._file.close()
            self._file = None


# ---------------------------------------------------------------------------------------------
# MCAP
# ---------------------------------------------------------------------------------------------

class McapOutput:
    """
    Write decoded signals, estimates and advice to an MCAP file via rosbags.

    ``path`` ending in ``.mcap`` gives one MCAP file (a bag directory is written beside it and
    its storage file moved into place); any other path gives a ROS 2 bag directory (MCAP
    storage, with metadata.yaml). ``ingest_params``/``estimator_params``/``advisor_params``
    are the nodes' flat parameter dicts (frame ids, reference torques).
    """

    def __init__(self, path, ingest_params=None, drum_names=(), estimate_messages=None,
                 advice_messages=None):
        from rclpy.serialization import serialize_message
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.typesys import get_typestore, Stores

        from brake_monitor.nodes import conversions

        self.path = Path(path)
        self.single_file = self.path.suffix == '.mcap'
        self._bag_dir = (self.path.with_name(self.path.name + '.partial')
                         if self.single_file else self.path)
        for target in {self.path, self._bag_dir}:
            if target.exists():
                raise InputError(f'{target}: exists already; an output bag is never '
                                 'overwritten')
        p = ingest_params or {}
        self._serialize = serialize_message
        self._conversions = conversions
        self.builder = conversions.MessageBuilder(
            p.get('frame_id', 'base_link'), p.get('fix_frame_id', 'gnss'),
            p.get('engine_reference_torque_nm') or None,
            p.get('retarder_reference_torque_nm') or None)
        self._estimate_messages = estimate_messages
        self._advice_messages = advice_messages
        self._typestore = get_typestore(Stores.ROS2_JAZZY)
        self._writer = Writer(self._bag_dir, version=9, storage_plugin=StoragePlugin.MCAP)
        try:
            self._writer.open()
        except Exception as err:  # rosbags WriterError, OSError
            raise InputError(f'{self.path}: cannot write MCAP: {err}') from None
        self._connections = {}
        self.messages = 0
        self.topics = {}

    def _connection(self, topic, msg):
        conn = self._connections.get(topic)
        if conn is None:
            module = type(msg).__module__.split('.')[0]
            msgtype = f'{module}/msg/{type(msg).__name__}'
            conn = self._writer.add_connection(topic, msgtype, typestore=self._typestore)
            self._connections[topic] = conn
            self.topics[topic] = msgtype
        return conn

    def write(self, topic, msg, timestamp):
        """Write one rclpy message on ``topic`` at ``timestamp`` (s)."""
        self._writer.write(self._connection(topic, msg), int(round(timestamp * 1e9)),
                           self._serialize(msg))
        self.messages += 1

    def measurements(self, measurements):
        """Write the messages can_ingest would publish for one frame's measurements."""
        stamp = measurements[0].timestamp
        for topic, msg in self.builder.build(measurements):
            self.write(topic, msg, stamp)

    def step(self, step):
        """Write the estimator's and the advisor's messages of one Step."""
        if self._estimate_messages is not None:
            for topic, msg in self._estimate_messages(step.estimate):
                self.write(topic, msg, step.timestamp)
        if self._advice_messages is not None and step.advice is not None:
            for topic, msg in self._advice_messages(step.advice):
                self.write(topic, msg, step.timestamp)

    def close(self):
        """Finish the bag; move the storage file to ``path`` for a single-file output."""
        if self._writer is None:
            return
        self._writer.close()
        self._writer = None
        if self.single_file:
            inner = self._bag_dir / f'{self._bag_dir.name}.mcap'
            shutil.move(str(inner), str(self.path))
            shutil.rmtree(self._bag_dir)


# ---------------------------------------------------------------------------------------------
# Plot
# ---------------------------------------------------------------------------------------------

class StepRecorder:
    """Keep every Step's row (for the plot and the summary); ``rows`` is a list of dicts."""

    def __init__(self, reference=None):
        self.reference = reference
        self.rows = []

    def measurements(self, measurements):
        """Ignore decoded signals."""

    def step(self, step):
        """Keep the row of one Step."""
        self.rows.append(step_row(step, self.reference))

    def close(self):
        """Nothing to close."""


def _column(rows, name):
    return [math.nan if r.get(name) is None else float(r[name]) for r in rows]


def plot_replay(rows, path, groups, title=None, fade_temperature_c=None):
    """
    Write the replay plot (PNG) of ``rows`` (Step rows) to ``path``.

    Panels against distance travelled (km): speed (km/h); grade (%) +- 2 sigma; drum
    temperature of each group +- 2 sigma with the truth or thermocouples of that group; safe
    distance (km) and recommended vs engaged gear.
    """
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    import numpy as np

    path = Path(path)
    if not rows:
        raise InputError(f'{path}: nothing to plot (the replay produced no output step)')
    x = np.array(_column(rows, 'distance_m')) / 1000.0
    colours = plt.rcParams['axes.prop_cycle'].by_key()['color']
    has_advice = 'safe_distance_m' in rows[0] or 'recommended_gear' in rows[0]
    n_panels = 4 if has_advice else 3
    fig, axes = plt.subplots(n_panels, 1, sharex=True, figsize=(11, 2.6 * n_panels + 1),
                             constrained_layout=True)
    ax = axes[0]
    ax.plot(x, np.array(_column(rows, 'speed_mps')) * 3.6, lw=1.0, label='speed')
    ref_speed = [k for k in rows[0] if k.startswith('ref_') and 'speed' in k]
    for k in ref_speed:
        ax.plot(x, np.array(_column(rows, k)) * 3.6, lw=0.8, ls='--', label=k[4:])
    ax.set_ylabel('speed (km/h)')
    ax.legend(loc='best', fontsize=8)
    ax.grid(alpha=0.3)

    ax = axes[1]
    g = np.array(_column(rows, 'grade')) * 100.0
    gs = np.array(_column(rows, 'grade_std')) * 100.0
    ax.fill_between(x, g - 2 * gs, g + 2 * gs, alpha=0.25, lw=0, label='estimate +- 2 sigma')
    ax.plot(x, g, lw=1.0, label='grade estimate')
    for k in [k for k in rows[0] if k.startswith('ref_') and k.endswith('grade')]:
        ax.plot(x, np.array(_column(rows, k)) * 100.0, lw=0.8, ls='--', color='k',
                label=k[4:])
    ax.set_ylabel('grade (%)')
    ax.legend(loc='best', fontsize=8)
    ax.grid(alpha=0.3)

    ax = axes[2]
    for i, group in enumerate(groups):
        c = colours[i % len(colours)]
        t = np.array(_column(rows, f'drum_{group}_c'))
        s = np.array(_column(rows, f'drum_{group}_std_c'))
        ax.fill_between(x, t - 2 * s, t + 2 * s, color=c, alpha=0.2, lw=0)
        ax.plot(x, t, color=c, lw=1.2, label=f'{group} estimate +- 2 sigma')
        refs = [k for k in rows[0] if k.startswith('ref_') and group in k
                and k.endswith('_c')]
        for j, k in enumerate(refs):
            ax.plot(x, _column(rows, k), color=c, lw=0.7, ls=('--', ':', '-.')[j % 3],
                    label=k[4:] if j < 3 else None)
    if fade_temperature_c is not None:
        ax.axhline(fade_temperature_c, color='r', lw=0.8, ls=':', label='fade limit')
    ax.set_ylabel('drum temperature (deg C)')
    ax.legend(loc='best', fontsize=7, ncol=2)
    ax.grid(alpha=0.3)

    if has_advice:
        ax = axes[3]
        if 'safe_distance_m' in rows[0]:
            ax.plot(x, np.array(_column(rows, 'safe_distance_m')) / 1000.0, lw=1.0,
                    color=colours[0], label='safe distance')
            ax.set_ylabel('safe distance (km)')
        ax.grid(alpha=0.3)
        ax2 = ax.twinx()
        if 'recommended_gear' in rows[0]:
            ax2.step(x, _column(rows, 'recommended_gear'), where='post', lw=1.0,
                     color=colours[1], label='recommended gear')
        if 'gear' in rows[0]:
            ax2.step(x, _column(rows, 'gear'), where='post', lw=0.8, ls='--',
                     color=colours[2], label='engaged gear')
        ax2.set_ylabel('gear')
        lines = ax.get_legend_handles_labels()
        lines2 = ax2.get_legend_handles_labels()
        ax.legend(lines[0] + lines2[0], lines[1] + lines2[1], loc='best', fontsize=8)
    axes[-1].set_xlabel('distance travelled (km)')
    if title:
        fig.suptitle(title, fontsize=10)
    try:
        fig.savefig(path, dpi=110)
    except OSError as err:
        raise InputError(f'{path}: cannot write plot: {err.strerror}') from None
    finally:
        plt.close(fig)
    return path


# ---------------------------------------------------------------------------------------------
# Fan-out
# ---------------------------------------------------------------------------------------------

class Outputs:
    """Send the pipeline's output to several sinks; ``close()`` closes them all."""

    def __init__(self, sinks):
        self.sinks = [s for s in sinks if s is not None]
        self._measurement_sinks = [s.measurements for s in self.sinks
                                   if not isinstance(s, (CsvOutput, StepRecorder))]

    def measurements(self, measurements):
        """Pass one frame's measurements on."""
        for f in self._measurement_sinks:
            f(measurements)

    def step(self, step):
        """Pass one Step on."""
        for s in self.sinks:
            s.step(step)

    def close(self):
        """Close every sink, even if one fails; re-raise the first failure."""
        first = None
        for s in self.sinks:
            try:
                s.close()
            except Exception as err:  # noqa: BLE001 - re-raised below
                first = first or err
        if first is not None:
            raise first
