# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
can_ingest on a real SocketCAN ``vcan0``, fed by python-can from another process.

Runs where the kernel has the vcan module and ``vcan0`` is up (``modprobe vcan; ip link add
dev vcan0 type vcan; ip link set up vcan0``); elsewhere it is skipped with the reason. The
checks are those of the udp_multicast test: values, stamps (kernel receive times), no frame
sent by the node, diagnostics.
"""

from helpers.can_ingest_helpers import check_live_run, run_live, vcan_missing
import pytest

CHANNEL = 'vcan0'


@pytest.mark.slow
@pytest.mark.ros
def test_vcan0():
    reason = vcan_missing(CHANNEL)
    if reason:
        pytest.skip(reason)
    check_live_run(run_live('socketcan', CHANNEL))
