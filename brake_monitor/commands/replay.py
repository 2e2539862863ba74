# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
``brake-monitor replay BAG``: run a recording through the whole pipeline offline, fast.

Frames -> J1939 ingest -> estimator -> advisor, the same core objects the nodes use
(:mod:`brake_monitor.replay.pipeline`), as fast as the machine allows. ``--csv`` writes one row per
output step, ``--out`` an MCAP with the decoded signals, estimates and advice (the nodes'
topics and messages), ``--plot`` a PNG against distance travelled. A progress bar (stderr)
appears on long replays when stderr is a terminal; a summary is printed at the end.
"""

import itertools
import math
import sys

HELP = 'Replay a bag or CAN log through ingest, estimator and advisor (CSV, MCAP, plot).'


def add_arguments(parser):
    """Add the replay options."""
    parser.add_argument('bag', metavar='BAG',
                        help='ROS 2 bag of can_msgs/msg/Frame (directory, .mcap, .db3) or a '
                             'CAN log file')
    parser.add_argument('--params', '--params-file', action='append', default=[], metavar='FILE',
                        help='ROS parameter file (vehicle, drums, node settings); repeatable, '
                             'later files win over the package defaults')
    parser.add_argument('--csv', metavar='OUT', help='write one row per output step to OUT')
    parser.add_argument('--out', metavar='OUT.mcap',
                        help='write decoded signals, estimates and advice to an MCAP file '
                             '(a path without .mcap gives a ROS 2 bag directory)')
    parser.add_argument('--plot', metavar='OUT.png', help='write the replay plot (PNG)')
    parser.add_argument('--topic',
                        help='can_msgs/msg/Frame topic of the bag, with or without the leading '
                             '/ (default: source.bag_topic of --params, from_can_bus)')
    parser.add_argument('--progress', choices=('auto', 'always', 'never'), default='auto',
                        help='progress bar on stderr: auto = on a terminal, for replays '
                             'longer than a second (default)')
    add_thermocouple_argument(parser)
    parser.add_argument('--quiet', '-q', action='store_true', help='no summary')
    add_state_arguments(parser)


def add_state_arguments(parser):
    """Add --state-in / --state-out (issue 9: drum state that survives restarts)."""
    parser.add_argument('--state-in', metavar='FILE',
                        help='start the drums from this state file (written by --state-out or '
                             'the estimator node), propagated over the time since its stamp; '
                             'default: drum_state.file of --params (empty: the prior)')
    parser.add_argument('--state-out', metavar='FILE',
                        help='write the drum state at the end to this file (atomically); '
                             'default: drum_state.file of --params (empty: none)')


def add_thermocouple_argument(parser):
    """Add ``--no-thermocouples`` (replay and run)."""
    parser.add_argument('--no-thermocouples', dest='thermocouples', action='store_false',
                        help="estimate blind: no drum thermocouple updates (the bag's "
                             'thermocouple topics stay the accuracy reference)')


class _Progress:
    """tqdm bar over frames, shown only when it will be useful."""

    def __init__(self, total, mode):
        self.bar = None
        if mode == 'never' or (mode == 'auto' and not sys.stderr.isatty()):
            return
        from tqdm import tqdm
        self.bar = tqdm(total=total, unit='frame', unit_scale=True, file=sys.stderr,
                        delay=0.0 if mode == 'always' else 1.0, leave=False,
                        dynamic_ncols=True, mininterval=0.25)
        self._done = 0

    def __call__(self, frames, timestamp):
        """Advance the bar to ``frames``."""
        self.bar.update(frames - self._done)
        self._done = frames

    @property
    def callback(self):
        """Return self as the pipeline's progress hook (None when there is no bar)."""
        return self if self.bar is not None else None

    def close(self):
        """Remove the bar."""
        if self.bar is not None:
            self.bar.close()


