# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
SAE J1939: signal table, decoder, encoder and passive transport-protocol reassembly.

Entry points: :class:`~brake_monitor.j1939.ingest.J1939Ingest` (frames -> SI
measurements, what the node and offline replay use: ``feed(frame)``, or ``feed_arrays(chunk)``
for columnar chunks of ``BagFrameReader.read_arrays()``), :class:`~.decoder.J1939Decoder`
(frames -> per-SPN values: ``decode``, ``decode_batch``, ``decode_arrays``),
:func:`~.encoder.encode` (values -> frames) and :func:`~.config.load_j1939_config`.
"""
