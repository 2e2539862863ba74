# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Fleet scale: every drive of every truck replayed, one row per drive (no Dask in here)."""
