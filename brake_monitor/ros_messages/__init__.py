# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Measurements, estimates and advice <-> standard ROS messages (common_interfaces).

Imports message packages and, for MCAP, rclpy.serialization; never creates a node. Used by
the nodes and by ``brake-monitor replay --out X.mcap``, so both write the same messages.
"""