def replay_to_outputs(bag, params=(), csv_path=None, out_path=None, plot_path=None,
                      topic=None, progress='never', keep_rows=False, thermocouples=True,
                      state_in=None, state_out=None):
    """
    Replay ``bag`` into the requested outputs; return ``(summary, pipeline, rows)``.

    ``topic``: the CAN frames topic of a bag (None: can_ingest's ``source.bag_topic`` of
    ``params``). ``rows`` are the Step rows (dicts) when a plot was requested or
    ``keep_rows``; else None. Every output is written under a temporary name and renamed when
    the whole replay succeeded: a failed replay leaves none of them. The shared
    implementation of ``replay`` and ``run``. ``thermocouples``: the bag's thermocouple topics
    (``thermocouples.topic_pattern``) are measurements beside the CAN frames (replacing the
    proprietary PGN's drum temperatures); False: no thermocouple updates at all (blind).
    ``state_in`` / ``state_out``: drum state files (None: ``drum_state.file`` of ``params``,
    :meth:`~brake_monitor.replay.pipeline.ReplayPipeline.use_state_file`).
    """
    from brake_monitor.replay.pipeline import ReplayPipeline
    from brake_monitor.replay.outputs import CsvOutput, Outputs, plot_replay, StepRecorder
    from brake_monitor.replay.recording import add_bag_thermocouples
    from brake_monitor.sources.paths import printable

    pipeline = ReplayPipeline(params, thermocouples=thermocouples)
    pipeline.use_state_file(state_in, state_out)
    source, chunks, is_bag = _open_chunks(bag, pipeline, bag_topic(topic, pipeline.parameters))
    thermocouple_error = add_bag_thermocouples(bag, pipeline) if is_bag and thermocouples \
        else None
    reference, reference_error = _read_reference(bag, is_bag and bool(
        csv_path or plot_path or keep_rows))
    recorder = None
    sinks = []
    try:
        if csv_path:
            sinks.append(CsvOutput(csv_path, reference))
        if plot_path or keep_rows:
            recorder = StepRecorder(reference)
            sinks.append(recorder)
        if out_path:
            sinks.append(_mcap_output(out_path, pipeline))
            if is_bag:
                reference_error = _carry_reference(sinks[-1], bag) or reference_error
        bar = _Progress(source.message_count, progress)
        try:
            summary = pipeline.run_arrays(chunks, Outputs(sinks) if sinks else None,
                                          bar.callback)
        finally:
            bar.close()
        for error in (reference_error, thermocouple_error):
            if error is not None and not source.warnings:
                raise error
        Outputs(sinks).close()  # CSV and MCAP renamed into place
        rows = recorder.rows if recorder is not None else None
        if plot_path:
            groups = pipeline.config.drums.names if pipeline.config else ()
            fade = pipeline.config.drums.fade_temperature_c if pipeline.config else None
            plot_replay(rows, plot_path, groups, title=f'brake-monitor replay {printable(bag)}',
                        fade_temperature_c=fade)
    except BaseException:
        Outputs(sinks).discard()  # no output of a failed replay, half-written or complete
        raise
    summary.stamps = source.stamps
    summary.source_warnings = [printable(w) for w in source.warnings]
    for error in (reference_error, thermocouple_error):
        if error is not None:  # a damaged bag: its frames were read, these topics not
            summary.source_warnings.append(printable(str(error)))
    summary.reference = reference
    for kind, path in (('csv', csv_path), ('mcap', out_path), ('plot', plot_path)):
        if path:
            summary.outputs[kind] = str(path)
    return summary, pipeline, rows


def _open_chunks(bag, pipeline, topic):
    """
    Open ``bag`` (any frame source) and read its first chunk; return ``(source, chunks, is_bag)``.

    Every source is read in columns (bags straight from storage, the fast path), through the
    time-stamp checks. The first chunk opens the source: a bag without the topic or of the
    wrong type fails here, before any output file is created; no frame at all is an InputError.
    """
    from brake_monitor.errors import InputError
    from brake_monitor.sources import open_frame_source
    from brake_monitor.sources.bag import BagFrameReader
    from brake_monitor.sources.paths import printable

    source = open_frame_source(bag, bag_options={'topic': topic})
    is_bag = isinstance(source, BagFrameReader)
    chunks = pipeline.read_source(source)
    first = next(chunks, None)
    if first is None:
        what = f"on '{source.topic}' " if is_bag else ''
        stamps = source.stamps
        why = f' ({stamps.dropped} dropped for their time stamps)' if stamps and \
            stamps.dropped else ''
        where = f'{printable(bag)}: '
        damage = ''.join('; ' + printable(w).removeprefix(where) for w in source.warnings[:1])
        raise InputError(f'{printable(bag)}: no CAN frames {what}to replay{why}{damage}')
    return source, itertools.chain([first], chunks), is_bag


def _read_reference(bag, wanted):
    """
    Return ``(Reference, error)``: the bag's truth and thermocouple topics when ``wanted``.

    An unreadable reference is returned, not raised: it is reported after the frames, so a
    truncated bag is reported as such by the frame reader first.
    """
    from brake_monitor.errors import InputError
    from brake_monitor.replay.outputs import read_reference, Reference
    if not wanted:
        return Reference(), None
    try:
        return read_reference(bag), None
    except InputError as err:
        return Reference(), err


