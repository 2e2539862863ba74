# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""SAE J1939: signal table, decoder, encoder and passive transport-protocol reassembly."""
