# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Diagnostic level policy: which level and message the nodes report for which state.

Plain functions, no ROS: the nodes only turn a :class:`Status` into a
``diagnostic_msgs/DiagnosticStatus`` (:mod:`brake_monitor.nodes.diagnostics`). :class:`Level`
has the values of ``DiagnosticStatus.OK/WARN/ERROR/STALE`` (0..3). Key/values carry their
units in the key (``speed_mps``, ``drum_<group>_c``).

- :func:`stale_check`: STALE when nothing was received or the last value is older than the
  timeout; after a learning period a signal never received is OK ("not sent by this
  vehicle"), or ERROR when it is required.
- :func:`estimator_status`: WARN while the grade sensors (SPN 580 altitude, SPN 583 pitch) are
  silent, the engine speed is outside the paper's Table 6 engine-brake curve, implausible
  values were dropped (counts per signal) or the brake switches disagree with the energy
  balance.
- :func:`advice_status`: the advisor's: STALE / ERROR (no speed) for a missing estimate, else
  the level the advisor core gave its Advice (:func:`advice_level` through
  :class:`LevelHysteresis`): ERROR at or predicted to reach the fade temperature within the
  horizon, WARN the warning temperature or a degraded input, with the reasons.
- :func:`source_level`: the frame source of can_ingest (bus state, failure, silence).
- :func:`with_input_drops`: a node's status with the input values it dropped (WARN when new).
"""

from collections import deque
import enum
import math
from typing import Any, NamedTuple, Optional, TYPE_CHECKING

if TYPE_CHECKING:  # annotations only
    from brake_monitor.advice.advisor import Advice
    from brake_monitor.estimation.estimator import Estimate


class Level(enum.IntEnum):
    """Diagnostic level, the values of diagnostic_msgs/DiagnosticStatus (byte 0..3)."""

    OK = 0
    WARN = 1
    ERROR = 2
    STALE = 3


class Status(NamedTuple):
    """A level, a one-line message and the key/values (key with unit -> value) to report."""

    level: Level
    message: str
    values: dict[str, object]


#: Level of a live bus in each python-can bus state of LiveFrameSource.state().
BUS_STATE_LEVELS = {'active': Level.OK, 'connecting': Level.WARN,
                    'error_warning': Level.WARN, 'error_passive': Level.WARN,
                    'bus_off': Level.ERROR, 'disconnected': Level.ERROR,
                    'closed': Level.WARN}


def stale_check(age_s: Optional[float], timeout_s: float, required: bool = True,
                traffic_s: Optional[float] = None,
                learning_period_s: float = math.inf) -> tuple[Level, str]:
    """
    Return (level, message) for a value ``age_s`` old (None: never received).

    ``traffic_s`` is how long the source has carried frames (last minus first frame time;
    None: not known). A signal never received within ``learning_period_s`` of traffic is
    ERROR when ``required``, otherwise OK: this vehicle does not send it. Before that, and
    for a value that stopped coming, STALE.
    """
    if age_s is None:
        if traffic_s is not None and traffic_s >= learning_period_s:
            if required:
                return Level.ERROR, (f'required signal not received in {traffic_s:.1f} s '
                                     f'of traffic')
            return Level.OK, 'not sent by this vehicle'
        return Level.STALE, 'no value received'
    if age_s > timeout_s:
        return Level.STALE, f'stale: last value {age_s:.1f} s ago (timeout {timeout_s:g} s)'
    return Level.OK, 'fresh'


def estimator_status(estimate: Optional['Estimate'], counters: dict[str, int],
                     drum_counters: dict[str, int], buffered: int,
                     age_s: Optional[float], stale_s: float) -> Status:
    """
    Return the estimator's status: staleness of the last estimate, then the estimate's health.

    ``estimate`` is the last :class:`~brake_monitor.estimation.estimator.Estimate` (None before
    the first), ``counters`` / ``drum_counters`` the Estimator's and its drum filter's counters,
    ``buffered`` the measurements waiting in the reorder buffer, ``age_s`` the age of the last
    estimate on the node's clock (None: none yet).
    """
    values: dict[str, object] = {
        'estimates': counters['estimates'], 'measurements': counters['measurements'],
        'late_measurements': counters['late'], 'reorder_buffer_measurements': buffered}
    values.update(_plausibility_values(counters))
    level, message = stale_check(age_s, stale_s)
    if estimate is None:
        return Status(level, message, values)
    e = estimate
    values.update({'speed_mps': e.speed_mps, 'grade': e.grade, 'grade_std': e.grade_std,
                   'grade_outage': e.grade_outage,
                   'gear': e.gear if e.gear is not None else 'unknown',
                   'engine_brake_force_n': e.engine_brake_force_n,
                   'service_brake_power_w': e.service_brake_power_w})
    for g, t, s in zip(e.group_names, e.drum_temperature_c, e.drum_temperature_std_c):
        values[f'drum_{g}_c'] = t
        values[f'drum_{g}_std_c'] = s
    values.update({f'thermocouple_{k}': v for k, v in drum_counters.items()})
    if level == Level.OK:
        warning = _plausibility_warning(counters)
        if warning:
            level, message = Level.WARN, warning
        elif e.grade_outage:
            level, message = Level.WARN, 'grade sensors (altitude, pitch) silent'
        elif not e.engine_brake_in_range:
            level, message = Level.WARN, 'engine speed outside Table 6 (1,100-2,200 rpm)'
        else:
            message = 'estimating'
    return Status(level, message, values)


_IMPLAUSIBLE = 'implausible'  # the Estimator's counters (brake_monitor.estimation.plausibility)


def _plausibility_values(counters: dict[str, Any]) -> dict[str, object]:
    """Return the key/values of the plausibility layer: dropped in total and per signal."""
    values: dict[str, object] = {
        'implausible_dropped': counters.get(_IMPLAUSIBLE, 0),
        'brake_switch_disagreements': counters.get('brake_switch_disagreements', 0)}
    prefix = _IMPLAUSIBLE + '.'
    values.update({f'implausible_{k[len(prefix):]}': v for k, v in sorted(counters.items())
                   if k.startswith(prefix)})
    return values


def _plausibility_warning(counters: dict[str, Any]) -> str:
    """Return the WARN message of dropped values or disagreeing brake switches ('' if none)."""
    prefix = _IMPLAUSIBLE + '.'
    dropped = sorted(((v, k[len(prefix):]) for k, v in counters.items()
                      if k.startswith(prefix)), reverse=True)
    parts = []
    if dropped:
        parts.append('implausible values dropped: '
                     + ', '.join(f'{name} {n}' for n, name in dropped[:3])
                     + (', ...' if len(dropped) > 3 else ''))
    if counters.get('brake_switch_disagreements'):
        n = counters['brake_switch_disagreements']
        parts.append(f'brake switches disagree with the energy balance ({n} times)')
    return '; '.join(parts)


def with_input_drops(state: Status, dropped: dict[str, int], rejected: int,
                     recent: bool) -> Status:
    """
    Return ``state`` with the input values a node dropped, WARN when ``recent``.

    ``dropped`` counts non-finite values per measurement name (``dropped_<name>``),
    ``rejected`` the inputs the core refused; ``recent``: some arrived since the last report.
    A level above WARN (ERROR, STALE) stays; a WARN gets the drops added to its message.
    """
    values = dict(state.values)
    values['dropped_non_finite'] = sum(dropped.values())
    values.update({f'dropped_{name}': n for name, n in sorted(dropped.items())})
    values['rejected_inputs'] = rejected
    level, message = state.level, state.message
    if recent and level <= Level.WARN:
        note = f'input dropped: {values["dropped_non_finite"]} non-finite, {rejected} refused'
        message = note if level == Level.OK else f'{message}; {note}'
        level = Level.WARN
    return Status(level, message, values)


def advice_status(advice: Optional['Advice'], estimate: Optional['Estimate'], advised: int,
                  age_s: Optional[float], stale_s: float, waiting_s: Optional[float] = None,
                  no_speed_s: float = math.inf) -> Status:
    """
    Return the advisor's status: staleness, then the advice's own level and reasons.

    ``advice`` is the last :class:`~brake_monitor.advice.advisor.Advice` and ``estimate`` the
    Estimate it came from (both None before the first), ``advised`` how many were given,
    ``age_s`` the age of the last one on the node's clock (None: none yet), ``waiting_s`` how
    long the node has waited (None: not known). STALE when the last estimate is older than
    ``stale_s``; before the first, STALE, and ERROR (no speed) after ``no_speed_s``.
    Otherwise the Advice's level (:func:`advice_level`, with its hysteresis): ERROR at or
    predicted to reach fade within the horizon, WARN the warning limit or a degraded input.
    """
    values: dict[str, object] = {'advice': advised}
    level, message = stale_check(age_s, stale_s)
    if advice is None:
        if waiting_s is not None and waiting_s >= no_speed_s:
            level, message = Level.ERROR, f'no speed: no estimate in {waiting_s:.1f} s'
        return Status(level, message, values)
    a = advice
    hottest = max(estimate.drum_temperature_c)  # type: ignore[union-attr]  # given with advice
    values.update({
        'hottest_group': a.hottest_group, 'drum_max_c': hottest,
        'drum_predicted_max_c': max(a.predicted_temperature_c), 'horizon_s': a.horizon_s,
        'warning_temperature_c': a.warning_temperature_c,
        'fade_temperature_c': a.fade_temperature_c, 'safe_distance_m': a.safe_distance_m,
        'safe_distance_conservative_m': a.safe_distance_conservative_m,
        'time_to_warning_s': a.time_to_warning_s,
        'current_gear': a.current_gear if a.current_gear is not None else 'unknown',
        'recommended_gear': a.recommended_gear or 'none',
        'gear_advice': a.gear_advice or 'no change',
        'max_safe_speed_mps': a.max_safe_speed_mps,
        'max_safe_speed_nominal_mps': a.max_safe_speed_nominal_mps,
        'gsrs_safe_speed_mps': a.gsrs_safe_speed_mps,
        'engine_brake_carries_load': a.engine_brake_carries_load,
        'gearbox_disagrees': a.gearbox_disagrees})
    for gear, ratio in a.observed_gear_ratios:
        values[f'observed_ratio_gear_{gear}'] = ratio
    if level == Level.OK:
        level, message = Level(a.status_level), a.status_message
    return Status(level, message, values)


def source_level(bus_state: Optional[str], last_error: str, ended: bool,
                 failure: Optional[str], age_s: Optional[float],
                 stale_s: float, waiting_s: Optional[float] = None) -> tuple[Level, str]:
    """
    Return (level, message) of can_ingest's frame source.

    ``bus_state`` is the live bus state (None: a bag or log replay), ``ended`` True once a
    replay reached the end of its file, ``failure`` the one-line error that stopped the
    source, ``age_s`` the age of the last frame (None: none yet), ``waiting_s`` how long the
    source has been open (None: not known). A failure is ERROR; no frame yet at least WARN,
    ERROR once ``waiting_s`` exceeds ``stale_s`` (a dead bus); no frame for longer than
    ``stale_s`` ERROR (not at the end of a file).
    """
    level, message = Level.OK, 'receiving'
    if bus_state is not None:
        level = BUS_STATE_LEVELS.get(bus_state, Level.WARN)
        detail = f': {last_error}' if level != Level.OK and last_error else ''
        message = f'bus {bus_state}{detail}'
    elif ended:
        message = 'end of file'
    if failure is not None:
        return Level.ERROR, failure
    if age_s is None:
        level = max(level, Level.WARN)
        if level == Level.WARN and message == 'receiving':
            message = 'no frame received yet'
        if waiting_s is not None and waiting_s > stale_s and level < Level.ERROR:
            level, message = Level.ERROR, f'no frame in {waiting_s:.1f} s ({message})'
    elif age_s > stale_s and message != 'end of file':
        level, message = Level.ERROR, f'no frame for {age_s:.1f} s'
    return level, message


# ---------------------------------------------------------------------------------------------
# The advice's own status (issue 10): levels from the prediction, reasons, hysteresis
# ---------------------------------------------------------------------------------------------

class AdviceLevel(NamedTuple):
    """A level with its reasons (most severe first), as the advisor core decides it."""

    level: Level
    reasons: tuple[str, ...]

    @property
    def message(self) -> str:
        """Return the reasons as one line ('drums within limits' when there are none)."""
        return '; '.join(self.reasons) if self.reasons else 'drums within limits'


def advice_level(group: str, now_c: float, peak_c: float, warning_c: float, fade_c: float,
                 horizon_s: float, degraded: tuple[str, ...] = (),
                 held: Level = Level.OK, hysteresis_c: float = 0.0) -> AdviceLevel:
    """
    Return the advice's level: ERROR at or towards fade, WARN towards the warning limit.

    ``now_c`` is the hottest group's temperature now, ``peak_c`` the highest it is predicted
    to reach within ``horizon_s`` (group ``group``). ERROR when ``now_c >= fade_c`` or
    ``peak_c >= fade_c``; WARN when ``peak_c >= warning_c`` or an input is ``degraded`` (one
    reason each). Hysteresis in temperature: while ``held`` is at a level, its limit is
    lowered by ``hysteresis_c``.
    """
    fade = fade_c - (hysteresis_c if held >= Level.ERROR else 0.0)
    warning = warning_c - (hysteresis_c if held >= Level.WARN else 0.0)
    horizon_min = horizon_s / 60.0
    if now_c >= fade_c:
        level, reasons = Level.ERROR, [f'{group} drums {now_c:.0f} degC, above fade '
                                       f'{fade_c:.0f} degC']
    elif peak_c >= fade:
        level, reasons = Level.ERROR, [f'{group} drums reach fade {fade_c:.0f} degC within '
                                       f'{horizon_min:g} min']
    elif peak_c >= warning:
        level, reasons = Level.WARN, [f'{group} drums reach warning {warning_c:.0f} degC '
                                      f'within {horizon_min:g} min']
    else:
        level, reasons = Level.OK, []
    if degraded:
        level = max(level, Level.WARN)
        reasons.extend(degraded)
    return AdviceLevel(level, tuple(reasons))


def road_ahead_level(base: AdviceLevel, group: str, distance_to_warning_m: float,
                     distance_to_fade_m: float, reach_m: float, warning_c: float,
                     fade_c: float) -> AdviceLevel:
    """
    Return ``base`` raised by a limit the look-ahead reaches within ``reach_m`` on the road.

    ERROR when the hottest group reaches ``fade_c`` within ``reach_m`` (the distance covered
    in the horizon at the present speed), WARN ``warning_c``, with the reason "... in X km on
    the road ahead" (first when it raises the level); NaN / inf distances: no change.
    """
    if distance_to_fade_m <= reach_m:
        level, name, limit, d = Level.ERROR, 'fade', fade_c, distance_to_fade_m
    elif distance_to_warning_m <= reach_m:
        level, name, limit, d = Level.WARN, 'warning', warning_c, distance_to_warning_m
    else:
        return base
    reason = (f'{group} drums reach {name} {limit:.0f} degC in {max(d, 0.0) / 1000.0:.1f} km '
              f'on the road ahead')
    reasons = (reason,) + base.reasons if level > base.level else base.reasons + (reason,)
    return AdviceLevel(max(base.level, level), reasons)


class LevelHysteresis:
    """
    Hysteresis in time of a level: a higher level at once, a lower one after ``hold_s``.

    ``update(t, proposed)`` returns the level to report at time ``t`` (s): the highest level
    proposed within the last ``hold_s`` (a sliding maximum), with the reasons of the latest
    proposal of that level. So a rise is reported at once and a fall only once nothing
    higher was proposed for ``hold_s``. ``worsened_since(t)`` tells whether the reported
    level rose after ``t``.
    """

    def __init__(self, hold_s: float) -> None:
        self.hold_s = hold_s
        self._window: deque[tuple[float, AdviceLevel]] = deque()  # levels decreasing
        self.reported: Optional[AdviceLevel] = None
        self._rose_at = -math.inf

    def update(self, t: float, proposed: AdviceLevel) -> AdviceLevel:
        """Return the level to report at ``t`` given the ``proposed`` one."""
        window = self._window
        while window and window[-1][1].level <= proposed.level:
            window.pop()
        window.append((t, proposed))
        while len(window) > 1 and window[0][0] <= t - self.hold_s:
            window.popleft()
        out = window[0][1]
        if self.reported is None or out.level > self.reported.level:
            self._rose_at = t
        self.reported = out
        return out

    def worsened_since(self, t: float) -> bool:
        """Return True when the reported level rose after time ``t``."""
        return self._rose_at > t
