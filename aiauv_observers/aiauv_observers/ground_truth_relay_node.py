"""ROS 2 node ``ground_truth_relay``: ground_truth/odom -> estimate/odom.

The paper's simulations "with measured velocities" (Sec. V): the true base pose and body
twist are the estimate. Each ground-truth message (one per tick in lockstep) gives exactly one
estimate with the same stamp and content, parsed and rebuilt through
``aiauv_description.ros.wire`` (raw CDR in and out, so it is validated without building message
objects): an invalid one (NaN, bad quaternion) is rejected and counted, and the last
good estimate is repeated with the new stamp (before the first: the "no data" marker of
``ekf_node``). No computation: nothing for a core to hold.
"""
from __future__ import annotations

import sys

from rclpy.node import Node

from aiauv_description.ros import messages as m
from aiauv_description.ros import wire
from aiauv_description.ros.node import (Diagnostics, ParameterError, check_no_unknown_parameters,
                                        contract_qos, run)
from aiauv_description.vehicle import package_config
from aiauv_observers.ekf import _read_section
from aiauv_observers.ekf_node import declare_from_file, no_data_odometry

DESCRIPTIONS = {
    'mode': "'lockstep' or 'realtime'",
    'vehicle_file': "vehicle YAML ('' = the paper's Eelume); not used by the relay",
    'lockstep_timeout': '[s] common lockstep parameter (the relay has a single input)',
}


class GroundTruthRelayNode(Node):
    """The ``ground_truth_relay`` node (see the module docstring)."""

    def __init__(self):
        super().__init__('ground_truth_relay')
        defaults = _read_section(package_config('aiauv_observers', 'ground_truth_relay.yaml'),
                                 'ground_truth_relay')
        values = declare_from_file(self, defaults, DESCRIPTIONS)
        qos = contract_qos(values['mode'])
        if not values['lockstep_timeout'] > 0.0:
            raise ParameterError("parameter 'lockstep_timeout': must be > 0")
        check_no_unknown_parameters(self)
        self.diag = Diagnostics(self, ['published', 'rejected_invalid'])
        self.pub = self.create_publisher(m.TOPICS['estimate'][1], m.TOPICS['estimate'][0], qos)
        self.create_subscription(m.TOPICS['ground_truth'][1], m.TOPICS['ground_truth'][0],
                                 self._on_ground_truth, qos, raw=True)
        self._last = None
        self._t_k = 0.0

    def _on_ground_truth(self, data: bytes) -> None:
        try:
            t_k, pos, quat, v, w = wire.odometry_to_arrays(data)
            self._t_k = t_k
            self._last = (pos, quat, v, w)
        except m.InvalidMessage as exc:
            self.diag.count('rejected_invalid')
            self.get_logger().warn(f'ground_truth/odom rejected: {exc}', throttle_duration_sec=5.0)
            try:  # an unreadable stamp: the tick is the previous one's stamp
                self._t_k = wire.stamp(data)
            except m.InvalidMessage:
                pass
        t_k = self._t_k
        if self._last is None:
            out = no_data_odometry(t_k)
        else:
            out = wire.odometry(t_k, *self._last)
        self.pub.publish(out)
        self.diag.count('published')
        self.diag.tick(t_k)


def main(args=None):
    sys.exit(run(lambda: GroundTruthRelayNode(), args))


if __name__ == '__main__':
    main()
