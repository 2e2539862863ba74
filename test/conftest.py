# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Test set-up shared by every test: DDS isolation and paths."""

import os
from pathlib import Path
import random
import tempfile

import pytest

ROOT = Path(__file__).resolve().parent.parent
SHARED = ROOT.parent / 'shared'

# Every test run gets its own DDS domain, localhost-only discovery and a private log folder,
# so tests never see (or disturb) other ROS programs on the machine.
os.environ.setdefault('ROS_DOMAIN_ID', str(random.randint(1, 100)))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('ROS_LOG_DIR', tempfile.mkdtemp(prefix='brake_monitor_roslog_'))


@pytest.fixture
def shared_dir():
    """Return ``../shared``, or skip when it is absent (CI without the reference material)."""
    if not SHARED.is_dir():
        pytest.skip(f'{SHARED} is absent')
    return SHARED
