# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The one CAN frame type every frame source yields and the decoder consumes.

Sources (live python-can buses, ROS 2 bags of ``can_msgs/msg/Frame``, CAN log files) convert
to this; nothing downstream knows where a frame came from.
"""

from typing import NamedTuple


class CanFrame(NamedTuple):
    """
    One received CAN frame.

    ``timestamp`` is the receive time in seconds (epoch for live buses and logs; bag time for
    bags); ``data`` holds ``dlc`` bytes (fewer if the frame was truncated).
    """

    timestamp: float
    arbitration_id: int
    is_extended: bool
    data: bytes
    dlc: int = None
    is_error: bool = False
    is_remote: bool = False
    channel: str = None

    @property
    def length(self):
        """Return the number of data bytes actually present."""
        return len(self.data)
