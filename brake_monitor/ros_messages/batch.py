# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
``vehicle/measurements``: every vehicle measurement of a few milliseconds in one message.

can_ingest publishes, alongside the per-signal topics of
:mod:`brake_monitor.ros_messages.conversions`, one batch per decoding cycle
(``batch_period_s``, 10 ms): the measurements those per-signal messages carry (what
:func:`~brake_monitor.ros_messages.conversions.measurements_from_msg` gives back from them), in
frame order. The estimator subscribes to this one topic instead of about 30: one wake-up per
batch instead of one per message (rclpy rebuilds its wait set on every wake-up, at a cost
that grows with the number of subscriptions), and one ordered stream, so its reorder buffer
waits for nothing (:class:`~brake_monitor.estimation.reorder.ReorderBuffer`, ``ordered``).

The message is the standard ``sensor_msgs/JointState`` (no custom interface: the package is
ament_python and builds no messages), used as a table of named float64 columns, as the
package already does for ``brake/estimate``:

- ``header.stamp``: the receive time of the batch's last frame (at least its newest
  measurement time): every measurement up to it has been sent, the stream's watermark (a batch
  of frames that carried no measurement is sent empty, for the watermark alone).
  ``header.frame_id``: the vehicle frame.
- ``name[i]``: measurement name (:mod:`brake_monitor.measurement`), SI unit in the name.
- ``position[i]``: its value (SI).
- ``velocity[i]``: its measurement time, seconds since the epoch as float64, exactly the
  float the per-signal message's stamp gives back.
- ``effort[i]``: source address, NaN when not known (the per-signal topics carry none).
"""

import math
from typing import Any, Iterable, Optional

from brake_monitor.measurement import Measurement
from brake_monitor.ros_messages.conversions import to_stamp
from sensor_msgs.msg import JointState

BATCH_TOPIC = 'vehicle/measurements'
NAN = math.nan


def batch_message(measurements: Iterable[Measurement], frame_id: str = 'base_link',
                  watermark: Optional[float] = None) -> Any:
    """
    Return the JointState batch of ``measurements`` (in their order), stamped ``watermark``.

    None when there are no measurements and no watermark.
    """
    ms = list(measurements)
    if not ms and watermark is None:
        return None
    newest = max((m.timestamp for m in ms), default=-math.inf)
    msg = JointState()
    msg.header.frame_id = frame_id
    msg.header.stamp = to_stamp(newest if watermark is None else max(watermark, newest))
    msg.name = [m.name for m in ms]
    msg.position = [float(m.value) for m in ms]
    msg.velocity = [float(m.timestamp) for m in ms]
    msg.effort = [NAN if m.source_address is None else float(m.source_address) for m in ms]
    return msg


def measurements_from_batch(msg: Any,
                            dropped: Optional[dict[str, int]] = None) -> list[Measurement]:
    """
    Return the Measurements of a batch, in order; ValueError when its columns disagree.

    A non-finite value or time is never returned: counted in ``dropped`` (name -> count).
    """
    names, values, times, sources = msg.name, msg.position, msg.velocity, msg.effort
    n = len(names)
    if not len(values) == len(times) == n or len(sources) not in (0, n):
        raise ValueError(f'{BATCH_TOPIC}: {n} names but {len(values)} values, '
                         f'{len(times)} times, {len(sources)} source addresses')
    out = []
    isfinite = math.isfinite
    for i, (name, value, t) in enumerate(zip(names, values, times)):
        if not (isfinite(value) and isfinite(t)):
            if dropped is not None:
                dropped[name] = dropped.get(name, 0) + 1
            continue
        sa = sources[i] if sources else NAN
        out.append(Measurement(t, name, value, int(sa) if isfinite(sa) else None))
    return out
