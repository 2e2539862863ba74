# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Diagnostic level policy: which level and message the nodes report for which state.

Plain functions, no ROS: the nodes only turn a :class:`Status` into a
``diagnostic_msgs/DiagnosticStatus`` (:mod:`brake_monitor.nodes.diagnostics`). :class:`Level`
has the values of ``DiagnosticStatus.OK/WARN/ERROR/STALE`` (0..3). Key/values carry their
units in the key (``speed_mps``, ``drum_<group>_c``).

- :func:`stale_check`: STALE when nothing was received or the last value is older than the
  timeout.
- :func:`estimator_status`: WARN while the grade sensors (SPN 580 altitude, SPN 583 pitch) are
  silent, the engine speed is outside the paper's Table 6 engine-brake curve, implausible
  values were dropped (counts per signal) or the brake switches disagree with the energy
  balance.
- :func:`advice_status`: ERROR when the hottest drum group is above the fade temperature now,
  WARN when it is predicted above it (or reaches it) within the horizon.
- :func:`source_level`: the frame source of can_ingest (bus state, failure, silence).
"""

import enum
import math
from typing import NamedTuple, Optional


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
    values: dict


#: Level of a live bus in each python-can bus state of LiveFrameSource.state().
BUS_STATE_LEVELS = {'active': Level.OK, 'connecting': Level.WARN,
                    'error_warning': Level.WARN, 'error_passive': Level.WARN,
                    'bus_off': Level.ERROR, 'disconnected': Level.ERROR,
                    'closed': Level.WARN}


def stale_check(age_s: Optional[float], timeout_s: float) -> tuple[Level, str]:
    """Return (level, message) for a value ``age_s`` old (None: never received)."""
    if age_s is None:
        return Level.STALE, 'no value received'
    if age_s > timeout_s:
        return Level.STALE, f'stale: last value {age_s:.1f} s ago (timeout {timeout_s:g} s)'
    return Level.OK, 'fresh'


def estimator_status(estimate, counters: dict, drum_counters: dict, buffered: int,
                     age_s: Optional[float], stale_s: float) -> Status:
    """
    Return the estimator's status: staleness of the last estimate, then the estimate's health.

    ``estimate`` is the last :class:`~brake_monitor.estimation.estimator.Estimate` (None before
    the first), ``counters`` / ``drum_counters`` the Estimator's and its drum filter's counters,
    ``buffered`` the measurements waiting in the reorder buffer, ``age_s`` the age of the last
    estimate on the node's clock (None: none yet).
    """
    values = {'estimates': counters['estimates'], 'measurements': counters['measurements'],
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


def _plausibility_values(counters: dict) -> dict:
    """Return the key/values of the plausibility layer: dropped in total and per signal."""
    values = {'implausible_dropped': counters.get(_IMPLAUSIBLE, 0),
              'brake_switch_disagreements': counters.get('brake_switch_disagreements', 0)}
    prefix = _IMPLAUSIBLE + '.'
    values.update({f'implausible_{k[len(prefix):]}': v for k, v in sorted(counters.items())
                   if k.startswith(prefix)})
    return values


def _plausibility_warning(counters: dict) -> str:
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


def advice_status(advice, estimate, advised: int, age_s: Optional[float],
                  stale_s: float) -> Status:
    """
    Return the advisor's status: staleness, then the brake state against the fade temperature.

    ``advice`` is the last :class:`~brake_monitor.advice.advisor.Advice` and ``estimate`` the
    Estimate it came from (both None before the first), ``advised`` how many were given,
    ``age_s`` the age of the last one on the node's clock (None: none yet). ERROR when the
    hottest drum is at or above the fade temperature, WARN when the prediction over the
    horizon reaches it (or the time to fade is within the horizon).
    """
    values = {'advice': advised}
    level, message = stale_check(age_s, stale_s)
    if advice is None:
        return Status(level, message, values)
    a = advice
    fade = a.fade_temperature_c
    hottest = max(estimate.drum_temperature_c)
    predicted = max(a.predicted_temperature_c)
    values.update({
        'hottest_group': a.hottest_group, 'drum_max_c': hottest,
        'drum_predicted_max_c': predicted, 'horizon_s': a.horizon_s,
        'fade_temperature_c': fade, 'safe_distance_m': a.safe_distance_m,
        'safe_distance_conservative_m': a.safe_distance_conservative_m,
        'current_gear': a.current_gear if a.current_gear is not None else 'unknown',
        'recommended_gear': a.recommended_gear or 'none',
        'engine_brake_carries_load': a.engine_brake_carries_load})
    if level == Level.OK:
        if hottest >= fade:
            level, message = Level.ERROR, f'{a.hottest_group} drums above fade'
        elif predicted >= fade or (math.isfinite(a.time_to_fade_s)
                                   and a.time_to_fade_s <= a.horizon_s):
            level, message = Level.WARN, (f'{a.hottest_group} drums reach fade in '
                                          f'{a.safe_distance_m / 1000.0:.1f} km')
        else:
            message = 'drums within limits'
    return Status(level, message, values)


def source_level(bus_state: Optional[str], last_error: str, ended: bool,
                 failure: Optional[str], age_s: Optional[float],
                 stale_s: float) -> tuple[Level, str]:
    """
    Return (level, message) of can_ingest's frame source.

    ``bus_state`` is the live bus state (None: a bag or log replay), ``ended`` True once a
    replay reached the end of its file, ``failure`` the one-line error that stopped the
    source, ``age_s`` the age of the last frame (None: none yet). A failure is ERROR; no frame
    yet at least WARN; no frame for longer than ``stale_s`` ERROR (not at the end of a file).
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
    elif age_s > stale_s and message != 'end of file':
        level, message = Level.ERROR, f'no frame for {age_s:.1f} s'
    return level, message
