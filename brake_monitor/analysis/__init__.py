# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Road-design analyses: critical slope length (Eq. 16-19), descent energy ledgers (Eq. 1, 13)."""
