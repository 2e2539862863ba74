# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Estimation: road grade and drum temperatures from Measurements.

The grade filter, the drum-temperature filter and the Estimator that feeds them.
"""
