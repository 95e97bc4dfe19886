"""ROS 2 node ``ekf``: mocap/pose (+ joint_states for the tick time) -> estimate/odom.

Thin wrapper around :class:`aiauv_observers.ekf.Ekf`: per tick it converts the messages with
``aiauv_description.ros.messages`` and makes one ``Ekf.step(t_k, measurement)`` call.

Lockstep: the n-th mocap/pose and the n-th joint_states belong to tick n; the tick time is the
joint_states stamp (the plant's). A mocap/pose with an empty frame_id (the "no data" marker),
a repeated stamp or an invalid content (NaN, bad quaternion: rejected and counted) is "no new
data". Before the first pose the node publishes the "no data" marker: an Odometry stamped t_k
with an EMPTY header.frame_id, identity pose, zero twist, zero covariance.
"""
from __future__ import annotations

import sys
from typing import Any, Dict

import numpy as np

from rclpy.node import Node

from aiauv_description.ros import messages as m
from aiauv_description.ros import wire
from aiauv_description.ros.node import (LockstepWatchdog, Diagnostics, ParameterError, TickSync,
                                        check_no_unknown_parameters, contract_qos, declare, run)
from aiauv_observers.ekf import Ekf, NODE_KEYS, _read_section, default_ekf_file, load_ekf_params

DESCRIPTIONS = {
    'mode': "'lockstep' or 'realtime'",
    'vehicle_file': "vehicle YAML ('' = the paper's Eelume); not used by the kinematic EKF",
    'lockstep_timeout': '[s] wall-clock wait for a missing lockstep input before exiting',
    'position_noise_std': '[m] mocap position noise std per axis',
    'orientation_noise_std': '[rad] mocap attitude noise std per body axis',
    'linear_accel_psd': '[m^2/s^3] random-walk body acceleration spectral density',
    'angular_accel_psd': '[rad^2/s^3] random-walk body angular acceleration spectral density',
    'initial_velocity_std': '[m/s] body velocity std at the first pose',
    'initial_angular_velocity_std': '[rad/s] body angular velocity std at the first pose',
    'gate_probability': '[-] chi-square innovation gate probability (6 dof)',
    'max_consecutive_rejections': '[-] rejections in a row before re-initialising on the pose',
}


def declare_from_file(node: Node, defaults: Dict[str, Any],
                      descriptions: Dict[str, str]) -> Dict[str, Any]:
    """Declare every key of the package's config section (its value as the default)."""
    values = {}
    for key, default in defaults.items():
        values[key] = declare(node, key, default, descriptions.get(key, key))
    return values


class EkfNode(Node):
    """The ``ekf`` node (see the module docstring)."""

    def __init__(self):
        super().__init__('ekf')
        defaults = _read_section(default_ekf_file(), 'ekf')
        values = declare_from_file(self, defaults, DESCRIPTIONS)
        self.mode = values['mode']
        qos = contract_qos(self.mode)
        try:
            params = load_ekf_params(overrides={k: v for k, v in values.items()
                                                if k not in NODE_KEYS})
        except ValueError as exc:
            raise ParameterError(str(exc)) from exc
        if not values['lockstep_timeout'] > 0.0:
            raise ParameterError("parameter 'lockstep_timeout': must be > 0")
        check_no_unknown_parameters(self)
        self.core = Ekf(params)
        self.diag = Diagnostics(self, ['published', 'no_data', 'rejected_invalid',
                                       'rejected_outlier', 'resets', 'nonfinite_output'])
        self.pub = self.create_publisher(m.TOPICS['estimate'][1], m.TOPICS['estimate'][0], qos)
        self._t_k = 0.0
        # raw subscriptions: CDR parsed and built by aiauv_description.ros.wire (speed)
        names = {'mocap': m.TOPICS['mocap'][0], 'joint_states': m.TOPICS['joint_states'][0]}
        if self.mode == 'lockstep':
            self.sync = TickSync(['mocap', 'joint_states'], self._on_tick)
            self.watchdog = LockstepWatchdog(self, self.sync, names, values['lockstep_timeout'])
            self.create_subscription(m.TOPICS['mocap'][1], names['mocap'],
                                     lambda msg: self._push('mocap', msg), qos, raw=True)
            self.create_subscription(m.TOPICS['joint_states'][1], names['joint_states'],
                                     lambda msg: self._push('joint_states', msg), qos,
                                     raw=True)
        else:
            self._latest_js = None
            # the trigger (mocap) last: ready subscriptions are served in creation order
            self.create_subscription(m.TOPICS['joint_states'][1], names['joint_states'],
                                     lambda msg: setattr(self, '_latest_js', msg), qos,
                                     raw=True)
            self.create_subscription(m.TOPICS['mocap'][1], names['mocap'], self._on_mocap_rt, qos,
                                     raw=True)

    def _push(self, key: str, msg) -> None:
        self.sync.push(key, msg)
        self.watchdog.pushed()

    def _on_mocap_rt(self, msg) -> None:
        if self._latest_js is not None:
            self._on_tick({'mocap': msg, 'joint_states': self._latest_js})

    def _measurement(self, msg: bytes):
        try:
            if wire.header(msg)[1] == '':
                self.diag.count('no_data')
                return None
            return wire.pose_stamped_to_arrays(msg)
        except m.InvalidMessage as exc:
            self.diag.count('rejected_invalid')
            self.get_logger().warn(f'mocap/pose rejected: {exc}', throttle_duration_sec=5.0)
            return None

    def _on_tick(self, batch: Dict[str, Any]) -> None:
        t_k = self._t_k = wire.stamp(batch['joint_states'], self._t_k)
        out = self.core.step(t_k, self._measurement(batch['mocap']))
        if out.rejected:
            self.diag.count('rejected_outlier')
        if out.reset and out.rejected:            # re-initialised after too many rejections
            self.diag.count('resets')
        msg = None
        if out.has_estimate:
            if _finite(out.position, out.quat_xyzw, out.v_body, out.w_body, out.P_pose,
                       out.P_twist):
                msg = wire.odometry(t_k, out.position, out.quat_xyzw, out.v_body, out.w_body,
                                    out.P_pose, out.P_twist)
            else:
                self.diag.count('nonfinite_output')
        if msg is None:
            msg = no_data_odometry(t_k)
        self.pub.publish(msg)
        self.diag.count('published')
        self.diag.tick(t_k)


def no_data_odometry(t_k: float) -> bytes:
    """The "no estimate yet" marker (CDR): stamp ``t_k``, empty frame_id, identity, zero
    twist."""
    return wire.odometry(t_k, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], [0.0] * 3, [0.0] * 3,
                         frame_id='')


def _finite(*arrays) -> bool:
    return all(bool(np.all(np.isfinite(np.asarray(a, dtype=float)))) for a in arrays)


def main(args=None):
    sys.exit(run(lambda: EkfNode(), args))


if __name__ == '__main__':
    main()