def bag_topic(option, parameters):
    """
    Return the CAN frames topic a command reads from a bag.

    ``option`` (``--topic``) when given, else node can_ingest's ``source.bag_topic`` of the
    ParameterSet ``parameters`` (``--params`` over the package default, ``from_can_bus``).
    With or without the leading slash: the bag reader matches either.
    """
    from brake_monitor.j1939.config import NODE
    if option is not None:
        return option
    return parameters.for_node(NODE)['source.bag_topic']


def _mcap_output(path, pipeline):
    """Return the MCAP sink writing what can_ingest, estimator and advisor would publish."""
    from brake_monitor.ros_messages import estimate_messages as em
    from brake_monitor.ros_messages.diagnostic_messages import ReplayDiagnostics
    from brake_monitor.ros_messages.mcap_output import McapOutput
    pset = pipeline.parameters
    est = pset.for_node('estimator')
    adv = pset.for_node('advisor')
    frame, profile_frame = est['frame_id'], est['profile_frame_id']
    adv_frame, max_m, sigma = adv['frame_id'], adv['max_distance_m'], adv['confidence_sigma']

    def estimate_messages(estimate):
        return em.estimate_messages(estimate, frame, profile_frame)

    def advice_messages(advice):
        out = em.advice_messages(advice, adv_frame, max_m, sigma)
        if advice.road_ahead is not None:  # a road profile is loaded: the node's road topics
            from brake_monitor.ros_messages.road_messages import road_ahead_messages
            out += road_ahead_messages(advice.road_ahead, advice.group_names, adv_frame, max_m,
                                       advice.timestamp)
        return out
    diagnostics = ReplayDiagnostics(pipeline.estimator, est, adv)
    return McapOutput(path, pset.for_node('can_ingest'), estimate_messages, advice_messages,
                      diagnostics.messages)


def _carry_reference(mcap, bag):
    """Copy the bag's thermocouple and truth topics into the MCAP; return an InputError or None."""
    from brake_monitor.errors import InputError
    from brake_monitor.replay.outputs import carried_topics
    try:
        mcap.copy(carried_topics(bag))
    except InputError as err:
        return err
    return None


def format_summary(summary, pipeline, rows=None):
    """Return the end-of-replay summary as text lines."""
    lines = []
    st = summary.ingest_stats
    lines.append(f'frames: {summary.frames} over {summary.duration_s:.1f} s of recording, '
                 f'replayed in {summary.wall_s:.2f} s ({summary.real_time_factor:.0f}x real '
                 'time)')
    if st is not None:
        lines.append(f'J1939 frames: {st.j1939_frames}, malformed {st.malformed}, error '
                     f'frames {st.error_frames}, non-J1939 {st.non_j1939}, unknown PGN '
                     f'{st.unknown_pgn}')
    if st is not None and (st.fd_frames or st.overlength):
        lines.append(f'not classic CAN (skipped): CAN FD {st.fd_frames}, over 8 bytes '
                     f'{st.overlength}')
    vi = getattr(summary, 'identification', None)
    if vi is not None and vi.summary_line():
        lines.append(vi.summary_line())
    damage = getattr(summary, 'source_warnings', ())
    if damage:
        lines.append(f'damaged input: {len(damage)} warning(s), read past (stderr)')
    lines.append(f'measurements: {summary.measurements} '
                 f'({len(summary.measurement_counts)} signals)')
    lines.append(f'output steps: {summary.steps}, advice: {summary.advice}')
    lines.extend(_time_lines(summary))
    lines.extend(_plausibility_lines(pipeline))
    est = pipeline.estimator.last_estimate if pipeline.estimator is not None else None
    if est is not None:
        lines.append(f'distance travelled: {est.distance_m / 1000.0:.2f} km, final speed '
                     f'{est.speed_mps * 3.6:.1f} km/h, grade {est.grade * 100:.2f} % '
                     f'(+- {est.grade_std * 100:.2f})')
        temps = ', '.join(f'{g} {t:.0f} +- {s:.0f}' for g, t, s in zip(
            est.group_names, est.drum_temperature_c, est.drum_temperature_std_c))
        lines.append(f'final drum temperatures (deg C): {temps}')
    lines.extend(state_lines(pipeline))
    if rows:
        peaks = []
        for g in (est.group_names if est is not None else ()):
            values = [r.get(f'drum_{g}_c') for r in rows if r.get(f'drum_{g}_c') is not None]
            if values:
                peaks.append(f'{g} {max(values):.0f}')
        if peaks:
            lines.append(f'peak drum temperatures (deg C): {", ".join(peaks)}')
    ref = getattr(summary, 'reference', None)
    if ref:
        truth = [n for n in ref.names if n.startswith('truth_')]
        tcs = [n for n in ref.names if n.startswith('thermocouple_')]
        lines.append(f'reference signals in the bag: {len(truth)} truth, {len(tcs)} '
                     'thermocouples (CSV columns truth_*, thermocouple_*)')
    if rows and est is not None:
        lines.extend(_accuracy_lines(rows, est.group_names))
        lines.extend(_advice_lines(rows))
    from brake_monitor.sources.paths import printable
    for kind, path in summary.outputs.items():
        lines.append(f'{kind}: {printable(path)}')
    return lines


