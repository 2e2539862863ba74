# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Shared by the graph tests: start a node (or the suite) as its own process, and stop it.

A process runs the node's console script (what ``ros2 run`` runs) when it is installed beside
the interpreter, else the same ``main()`` through the interpreter; its output is kept (text,
stderr into stdout) and returned by :func:`stop_process`.
"""

import os
from pathlib import Path
import signal
import subprocess
import sys

ROOT = Path(__file__).resolve().parents[2]
MODULES = {'can_ingest': 'can_ingest_node', 'estimator': 'estimator_node',
           'advisor': 'advisor_node', 'suite': 'suite'}


def node_command(executable):
    """Return the command line that runs ``executable`` (a key of MODULES)."""
    script = Path(sys.executable).parent / executable
    if script.exists():
        return [str(script)]
    return [sys.executable, '-c', f'import sys; from brake_monitor.nodes.'
            f'{MODULES[executable]} import main; sys.exit(main())']


def start_process(executable, *ros_args):
    """Start ``executable`` with ``--ros-args ros_args`` in the package root; return the Popen."""
    return subprocess.Popen(node_command(executable) + ['--ros-args', *ros_args], cwd=ROOT,
                            env=dict(os.environ), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)


def stop_process(proc, timeout_s=15.0):
    """SIGINT (as Ctrl-C), kill after ``timeout_s``; return what the process printed."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
    return proc.communicate(timeout=10)[0]
