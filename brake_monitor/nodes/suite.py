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
its own, as in its own process. The run ends like a node's (:mod:`brake_monitor.nodes.node_main`):
Ctrl-C or SIGTERM, or the end of a replay with ``replay.exit_at_end``; the estimator then
finishes its buffered step, every node is destroyed and the exit status is can_ingest's.
"""

import sys

from brake_monitor.errors import BrakeMonitorError
from brake_monitor.nodes.advisor_node import AdvisorNode
from brake_monitor.nodes.can_ingest_node import CanIngestNode
from brake_monitor.nodes.estimator_node import EstimatorNode
from brake_monitor.nodes.node_main import check_params_files, init_error_line, NodeExit
import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
import rclpy.logging

NAME = 'suite'
#: Built in this order, so that the consumers subscribe before can_ingest publishes.
FACTORIES = (EstimatorNode, AdvisorNode, CanIngestNode)


def run_suite(args=None, factories=FACTORIES):
    """Run the nodes built by ``factories`` on one executor until shutdown; return the status."""
    nodes = []
    status = 0
    executor = None
    try:
        check_params_files(sys.argv if args is None else args)
        try:
            rclpy.init(args=args)
        except RuntimeError as err:  # rclpy's RCLError: the params file or --ros-args
            raise BrakeMonitorError(init_error_line(err)) from None
        executor = SingleThreadedExecutor()
        for factory in factories:
            nodes.append(factory())
            executor.add_node(nodes[-1])
        done = [n.done for n in nodes if getattr(n, 'done', None) is not None]
        if done:
            executor.spin_until_future_complete(done[0])
            if done[0].done():
                status = int(done[0].result() or 0)
        else:
            executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except NodeExit as end:
        status = end.status
    except BrakeMonitorError as err:
        logger = nodes[-1].get_logger() if nodes else rclpy.logging.get_logger(NAME)
        logger.fatal(str(err))
        status = 1
    finally:
        for node in reversed(nodes):  # can_ingest stops first, the estimator flushes
            close = getattr(node, 'close', None)
            if close is not None:
                close()
        for node in nodes:
            node.destroy_node()
        if executor is not None:
            executor.shutdown()
        rclpy.try_shutdown()
    return status


def main(args=None):
    """Run can_ingest, estimator and advisor in this process."""
    sys.exit(run_suite(args))


if __name__ == '__main__':
    main()
