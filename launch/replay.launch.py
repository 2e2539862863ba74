# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Replay a recording through all three nodes on simulated time, then stop.

``ros2 launch brake_monitor replay.launch.py bag:=PATH`` (or ``log:=FILE``) ``rate:=4.0``:
can_ingest reads the recording, publishes /clock from the frame times (every node runs with
use_sim_time) and exits at the end of the recording, which ends the launch. Without ``bag``
and ``log`` it replays the bundled field-test bag (``share/brake_monitor/bags``) if there is
one. ``single_process:=true`` runs the three nodes in one process (the ``suite`` executable),
which then ends the launch at the end of the recording.
"""

from glob import glob
import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import (DeclareLaunchArgument, EmitEvent, OpaqueFunction,
                            RegisterEventHandler)
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

PACKAGE = 'brake_monitor'
ARGUMENTS = (
    ('bag', '', 'ROS 2 bag of can_msgs/msg/Frame (from_can_bus).'),
    ('log', '', 'CAN log file (candump, .asc, .blf, .trc, .csv, .mf4).'),
    ('rate', '1.0', 'Replay speed, x real time (0 = as fast as possible).'),
    ('params_file', '', 'Parameter file applied after the package defaults.'),
    ('namespace', '', 'Namespace of the nodes and their (relative) topics.'),
    ('single_process', 'false', 'Run the three nodes in one process on one executor (suite).'),
)


def _bundled_bag(share):
    bags = sorted(glob(os.path.join(share, 'bags', '*.mcap')) +
                  glob(os.path.join(share, 'bags', '*', 'metadata.yaml')))
    return os.path.dirname(bags[0]) if bags and bags[0].endswith('.yaml') else (
        bags[0] if bags else '')


def _nodes(context):
    def arg(name):
        return LaunchConfiguration(name).perform(context)

    share = get_package_share_directory(PACKAGE)
    files = sorted(glob(os.path.join(share, 'config', '*.yaml')))
    if arg('params_file'):
        files.append(arg('params_file'))
    bag, log = arg('bag'), arg('log')
    if not bag and not log:
        bag = _bundled_bag(share)
        if not bag:
            raise RuntimeError('replay.launch.py: give bag:=PATH or log:=FILE')
    ingest = ({'source.type': 'bag', 'source.bag_path': bag} if bag else
              {'source.type': 'log', 'source.log_path': log})
    ingest.update({'replay.rate': float(arg('rate')), 'replay.loop': False,
                   'replay.exit_at_end': True, 'replay.publish_clock': True,
                   'replay.start_delay_s': 3.0,  # the other nodes subscribe meanwhile
                   'replay.expect_consumers': True})  # and wait for them if they are slower
    sim = {'use_sim_time': True}
    common = {'package': PACKAGE, 'namespace': arg('namespace'), 'output': 'screen',
              'emulate_tty': True}
    if arg('single_process').strip().lower() in ('true', '1', 'yes', 'on'):
        scoped = []
        for key, value in ingest.items():
            text = str(value).lower() if isinstance(value, bool) else str(value)
            scoped += ['-p', f'can_ingest:{key}:={text}']
        suite = Node(executable='suite', parameters=files + [sim], ros_arguments=scoped,
                     **common)
        return [suite, RegisterEventHandler(OnProcessExit(
            target_action=suite, on_exit=[EmitEvent(event=Shutdown(
                reason='end of the recording'))]))]
    ingest_node = Node(executable='can_ingest', name='can_ingest',
                       parameters=files + [ingest, sim], **common)
    return [
        Node(executable='estimator', name='estimator', parameters=files + [sim], **common),
        Node(executable='advisor', name='advisor', parameters=files + [sim], **common),
        ingest_node,
        RegisterEventHandler(OnProcessExit(target_action=ingest_node,
                                           on_exit=[EmitEvent(event=Shutdown(
                                               reason='end of the recording'))])),
    ]


def generate_launch_description():
    """Return the launch description: arguments, then the nodes and the end-of-replay stop."""
    return LaunchDescription(
        [DeclareLaunchArgument(name, default_value=default, description=doc)
         for name, default, doc in ARGUMENTS] + [OpaqueFunction(function=_nodes)])
