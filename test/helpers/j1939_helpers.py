# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Helpers of the test_j1939_* tests: python-can messages <-> CanFrame."""

from brake_monitor.frames import CanFrame
import can


def frame_from_message(m):
    """Return the CanFrame of a python-can Message."""
    return CanFrame(m.timestamp, m.arbitration_id, m.is_extended_id, bytes(m.data), m.dlc,
                    m.is_error_frame, m.is_remote_frame, m.channel)


def message_from_frame(f):
    """Return the python-can Message of a CanFrame."""
    return can.Message(timestamp=f.timestamp, arbitration_id=f.arbitration_id,
                       is_extended_id=f.is_extended, data=f.data, dlc=len(f.data),
                       is_error_frame=f.is_error, is_remote_frame=f.is_remote,
                       channel=f.channel or 'can0')


def read_log(path):
    """Return the frames of a log file python-can reads (candump -l .log, .mf4, ...)."""
    with can.LogReader(str(path)) as reader:
        return [frame_from_message(m) for m in reader]
