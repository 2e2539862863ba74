# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Advice from an Estimate: predicted drum temperature, safe distance, recommended gear."""
