"""ROS 2 node ``ground_truth_relay``: ground_truth/odom -> estimate/odom.

The paper's simulations "with measured velocities" (Sec. V): the true base pose and body
twist are the estimate. Each ground-truth message (the trigger and the clock) gives one
estimate with its stamp and content, parsed and rebuilt through
:mod:`aiauv_description.messages.wire`. An invalid one (NaN, bad quaternion) is rejected
(``rejected_invalid``): in lockstep the tick is still served with the last good estimate
(before the first: the "no estimate" Odometry), in real time it publishes nothing. No
computation; the core (:class:`aiauv_observers.cores.GroundTruthEstimator`) holds the last
good one.
"""
from __future__ import annotations

import sys
from typing import Any, Dict

from aiauv_description.messages import wire
from aiauv_description.ros.node import Input, TickNode, as_parameter_error, run
from aiauv_observers.estimators import EstimatorInputs, estimator_class, params_file


class GroundTruthRelayNode(TickNode):
    """The ``ground_truth_relay`` node (see the module docstring)."""

    ESTIMATOR = 'ground_truth'

    def __init__(self):
        cls = estimator_class(self.ESTIMATOR)
        super().__init__(cls.node, 'aiauv_observers', param_file=params_file(cls),
                         counters=('rejected_invalid',))
        self.core = as_parameter_error(lambda: cls.from_params(self.params, None))
        self.pub = self.publisher('estimate')
        self.add_inputs([Input('ground_truth', wire.odometry_to_arrays, trigger=True,
                               counter='rejected_invalid')], self.on_tick, clock='ground_truth')

    def on_tick(self, t_k: float, x: Dict[str, Any]) -> None:
        out = self.core.step(t_k, EstimatorInputs(ground_truth=x['ground_truth']))
        self.pub.publish(wire.odometry(t_k, out.position, out.quat_xyzw, out.v_body, out.w_body)
                         if out.has_estimate else wire.no_data_odometry(t_k))
        self.done(t_k)


def main(args=None):
    sys.exit(run(GroundTruthRelayNode, args))


if __name__ == '__main__':
    main()
