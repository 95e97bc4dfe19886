"""ROS 2 node ``ground_truth_relay``: ground_truth/odom -> estimate/odom.

The paper's simulations "with measured velocities" (Sec. V): the true base pose and body
twist are the estimate. The estimator node (:mod:`aiauv_observers.estimator_node`) on the
registry's ``ground_truth``: each ground-truth message (the trigger and the clock) gives one
estimate with its stamp and content, parsed and rebuilt through
:mod:`aiauv_description.messages.wire`; an invalid one is rejected (``rejected_invalid``):
in lockstep the tick is still served with the last good estimate (before the first: the "no
estimate" Odometry), in real time it publishes nothing. No computation; the core
(:class:`aiauv_observers.cores.GroundTruthEstimator`) holds the last good one.
"""
from aiauv_observers.estimator_node import EstimatorNode, main_of


class GroundTruthRelayNode(EstimatorNode):
    """The ``ground_truth_relay`` node (see the module docstring)."""

    ESTIMATOR = 'ground_truth'


main = main_of(GroundTruthRelayNode)


if __name__ == '__main__':
    main()
