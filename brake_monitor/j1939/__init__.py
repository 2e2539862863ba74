# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
SAE J1939: signal table, decoder, encoder and passive transport-protocol reassembly.

Entry points: :class:`~brake_monitor.j1939.measurements.J1939Ingest` (frames -> SI
measurements, what the node and offline replay use), :class:`~.decoder.J1939Decoder`
(frames -> per-SPN values), :func:`~.encoder.encode` (values -> frames) and
:func:`~.config.load_j1939_config`.
"""
