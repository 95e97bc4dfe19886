"""``aiauv_sim mocap``: Qualisys-like base pose from ground truth (thin wrapper of aiauv_sim.mocap).

Subscribes ``ground_truth/odom``; for every ground-truth message (one per control tick)
publishes exactly one ``mocap/pose`` (INTERFACES.md, "Lockstep"):

* a fresh frame, stamped with its measurement time (t_k - latency);
* nothing new (dropout, off-rate tick): the last pose again with its OLD stamp;
* no frame yet: the "no data" marker, ``header.frame_id`` '' (empty), stamp 0, identity pose.

A ground-truth message that breaks the contract (NaN, non-unit quaternion) is rejected and
counted; the tick is still served (the previous output again), so the pipeline never waits.
Counters on ``/diagnostics``: published, fresh, outliers, dropouts, no_data, rejected.
Lockstep watchdog: no ground truth for ``lockstep_timeout`` s of wall time after the first one
ends the node with exit code 1 and an error naming the topic.
"""
from __future__ import annotations

import sys
import time

from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from aiauv_description.ros import messages as M
from aiauv_description.ros import wire
from aiauv_description.ros.node import (MODES, Diagnostics, ParameterError,
                                        check_no_unknown_parameters, contract_qos,
                                        declare_from_file, run)
from aiauv_sim.mocap import NODE_KEYS, Mocap, MocapOutput, default_mocap_file, load_mocap_params

NODE_NAME = 'mocap'


class MocapNode(Node):
    """ROS wrapper: one :meth:`aiauv_sim.mocap.Mocap.step` per ground-truth message."""

    def __init__(self):
        super().__init__(NODE_NAME)
        path = default_mocap_file()
        values = declare_from_file(self, path, NODE_NAME)
        self.mode = values['mode']
        if self.mode not in MODES:
            raise ParameterError(f"parameter 'mode': expected one of {MODES}, got {self.mode!r}")
        seed = values['seed']
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ParameterError(f"parameter 'seed': expected an integer >= 0, got {seed!r}")
        self.lockstep_timeout = values['lockstep_timeout']
        if isinstance(self.lockstep_timeout, bool) or not isinstance(
                self.lockstep_timeout, (int, float)) or not self.lockstep_timeout > 0:
            raise ParameterError("parameter 'lockstep_timeout': expected a number > 0 [s], "
                                 f"got {self.lockstep_timeout!r}")
        if not isinstance(values['vehicle_file'], str):
            raise ParameterError("parameter 'vehicle_file': expected a string")
        try:
            params = load_mocap_params(path, {k: v for k, v in values.items()
                                              if k not in NODE_KEYS})
        except ValueError as exc:
            raise ParameterError(str(exc)) from exc
        check_no_unknown_parameters(self)
        self.core = Mocap(params, seed)

        qos = contract_qos(self.mode)
        gt_topic, gt_type = M.TOPICS['ground_truth']
        pose_topic, pose_type = M.TOPICS['mocap']
        self.diag = Diagnostics(self, ('published', 'fresh', 'outliers', 'dropouts', 'no_data',
                                       'rejected'))
        self.pub = self.create_publisher(pose_type, pose_topic, qos)
        self.sub = self.create_subscription(gt_type, gt_topic, self._on_ground_truth, qos,
                                            raw=True)  # CDR in/out: aiauv_description.ros.wire
        self._gt_topic = self.sub.topic_name
        self._last_out: MocapOutput | None = None
        self._last_rx: float | None = None  # steady clock [s]
        self._t_k = 0.0
        self._last_warn = -1e9
        if self.mode == 'lockstep':
            period = min(1.0, self.lockstep_timeout / 4.0)
            self._watchdog = self.create_timer(period, self._check_watchdog,
                                               clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(
            f'mocap: {params.rate:g} Hz, latency {params.latency_ticks} tick(s), '
            f'sigma_p {params.position_noise_std:g} m, sigma_o {params.orientation_noise_std:g} '
            f'rad, outliers {params.outlier_probability:g}/frame, seed {seed}, mode {self.mode}')

    def _warn(self, text: str) -> None:
        now = time.monotonic()
        if now - self._last_warn > 1.0:  # throttled (wall clock: works with sim time too)
            self._last_warn = now
            self.get_logger().warning(text)

    def _on_ground_truth(self, data: bytes) -> None:
        self._last_rx = time.monotonic()
        try:
            t_k = wire.stamp(data)
        except M.InvalidMessage:
            t_k = self._t_k  # unreadable: the previous tick's time
        self._t_k = t_k
        try:
            _, position, quat, _, _ = wire.odometry_to_arrays(data)
            out = self.core.step(t_k, position, quat)
        except (M.InvalidMessage, ValueError) as exc:
            self.diag.count('rejected')
            self._warn(f'rejected ground truth at t = {t_k:.3f} s: {exc}')
            out = self._last_out  # serve the tick anyway: "no new data"
            if out is not None:
                out = MocapOutput(False, out.stamp, out.position, out.quat, out.has_data,
                                  False, False)
        self._publish(t_k, out)

    def _publish(self, t_k: float, out: MocapOutput | None) -> None:
        if out is None or not out.has_data:
            msg = wire.pose_stamped(0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0), frame_id='')
            self.diag.count('no_data')
        else:
            msg = wire.pose_stamped(out.stamp, out.position, out.quat)
            self.diag.count('fresh', int(out.fresh))
            self.diag.count('outliers', int(out.outlier))
        if out is not None:
            self.diag.count('dropouts', int(out.dropout))
            self._last_out = out
        self.pub.publish(msg)
        self.diag.count('published')
        self.diag.tick(t_k)

    def _check_watchdog(self) -> None:
        if self._last_rx is None:
            return  # the run has not started
        waited = time.monotonic() - self._last_rx
        if waited > self.lockstep_timeout:
            text = (f'lockstep timeout: no message on {self._gt_topic} for {waited:.1f} s '
                    f'(lockstep_timeout = {self.lockstep_timeout:g} s)')
            self.get_logger().error(text)
            raise SystemExit(text)


def main(args=None):
    sys.exit(run(MocapNode, args))


if __name__ == '__main__':
    main()
