# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
``/diagnostics`` of offline replay: what the estimator and advisor nodes would publish.

The level policy is :mod:`brake_monitor.advice.status` (the nodes' own); this module turns a
:class:`~brake_monitor.advice.status.Status` into ``diagnostic_msgs/DiagnosticArray`` the way
:mod:`brake_monitor.nodes.diagnostics` does (same status names, hardware_id, key/values and
value formats) and times the arrays on the recording's clock: one per node every
``diagnostics.period_s`` of stream time, stamped with the step that triggered it, as a node
with ``use_sim_time`` would stamp its timer's report.
"""

import math
from typing import Any, Optional, TYPE_CHECKING

from brake_monitor.advice import status as policy
from brake_monitor.ros_messages.conversions import to_stamp
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

if TYPE_CHECKING:  # annotations only
    from brake_monitor.estimation.estimator import Estimator
    from brake_monitor.replay.pipeline import Step

DIAGNOSTICS_TOPIC = '/diagnostics'


def format_value(value: Any) -> str:
    """
    Format one key/value value: bools lower-case, floats to 6 significant digits, None ''.

    The one formatter of diagnostic key/values: the nodes' ``/diagnostics``
    (:mod:`brake_monitor.nodes.diagnostics`), the replay's and ``advice/status`` use it.
    """
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, float):
        return 'nan' if math.isnan(value) else f'{value:.6g}'
    return '' if value is None else str(value)


def status_msg(name: str, hardware_id: str, state: policy.Status) -> DiagnosticStatus:
    """Return the DiagnosticStatus of one node's Status (level byte, message, key/values)."""
    return DiagnosticStatus(
        level=bytes([int(state.level)]), name=name, message=state.message,
        hardware_id=hardware_id or 'truck',
        values=[KeyValue(key=str(k), value=format_value(v)) for k, v in state.values.items()])


def diagnostics_msg(timestamp: float, statuses: list[DiagnosticStatus]) -> DiagnosticArray:
    """Return a DiagnosticArray stamped ``timestamp`` (s)."""
    array = DiagnosticArray()
    array.header.stamp = to_stamp(timestamp)
    array.status = statuses
    return array


class ReplayDiagnostics:
    """
    The estimator's and the advisor's ``/diagnostics`` over a replay, on its stream clock.

    ``estimator``: the replay's Estimator (its counters are reported); ``estimator_params`` /
    ``advisor_params``: the nodes' flat parameters (``hardware_id``, ``diagnostics.period_s``,
    ``diagnostics.stale_s``). :meth:`messages` is called once per Step.
    """

    def __init__(self, estimator: Optional['Estimator'], estimator_params: dict[str, Any],
                 advisor_params: dict[str, Any], estimator_name: str = 'estimator',
                 advisor_name: str = 'advisor') -> None:
        self.estimator = estimator
        self._est = estimator_params
        self._adv = advisor_params
        self._names = (f'{estimator_name}: estimator', f'{advisor_name}: brake advice')
        self._next: list[Optional[float]] = [None, None]
        self.advised = 0
        self.arrays = 0

    def _due(self, which: int, t: float, period_s: float) -> bool:
        """Return True when node ``which``'s timer fires by stream time ``t``."""
        due = self._next[which]
        if due is None:
            self._next[which] = t + period_s  # a node's first report: one period after start
            return False
        if t < due:
            return False
        self._next[which] = due + period_s * (1 + math.floor((t - due) / period_s))
        return True

    def messages(self, step: 'Step') -> list[tuple[str, Any]]:
        """Return ``[(DIAGNOSTICS_TOPIC, DiagnosticArray)]`` due at this step (often none)."""
        if step.advice is not None:
            self.advised += 1
        out: list[tuple[str, Any]] = []
        t = step.timestamp
        est = self.estimator
        if est is not None and self._due(0, t, self._est['diagnostics.period_s']):
            counters: dict[str, Any] = dict(est.counters)  # counts (typed as floats there)
            state = policy.estimator_status(step.estimate, counters, est.drum.counters, 0,
                                            0.0, self._est['diagnostics.stale_s'])
            state = policy.with_input_drops(state, {}, 0, False)
            out.append((DIAGNOSTICS_TOPIC, diagnostics_msg(t, [status_msg(
                self._names[0], self._est['hardware_id'], state)])))
        if step.advice is not None and self._due(1, t, self._adv['diagnostics.period_s']):
            state = policy.advice_status(step.advice, step.estimate, self.advised, 0.0,
                                         self._adv['diagnostics.stale_s'])
            state = policy.with_input_drops(state, {}, 0, False)
            out.append((DIAGNOSTICS_TOPIC, diagnostics_msg(t, [status_msg(
                self._names[1], self._adv['hardware_id'], state)])))
        self.arrays += len(out)
        return out
