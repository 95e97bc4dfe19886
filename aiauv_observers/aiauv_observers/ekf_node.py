"""ROS 2 node ``ekf``: mocap/pose (+ joint_states for the tick time) -> estimate/odom.

Thin wrapper around :class:`aiauv_observers.ekf.Ekf`: one ``Ekf.step(t_k, measurement)`` a
tick. Trigger: mocap/pose; joint_states only gives the tick time (its stamp, the plant's).
A pose with an empty frame_id is the mocap's valid "no data" marker: the filter predicts
without a measurement (``no_data``). An invalid pose (NaN, bad quaternion) is rejected
(``rejected_invalid``): in lockstep the tick is still served as "no data", in real time it
starts nothing. Before the first pose the output is the "no estimate" Odometry (empty
frame_id, :func:`~aiauv_description.messages.wire.no_data_odometry`).
"""
from __future__ import annotations

import sys
from typing import Any, Dict

import numpy as np

from aiauv_description.messages import wire
from aiauv_description.ros.node import Input, TickNode, as_parameter_error, run, vehicle_or_error
from aiauv_observers.estimators import estimator_class, params_file

#: Parsed mocap/pose "no data" marker (a valid message: the estimator predicts).
NO_DATA = object()


def parse_mocap(data: bytes):
    """mocap/pose CDR -> ``(stamp, position, quat_xyzw)`` or :data:`NO_DATA`; raises
    InvalidMessage."""
    return NO_DATA if wire.header(data)[1] == '' else wire.pose_stamped_to_arrays(data)


def mocap_input() -> Input:
    """The estimators' trigger. Not stamp-checked: a pose carries its measurement time
    t_m <= t_k (latency), and the "no data" marker an old stamp."""
    return Input('mocap', parse_mocap, trigger=True, stamped=False, counter='rejected_invalid')


def finite(*arrays) -> bool:
    """Every value of ``arrays`` finite (no node publishes NaN)."""
    return all(bool(np.all(np.isfinite(a))) for a in arrays)


class EkfNode(TickNode):
    """The ``ekf`` node (see the module docstring); a subclass with another ``ESTIMATOR``
    runs that estimator of the registry (an EKF variant: its node name and parameter file)."""

    ESTIMATOR = 'ekf'

    def __init__(self):
        cls = estimator_class(self.ESTIMATOR)
        super().__init__(cls.node, 'aiauv_observers', param_file=params_file(cls),
                         counters=('no_data', 'rejected_invalid', 'rejected_joint_states',
                                   'rejected_outlier', 'resets', 'nonfinite_output'))
        self.core = as_parameter_error(lambda: cls.from_params(self.params, None)).ekf
        self.pub = self.publisher('estimate')
        names = vehicle_or_error(self.params['vehicle_file']).joint_names

        def tick_time(data: bytes) -> float:
            """Only the stamp is used, but the whole message is checked (names, lengths,
            NaN): a bad one moves no clock."""
            wire.joint_state_to_arrays(data, names, fields=('position',))
            return wire.stamp(data)
        self.add_inputs([Input('joint_states', tick_time), mocap_input()], self.on_tick,
                        clock='joint_states')

    def on_tick(self, t_k: float, x: Dict[str, Any]) -> None:
        meas = x['mocap']
        if meas is NO_DATA:
            self.diag.count('no_data')
            meas = None
        out = self.core.step(t_k, meas)
        self.diag.count('rejected_outlier', int(out.rejected))
        self.diag.count('resets', int(out.reset and out.rejected))  # re-initialised on outliers
        msg = wire.no_data_odometry(t_k)
        if out.has_estimate:
            if finite(out.position, out.quat_xyzw, out.v_body, out.w_body, out.P_pose,
                      out.P_twist):
                msg = wire.odometry(t_k, out.position, out.quat_xyzw, out.v_body, out.w_body,
                                    out.P_pose, out.P_twist)
            else:
                self.diag.count('nonfinite_output')
        self.pub.publish(msg)
        self.done(t_k)


def main(args=None):
    sys.exit(run(EkfNode, args))


if __name__ == '__main__':
    main()
