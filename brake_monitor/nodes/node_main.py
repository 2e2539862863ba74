# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The ``main()`` every brake_monitor node shares.

``rclpy.init``, build the node, spin until Ctrl-C / SIGTERM / external shutdown (or until the
node's ``done`` future completes, e.g. a replay that ends), then ``destroy_node`` and
``rclpy.try_shutdown``; :func:`run_nodes` does the same for several nodes on one executor (the
single-process suite). After start-up the objects alive are frozen out of the garbage
collector (:func:`freeze_startup_objects`). An expected failure (a bad parameter, an
unreadable file) is one fatal log line and exit status 1, without a traceback.
"""

import gc
from pathlib import Path
import re
import sys
import time

from brake_monitor.errors import BrakeMonitorError, ConfigError
from brake_monitor.nodes.ros_params import params_files_from_args
import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
import rclpy.logging
import yaml


class NodeExit(Exception):
    """Raised inside a callback to end the node with ``status`` (0 = normal end)."""

    def __init__(self, status=0):
        super().__init__(status)
        self.status = status


def check_params_files(args):
    """Raise ConfigError when a ``--params-file`` of ``args`` is unreadable or not YAML."""
    for path in params_files_from_args(args):
        try:
            text = Path(path).read_text()
        except OSError as err:
            raise ConfigError('--params-file', f'{path}: {err.strerror}') from None
        try:
            yaml.safe_load(text)
        except yaml.YAMLError as err:
            mark = getattr(err, 'problem_mark', None)
            line = f' at line {mark.line + 1}' if mark else ''
            raise ConfigError('--params-file', f'{path}: not valid YAML{line}') from None


def init_error_line(err):
    """Return rcl's init error (a malformed params file or argument) as one line."""
    text = ' '.join(str(err).split())
    text = re.sub(r',? at /\S+:\d+', '', text)  # rcl's source locations
    return text.replace('failed to initialize rcl: ', 'cannot start: ')


def run_node(factory, name, args=None):
    """
    Run the node built by ``factory()`` until shutdown; return the exit status.

    ``name`` is used for the logger when the node cannot be built. A node may offer a
    ``done`` attribute (an ``rclpy.task.Future``): spinning stops when it completes, and its
    result (an int) is the exit status.
    """
    return run_nodes((factory,), name, args)


def freeze_startup_objects():
    """
    Move every object alive after start-up out of the garbage collector's reach (gc.freeze).

    Modules, classes, parameters and the nodes themselves live until the end: without this,
    each full collection traverses them again (pauses of milliseconds in the latency tail,
    issue 11); what is allocated afterwards is collected as before.
    """
    gc.collect()
    gc.freeze()


#: Wall time the other nodes of one executor keep running after the first node is done (s):
#: at the end of a replay the estimator's and the advisor's last steps are still queued.
DRAIN_S = 1.0


def run_nodes(factories, name, args=None):
    """
    Run the nodes built by ``factories`` (in that order) on one executor; return the status.

    The status is that of the first node with a ``done`` future (see :func:`run_node`); on
    the way out every node's ``close()`` is called in reverse order (a source stops before
    its consumers finish what they buffered), then every node is destroyed.
    """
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
        freeze_startup_objects()
        done = [n.done for n in nodes if getattr(n, 'done', None) is not None]
        if done:
            executor.spin_until_future_complete(done[0])
            if done[0].done():
                status = int(done[0].result() or 0)
                if len(nodes) > 1:  # one executor: the others take what it sent them last
                    drain_until = time.monotonic() + DRAIN_S
                    while time.monotonic() < drain_until:
                        executor.spin_once(timeout_sec=0.05)
        else:
            executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except NodeExit as end:
        status = end.status
    except BrakeMonitorError as err:
        logger = nodes[-1].get_logger() if nodes else rclpy.logging.get_logger(name)
        logger.fatal(str(err))
        status = 1
    finally:
        for node in reversed(nodes):
            close = getattr(node, 'close', None)
            if close is not None:
                close()
        for node in nodes:
            node.destroy_node()
        if executor is not None:
            executor.shutdown()
        rclpy.try_shutdown()
    return status


def main_for(factory, name):
    """Return a console-script ``main()`` for the node built by ``factory``."""
    def main(args=None):
        sys.exit(run_node(factory, name, args))
    main.__doc__ = f'Run the {name} node.'
    return main
