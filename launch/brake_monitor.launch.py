# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
All three brake_monitor nodes: can_ingest -> estimator -> advisor.

Live (default): ``ros2 launch brake_monitor brake_monitor.launch.py channel:=can0``.
Recorded: ``bag:=PATH`` (ROS 2 bag of can_msgs/msg/Frame) or ``log:=FILE`` (CAN log); then
can_ingest publishes /clock from the frame times and every node runs with use_sim_time.
Every node gets the package's ``config/*.yaml`` and then ``params_file`` (optional overrides).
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
)


def _nodes(context):
    def arg(name):
        return LaunchConfiguration(name).perform(context)

    share = get_package_share_directory(PACKAGE)
    files = sorted(glob(os.path.join(share, 'config', '*.yaml')))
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
                       'replay.loop': arg('loop').lower() in ('true', '1', 'yes'),
                       'replay.publish_clock': True})
    sim = {'use_sim_time': replay}
    common = {'package': PACKAGE, 'namespace': arg('namespace'), 'output': 'screen',
              'emulate_tty': True}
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
