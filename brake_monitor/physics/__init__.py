# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The paper's physics, plain functions of SI values: no state, no estimation.

Resistances (Eq. 3-5), engine braking (Table 6, Eq. 14-15), drum thermal models (Eq. 7-11,
GSRS).
"""
