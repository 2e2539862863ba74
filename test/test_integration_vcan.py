# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
can_ingest on a real SocketCAN ``vcan0``, fed by python-can from another process.

Runs where the kernel has the vcan module and ``vcan0`` is up (``modprobe vcan; ip link add
dev vcan0 type vcan; ip link set up vcan0``); elsewhere it is skipped with the reason. The
checks are those of the udp_multicast test: values, stamps (kernel receive times), no frame
sent by the node, diagnostics.
"""

from pathlib import Path
import socket

from helpers.can_ingest_helpers import check_live_run, run_live
import pytest

CHANNEL = 'vcan0'


def _vcan_missing():
    if not hasattr(socket, 'AF_CAN'):
        return 'this Python has no AF_CAN (SocketCAN) support'
    try:
        socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW).close()
    except OSError as err:
        return f'the kernel refuses AF_CAN sockets ({err.strerror}): no SocketCAN here'
    link = Path('/sys/class/net') / CHANNEL
    if not link.exists():
        return (f'no {CHANNEL} (modprobe vcan && ip link add dev {CHANNEL} type vcan && '
                f'ip link set up {CHANNEL})')
    if (link / 'operstate').read_text().strip() == 'down':
        return f'{CHANNEL} is down (ip link set up {CHANNEL})'
    return None


@pytest.mark.slow
@pytest.mark.ros
def test_vcan0():
    reason = _vcan_missing()
    if reason:
        pytest.skip(reason)
    check_live_run(run_live('socketcan', CHANNEL))
