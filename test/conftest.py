# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Test set-up shared by every test: DDS isolation and paths."""

import os
from pathlib import Path
import random
import re
import subprocess
import sys
import tempfile

import pytest

ROOT = Path(__file__).resolve().parent.parent
SHARED = ROOT.parent / 'shared'

# Every test run gets its own DDS domain, localhost-only discovery and a private log folder,
# so tests never see (or disturb) other ROS programs on the machine.
os.environ.setdefault('ROS_DOMAIN_ID', str(random.randint(1, 100)))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('ROS_LOG_DIR', tempfile.mkdtemp(prefix='brake_monitor_roslog_'))


@pytest.fixture(scope='session')
def config():
    """Return the package's default Config (Table 2 truck, config/*.yaml); frozen, so shared."""
    from brake_monitor.settings.model import load_config
    return load_config()


@pytest.fixture
def shared_dir():
    """Return ``../shared``, or skip when it is absent (CI without the reference material)."""
    if not SHARED.is_dir():
        pytest.skip(f'{SHARED} is absent')
    return SHARED


# Node processes: ``python -m brake_monitor.nodes.<node>`` or an installed node executable.
_NODE_COMMAND = re.compile(
    r'brake_monitor\.nodes\.|lib/brake_monitor/(can_ingest|estimator|advisor)\b')


@pytest.fixture(autouse=True)
def _ros_marker_is_honest(request, monkeypatch):
    """
    Fail a test that starts ROS (rclpy.init, a node process) without the ``ros`` marker.

    The fast tier (``-m "not ros and not slow"``) must not need DDS; this keeps the marker true.
    """
    if request.node.get_closest_marker('ros') is not None:
        return

    def refuse(what):
        raise AssertionError(f'{request.node.nodeid} {what} but is not marked ros '
                             '(pytestmark = pytest.mark.ros)')

    rclpy = sys.modules.get('rclpy')
    if rclpy is not None:
        monkeypatch.setattr(rclpy, 'init', lambda *a, **k: refuse('calls rclpy.init'))
    popen_init = subprocess.Popen.__init__

    def checked_popen_init(self, args, *rest, **kwargs):
        text = ' '.join(map(str, args)) if isinstance(args, (list, tuple)) else str(args)
        if _NODE_COMMAND.search(text):
            refuse(f'starts a node process ({text[:100]})')
        popen_init(self, args, *rest, **kwargs)

    monkeypatch.setattr(subprocess.Popen, '__init__', checked_popen_init)
