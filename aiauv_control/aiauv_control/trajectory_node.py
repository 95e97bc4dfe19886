"""ROS 2 node ``trajectory``: reference schedule, filter and joint references (thin wrapper).

On every ``/clock`` message (one per control tick, from the plant) it publishes exactly one
``reference`` (MultiDOFJointTrajectory: desired base pose in ``world``, zeta_d and zeta_d_dot
in the desired body frame) and one ``joint_reference`` (JointTrajectory: q_d, q_d_dot,
q_d_ddot), both stamped with the tick time. The per-tick computation is ONE call,
:meth:`aiauv_control.trajectory.Trajectory.sample` (a pure function of t).

``setpoint`` (PoseStamped, optional): a run-time base setpoint, applied from the next tick
(``Trajectory.set_setpoint`` at that tick's time) and filtered like the schedule; an invalid
one is rejected and counted.
"""
from __future__ import annotations

import sys
import time
from typing import Optional, Tuple

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from aiauv_description.ros import messages as m
from aiauv_description.ros import wire
from aiauv_description.ros.node import (Diagnostics, ParameterError,
                                        check_no_unknown_parameters, contract_qos, declare, run)
from aiauv_description.vehicle import load_vehicle, package_config

from .controller import read_param_section
from .scenario import load_scenario
from .trajectory import Trajectory, load_trajectory_params

DESCRIPTIONS = {
    'mode': "'lockstep' or 'realtime' (both publish on each /clock)",
    'scenario_file': "scenario YAML with the schedule ('' = scenarios/c_shape_gsta.yaml)",
    'vehicle_file': "vehicle YAML for the joint names ('' = the paper's Eelume)",
    'time_constant_position': '[s] reference filter time constant, x y z',
    'time_constant_attitude': '[s] reference filter time constant, roll pitch yaw',
    'time_constant_joints': '[s] reference filter time constant, joints',
    'lockstep_timeout': '[s wall] no /clock for this long after the first ends the node',
}


class TrajectoryNode(Node):
    """The ``trajectory`` node (see the module docstring)."""

    def __init__(self):
        super().__init__('trajectory')
        defaults = read_param_section(package_config('aiauv_control', 'trajectory.yaml'),
                                      'trajectory')
        values = {k: declare(self, k, v, DESCRIPTIONS.get(k, k)) for k, v in defaults.items()}
        check_no_unknown_parameters(self)
        try:
            scenario = load_scenario(values['scenario_file'] or None)
            params = load_trajectory_params(overrides=values)
            self.traj = Trajectory(scenario.reference, params)
            spec = load_vehicle(values['vehicle_file'] or None)
        except (ValueError, OSError) as exc:
            raise ParameterError(str(exc)) from exc
        if spec.n_joints != self.traj.n_joints:
            raise ParameterError(
                f"parameter 'vehicle_file': {spec.n_joints} joints, but the scenario's "
                f"joint_angles_deg has {self.traj.n_joints}")
        self.joint_names = spec.joint_names
        self.lockstep_timeout = float(values['lockstep_timeout'])
        if not self.lockstep_timeout > 0.0:
            raise ParameterError("parameter 'lockstep_timeout': must be > 0")
        self.mode = values['mode']
        qos = contract_qos(self.mode)
        self.diag = Diagnostics(self, ['published', 'rejected_clock', 'rejected_setpoint',
                                       'setpoints'])
        self._t: Optional[float] = None
        self.pub_ref = self.create_publisher(m.TOPICS['reference'][1], m.TOPICS['reference'][0],
                                             qos)
        self.pub_jref = self.create_publisher(m.TOPICS['joint_reference'][1],
                                              m.TOPICS['joint_reference'][0], qos)
        self.create_subscription(m.CLOCK_TOPIC[1], m.CLOCK_TOPIC[0], self._on_clock, qos,
                                 raw=True)  # CDR in/out via aiauv_description.ros.wire (speed)
        self.create_subscription(m.TOPICS['setpoint'][1], m.TOPICS['setpoint'][0],
                                 self._on_setpoint, qos)
        self._pending: Optional[Tuple[np.ndarray, np.ndarray]] = None
        self._last_clock: Optional[float] = None
        self.create_timer(min(1.0, max(0.05, self.lockstep_timeout / 10.0)), self._watchdog,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _on_setpoint(self, msg) -> None:
        try:
            _, pos, quat = m.pose_stamped_to_arrays(msg)
        except m.InvalidMessage as exc:
            self.diag.count('rejected_setpoint')
            self.get_logger().warn(f'setpoint rejected: {exc}', throttle_duration_sec=5.0)
            return
        self._pending = (pos, quat)

    def _on_clock(self, data: bytes) -> None:
        self._last_clock = time.monotonic()
        try:
            t = wire.stamp(data)
        except m.InvalidMessage as exc:  # serve the tick anyway (lockstep waits for it)
            self.diag.count('rejected_clock')
            self.get_logger().warn(f'/clock rejected: {exc}', throttle_duration_sec=5.0)
            t = self._t if self._t is not None else 0.0
        self._t = t
        if self._pending is not None:
            self.traj.set_setpoint(t, *self._pending)
            self._pending = None
            self.diag.count('setpoints')
        r = self.traj.sample(t)
        self.pub_ref.publish(wire.base_reference(t, r.position, r.quat_xyzw, r.zeta_d, r.zeta_d_dot))
        self.pub_jref.publish(wire.joint_trajectory(t, self.joint_names,
                                                 [(r.q_d, r.q_d_dot, r.q_d_ddot)]))
        self.diag.count('published')
        self.diag.tick(t)

    def _watchdog(self) -> None:
        if self.mode != 'lockstep' or self._last_clock is None:
            return
        if time.monotonic() - self._last_clock > self.lockstep_timeout:
            msg = f'lockstep: no message on /clock for {self.lockstep_timeout:.1f} s'
            self.get_logger().error(msg)
            raise SystemExit(msg)


def main(args=None):
    sys.exit(run(lambda: TrajectoryNode(), args))


if __name__ == '__main__':
    main()
