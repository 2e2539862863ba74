# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
brake_monitor: drum brake temperature monitor and gear advisor for heavy trucks.

The algorithms live in plain Python modules that never import rclpy; the nodes in
``brake_monitor.nodes`` are thin wrappers around them.
"""

__version__ = '0.1.0'
