"""Law ``ismc``: integral sliding mode control of the base, lifted from velocity to pose tracking
(a baseline). No rclpy here (pure core).

Source formulation: the ``IntegralSlidingModeController`` of the ros2_control package
auv_controllers (Robotic-Decision-Making-Lab/auv_controllers, ``velocity_controllers``; its
README credits the design to E. Palmer, C. Holm, G. Hollinger, "Angler: An Autonomy Framework
for Intervention Tasks with Lightweight Underwater Vehicle Manipulator Systems", ICRA 2024).
There the controller tracks a body velocity reference ``V_ref``: with the velocity error
``e = V_ref - V``, a computed torque ``tau0 = M (Kp e) + C(V) V + D(V) V + g`` (the model's
inverse dynamics, reference acceleration taken as zero), a sliding surface on the velocity
error with an integral term, ``s = e + Kp int e - (initial error term)``, and the disturbance
rejection ``tau1 = rho tanh(s / lambda)`` (``lambda``: the boundary-layer thickness that
attenuates chattering); ``tau = tau0 + tau1``.

How it is lifted here (this project's base tracks a pose):

* the velocity reference comes from the pose error through a kinematic loop (first-order,
  gains ``Lambda``), with the reference's own velocity as feedforward::

      p_r_dot = R_d v_d - Lambda_p e_p      (world),   v_r = R^T p_r_dot
      w_r     = R(p_tilde)^T w_d - Lambda_a e_a        (base_link, e_a = 2 eps_tilde)

  (errors of :func:`aiauv_control.base_model.pose_errors`); once ``nu = nu_r``,
  ``e_p_dot = -Lambda_p e_p`` and ``d/dt eps_tilde = -Lambda_a eta_tilde eps_tilde``;
* the computed torque includes the reference acceleration ``nu_r_dot`` (computed exactly from
  the measurements: ``v_r_dot = -w x v_r + R^T (p_d_ddot - Lambda_p e_p_dot)``,
  ``w_r_dot = d/dt(R(p_tilde)^T w_d) - Lambda_a (eta_tilde I + S(eps_tilde)) w_tilde``) and
  the joints' reference acceleration, on the controller's model
  (:class:`aiauv_control.base_model.BaseInverseDynamics`)::

      tau0 = [M a + C zeta + D zeta + g]_b,   a = [nu_r_dot + Kp e; q_d_ddot],  e = nu_r - nu

* the sliding variable is the integral sliding surface (V. Utkin, J. Shi, "Integral sliding
  mode in systems operating under uncertainty conditions", CDC 1996)::

      s = e - e(t0) + Kp int_{t0}^{t} e dt

  so ``s(t0) = 0``: there is no reaching phase. The package subtracts ``Kp e(t0)``, which is
  zero at ``t0`` only for ``Kp = 1``; here ``e(t0)`` itself. ``t0`` is the first tick after a
  reset (start, re-arming); the integral is explicit Euler, ``I_{k+1} = I_k + dt e_k``.
* ``tau = tau0 + rho tanh(s / lambda)`` per DOF (wrench units, as the package).

On the model with a matched disturbance ``d`` (``M nu_dot + n = tau + d``)::

    M e_dot = -M Kp e - rho tanh(s/lambda) - d   =>   s_dot = -M^{-1} (rho tanh(s/lambda) + d)

so with ``V = s^T M s / 2`` (``M`` constant), ``V_dot = -s^T (rho tanh(s/lambda) + d) < 0``
wherever ``|s_i|`` is beyond the boundary layer and ``rho_i > |d_i|``: ``s`` stays in a layer
of width ~``lambda atanh(|d|/rho)`` around 0, and ``e`` follows ``e_dot = -Kp e`` up to it.
"""
from __future__ import annotations

import math
from typing import Any, Mapping, Optional, Tuple

import numpy as np

from aiauv_description.ros.params import require

from .base_model import ModelBasedLaw, pose_errors
from .law_io import ControlOutput, LawInputs


class IsmcLaw(ModelBasedLaw):
    """Integral sliding mode on the body-velocity error of a kinematic pose loop (module
    docstring).

    Parameters
    ----------
    params : mapping
        ``kinematic_gain`` ``Lambda`` [1/s], ``kp`` [1/s], ``rho`` [N, N m] (1 or 6 values:
        surge..heave rows, then the rotation rows), ``boundary_thickness`` ``lambda`` [m/s,
        rad/s].
    spec : VehicleSpec
    control_period : float
        [s] the tick.
    """

    name = 'ismc'
    description = ('baseline: integral sliding mode (auv_controllers ISMC) on a kinematic '
                   'pose loop, computed torque on the controller model')
    params_file = ('aiauv_control', 'laws/ismc.yaml')
    gain_keys = ('kinematic_gain', 'kp', 'rho')

    def __init__(self, params: Mapping[str, Any], spec, control_period: float):
        super().__init__(params, spec, control_period)
        self.phi = float(params['boundary_thickness'])
        self.reset()

    @classmethod
    def validate(cls, params: Mapping[str, Any], n_states: Optional[int] = None) -> None:
        super().validate(params, n_states)
        require(params, {'boundary_thickness': (lambda v: 0.0 < v < math.inf,
                                                'must be > 0 and finite')})

    def velocity_reference(self, est, ref) -> Tuple[np.ndarray, np.ndarray, Any]:
        """``nu_r`` (6,) [m/s, rad/s] and ``nu_r_dot`` (6,) of the kinematic loop, base_link."""
        e = pose_errors(est, ref)
        lp, la = self.kinematic_gain[0:3], self.kinematic_gain[3:6]
        pr_dot = e.R @ est.v_body - e.e_p_dot - lp * e.e_p        # = R_d v_d - Lambda_p e_p
        v_r = e.R.T @ pr_dot
        w_r = e.w_d_b - la * e.e_a
        v_r_dot = -np.cross(est.w_body, v_r) + e.R.T @ (e.p_d_ddot - lp * e.e_p_dot)
        w_r_dot = e.w_d_b_dot - la * e.e_a_dot()
        return np.concatenate([v_r, w_r]), np.concatenate([v_r_dot, w_r_dot]), e

    def step(self, t: float, inputs: LawInputs) -> ControlOutput:
        """One tick; diagnostics ``s`` (the sliding variable), ``e_velocity`` (``nu_r - nu``),
        ``e_position`` [m, world], ``e_attitude`` (``2 eps_tilde`` [rad])."""
        est, ref, jref, joints = inputs.estimate, inputs.reference, inputs.joint_reference, \
            inputs.joints
        nu_r, nu_r_dot, err = self.velocity_reference(est, ref)
        nu = np.concatenate([est.v_body, est.w_body])
        e = nu_r - nu
        if self.e0 is None:
            self.e0 = e.copy()
        s = e - self.e0 + self.kp * self.integral
        tau0 = self.dyn.base_wrench(est, joints.q, self.joint_velocity(joints),
                                    nu_r_dot + self.kp * e, jref.q_d_ddot)
        tau = tau0 + self.rho * np.tanh(s / self.phi)
        self.integral = self.integral + self.control_period * e
        flags: Tuple[str, ...] = ('attitude_flip',) if err.flipped else ()
        return ControlOutput(tau, flags, {'s': s, 'e_velocity': e, 'e_position': err.e_p,
                                          'e_attitude': err.e_a})

    def save(self) -> Any:
        return self.integral.copy(), None if self.e0 is None else self.e0.copy()

    def restore(self, state: Any) -> None:
        self.integral, self.e0 = state

    def reset(self) -> None:
        self.integral = np.zeros(6)
        self.e0: Optional[np.ndarray] = None