def state_lines(pipeline):
    """Return the summary lines of the drum filter's start and state file (issue 9)."""
    est = pipeline.estimator
    if est is None or est.initial_state == 'none':
        return []
    out = [f'initial drum state: {est.initial_state_note or est.initial_state}']
    out.extend(f'  {m}' for m in est.state_messages)
    if pipeline.state_out and est.drum.initialised:
        from brake_monitor.sources.paths import printable
        out.append(f'drum state written: {printable(pipeline.state_out)}')
    return out


def print_state_messages(pipeline):
    """Print the refused or unreadable state files on stderr (one line each)."""
    import sys
    est = pipeline.estimator
    for m in (est.state_messages if est is not None else ()):
        print(f'brake-monitor: {m}', file=sys.stderr)


def _time_lines(summary):
    """Time-stamp checks and gaps (only when something was found)."""
    st = getattr(summary, 'stamps', None)
    out = []
    if st is not None and (st.rejected or st.late or st.reordered or st.clock_steps_back
                           or st.jumps_forward):
        out.append(f'time stamps: {st.rejected} frames rejected (non-finite {st.non_finite}, '
                   f'negative {st.negative}, out of range {st.out_of_range}, out of sequence '
                   f'{st.out_of_sequence}), {st.late} late frames dropped, {st.reordered} '
                   'reordered')
        if st.reversed_file:
            out.append('  the file runs backwards in time: read whole and reversed')
        if st.clock_steps_back or st.jumps_forward:
            out.append(f'  clock steps back: {st.clock_steps_back} (re-based by '
                       f'{st.clock_steps_back_s:.1f} s), jumps forward: {st.jumps_forward} '
                       '(kept as gaps)')
    if getattr(summary, 'gaps', 0):
        out.append(f'gaps in the speed samples: {summary.gaps} ({summary.gap_s:.1f} s in all): '
                   'no distance over them, the drums cool at standstill')
    return out


def time_problems(summary):
    """Return the stderr lines of time-stamp data problems (dropped frames, clock steps)."""
    st = getattr(summary, 'stamps', None)
    out = []
    if st is not None and st.dropped:
        out.append(f'{st.dropped} frames dropped for their time stamps ({st.rejected} rejected, '
                   f'{st.late} late)')
    if st is not None and st.clock_steps_back:
        out.append(f'{st.clock_steps_back} clock steps back: later stamps re-based')
    if st is not None and st.reversed_file:
        out.append('the file runs backwards in time: reversed')
    if getattr(summary, 'gaps', 0):
        out.append(f'{summary.gaps} gaps longer than input_timeout_s in the speed samples')
    return out


def data_problems(summary):
    """Return one line per data problem of a replay (empty: the data were complete)."""
    out = time_problems(summary) + list(getattr(summary, 'source_warnings', ()))
    if summary.implausible:
        out.append(f'{summary.implausible} implausible values dropped (see the summary)')
    if summary.frames and not summary.steps and summary.speed_measurement:
        out.append(f'no output step: no {summary.speed_measurement} in the input '
                   "(estimator parameter 'speed_measurement')")
    return out


def exit_status(command, summary):
    """Print the data problems on stderr; return EXIT_DATA_PROBLEMS if any, else 0."""
    from brake_monitor.errors import EXIT_DATA_PROBLEMS
    problems = data_problems(summary)
    for line in problems:
        print(f'brake-monitor {command}: warning: {line}', file=sys.stderr)
    return EXIT_DATA_PROBLEMS if problems else 0


def _plausibility_lines(pipeline):
    """Implausible values dropped per signal, brake switches against the energy balance."""
    est = pipeline.estimator
    if est is None:
        return []
    from brake_monitor.estimation.plausibility import format_dropped
    c = est.counters
    dropped = est.plausibility.dropped
    lines = [f'implausible values dropped: {c["implausible"]}'
             + (f' ({format_dropped(dropped)})' if dropped else '')]
    if c['brake_switch_disagreements']:
        lines.append(f'brake switches disagreed with the energy balance '
                     f'{c["brake_switch_disagreements"]} times: service-brake heat from the '
                     'energy balance' + (' (still distrusted at the end)'
                                         if est.brake_switch_distrusted else ''))
    return lines


