# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Frame sources: live python-can buses, ROS 2 bags and CAN log files, all yielding CanFrame."""
