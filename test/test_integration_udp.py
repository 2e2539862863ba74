# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
can_ingest as its own process, fed over python-can's udp_multicast by another process.

All of it runs inside a private network namespace (``unshare -n``, root), where multicast on
the loopback interface reaches only these processes: the sender, the node and the checker
(an rclpy subscriber plus a second bus listener, which proves that the node sends nothing).
The outer test starts the namespace and runs the inner test in it.
"""

import os
from pathlib import Path
import shutil
import subprocess
import sys

from helpers.can_ingest_helpers import check_live_run, run_live
import pytest

INNER = 'BRAKE_MONITOR_IN_NETNS'
GROUP = '239.74.163.2'  # python-can's default IPv4 group
SETUP = ('ip link set lo up && ip link set lo multicast on && '
         'ip route add 224.0.0.0/4 dev lo')


def _can_unshare():
    if shutil.which('unshare') is None or shutil.which('ip') is None:
        return 'unshare or ip (util-linux, iproute2) is not installed'
    probe = subprocess.run(['unshare', '-n', 'sh', '-c', SETUP], capture_output=True,
                           text=True, timeout=30)
    if probe.returncode != 0:
        return f'no private network namespace here: {probe.stderr.strip()[:200]}'
    return None


@pytest.mark.slow
@pytest.mark.ros
def test_udp_multicast_in_private_netns():
    if os.environ.get(INNER):
        pytest.skip('outer test only')
    reason = _can_unshare()
    if reason:
        pytest.skip(reason)
    pytest.importorskip('msgpack', reason='python-can udp_multicast needs msgpack')
    test = f'{Path(__file__).resolve()}::test_inside_netns'
    inner = (f'{SETUP} && exec {sys.executable} -m pytest -q -p no:cacheprovider '
             f'-p no:randomly {test}')
    proc = subprocess.run(['unshare', '-n', 'sh', '-c', inner], capture_output=True,
                          text=True, timeout=180, env={**os.environ, INNER: '1'},
                          cwd=Path(__file__).resolve().parent.parent)
    assert proc.returncode == 0, proc.stdout[-6000:] + proc.stderr[-3000:]
    assert '1 passed' in proc.stdout


@pytest.mark.ros
def test_inside_netns():
    if not os.environ.get(INNER):
        pytest.skip('runs inside the network namespace of test_udp_multicast_in_private_netns')
    check_live_run(run_live('udp_multicast', GROUP))
