# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""The ROS 2 nodes: thin wrappers (parameters, QoS, stamps, diagnostics, conversions)."""
