# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""Design rule: the algorithms are plain Python; only brake_monitor.nodes imports rclpy."""

from pathlib import Path
import subprocess
import sys

ROOT = Path(__file__).resolve().parent.parent


def _core_modules():
    for path in sorted((ROOT / 'brake_monitor').rglob('*.py')):
        rel = path.relative_to(ROOT).with_suffix('')
        if rel.parts[1] in ('nodes', 'commands'):
            continue  # the ROS layer and the command-line edges
        yield '.'.join(p for p in rel.parts if p != '__init__')


def test_core_modules_never_load_rclpy():
    modules = list(_core_modules())
    assert 'brake_monitor.replay.pipeline' in modules
    assert 'brake_monitor.estimation.drums' in modules
    code = ('import importlib, sys\n'
            f'for name in {modules!r}:\n'
            '    importlib.import_module(name)\n'
            "loaded = sorted(m for m in sys.modules if m == 'rclpy' or m.startswith('rclpy.'))\n"
            'print(loaded)\n')
    proc = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                          timeout=120, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == '[]', proc.stdout
