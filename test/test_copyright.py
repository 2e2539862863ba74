# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The ament template's copyright lint test.

ament_copyright is not published on PyPI, so on machines without a ROS install the same rule is
checked here directly: every Python source file starts with a copyright line and an SPDX licence
identifier. Where ament_copyright is installed (a full Jazzy install), the template's test runs.
"""

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SKIP_DIRS = {'.venv', 'build', 'install', 'log', '.git', '.pytest_cache', '.hypothesis'}


def _python_files():
    for path in ROOT.rglob('*.py'):
        if not SKIP_DIRS.intersection(path.relative_to(ROOT).parts):
            yield path


@pytest.mark.copyright
@pytest.mark.linter
def test_copyright():
    try:
        from ament_copyright.main import main
    except ImportError:
        main = None
    if main is not None:
        rc = main(argv=['.', 'test'])
        assert rc == 0, 'Found errors'
        return
    missing = []
    for path in _python_files():
        head = path.read_text().splitlines()[:3]
        if not (any(line.startswith('# Copyright ') for line in head)
                and any('SPDX-License-Identifier:' in line for line in head)):
            missing.append(str(path.relative_to(ROOT)))
    assert not missing, 'files without a copyright header: ' + ', '.join(missing)
