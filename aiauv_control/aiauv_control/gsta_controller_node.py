"""ROS 2 node ``gsta_controller``: the GSTA laws of Sec. III (thin wrapper of laws.Controller).

Inputs per tick (INTERFACES.md "Lockstep", step 5): ``estimate/odom``, ``reference``,
``joint_reference``, ``joint_states`` (its stamp is the tick time), with law ``gsta_hosmo`` also
``estimate/hosmo``, and ``allocation/error`` of tick k-1 (prefilled with a zero wrench for tick
0; used only for the anti-windup). Outputs, stamped t_k: ``control/wrench`` (6 base DOF in
``base_link``; the joints follow q_d through the vehicle's own servos, Sec. V-A) and
``control/sliding_surface`` (JointState: name = the state components, position = sigma,
velocity = the GSTA integrator z, effort = u_gsta; with law ``gsta`` the attitude rows are
quaternion-error components).

Every message is parsed with ``aiauv_description.ros.messages``; a rejected one (NaN, wrong
length, names) or an estimate with the "no data" marker (empty frame_id) is counted on
/diagnostics and passed to the core as missing: the core holds its last good output, and past
``input_timeout`` (tick time) it outputs a zero wrench (logged as an error once). The per-tick
computation is ONE call, :meth:`aiauv_control.laws.Controller.step`.

Real-time mode: the trigger is ``estimate/odom`` (law ``gsta``) or ``estimate/hosmo`` (law
``gsta_hosmo``), computed with the newest message of every other input.
"""
from __future__ import annotations

import sys
import time
from typing import Any, Dict, Optional

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from aiauv_description.ros import messages as m
from aiauv_description.ros import wire
from aiauv_description.ros.node import (Diagnostics, ParameterError, TickSync,
                                        check_no_unknown_parameters, check_tick_stamps,
                                        contract_qos, declare, run)
from aiauv_description.vehicle import package_config

from .controller import Controller, load_controller_params, read_param_section
from .law_io import BaseReference, Estimate, HosmoState, JointMeasurement, JointReference

DESCRIPTIONS = {
    'mode': "'lockstep' (inputs matched per tick) or 'realtime' (compute on each estimate)",
    'law': "'gsta' (law A, Sec. III-A) or 'gsta_hosmo' (law B, Sec. III-B)",
    'k1': 'GSTA gain k1 of Eq. (20), 1 value (broadcast) or 6+(n-1)',
    'k2': 'GSTA gain k2 of Eq. (20), 1 value (broadcast) or 6+(n-1)',
    'beta': 'GSTA gain beta of Eq. (21), 1 value (broadcast) or 6+(n-1)',
    'control_period': '[s] control tick = GSTA integrator step',
    'vehicle_file': "the controller's vehicle model ('' = the paper's Eelume)",
    'antiwindup': 'conditional integration of z while the allocation saturates',
    'windup_threshold': '[N, N m] allocation-error component that counts as saturated',
    'input_timeout': '[s tick time] without good inputs -> zero wrench',
    'max_input_age': '[s] estimate/reference older than this at the tick are stale',
    'attitude_eta_min': 'law A: error-quaternion scalar part below which T^-1 -> T^T',
    'euler_cos_min': 'law B: |cos theta| below which J(eta2) counts as singular',
    'use_joint_torque': 'law B: use joint_states.effort as the joint torques',
    'joint_model': "law B: 'rigid' (joints held by their servos) or 'torque' (Schur complement)",
    'lockstep_timeout': '[s wall] waiting longer for a missing input ends the node',
}

INPUT_TOPICS = {'estimate': 'estimate', 'reference': 'reference',
                'joint_reference': 'joint_reference', 'joint_states': 'joint_states',
                'hosmo': 'hosmo', 'allocation_error': 'allocation_error'}


