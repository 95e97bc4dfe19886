"""ROS 2 node ``hosmo``: mocap/pose, joint_states, control/wrench (tick k-1) ->
estimate/odom and estimate/hosmo.

Thin wrapper around :class:`aiauv_observers.hosmo.HosmoEstimator`: one
``HosmoEstimator.step(t_k, measurement, q, joint_torques, tau_base_prev)`` a tick. Trigger:
mocap/pose (the "no data" marker and rejections as in :mod:`aiauv_observers.ekf_node`); side
inputs joint_states (its stamp is the tick time) and the controller's wrench of tick k-1 (a
zero wrench for tick 0; in lockstep its stamp is the previous tick's, so not checked).

Outputs (INTERFACES.md): estimate/odom (pose from x1_hat, body twist
``J^{-1}(eta2_hat) x2_hat``, no covariance) and estimate/hosmo (JointTrajectory,
``joint_names`` = the 6+(n-1) state components, ``points[0]`` = (x1_hat, x2_hat, x3_hat),
``points[1]`` = (z1, z2, z3) of Eq. (28), ``time_from_start`` 0). Before the first complete
measurement: the "no estimate" Odometry (empty frame_id) and a JointTrajectory with the state
names and NO points.
"""
from __future__ import annotations

import sys
from typing import Any, Dict

import numpy as np

from aiauv_description.messages import wire
from aiauv_description.model import build_model
from aiauv_description.ros.node import (
    Input,
    TickNode,
    as_parameter_error,
    run,
    vehicle_or_error,
)
from aiauv_description.ros.params import ParameterError
from aiauv_observers.ekf_node import NO_DATA, finite, mocap_input
from aiauv_observers.estimators import estimator_class, params_file


class HosmoNode(TickNode):
    """The ``hosmo`` node (see the module docstring); a subclass with another ``ESTIMATOR``
    runs that estimator of the registry (a HOSMO variant)."""

    ESTIMATOR = 'hosmo'

    def __init__(self):
        cls = estimator_class(self.ESTIMATOR)
        super().__init__(cls.node, 'aiauv_observers', kinds=cls.param_kinds,
                         param_file=params_file(cls),
                         counters=('no_data', 'rejected_invalid', 'rejected_joint_states',
                                   'rejected_wrench', 'singular', 'nonfinite_output'))
        if self.params['joint_model'] == 'base_rows':
            # its input term needs law B's w_q (Eq. 34), which no contract topic carries
            raise ParameterError("parameter 'joint_model': 'base_rows' needs law B's w_q, "
                                 'which no topic carries: one-process runs only')
        spec = vehicle_or_error(self.params['vehicle_file'])
        # the estimator checks L and wrap against the vehicle's 6+(n-1) states
        self.core = as_parameter_error(
            lambda: cls.from_params(self.params, build_model(spec))).hosmo
        self.state_names, joints = spec.state_names, spec.joint_names
        self.pub_odom = self.publisher('estimate')
        self.pub_hosmo = self.publisher('hosmo')
        self.add_inputs([
            Input('joint_states', lambda b: wire.joint_state_to_arrays(
                b, joints, required=('position',))),
            Input('wrench', lambda b: wire.wrench_to_array(b)[1], stamped=False,
                  prefill=wire.wrench_stamped(0.0, np.zeros(6))),
            mocap_input(),
        ], self.on_tick, clock='joint_states')

    def on_tick(self, t_k: float, x: Dict[str, Any]) -> None:
        meas, js = x['mocap'], x['joint_states'] or {'position': None, 'effort': None}
        if meas is NO_DATA:
            self.diag.count('no_data')
            meas = None
        est = self.core.step(t_k, meas, js['position'], js['effort'], x['wrench'])
        odom = traj = None
        if est.has_estimate:
            self.diag.count('singular', int(est.singular))
            h = est.hosmo
            if finite(est.position, est.quat_xyzw, est.v_body, est.w_body, h.x1_hat, h.x2_hat,
                      h.x3_hat, h.z1, h.z2, h.z3):
                odom = wire.odometry(t_k, est.position, est.quat_xyzw, est.v_body, est.w_body)
                traj = wire.joint_trajectory(
                    t_k, self.state_names, [(h.x1_hat, h.x2_hat, h.x3_hat), (h.z1, h.z2, h.z3)])
            else:
                self.diag.count('nonfinite_output')
        if odom is None:
            odom = wire.no_data_odometry(t_k)
            traj = wire.joint_trajectory(t_k, self.state_names, [])
        self.pub_odom.publish(odom)
        self.pub_hosmo.publish(traj)
        self.done(t_k)


def main(args=None):
    sys.exit(run(HosmoNode, args))


if __name__ == '__main__':
    main()
