"""Law ``pd``: model-based PD (PID) with feedforward, i.e. computed torque on the base.

A baseline for the comparison of controllers on one vehicle. The law cancels the controller
model's dynamics (feedback linearization, "computed torque") and imposes linear error dynamics
per DOF. Sources: T. I. Fossen, *Handbook of Marine Craft Hydrodynamics and Motion Control*,
2nd ed., Wiley, 2021 (its motion-control part, feedback linearization of the 6-DOF model
``M nu_dot + C nu + D nu + g = tau``); the same construction as the robot manipulator's
inverse-dynamics control (B. Siciliano et al., *Robotics: Modelling, Planning and Control*,
Springer, 2009, inverse dynamics control). No rclpy here (pure core).

Law (errors of :func:`aiauv_control.base_model.pose_errors`; gains per DOF, diagonal)::

    a_p = p_d_ddot - Kd_p e_p_dot - Kp_p e_p - Ki_p int e_p                  (world) [m/s^2]
    v_dot_cmd = R^T a_p - w x v                                              (base_link)
    w_dot_cmd = d/dt(R(p_tilde)^T w_d) - Kd_a w_tilde - Kp_a e_a - Ki_a int e_a
    tau_b = [M(q) a + C zeta + D zeta + g]_b,  a = [v_dot_cmd; w_dot_cmd; q_d_ddot]

(:class:`aiauv_control.base_model.BaseInverseDynamics`). On the model (plant = model, joints
at rest) this gives, with ``e_p_ddot = R (v_dot + w x v) - p_d_ddot`` and
``w_tilde_dot = w_dot - d/dt(R(p_tilde)^T w_d)``::

    e_p_ddot + Kd_p e_p_dot + Kp_p e_p + Ki_p int e_p = 0          (exact, linear)
    w_tilde_dot + Kd_a w_tilde + Kp_a (2 eps_tilde) + Ki_a int e_a = 0

and with ``d/dt(2 eps_tilde) = (eta_tilde I + S(eps_tilde)) w_tilde`` the attitude rows are
the quaternion PD, linearly ``theta_ddot + Kd theta_dot + Kp theta = 0``. With ``Ki = 0`` each
DOF is a second-order system of natural frequency ``omega_n = sqrt(Kp)`` [rad/s] and damping
``zeta = Kd / (2 sqrt(Kp))``: the errors decay like ``exp(-zeta omega_n t)`` (critically damped
``zeta = 1``: ``(1 + omega_n t) exp(-omega_n t)`` from rest).

The integral rows (``Ki > 0``, PID) are held while the allocation cannot deliver the wrench
(any component of the previous tick's allocation error above ``windup_threshold``): conditional
integration, as law A's anti-windup.
"""
from __future__ import annotations

import math
from typing import Any, Mapping, Optional, Tuple

import numpy as np

from aiauv_description.ros.params import require

from .base_model import ModelBasedLaw, pose_errors
from .law_io import ControlOutput, LawInputs


class PdLaw(ModelBasedLaw):
    """Computed-torque PD/PID on the base pose (module docstring).

    Parameters
    ----------
    params : mapping
        ``kp`` [1/s^2], ``kd`` [1/s], ``ki`` [1/s^3] (1 or 6 values: x, y, z in ``world``,
        then the attitude rows in ``base_link``), ``windup_threshold`` [N or N m].
    spec : VehicleSpec
        The controller's vehicle model.
    control_period : float
        [s] the tick (the integrator's step).
    """

    name = 'pd'
    description = 'baseline: computed-torque PD/PID with feedforward on the controller model'
    params_file = ('aiauv_control', 'laws/pd.yaml')
    gain_keys = ('kp', 'kd', 'ki')

    def __init__(self, params: Mapping[str, Any], spec, control_period: float):
        super().__init__(params, spec, control_period)
        self.windup_threshold = float(params['windup_threshold'])
        self.integral = np.zeros(6)          # [int e_p (m s); int e_a (rad s)]

    @classmethod
    def validate(cls, params: Mapping[str, Any], n_states: Optional[int] = None) -> None:
        super().validate(params, n_states)
        require(params, {'windup_threshold': (lambda v: 0.0 <= v < math.inf,
                                              'must be >= 0 and finite')})

    def step(self, t: float, inputs: LawInputs) -> ControlOutput:
        """One tick: ``tau_b`` of the computed torque; diagnostics ``e_position`` [m, world],
        ``e_attitude`` (``2 eps_tilde`` [rad]), ``integral`` (the PID's integrator)."""
        est, ref, jref, joints = inputs.estimate, inputs.reference, inputs.joint_reference, \
            inputs.joints
        e = pose_errors(est, ref)
        kp, kd, ki = self.kp, self.kd, self.ki
        e6 = np.concatenate([e.e_p, e.e_a])
        i6 = self.integral
        a_p = e.p_d_ddot - kd[0:3] * e.e_p_dot - kp[0:3] * e.e_p - ki[0:3] * i6[0:3]
        v_dot = e.R.T @ a_p - np.cross(est.w_body, est.v_body)
        w_dot = e.w_d_b_dot - kd[3:6] * e.w_tilde - kp[3:6] * e.e_a - ki[3:6] * i6[3:6]
        tau = self.dyn.base_wrench(est, joints.q, self.joint_velocity(joints),
                                   np.concatenate([v_dot, w_dot]),
                                   jref.q_d_ddot)
        flags: Tuple[str, ...] = ('attitude_flip',) if e.flipped else ()
        hold = (inputs.alloc_error is not None
                and bool((np.abs(inputs.alloc_error) > self.windup_threshold).any()))
        if hold and ki.any():
            flags += ('antiwindup',)
        else:
            self.integral = i6 + self.control_period * e6
        return ControlOutput(tau, flags, {'e_position': e.e_p, 'e_attitude': e.e_a,
                                          'integral': i6.copy()})

    def save(self) -> np.ndarray:
        return self.integral.copy()

    def restore(self, state: np.ndarray) -> None:
        self.integral = state

    def reset(self) -> None:
        self.integral = np.zeros(6)
