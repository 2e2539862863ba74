# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Parameters: the schema (type, description, range), YAML files, typed settings objects."""
