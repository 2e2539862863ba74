# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
``suite``: can_ingest, estimator and advisor in one process, on one executor.

For small vehicle computers: one Python interpreter, one rclpy context and one DDS
participant instead of three (``ros2 run brake_monitor suite --ros-args --params-file ...``, or
``ros2 launch brake_monitor brake_monitor.launch.py single_process:=true``). The nodes are the
same classes with the same names, parameters (each reads its own section of the parameter
files) and topics as the three-process graph, which stays the default for debugging. One
``SingleThreadedExecutor`` runs every callback; can_ingest's receive and decoding threads are
its own, as in its own process. The run is :func:`brake_monitor.nodes.node_main.run_nodes`
and ends like a node's: Ctrl-C or SIGTERM, or the end of a replay with
``replay.exit_at_end``; the estimator then finishes its buffered step, every node is destroyed
and the exit status is can_ingest's.
"""

import sys

from brake_monitor.nodes.advisor_node import AdvisorNode
from brake_monitor.nodes.can_ingest_node import CanIngestNode
from brake_monitor.nodes.estimator_node import EstimatorNode
from brake_monitor.nodes.node_main import run_nodes

NAME = 'suite'
#: Built in this order, so that the consumers subscribe before can_ingest publishes.
FACTORIES = (EstimatorNode, AdvisorNode, CanIngestNode)


def run_suite(args=None, factories=FACTORIES):
    """Run the nodes built by ``factories`` on one executor until shutdown; return the status."""
    return run_nodes(factories, NAME, args)


def main(args=None):
    """Run can_ingest, estimator and advisor in this process."""
    sys.exit(run_suite(args))


if __name__ == '__main__':
    main()
