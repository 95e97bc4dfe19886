"""ROS 2 node ``ekf``: mocap/pose (+ joint_states for the tick time) -> estimate/odom.

The estimator node (:mod:`aiauv_observers.estimator_node`) on the registry's ``ekf``
(:class:`aiauv_observers.ekf.Ekf`, one ``Ekf.step(t_k, measurement)`` a tick). joint_states
only gives the tick time, but its positions are checked (names, lengths, NaN): a bad message
moves no clock.
"""
from aiauv_observers.estimator_node import EstimatorNode, main_of


class EkfNode(EstimatorNode):
    """The ``ekf`` node; a subclass with another ``ESTIMATOR`` runs that estimator of the
    registry (an EKF variant: its node name and parameter file)."""

    ESTIMATOR = 'ekf'
    JOINT_STATES = {'fields': ('position',)}


main = main_of(EkfNode)


if __name__ == '__main__':
    main()
