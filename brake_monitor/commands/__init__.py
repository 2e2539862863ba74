# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Subcommands of ``brake-monitor``; see :mod:`brake_monitor.cli`."""
