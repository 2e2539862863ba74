# Copyright 2026 brake_monitor developers
# SPDX-License-Identifier: Apache-2.0
"""
``estimator`` node: road grade and drum temperatures from can_ingest's measurements.

Thin: parameters from the schema (:mod:`brake_monitor.nodes.ros_params`), diagnostics on
``/diagnostics``; the algorithms are in :mod:`brake_monitor.estimator` (no rclpy).
"""

from brake_monitor.nodes import diagnostics as diag
from brake_monitor.nodes.node_main import main_for
from brake_monitor.nodes.ros_params import declare_node_parameters
from rclpy.node import Node

NODE_NAME = 'estimator'


class EstimatorNode(Node):
    """Declare parameters, publish diagnostics (the estimator core is wired in next)."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        self.params = declare_node_parameters(self, NODE_NAME)
        self._diag = diag.DiagnosticsPublisher(self)
        self._hardware_id = self.params['hardware_id'] or 'truck'
        self.create_timer(self.params['diagnostics.period_s'], self._publish_diagnostics)

    def _publish_diagnostics(self):
        status = diag.make_status(f'{self.get_name()}: estimator', self._hardware_id, diag.STALE,
                                  'no speed measurement received')
        self._diag.publish([status])


main = main_for(EstimatorNode, NODE_NAME)
