# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
``colcon build`` and ``colcon test`` in a fresh workspace; the install tree; the launch files.

colcon comes from PyPI (colcon-common-extensions); the ROS packages are pip wheels, so
``AMENT_PREFIX_PATH`` starts at ``$VIRTUAL_ENV`` (../shared/ros2_conventions.md). The installed
``can_ingest`` runs with the environment ``install/setup.bash`` would give (PYTHONPATH and
AMENT_PREFIX_PATH of the install tree), so it finds its config through the ament index.
``colcon test`` runs only the lint tests, with BRAKE_MONITOR_COLCON_TEST set so that this file
is not run again inside it.
"""

import ast
import os
from pathlib import Path
import shutil
import subprocess
import sys
from xml.etree import ElementTree

from helpers.can_ingest_helpers import write_log
import pytest

ROOT = Path(__file__).resolve().parent.parent
PKG = 'brake_monitor'
EXECUTABLES = ('can_ingest', 'estimator', 'advisor', 'suite', 'brake-monitor')
GUARD = 'BRAKE_MONITOR_COLCON_TEST'
_SKIP_TOP = {'.git', '.venv', 'build', 'install', 'log', '.pytest_cache', '.hypothesis',
             'brake_monitor.egg-info'}


def _copy_package(dest):
    def ignore(folder, names):
        top = Path(folder) == ROOT
        return [n for n in names if n == '__pycache__' or n.endswith('.egg-info') or
                (top and n in _SKIP_TOP)]
    shutil.copytree(ROOT, dest, ignore=ignore, symlinks=True)


def _env(**extra):
    env = dict(os.environ)
    venv = env.get('VIRTUAL_ENV') or str(Path(sys.executable).resolve().parent.parent)
    env['AMENT_PREFIX_PATH'] = venv
    env.pop('BRAKE_MONITOR_CONFIG_DIR', None)
    env.update(extra)
    return env


def _run(cmd, cwd, env, timeout):
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=timeout)
    assert proc.returncode == 0, f'{cmd} failed:\n{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}'
    return proc


@pytest.fixture(scope='module')
def workspace(tmp_path_factory):
    if os.environ.get(GUARD):
        pytest.skip('running inside colcon test (no recursive colcon build)')
    colcon = shutil.which('colcon', path=str(Path(sys.executable).parent)) or \
        shutil.which('colcon')
    if colcon is None:
        pytest.skip('colcon is not installed (pip install colcon-common-extensions)')
    ws = tmp_path_factory.mktemp('ws')
    _copy_package(ws / 'src' / PKG)
    _run([colcon, 'build', '--event-handlers', 'console_direct-'], ws, _env(), 120)
    return ws, colcon


@pytest.mark.slow
def test_install_tree(workspace):
    ws, _ = workspace
    prefix = ws / 'install' / PKG
    for exe in EXECUTABLES:
        path = prefix / 'lib' / PKG / exe
        assert path.is_file() and os.access(path, os.X_OK), path
    share = prefix / 'share' / PKG
    configs = sorted(p.name for p in (ROOT / 'config').glob('*.yaml'))
    assert configs and sorted(p.name for p in (share / 'config').glob('*.yaml')) == configs
    launches = sorted(p.name for p in (ROOT / 'launch').glob('*.launch.py'))
    assert {'brake_monitor.launch.py', 'replay.launch.py'} <= set(launches)
    assert sorted(p.name for p in (share / 'launch').glob('*.launch.py')) == launches
    assert (share / 'package.xml').is_file()
    assert (prefix / 'share' / 'ament_index' / 'resource_index' / 'packages' / PKG).is_file()


@pytest.mark.slow
@pytest.mark.ros
def test_installed_can_ingest_runs(workspace, tmp_path):
    ws, _ = workspace
    prefix = ws / 'install' / PKG
    site = next(prefix.glob('lib/python*/site-packages'))
    env = _env(PYTHONPATH=os.pathsep.join([str(site), os.environ.get('PYTHONPATH', '')]),
               AMENT_PREFIX_PATH=os.pathsep.join([str(prefix), _env()['AMENT_PREFIX_PATH']]))
    where = _run([sys.executable, '-c', 'import brake_monitor; print(brake_monitor.__file__)'],
                 tmp_path, env, 60).stdout.strip()
    assert where.startswith(str(site)), where  # the installed copy, not the checkout
    log = tmp_path / 'drive.log'
    frames = write_log(log)
    proc = _run([str(prefix / 'lib' / PKG / 'can_ingest'), '--ros-args',
                 '-p', 'source.type:=log', '-p', f'source.log_path:={log}',
                 '-p', 'replay.rate:=0.0', '-p', 'replay.start_delay_s:=0.0',
                 '-p', 'replay.exit_at_end:=true'], tmp_path, env, 60)
    out = proc.stdout + proc.stderr
    assert f'end of {log}: {len(frames)} frames' in out, out


@pytest.mark.slow
def test_colcon_test_runs_the_lint_tests(workspace):
    ws, colcon = workspace
    env = _env(**{GUARD: '1'})
    _run([colcon, 'test', '--event-handlers', 'console_direct-', '--pytest-args', '-m',
          'linter'], ws, env, 240)
    report = ws / 'build' / PKG / 'pytest.xml'
    ran = {case.get('name') for case in ElementTree.parse(report).iter('testcase')}
    assert {'test_flake8', 'test_pep257', 'test_copyright'} <= ran, ran
    summary = subprocess.run([colcon, 'test-result'], cwd=ws, env=env, capture_output=True,
                             text=True, timeout=60)
    assert summary.returncode == 0, summary.stdout + summary.stderr
    assert ' 0 errors, 0 failures' in summary.stdout, summary.stdout


def _launch_calls(path):
    """Return the keyword arguments of every Node(...) call in a launch file."""
    tree = ast.parse(path.read_text(), filename=str(path))
    calls = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and getattr(node.func, 'id', None) == 'Node':
            calls.append({k.arg: k.value for k in node.keywords if k.arg})
    return tree, calls


@pytest.mark.parametrize('name', ['brake_monitor.launch.py', 'replay.launch.py'])
def test_launch_file_compiles_and_names_installed_things(name):
    # launch / launch_ros cannot be installed here: check what can be checked without them.
    path = ROOT / 'launch' / name
    compile(path.read_text(), str(path), 'exec')
    tree, calls = _launch_calls(path)
    setup = (ROOT / 'setup.py').read_text()
    executables = {c['executable'].value for c in calls}
    # the three nodes, and (brake_monitor.launch.py, single_process:=true) the suite of them
    assert executables - {'suite'} == {'can_ingest', 'estimator', 'advisor'}
    for exe in executables:
        assert f"'{exe} = brake_monitor.nodes." in setup  # a console script of the package
    assert all('name' in c for c in calls if c['executable'].value != 'suite')
    assert not any('name' in c for c in calls if c['executable'].value == 'suite')  # 3 names
    names = [c['name'].value for c in calls if 'name' in c]
    assert sorted(names) == ['advisor', 'can_ingest', 'estimator']  # = the YAML sections
    for node in names:
        assert (ROOT / 'config' / f'{node}.yaml').is_file() or node != 'can_ingest'
    funcs = {n.name for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)}
    assert 'generate_launch_description' in funcs
    text = path.read_text()
    assert "'config', '*.yaml'" in text and "'use_sim_time'" in text
