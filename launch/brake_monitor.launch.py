# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
All three brake_monitor nodes: can_ingest -> estimator -> advisor.

Live (default): ``ros2 launch brake_monitor brake_monitor.launch.py channel:=can0``.
Recorded: ``bag:=PATH`` (ROS 2 bag of can_msgs/msg/Frame) or ``log:=FILE`` (CAN log); then
can_ingest publishes /clock from the frame times and every node runs with use_sim_time.
Every node gets the package's ``config/*.yaml`` (or ``config_files``) and then ``params_file``
(optional overrides). ``use_sim_time`` (default: true when replaying a bag or log) is passed to
every node. ``single_process:=true`` runs the three nodes in one process on one executor (the
``suite`` executable: less memory, for small vehicle computers); the default is three processes,
one per node, for debugging.
"""

from glob import glob
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = 'brake_monitor'
ARGUMENTS = (
    ('namespace', '', 'Namespace of the nodes and their (relative) topics.'),
    ('params_file', '', 'Parameter file applied after the package defaults.'),
    ('interface', '', 'python-can interface of a live bus (empty: from the config).'),
    ('channel', '', 'Channel of a live bus (empty: from the config).'),
    ('bag', '', 'Replay this ROS 2 bag (can_msgs/msg/Frame on from_can_bus) instead.'),
    ('log', '', 'Replay this CAN log file instead.'),
    ('rate', '1.0', 'Replay speed, x real time (0 = as fast as possible).'),
    ('loop', 'false', 'Start the bag or log again at its end.'),
    ('use_sim_time', '', 'Run the nodes on /clock (true/false; empty: true when replaying).'),
    ('config_files', '', 'Parameter files replacing the package defaults (config/*.yaml), '
                         'separated by commas; params_file still comes after them.'),
    ('single_process', 'false', 'Run the three nodes in one process on one executor (suite).'),
)


def _true(text):
    return text.strip().lower() in ('true', '1', 'yes', 'on')


def _suite(files, ingest, sim, common):
    """Return the one-process action: suite, can_ingest's settings scoped to its name."""
    scoped = []
    for key, value in ingest.items():
        text = str(value).lower() if isinstance(value, bool) else str(value)
        scoped += ['-p', f'can_ingest:{key}:={text}']
    return [Node(executable='suite', parameters=files + [sim], ros_arguments=scoped, **common)]


def _nodes(context):
    def arg(name):
        return LaunchConfiguration(name).perform(context)

    share = get_package_share_directory(PACKAGE)
    files = sorted(glob(os.path.join(share, 'config', '*.yaml')))
    if arg('config_files'):
        files = [f.strip() for f in arg('config_files').split(',') if f.strip()]
    if arg('params_file'):
        files.append(arg('params_file'))
    bag, log = arg('bag'), arg('log')
    replay = bool(bag or log)
    ingest = {}
    if bag:
        ingest.update({'source.type': 'bag', 'source.bag_path': bag})
    elif log:
        ingest.update({'source.type': 'log', 'source.log_path': log})
    else:
        if arg('interface'):
            ingest['source.interface'] = arg('interface')
        if arg('channel'):
            ingest['source.channel'] = arg('channel')
    if replay:
        ingest.update({'replay.rate': float(arg('rate')),
                       'replay.loop': _true(arg('loop')),
                       'replay.publish_clock': True,
                       'replay.expect_consumers': True})  # estimator, advisor start beside
    sim = {'use_sim_time': _true(arg('use_sim_time')) if arg('use_sim_time') else replay}
    common = {'package': PACKAGE, 'namespace': arg('namespace'), 'output': 'screen',
              'emulate_tty': True}
    if _true(arg('single_process')):
        return _suite(files, ingest, sim, common)
    return [
        Node(executable='can_ingest', name='can_ingest', parameters=files + [ingest, sim],
             **common),
        Node(executable='estimator', name='estimator', parameters=files + [sim], **common),
        Node(executable='advisor', name='advisor', parameters=files + [sim], **common),
    ]


def generate_launch_description():
    """Return the launch description: arguments, then the three nodes."""
    return LaunchDescription(
        [DeclareLaunchArgument(name, default_value=default, description=doc)
         for name, default, doc in ARGUMENTS] + [OpaqueFunction(function=_nodes)])
