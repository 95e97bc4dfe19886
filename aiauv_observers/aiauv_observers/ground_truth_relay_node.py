"""ROS 2 node ``ground_truth_relay``: ground_truth/odom -> estimate/odom.

The paper's simulations "with measured velocities" (Sec. V): the true base pose and body
twist are the estimate. Each ground-truth message (the trigger and the clock) gives one
estimate with its stamp and content, parsed and rebuilt through
:mod:`aiauv_description.messages.wire`. An invalid one (NaN, bad quaternion) is rejected
(``rejected_invalid``): in lockstep the tick is still served with the last good estimate
(before the first: the "no estimate" Odometry), in real time it publishes nothing. No
computation: nothing for a core to hold.
"""
from __future__ import annotations

import sys
from typing import Any, Dict

from aiauv_description.messages import wire
from aiauv_description.ros.node import Input, TickNode, run


class GroundTruthRelayNode(TickNode):
    """The ``ground_truth_relay`` node (see the module docstring)."""

    def __init__(self):
        super().__init__('ground_truth_relay', 'aiauv_observers', counters=('rejected_invalid',))
        self.pub = self.publisher('estimate')
        self._last = None            # (position, quat_xyzw, v_body, w_body) of the last good one
        self.add_inputs([Input('ground_truth', wire.odometry_to_arrays, trigger=True,
                               counter='rejected_invalid')], self.on_tick, clock='ground_truth')

    def on_tick(self, t_k: float, x: Dict[str, Any]) -> None:
        if x['ground_truth'] is not None:
            self._last = x['ground_truth'][1:]
        self.pub.publish(wire.no_data_odometry(t_k) if self._last is None
                         else wire.odometry(t_k, *self._last))
        self.done(t_k)


def main(args=None):
    sys.exit(run(GroundTruthRelayNode, args))


if __name__ == '__main__':
    main()
