# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""ament_python package set-up for brake_monitor."""

from glob import glob
import os

from setuptools import find_packages, setup

package_name = 'brake_monitor'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        # bundled road profiles (brake-monitor assess, advisor lookahead.road_profile_file)
        ('share/' + package_name + '/config/roads', glob('config/roads/*')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
        # viewer layouts for the replay MCAP (Foxglove JSON, PlotJuggler XML, README.md)
        ('share/' + package_name + '/layouts', glob('layouts/*.json') + glob('layouts/*.xml')
         + glob('layouts/*.md')),
        # bundled field-test bags: single files (.mcap, .db3, README.md) and bag folders
        ('share/' + package_name + '/bags', [f for f in glob('bags/*') if os.path.isfile(f)]),
    ] + [('share/' + package_name + '/' + d.rstrip('/'), glob(d + '*')) for d in glob('bags/*/')],
    install_requires=['setuptools'],
    extras_require={'test': ['pytest']},  # colcon test runs pytest (ros2 pkg create)
    zip_safe=True,
    maintainer='brake_monitor developers',
    maintainer_email='brake-monitor@example.com',
    description='Drum brake temperature monitor and gear advisor for heavy trucks.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'can_ingest = brake_monitor.nodes.can_ingest_node:main',
            'estimator = brake_monitor.nodes.estimator_node:main',
            'advisor = brake_monitor.nodes.advisor_node:main',
            'suite = brake_monitor.nodes.suite:main',
            'brake-monitor = brake_monitor.cli:main',
        ],
    },
)