class GstaControllerNode(Node):
    """The ``gsta_controller`` node (see the module docstring)."""

    def __init__(self):
        super().__init__('gsta_controller')
        defaults = read_param_section(package_config('aiauv_control', 'gsta_controller.yaml'),
                                      'gsta_controller')
        values = {k: declare(self, k, v, DESCRIPTIONS.get(k, k)) for k, v in defaults.items()}
        check_no_unknown_parameters(self)
        try:
            params = load_controller_params(overrides=values)
            self.core = Controller(params)
        except (ValueError, OSError) as exc:
            raise ParameterError(str(exc)) from exc
        qos = contract_qos(values['mode'])
        self.mode = values['mode']
        self.lockstep_timeout = float(values['lockstep_timeout'])
        if not self.lockstep_timeout > 0.0:
            raise ParameterError("parameter 'lockstep_timeout': must be > 0")
        spec = self.core.spec
        self.joint_names = spec.joint_names
        self.state_names = spec.state_names
        self.law_b = self.core.needs_hosmo
        self.inputs = ['estimate', 'reference', 'joint_reference', 'joint_states']
        if self.law_b:
            self.inputs.append('hosmo')
        self.inputs.append('allocation_error')
        self.diag = Diagnostics(self, ['published', 'held', 'timeout', 'no_data', 'stale',
                                       'stamp_mismatch',
                                       'antiwindup', 'euler_singular'] +
                                [f'rejected_{k}' for k in self.inputs])
        self.pub_wrench = self.create_publisher(m.TOPICS['wrench'][1], m.TOPICS['wrench'][0], qos)
        self.pub_sigma = self.create_publisher(m.TOPICS['sliding_surface'][1],
                                               m.TOPICS['sliding_surface'][0], qos)
        self.sync = TickSync(self.inputs, self._on_tick,
                             prefill={'allocation_error': wire.wrench_stamped(0.0, np.zeros(6))})
        trigger = 'hosmo' if self.law_b else 'estimate'
        # the trigger last: an executor serves ready subscriptions in creation order, so in
        # real time the inputs that arrived with the trigger are taken before it computes
        for key in sorted(self.inputs, key=lambda k: k == trigger):
            name, typ = m.TOPICS[key]
            # raw: CDR parsed by aiauv_description.ros.wire, no message objects (speed)
            self.create_subscription(typ, name, lambda msg, k=key: self._on_msg(k, msg), qos,
                                     raw=True)
        self._trigger = trigger
        self._latest: Dict[str, Any] = {'allocation_error': wire.wrench_stamped(0.0, np.zeros(6))}
        self._waiting_since: Optional[float] = None
        self._ticks_seen = 0
        self._started = False
        self.create_timer(min(1.0, max(0.05, self.lockstep_timeout / 10.0)), self._watchdog,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))

    # -- input handling -------------------------------------------------------------------------
    def _on_msg(self, key: str, msg: Any) -> None:
        if self.mode == 'lockstep':
            self._started = True
            self.sync.push(key, msg)
            pending = any(self.sync.backlog().values())
            if self.sync.ticks != self._ticks_seen:
                self._ticks_seen = self.sync.ticks
                self._waiting_since = time.monotonic() if pending else None
            elif pending and self._waiting_since is None:
                self._waiting_since = time.monotonic()
            return
        self._latest[key] = msg                 # real time: newest of each input
        if key == self._trigger:
            batch = {k: self._latest.get(k) for k in self.inputs}
            if any(v is None for v in batch.values()):
                return
            self._on_tick(batch)

    def _watchdog(self) -> None:
        if self.mode != 'lockstep' or not self._started or self._waiting_since is None:
            return
        if time.monotonic() - self._waiting_since > self.lockstep_timeout:
            missing = [m.TOPICS[k][0] for k, n in self.sync.backlog().items() if n == 0]
            msg = (f'lockstep: no message on {missing} for {self.lockstep_timeout:.1f} s '
                   f'(tick {self.sync.ticks})')
            self.get_logger().error(msg)
            raise SystemExit(msg)

    def _parse(self, key: str, msg: Any):
        """Message -> core input dataclass; None (counted) if rejected."""
        try:
            if key == 'estimate':
                if wire.header(msg)[1] == '':
                    return None                     # the "no data yet" marker
                return Estimate(*wire.odometry_to_arrays(msg))
            if key == 'reference':
                return BaseReference(*wire.base_reference_to_arrays(msg))
            if key == 'joint_reference':
                t, pts = wire.joint_trajectory_to_arrays(msg, self.joint_names, 1)
                return JointReference(t, *pts[0])
            if key == 'joint_states':
                d = wire.joint_state_to_arrays(msg, self.joint_names, required=('position',))
                return JointMeasurement(wire.stamp(msg), d['position'],
                                        d['velocity'], d['effort'])
            if key == 'hosmo':
                t, pts = wire.joint_trajectory_to_arrays(msg, self.state_names, 2)
                return HosmoState(t, pts[0][0], pts[0][1], pts[0][2], pts[1][0], pts[1][1])
            if key == 'allocation_error':
                return wire.wrench_to_array(msg)[1]
        except m.InvalidMessage as exc:
            self.diag.count(f'rejected_{key}')
            self.get_logger().warn(f'{m.TOPICS[key][0]} rejected: {exc}',
                                   throttle_duration_sec=5.0)
        return None

    def _on_tick(self, batch: Dict[str, Any]) -> None:
        if self.mode == 'lockstep':  # the inputs of tick k (allocation error: k-1, not checked)
            check_tick_stamps(self, self.diag, batch, [k for k in self.inputs
                                                       if k != 'allocation_error'])
        x = {k: self._parse(k, msg) for k, msg in batch.items()}
        js = x['joint_states']
        t = js.t if js is not None else None
        step = self.core.step(t, x['estimate'], x['reference'], x['joint_reference'], js,
                              x.get('hosmo'), x['allocation_error'])
        out = step.output
        if step.status != 'ok':
            self.diag.count(step.status)
            if any('stale' in p for p in step.problems):
                self.diag.count('stale')
            if step.timeout_started:
                self.get_logger().error(
                    f'no good input for more than {self.core.params.input_timeout} s '
                    f'({"; ".join(step.problems)}): wrench set to zero')
            elif step.status == 'held':
                self.get_logger().warn(f'holding the last output: {"; ".join(step.problems)}',
                                       throttle_duration_sec=5.0)
        for flag in ('antiwindup', 'euler_singular'):
            if flag in out.flags:
                self.diag.count(flag)
        if 'euler_singular' in out.flags:
            self.get_logger().warn('law B: J(eta2) near theta = +-90 deg, pitch clamped',
                                   throttle_duration_sec=5.0)
        self.pub_wrench.publish(wire.wrench_stamped(step.t, out.tau_base))
        self.pub_sigma.publish(wire.joint_state(step.t, self.state_names, out.sigma, out.z,
                                             out.u_gsta))
        self.diag.count('published')
        self.diag.tick(step.t)


def main(args=None):
    sys.exit(run(lambda: GstaControllerNode(), args))


if __name__ == '__main__':
    main()
