# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Timing shared by the benchmark scripts (imported from their own folder, run as scripts)."""

import time


def best(fn, repeat):
    """Return ``(best wall time s, result of the last call)`` of ``repeat`` calls of ``fn``."""
    times, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - start)
    return min(times), result
