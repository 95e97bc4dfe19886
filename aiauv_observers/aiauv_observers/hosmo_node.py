"""ROS 2 node ``hosmo``: mocap/pose, joint_states, control/wrench (tick k-1) ->
estimate/odom and estimate/hosmo.

Thin wrapper around :class:`aiauv_observers.hosmo.HosmoEstimator`: per tick one
``HosmoEstimator.step(t_k, measurement, q, joint_torques, tau_base_prev)`` call.

Lockstep inputs of tick k: the n-th mocap/pose and joint_states, and the controller's wrench of
tick k-1 (the wrench queue is prefilled with a zero wrench for tick 0). The tick time is the
joint_states stamp. Outputs (INTERFACES.md): estimate/odom (pose from x1_hat, body twist
``J^{-1}(eta2_hat) x2_hat``, no covariance) and estimate/hosmo (JointTrajectory,
``joint_names`` = the 6+(n-1) state components, ``points[0]`` = (x1_hat, x2_hat, x3_hat),
``points[1]`` = (z1, z2, z3), ``time_from_start`` 0). Before the first pose: the "no data"
markers, an Odometry with an empty frame_id (see ``ekf_node``) and a JointTrajectory with the
joint names and NO points.
"""
from __future__ import annotations

import sys
from typing import Any, Dict

import numpy as np
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node

from aiauv_description.ros import messages as m
from aiauv_description.ros import wire
from aiauv_description.model import build_model
from aiauv_description.ros.node import (Diagnostics, ParameterError, TickSync,
                                        check_no_unknown_parameters, contract_qos, run)
from aiauv_description.vehicle import VehicleFileError, load_vehicle
from aiauv_description.ros.node import LockstepWatchdog
from aiauv_observers.ekf_node import (_finite, declare_from_file,
                                      no_data_odometry)
from aiauv_observers.hosmo import (NODE_KEYS, HosmoEstimator, _read_section, default_hosmo_file,
                                   load_hosmo_params)

DESCRIPTIONS = {
    'mode': "'lockstep' or 'realtime'",
    'vehicle_file': "vehicle YAML for M(q) ('' = the paper's Eelume)",
    'lockstep_timeout': '[s] wall-clock wait for a missing lockstep input before exiting',
    'gains': "'paper' (6 L^1/3, 11 L^1/2, 6 L) or 'homogeneous' (2 L^1/3, 2.12 L^2/3, 1.1 L)",
    'control_period': '[s] observer step h (the control period)',
    'substeps': '[-] Euler substeps per h, measurement held',
    'discretization': "'euler' or 'taylor' (Livne-Levant proper discretisation)",
    'wrap': '[-] state indices whose error e1 is wrapped to (-pi, pi] (yaw = 5)',
    'use_joint_torques': 'use joint_states effort as the joint torques in J M^-1 tau',
    'joint_model': "'rigid' (joints held by their servos) or 'torque' (driven by measured torques)",
}


