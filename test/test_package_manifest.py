# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
package.xml declares what the package imports, with real rosdep keys, and nothing else.

Every import in ``brake_monitor/`` and ``launch/`` is read with :mod:`ast` (lazy ones too). A
module with a rosdep key must be an ``exec_depend`` of package.xml under that key; a module
without one must be in requirements.txt (the README's install line names those). The keys are
the ones ros/rosdistro's ``rosdep/python.yaml`` lists (checked there on 2026-12-15; e.g.
filterpy is ``python3-filterpy-pip``, there is no ``python3-filterpy``), and
``../shared/ros2_conventions.md`` ("Facts measured on real tools") names the modules without a
key.
"""

import ast
from pathlib import Path
import re
import sys
import xml.etree.ElementTree as ET

ROOT = Path(__file__).resolve().parent.parent

#: Top-level module -> rosdep key (ROS packages are their own key).
ROSDEP_KEYS = {
    'numpy': 'python3-numpy',
    'scipy': 'python3-scipy',
    'yaml': 'python3-yaml',
    'can': 'python3-can',
    'matplotlib': 'python3-matplotlib',
    'tqdm': 'python3-tqdm',
    'filterpy': 'python3-filterpy-pip',
    'rosbags': 'python3-rosbags-pip',
    'cantools': 'python3-cantools-pip',
    'gpxpy': 'python3-gpxpy',
}
#: Imported modules with no rosdep key: pip requirement name as written in requirements.txt.
NO_ROSDEP_KEY = {
    'mcap': 'mcap',
    'mcap_ros2': 'mcap-ros2-support',
    'zstandard': 'zstandard',
    'lz4': 'lz4',
    'asammdf': 'asammdf',
    'dask': 'dask',
    'distributed': 'dask',
    'pyarrow': 'pyarrow',
}
ROS_PACKAGES = {
    'rclpy', 'rcl_interfaces', 'builtin_interfaces', 'std_msgs', 'sensor_msgs', 'geometry_msgs',
    'nav_msgs', 'diagnostic_msgs', 'rosgraph_msgs', 'ament_index_python', 'launch', 'launch_ros',
}
#: Declared but not imported by our code: python-can's udp_multicast interface imports msgpack.
INDIRECT = {'python3-msgpack'}


def _imported_modules():
    """Return the top-level modules imported by brake_monitor/ and launch/."""
    found = set()
    files = list((ROOT / 'brake_monitor').rglob('*.py')) + list((ROOT / 'launch').glob('*.py'))
    for path in files:
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                found.update(alias.name.split('.')[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                found.add(node.module.split('.')[0])
    return found - set(sys.stdlib_module_names) - {'brake_monitor'}


def _declared(kind):
    tree = ET.parse(ROOT / 'package.xml')
    return {e.text.strip() for e in tree.getroot() if e.tag == kind}


def _requirements():
    names = set()
    for line in (ROOT / 'requirements.txt').read_text().splitlines():
        line = line.split('#')[0].strip()
        if line:
            names.add(re.split(r'[\[<>=!~ ]', line)[0].lower())
    return names


def test_every_imported_module_is_known():
    unknown = _imported_modules() - set(ROSDEP_KEYS) - set(NO_ROSDEP_KEY) - ROS_PACKAGES
    assert not unknown, f'imports without a decision on rosdep key or requirements: {unknown}'


def test_imports_with_a_rosdep_key_are_exec_depends():
    imported = _imported_modules()
    wanted = {ROSDEP_KEYS[m] for m in imported if m in ROSDEP_KEYS} | (imported & ROS_PACKAGES)
    missing = wanted - _declared('exec_depend') - _declared('test_depend')
    assert not missing, f'package.xml lacks exec_depend {sorted(missing)}'


def test_exec_depends_are_imported():
    imported = _imported_modules()
    used = {ROSDEP_KEYS[m] for m in imported if m in ROSDEP_KEYS} | (imported & ROS_PACKAGES)
    unused = _declared('exec_depend') - used - INDIRECT
    assert not unused, f'package.xml declares {sorted(unused)}, which nothing imports'


def test_no_made_up_rosdep_keys():
    declared = _declared('exec_depend') | _declared('test_depend')
    python_keys = {k for k in declared if k.startswith('python3-')}
    known = set(ROSDEP_KEYS.values()) | INDIRECT | {'python3-pytest', 'python3-hypothesis'}
    assert python_keys <= known, f'not a rosdep key we checked: {sorted(python_keys - known)}'
    assert 'python3-filterpy' not in declared  # the key is python3-filterpy-pip


def test_modules_without_a_key_are_in_requirements():
    requirements = _requirements()
    imported = _imported_modules()
    missing = {NO_ROSDEP_KEY[m] for m in imported if m in NO_ROSDEP_KEY} - requirements
    assert not missing, f'requirements.txt lacks {sorted(missing)}'


def test_licence_file_matches_package_xml():
    assert 'Apache License' in (ROOT / 'LICENSE').read_text()
    assert _declared('license') == {'Apache-2.0'}
