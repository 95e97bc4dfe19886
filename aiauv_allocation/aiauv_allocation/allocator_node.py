"""ROS 2 node ``allocator``: control/wrench + joint_states -> thrusters/command, allocation/error.

Thin wrapper around :class:`aiauv_allocation.allocation.Allocator`: per tick one
``Allocator.step(tau_base, joint_angles)`` call. Lockstep: the n-th wrench and the n-th
joint_states belong to tick n; outputs are stamped with the joint_states stamp (the plant's
tick time). Real time: every wrench is allocated with the newest joint_states.

Outputs: thrusters/command (JointState, ``name`` = thruster names, ``effort`` = f [N]) and
allocation/error (WrenchStamped, desired minus achievable base wrench in ``base_link``, the
paper's Fig. 6). An invalid input (NaN, wrong names or length) is rejected and counted on
/diagnostics and the last good one is reused (zero wrench before the first), so every tick
still has exactly one command.
"""
from __future__ import annotations

import math
import sys
from typing import Any, Dict

from rclpy.node import Node

from aiauv_allocation.allocation import (NODE_KEYS, Allocator, default_allocator_file,
                                         load_allocator_params, read_param_section)
from aiauv_description.ros import messages as m
from aiauv_description.ros import wire
from aiauv_description.model import build_model
from aiauv_description.ros.node import (LockstepWatchdog, Diagnostics, ParameterError, TickSync,
                                        check_no_unknown_parameters, check_tick_stamps,
                                        contract_qos, declare, run)
from aiauv_description.vehicle import VehicleFileError, load_vehicle

DESCRIPTIONS = {
    'mode': "'lockstep' or 'realtime'",
    'vehicle_file': "vehicle YAML for T(q) ('' = the paper's Eelume)",
    'lockstep_timeout': '[s] wall-clock wait for a missing lockstep input before exiting',
    'method': "'qp' (saturation-aware), 'pinv_rank' (unactuated removed) or 'pinv'",
    'max_thrust': "[N] thrust limit; 0 = the vehicle file's",
    'rank_rel_tol': '[-] relative singular-value cut-off of the unactuated directions',
    'regularization': '[-] eps of the QP regularisation eps ||g||^2',
    'wrench_weights': '[-] weights of the wrench error [Fx Fy Fz Mx My Mz]',
    'thruster_weights': '[-] thrust cost per thruster (m values or 1)',
}


class AllocatorNode(Node):
    """The ``allocator`` node (see the module docstring)."""

    def __init__(self):
        super().__init__('allocator')
        defaults = read_param_section(default_allocator_file(), 'allocator')
        values = {k: declare(self, k, v, DESCRIPTIONS.get(k, k)) for k, v in defaults.items()}
        self.mode = values['mode']
        qos = contract_qos(self.mode)
        try:
            spec = load_vehicle(values['vehicle_file'] or None)
        except (VehicleFileError, OSError) as exc:
            raise ParameterError(f"parameter 'vehicle_file': {exc}") from exc
        try:
            params = load_allocator_params(overrides={k: v for k, v in values.items()
                                                      if k not in NODE_KEYS})
            tw = list(params.thruster_weights)
            if len(tw) not in (1, spec.n_thrusters):
                raise ValueError(f"allocator parameter 'thruster_weights': expected 1 or "
                                 f"{spec.n_thrusters} values, got {len(tw)}")
        except ValueError as exc:
            raise ParameterError(str(exc)) from exc
        if not values['lockstep_timeout'] > 0.0:
            raise ParameterError("parameter 'lockstep_timeout': must be > 0")
        check_no_unknown_parameters(self)
        self.core = Allocator.from_params(build_model(spec), params)
        self.joint_names = spec.joint_names
        self.thruster_names = spec.thruster_names
        self.diag = Diagnostics(self, ['published', 'stamp_mismatch', 'rejected_wrench',
                                       'rejected_joint_states',
                                       'held', 'saturated', 'nonfinite_output'])
        self.pub_cmd = self.create_publisher(m.TOPICS['thruster_command'][1],
                                             m.TOPICS['thruster_command'][0], qos)
        self.pub_err = self.create_publisher(m.TOPICS['allocation_error'][1],
                                             m.TOPICS['allocation_error'][0], qos)
        self._t_k = 0.0
        # raw subscriptions, CDR parsed and built by aiauv_description.ros.wire (no message objects)
        keys = ('wrench', 'joint_states')
        names = {k: m.TOPICS[k][0] for k in keys}
        if self.mode == 'lockstep':
            self.sync = TickSync(list(keys), self._on_tick)
            self.watchdog = LockstepWatchdog(self, self.sync, names, values['lockstep_timeout'])
            for k in keys:
                self.create_subscription(m.TOPICS[k][1], names[k],
                                         lambda msg, k=k: self._push(k, msg), qos, raw=True)
        else:
            self._latest_js = None
            # the trigger (wrench) is created last: an executor serves ready subscriptions in
            # creation order, so a joint state that arrived with the wrench is taken first
            self.create_subscription(m.TOPICS['joint_states'][1], names['joint_states'],
                                     lambda msg: setattr(self, '_latest_js', msg), qos, raw=True)
            self.create_subscription(m.TOPICS['wrench'][1], names['wrench'], self._on_wrench_rt,
                                     qos, raw=True)

    def _push(self, key: str, msg) -> None:
        self.sync.push(key, msg)
        self.watchdog.pushed()

    def _on_wrench_rt(self, msg) -> None:
        if self._latest_js is not None:
            self._on_tick({'wrench': msg, 'joint_states': self._latest_js})

    def _on_tick(self, batch: Dict[str, Any]) -> None:
        if self.mode == 'lockstep':
            check_tick_stamps(self, self.diag, batch, ('wrench', 'joint_states'))
        js = batch['joint_states']
        t_k = self._t_k = wire.stamp(js, self._t_k)
        tau = q = None
        try:
            tau = wire.wrench_to_array(batch['wrench'])[1]
        except m.InvalidMessage as exc:
            self.diag.count('rejected_wrench')
            self.get_logger().warn(f'control/wrench rejected: {exc}', throttle_duration_sec=5.0)
        try:
            q = wire.joint_state_to_arrays(js, self.joint_names, fields=('position',),
                                        required=('position',))['position']
        except m.InvalidMessage as exc:
            self.diag.count('rejected_joint_states')
            self.get_logger().warn(f'joint_states rejected: {exc}', throttle_duration_sec=5.0)
        out = self.core.step(tau, q)
        if out.held:
            self.diag.count('held')
        if out.saturated:
            self.diag.count('saturated')
        f, err = out.f, out.error
        if not all(math.isfinite(x) for x in list(f) + list(err)):
            self.diag.count('nonfinite_output')   # never expected; publish a safe zero command
            f, err = [0.0] * len(f), [0.0] * 6
        self.pub_cmd.publish(wire.joint_state(t_k, self.thruster_names, effort=f))
        self.pub_err.publish(wire.wrench_stamped(t_k, err))
        self.diag.count('published')
        self.diag.tick(t_k)


def main(args=None):
    sys.exit(run(lambda: AllocatorNode(), args))


if __name__ == '__main__':
    main()
