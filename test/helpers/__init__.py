# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Test helpers shared by several test modules (not tests themselves)."""
