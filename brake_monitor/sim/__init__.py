# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Field-test simulator: a truck descending a road profile, written as J1939 bags and logs."""