def _accuracy_lines(rows, groups):
    """Estimate against the bag's truth: RMS and worst error, share inside +- 2 sigma."""
    out = []
    for g in groups:
        key, std_key, truth_key = f'drum_{g}_c', f'drum_{g}_std_c', f'truth_drum_{g}_c'
        pairs = [(r[key], r[std_key], r[truth_key]) for r in rows
                 if r.get(truth_key) is not None and r.get(key) is not None]
        if not pairs:
            continue
        errors = [e - t for e, _, t in pairs]
        rms = math.sqrt(sum(x * x for x in errors) / len(errors))
        inside = sum(abs(e - t) <= 2.0 * s for e, s, t in pairs) / len(pairs)
        out.append(f'  {g} drums vs truth (group mean): RMS {rms:.1f} K, worst '
                   f'{max(errors, key=abs):+.1f} K, {100 * inside:.0f} % of steps within '
                   '+- 2 sigma')
    pairs = [(r['grade'], r['truth_grade']) for r in rows if r.get('truth_grade') is not None]
    if pairs:
        rms = math.sqrt(sum((a - b) ** 2 for a, b in pairs) / len(pairs))
        out.append(f'  grade vs truth: RMS {100 * rms:.2f} % grade')
    return ['accuracy:'] + out if out else []


def _advice_lines(rows):
    """Shortest safe distance and the gear advice of the replay."""
    safe = [(r['safe_distance_m'], r['distance_m']) for r in rows
            if r.get('safe_distance_m') is not None and math.isfinite(r['safe_distance_m'])]
    out = []
    if safe:
        d, at = min(safe)
        out.append(f'advice: shortest safe distance {d / 1000.0:.2f} km (at '
                   f'{at / 1000.0:.2f} km travelled)')
    else:
        out.append('advice: safe distance unlimited throughout (the drums never reach fade)')
    gears = [(r.get('recommended_gear'), r.get('gear')) for r in rows]
    differ = sum(1 for rec, eng in gears if rec and eng and rec != eng)
    out.append(f'  recommended gear at the end {gears[-1][0] or "none"} (engaged '
               f'{gears[-1][1] or "unknown"}); a different gear advised in '
               f'{100 * differ / len(gears):.0f} % of steps')
    out.extend(_gear_advice_lines(rows))
    return out


def _gear_advice_lines(rows):
    """Gear advice share and changes, maximum safe speed range, status levels (issue 10)."""
    if not rows or 'gear_advice' not in rows[0]:
        return []
    advice = [int(r['gear_advice'] or 0) for r in rows]
    changes = sum(1 for a, b in zip(advice, advice[1:]) if a != b)
    km = (rows[-1]['distance_m'] - rows[0]['distance_m']) / 1000.0
    per_km = f'{changes / km:.2f} per km' if km > 0 else 'no distance'
    out = [f'  gear advice in {100 * sum(1 for a in advice if a) / len(advice):.0f} % of steps, '
           f'{changes} changes ({per_km})']
    speeds = [r['max_safe_speed_mps'] * 3.6 for r in rows
              if r.get('max_safe_speed_mps') is not None]
    gsrs = [r['gsrs_safe_speed_mps'] * 3.6 for r in rows
            if r.get('gsrs_safe_speed_mps') is not None and
            math.isfinite(r['gsrs_safe_speed_mps'])]
    if speeds:
        line = (f'  maximum safe speed {min(speeds):.0f}-{max(speeds):.0f} km/h (at the end '
                f'{speeds[-1]:.0f})')
        if gsrs:
            line += f'; GSRS weight-specific speed {min(gsrs):.0f}-{max(gsrs):.0f} km/h'
        out.append(line)
    levels = [int(r.get('status_level') or 0) for r in rows]
    names = ('OK', 'WARN', 'ERROR', 'STALE')
    out.append('  status: ' + ', '.join(f'{names[lv]} {100 * levels.count(lv) / len(levels):.0f} %'
                                        for lv in range(4) if levels.count(lv)))
    return out


def run(args):
    """Replay, write the outputs, print the summary."""
    summary, pipeline, rows = replay_to_outputs(
        args.bag, args.params, args.csv, args.out, args.plot, args.topic, args.progress,
        thermocouples=args.thermocouples, state_in=args.state_in, state_out=args.state_out)
    print_state_messages(pipeline)
    if not args.quiet:
        for line in format_summary(summary, pipeline, rows):
            print(line)
    return exit_status('replay', summary)
