# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Offline replay: frames -> ingest -> estimator -> advisor in one process, and its outputs."""