class HosmoNode(Node):
    """The ``hosmo`` node (see the module docstring)."""

    def __init__(self):
        super().__init__('hosmo')
        defaults = _read_section(default_hosmo_file(), 'hosmo')
        L_default = defaults.pop('L')
        values = declare_from_file(self, defaults, DESCRIPTIONS)
        # L may be a double or a double array (a gain file may write `L: 0.1`).
        values['L'] = self.declare_parameter(
            'L', L_default, ParameterDescriptor(
                description='gain scale L of Eq. (28) (Table II): one value or 6+(n-1)',
                dynamic_typing=True)).value
        self.mode = values['mode']
        qos = contract_qos(self.mode)
        try:
            spec = load_vehicle(values['vehicle_file'] or None)
        except (VehicleFileError, OSError) as exc:
            raise ParameterError(f"parameter 'vehicle_file': {exc}") from exc
        self.am = build_model(spec)
        try:
            params = load_hosmo_params(overrides={k: v for k, v in values.items()
                                                  if k not in NODE_KEYS})
            params.validate(spec.nv)
        except (ValueError, TypeError) as exc:
            raise ParameterError(str(exc)) from exc
        if not values['lockstep_timeout'] > 0.0:
            raise ParameterError("parameter 'lockstep_timeout': must be > 0")
        check_no_unknown_parameters(self)
        self.core = HosmoEstimator(self.am, params)
        self.state_names = spec.state_names
        self.joint_names = spec.joint_names
        self.diag = Diagnostics(self, ['published', 'no_data', 'rejected_invalid',
                                       'rejected_joint_states', 'rejected_wrench', 'singular',
                                       'nonfinite_output'])
        self.pub_odom = self.create_publisher(m.TOPICS['estimate'][1], m.TOPICS['estimate'][0],
                                              qos)
        self.pub_hosmo = self.create_publisher(m.TOPICS['hosmo'][1], m.TOPICS['hosmo'][0], qos)
        self._t_k = 0.0
        # raw subscriptions: CDR parsed and built by aiauv_description.ros.wire (speed)
        keys = ('mocap', 'joint_states', 'wrench')
        names = {k: m.TOPICS[k][0] for k in keys}
        if self.mode == 'lockstep':
            self.sync = TickSync(list(keys), self._on_tick,
                                 prefill={'wrench': wire.wrench_stamped(0.0, np.zeros(6))})
            self.watchdog = LockstepWatchdog(self, self.sync, names, values['lockstep_timeout'])
            for k in keys:
                self.create_subscription(m.TOPICS[k][1], names[k],
                                         lambda msg, k=k: self._push(k, msg), qos, raw=True)
        else:
            self._latest: Dict[str, Any] = {'wrench': wire.wrench_stamped(0.0, np.zeros(6))}
            # the trigger (mocap) last: ready subscriptions are served in creation order
            for k in ('joint_states', 'wrench'):
                self.create_subscription(m.TOPICS[k][1], names[k],
                                         lambda msg, k=k: self._latest.__setitem__(k, msg), qos,
                                         raw=True)
            self.create_subscription(m.TOPICS['mocap'][1], names['mocap'], self._on_mocap_rt, qos,
                                     raw=True)

    def _push(self, key: str, msg) -> None:
        self.sync.push(key, msg)
        self.watchdog.pushed()

    def _on_mocap_rt(self, msg) -> None:
        if 'joint_states' in self._latest:
            self._on_tick({'mocap': msg, **self._latest})

    def _on_tick(self, batch: Dict[str, Any]) -> None:
        js = batch['joint_states']
        t_k = self._t_k = wire.stamp(js, self._t_k)
        meas = None
        try:
            if wire.header(batch['mocap'])[1] == '':
                self.diag.count('no_data')
            else:
                meas = wire.pose_stamped_to_arrays(batch['mocap'])
        except m.InvalidMessage as exc:
            self.diag.count('rejected_invalid')
            self.get_logger().warn(f'mocap/pose rejected: {exc}', throttle_duration_sec=5.0)
        q = tq = None
        try:
            arr = wire.joint_state_to_arrays(js, self.joint_names, required=('position',))
            q, tq = arr['position'], arr['effort']
        except m.InvalidMessage as exc:
            self.diag.count('rejected_joint_states')
            self.get_logger().warn(f'joint_states rejected: {exc}', throttle_duration_sec=5.0)
        tau = None
        try:
            tau = wire.wrench_to_array(batch['wrench'])[1]
        except m.InvalidMessage as exc:
            self.diag.count('rejected_wrench')
            self.get_logger().warn(f'control/wrench rejected: {exc}', throttle_duration_sec=5.0)
        est = self.core.step(t_k, meas, q, tq, tau)
        odom = traj = None
        if est.has_estimate:
            if est.singular:
                self.diag.count('singular')
            h = est.hosmo
            if _finite(est.position, est.quat_xyzw, est.v_body, est.w_body, h.x1_hat, h.x2_hat,
                       h.x3_hat, h.z1, h.z2, h.z3):
                odom = wire.odometry(t_k, est.position, est.quat_xyzw, est.v_body, est.w_body)
                traj = wire.joint_trajectory(
                    t_k, self.state_names, [(h.x1_hat, h.x2_hat, h.x3_hat), (h.z1, h.z2, h.z3)])
            else:
                self.diag.count('nonfinite_output')
        if odom is None:  # "no estimate": the odometry marker and a trajectory without points
            odom = no_data_odometry(t_k)
            traj = wire.joint_trajectory(t_k, self.state_names, [])
        self.pub_odom.publish(odom)
        self.pub_hosmo.publish(traj)
        self.diag.count('published')
        self.diag.tick(t_k)


def main(args=None):
    sys.exit(run(lambda: HosmoNode(), args))


if __name__ == '__main__':
    main()
