# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
Shared by the estimator and advisor node tests: node processes and a publishing test graph.

A node runs as its own process (``python -c 'from brake_monitor.nodes.<name>_node import
main; main()'``, what ``ros2 run`` runs), its stdout and stderr kept apart; a
:class:`PublishingGraph` is the test's side over DDS: a publisher node for can_ingest's
topics, a listener node spun in a thread, and a paced replay of Measurements as the messages
:class:`~brake_monitor.ros_messages.conversions.MessageBuilder` makes. The can_ingest tests'
side (a Recorder of its topics) is :mod:`helpers.can_ingest_helpers`.
"""

import os
import subprocess
import sys
import threading
import time

from helpers.can_ingest_helpers import Recorder, ROOT, start_node


def node_process(name, *ros_args):
    """Start node ``name`` (estimator, advisor) with ``--ros-args ros_args``; return the Popen."""
    code = f'from brake_monitor.nodes.{name}_node import main; main()'
    cmd = [sys.executable, '-c', code]
    if ros_args:
        cmd += ['--ros-args', *ros_args]
    return subprocess.Popen(cmd, cwd=ROOT, env=dict(os.environ), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def stop_node(proc, timeout_s=10.0):
    """SIGINT (as Ctrl-C), kill after ``timeout_s``; return ``(stdout, stderr)``."""
    if proc.poll() is None:
        proc.send_signal(2)  # SIGINT
        try:
            proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.stdout.read(), proc.stderr.read()


def wait_until(done, timeout_s):
    """Poll ``done()`` every 20 ms for at most ``timeout_s``; return its last value."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and not done():
        time.sleep(0.02)
    return done()


def reliable_inputs(path, topics, node, lines=()):
    """
    Write a params file for ``node``: ``lines`` (its own settings) and qos_overrides.

    The overrides make the subscriptions of ``topics`` reliable with a deep queue (a replay
    faster than real time would lose messages in qos_profile_sensor_data's short queue).
    """
    out = [f'{node}:', '  ros__parameters:', *(f'    {line}' for line in lines),
           '    qos_overrides:']
    for topic in topics:
        out += [f'      /{topic.lstrip("/")}:', '        subscription:',
                '          reliability: reliable', '          depth: 2000']
    path.write_text('\n'.join(out) + '\n')
    return str(path)


def by_timestamp(measurements):
    """Return ``{timestamp: [Measurement, ...]}`` in the measurements' order."""
    out = {}
    for m in measurements:
        out.setdefault(m.timestamp, []).append(m)
    return out


def run_can_ingest(*ros_args, timeout_s=30.0, name='can_ingest_test_recorder'):
    """
    Run can_ingest to its end (``replay.exit_at_end``) with a Recorder subscribed.

    Return ``(messages, output)``: the Recorder's messages by topic and what the node
    printed; fails (assert) unless it exited with 0.
    """
    rec = Recorder(name=name)
    proc = start_node(*ros_args)
    try:
        rec.spin_for(timeout_s, until=lambda: proc.poll() is not None)
        rec.spin_for(0.5)  # the last messages in flight
        out = proc.communicate(timeout=10)[0]
    finally:
        if proc.poll() is None:
            proc.kill()
        rec.close()
    assert proc.returncode == 0, out
    return rec.messages, out


def watch_can_ingest(until, *ros_args, timeout_s=30.0, message='', name='can_ingest_watch'):
    """
    Run can_ingest with a Recorder until ``until(messages)``, then stop it as Ctrl-C does.

    Return the Recorder's messages by topic; fails (assert ``message``) when ``until`` never
    held within ``timeout_s``, or unless the node exited cleanly (0) on SIGINT.
    """
    rec = Recorder(name=name)
    proc = start_node(*ros_args)
    try:
        reached = rec.spin_for(timeout_s, until=lambda: until(rec.messages))
    finally:
        proc.send_signal(2)  # SIGINT
        out = proc.communicate(timeout=15)[0]
        rec.close()
    assert reached, message
    assert proc.returncode == 0, out  # clean shutdown on SIGINT
    return rec.messages


class PublishingGraph:
    """
    The test's nodes: ``node`` publishes can_ingest's ``topics``, ``listener`` is spun.

    Use as a context manager (rclpy.init ... rclpy.try_shutdown); subscribe on ``listener``,
    then :meth:`wait_matched` and :meth:`publish_paced`.
    """

    def __init__(self, name, topics, depth=2000, listener=True):
        self.name = name
        self.topics = dict(topics)
        self.depth = depth
        self.separate_listener = listener

    def __enter__(self):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import QoSProfile
        rclpy.init()
        self.node = rclpy.create_node(self.name)
        self.listener = (rclpy.create_node(f'{self.name}_listener') if self.separate_listener
                         else self.node)
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.listener)
        self.spinner = threading.Thread(target=self.executor.spin, daemon=True)
        self.pubs = {t: self.node.create_publisher(k, t, QoSProfile(depth=self.depth))
                     for t, k in self.topics.items()}
        return self

    def __exit__(self, *exc):
        import rclpy
        self.executor.shutdown()
        if self.spinner.is_alive():
            self.spinner.join(5.0)
        if self.listener is not self.node:
            self.listener.destroy_node()
        self.node.destroy_node()
        rclpy.try_shutdown()
        return False

    def wait_matched(self, subscriptions, proc, what='estimator', timeout_s=30.0,
                     also=lambda: True):
        """
        Spin the listener; assert that the node process ``proc`` (``what``) came up.

        Up: every one of ``subscriptions`` has a publisher, every publisher a subscriber and
        ``also()``; then 1 s more (discovery is not symmetric: the writers match the readers).
        """
        self.spinner.start()
        assert wait_until(lambda: all(s.get_publisher_count() > 0 for s in subscriptions)
                          and all(p.get_subscription_count() > 0 for p in self.pubs.values())
                          and also(), timeout_s), f'{what} did not come up: {proc.poll()}'
        time.sleep(1.0)

    def publish_paced(self, measurements, rate, t0=0.0, each=None, after=None):
        """
        Publish ``measurements`` on their topics at ``rate`` x real time from ``t0``.

        For every time's batch: ``each(timestamp, batch)``, if given, returns the measurements
        to publish through the MessageBuilder (it publishes the others itself); ``after
        (timestamp)``, if given, is called once the batch is out.
        """
        from brake_monitor.ros_messages import conversions
        builder = conversions.MessageBuilder()
        batches = by_timestamp(measurements)
        start = time.monotonic()
        for ts in sorted(batches):
            delay = start + (ts - t0) / rate - time.monotonic()
            if delay > 0.0:
                time.sleep(delay)
            batch = batches[ts] if each is None else each(ts, batches[ts])
            for topic, msg in builder.build(batch):
                self.pubs[topic].publish(msg)
            if after is not None:
                after(ts)
