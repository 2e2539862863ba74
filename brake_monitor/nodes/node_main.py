# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
The ``main()`` every brake_monitor node shares.

``rclpy.init``, build the node, spin until Ctrl-C / SIGTERM / external shutdown (or until the
node's ``done`` future completes, e.g. a replay that ends), then ``destroy_node`` and
``rclpy.try_shutdown``. An expected failure (a bad parameter, an unreadable file) is one fatal
log line and exit status 1, without a traceback.
"""

from pathlib import Path
import re
import sys

from brake_monitor.errors import BrakeMonitorError, ConfigError
from brake_monitor.nodes.ros_params import params_files_from_args
import rclpy
from rclpy.executors import ExternalShutdownException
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
    node = None
    status = 0
    try:
        check_params_files(sys.argv if args is None else args)
        try:
            rclpy.init(args=args)
        except RuntimeError as err:  # rclpy's RCLError: the params file or --ros-args
            raise BrakeMonitorError(init_error_line(err)) from None
        node = factory()
        done = getattr(node, 'done', None)
        if done is not None:
            rclpy.spin_until_future_complete(node, done)
            if done.done():
                status = int(done.result() or 0)
        else:
            rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except NodeExit as end:
        status = end.status
    except BrakeMonitorError as err:
        logger = node.get_logger() if node is not None else rclpy.logging.get_logger(name)
        logger.fatal(str(err))
        status = 1
    finally:
        if node is not None:
            close = getattr(node, 'close', None)
            if close is not None:
                close()
            node.destroy_node()
        rclpy.try_shutdown()
    return status


def main_for(factory, name):
    """Return a console-script ``main()`` for the node built by ``factory``."""
    def main(args=None):
        sys.exit(run_node(factory, name, args))
    main.__doc__ = f'Run the {name} node.'
    return main
