"""What the model-based baseline laws (``pd``, ``ismc``) share: the controller's inverse dynamics
of the base and the pose-tracking errors on law A's error quaternion. No rclpy here (pure core).

Inverse dynamics (:class:`BaseInverseDynamics`)
-----------------------------------------------
Eq. (1) of the paper, ``M(q) zeta_dot + C(zeta) zeta + D(zeta) zeta + g(xi) = tau``, in the
controller's own model (its vehicle file, :func:`aiauv_description.model.build_model`, the
model law B takes its ``M(q)`` from). Only the base is actuated; the joints follow ``q_d``
through the vehicle's servos, so their acceleration is taken as the reference's ``q_d_ddot``
(law B's ``joint_model: rigid`` idea, with the reference's acceleration instead of zero). The
base rows of::

    tau = M(q) a + C(zeta) zeta + D(zeta) zeta + g(xi),   a = [nu_dot_cmd; q_d_ddot]

are computed link by link (recursive Newton-Euler, Pinocchio's ``rnea`` without gravity for the
rigid bodies) plus, per link i with LOCAL spatial velocity ``nu_i`` and acceleration ``a_i``:

* added mass ``M_A,i a_i + nu_i x* (M_A,i nu_i)`` (its inertia and Coriolis-centripetal part);
* linear and quadratic drag at the link's centre, ``-(D_l + D_q |nu_c|) nu_c`` (fully submerged);
* gravity ``-m g`` at the CG and buoyancy ``rho g V`` at the centre of buoyancy (fully
  submerged: the controller's model knows no surface),

each mapped to the generalized forces by the link's Jacobian, ``J_i^T f_i``. The same terms as
the plant's (aiauv_sim.hydrodynamics), except emergence and ocean current. ``tau_b`` is what
a computed-torque law commands; :meth:`BaseInverseDynamics.mass_base` and
:meth:`BaseInverseDynamics.bias` are the pieces of the same model (forward dynamics of the
tests, plant = model).

Errors (:func:`pose_errors`)
----------------------------
With ``R``, ``R_d`` the base and desired attitudes and ``p_tilde = p_d* (x) p`` (Eq. 9, scalar
part ``eta_tilde >= 0``, vector part ``eps_tilde``, ``R(p_tilde) = R_d^T R``; law A's
:func:`aiauv_control.law_a.error_quaternion`)::

    e_p     = p - p_d                              (world) [m]
    e_p_dot = R v - R_d v_d                        (world) [m/s]
    p_d_ddot = R_d (w_d x v_d + v_d_dot)           (world) [m/s^2]
    e_a     = 2 eps_tilde                          (base_link, ~ the rotation vector) [rad]
    w_tilde = w - R(p_tilde)^T w_d                 (base_link) [rad/s]
    d/dt (R(p_tilde)^T w_d) = R(p_tilde)^T w_d_dot - w_tilde x R(p_tilde)^T w_d
    d/dt e_a = (eta_tilde I + S(eps_tilde)) w_tilde

(``R(p_tilde)_dot = R(p_tilde) S(w_tilde)``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping, Optional, Tuple

import numpy as np
import pinocchio as pin

from aiauv_description.model import AiauvModel, build_model
from aiauv_description.ros.params import require
from aiauv_description.rotations import quat_to_rot, skew

from .law_a import error_quaternion
from .law_io import BaseReference, Estimate, Law


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` of two 3-vectors (``np.cross`` costs ~10 us a call in its axis handling: it
    was 70 % of a tick of the computed-torque laws)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def _force_cross(nu: np.ndarray, f: np.ndarray) -> np.ndarray:
    """``nu x* f`` for a twist ``[v; w]`` and a wrench ``[F; M]``: ``[w x F; w x M + v x F]``."""
    v, w = nu[0:3], nu[3:6]
    return np.concatenate([_cross(w, f[0:3]), _cross(w, f[3:6]) + _cross(v, f[0:3])])


class BaseInverseDynamics:
    """The base rows of the controller model's inverse dynamics (module docstring).

    Parameters
    ----------
    model : AiauvModel
        The controller's model (``build_model(spec)``).
    """

    def __init__(self, model: AiauvModel):
        self.am = model
        self.model = pin.Model(model.model)            # a copy: gravity handled per link here
        self.model.gravity = pin.Motion.Zero()
        self.data = self.model.createData()
        spec = model.spec
        self.nv = self.model.nv
        g = float(spec.gravity)
        self._links = [(jid, MA, np.asarray(lk.cg, float), np.asarray(lk.centre, float),
                        np.asarray(lk.drag_linear, float), np.asarray(lk.drag_quadratic, float),
                        lk.mass * g,                            # weight [N]
                        float(spec.rho) * g * lk.volume)        # buoyancy, fully submerged [N]
                       for jid, MA, lk in zip(model.link_joint_ids, model.added_mass_local,
                                              spec.links)]

    @staticmethod
    def configuration(position: np.ndarray, quat_xyzw: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Pinocchio's ``q_pin = [p; quat (x, y, z, w); q]``."""
        return np.concatenate([np.asarray(position, float), np.asarray(quat_xyzw, float),
                               np.asarray(q, float)])

    def generalized(self, q_pin: np.ndarray, v_pin: np.ndarray, a_pin: np.ndarray) -> np.ndarray:
        """``M a + C zeta + D zeta + g`` of the whole model, (nv,) [N, N m]."""
        model, data = self.model, self.data
        tau = pin.rnea(model, data, q_pin, v_pin, a_pin).copy()   # rigid bodies, no gravity
        pin.computeJointJacobians(model, data, q_pin)
        pin.forwardKinematics(model, data, q_pin, v_pin, a_pin)   # data.v, data.a (LOCAL)
        for jid, MA, cg, c, dl, dq, weight, buoy in self._links:
            nu = data.v[jid].vector
            acc = data.a[jid].vector
            R = data.oMi[jid].rotation
            ez = R[2, :]                                           # world z in the link frame
            f = MA @ acc + _force_cross(nu, MA @ nu)               # added mass
            fg, fb = -weight * ez, buoy * ez                       # [N], link frame
            v_c = nu[0:3] + _cross(nu[3:6], c)                   # centre's velocity [m/s]
            nu_c = np.concatenate([v_c, nu[3:6]])
            fd = -(dl + dq * np.abs(nu_c)) * nu_c                  # drag at the centre
            ext = np.concatenate([fg + fb + fd[0:3],
                                  _cross(cg, fg) + _cross(c, fb + fd[0:3]) + fd[3:6]])
            J = pin.getJointJacobian(model, data, jid, pin.ReferenceFrame.LOCAL)
            tau += J.T @ (f - ext)
        return tau

    def base_wrench(self, est: Estimate, q: np.ndarray, q_dot: np.ndarray,
                    nu_dot: np.ndarray, q_ddot: np.ndarray) -> np.ndarray:
        """``tau_b`` (6,) [N, N m] that gives the base acceleration ``nu_dot`` [m/s^2, rad/s^2]
        (body frame) with the joints at ``q``, ``q_dot``, ``q_ddot``."""
        q_pin = self.configuration(est.position, est.quat_xyzw, q)
        v = np.concatenate([est.v_body, est.w_body, q_dot])
        a = np.concatenate([nu_dot, q_ddot])
        return self.generalized(q_pin, v, a)[0:6]

    def mass_base(self, q_pin: np.ndarray) -> np.ndarray:
        """``M_bb`` (6x6), the base block of ``M(q)`` (rigid body and added mass)."""
        return self.am.mass_matrix(q_pin)[0:6, 0:6]

    def bias(self, q_pin: np.ndarray, v_pin: np.ndarray,
             q_ddot: Optional[np.ndarray] = None) -> np.ndarray:
        """Base rows of ``C zeta + D zeta + g`` (and ``M_bq q_ddot``): the inverse dynamics with
        zero base acceleration."""
        a = np.zeros(self.nv)
        if q_ddot is not None:
            a[6:] = q_ddot
        return self.generalized(q_pin, v_pin, a)[0:6]


@dataclass
class PoseErrors:
    """The errors of :func:`pose_errors` (module docstring; units there)."""

    R: np.ndarray           # (3, 3) base attitude
    Rt: np.ndarray          # (3, 3) R(p_tilde) = R_d^T R
    e_p: np.ndarray         # (3,) world [m]
    e_p_dot: np.ndarray     # (3,) world [m/s]
    p_d_ddot: np.ndarray    # (3,) world [m/s^2]
    eps: np.ndarray         # (3,) eps_tilde
    eta: float              # eta_tilde >= 0
    w_tilde: np.ndarray     # (3,) base_link [rad/s]
    w_d_b: np.ndarray       # (3,) R(p_tilde)^T w_d, base_link [rad/s]
    w_d_b_dot: np.ndarray   # (3,) its time derivative [rad/s^2]
    flipped: bool           # the error quaternion's sign was flipped (eta_tilde >= 0)

    @property
    def e_a(self) -> np.ndarray:
        """``2 eps_tilde`` [rad] (small errors: the rotation vector from desired to actual)."""
        return 2.0 * self.eps

    def e_a_dot(self) -> np.ndarray:
        """``d/dt 2 eps_tilde = (eta_tilde I + S(eps_tilde)) w_tilde`` [rad/s]."""
        return self.eta * self.w_tilde + _cross(self.eps, self.w_tilde)


def pose_errors(est: Estimate, ref: BaseReference) -> PoseErrors:
    """Position and attitude errors of the base against the reference (module docstring)."""
    R, Rd = quat_to_rot(est.quat_xyzw), quat_to_rot(ref.quat_xyzw)
    pt, flipped = error_quaternion(np.asarray(est.quat_xyzw, float),
                                   np.asarray(ref.quat_xyzw, float))
    Rt = quat_to_rot(pt)
    v_d, w_d = ref.zeta_d[0:3], ref.zeta_d[3:6]
    vd_dot, wd_dot = ref.zeta_d_dot[0:3], ref.zeta_d_dot[3:6]
    w_d_b = Rt.T @ w_d
    w_tilde = np.asarray(est.w_body, float) - w_d_b
    return PoseErrors(
        R=R, Rt=Rt,
        e_p=np.asarray(est.position, float) - ref.position,
        e_p_dot=R @ est.v_body - Rd @ v_d,
        p_d_ddot=Rd @ (skew(w_d) @ v_d + vd_dot),
        eps=pt[0:3].copy(), eta=float(pt[3]), w_tilde=w_tilde, w_d_b=w_d_b,
        w_d_b_dot=Rt.T @ wd_dot - _cross(w_tilde, w_d_b), flipped=flipped)


def gain6(value, name: str) -> np.ndarray:
    """A per-DOF gain of the base (6,) from 1 or 6 finite values >= 0 (ValueError naming it)."""
    a = np.atleast_1d(np.asarray(value, dtype=float)).reshape(-1)
    if a.size == 1:
        a = np.full(6, float(a[0]))
    if a.size != 6 or not np.isfinite(a).all() or (a < 0.0).any():
        raise ValueError(f"gain '{name}': expected 1 or 6 finite values >= 0, got {a.tolist()}")
    return a


#: ``require`` check of a base gain: 1 or 6 finite numbers >= 0.
GAIN6_CHECK = (lambda v: len(v) in (1, 6) and all(0.0 <= x < math.inf for x in v),
               'must be 1 or 6 finite numbers >= 0')


class ModelBasedLaw(Law):
    """Base of the laws that command the controller model's inverse dynamics (``pd``,
    ``ismc``): law A's inputs (the estimate, measured joint velocities), ``self.dyn``, the
    base gains ``gain_keys`` of their file as (6,) arrays (attributes of the same names; one
    number or a list in the file, ``param_kinds`` ``double_or_array``)."""

    reads = ('estimate',)
    default_estimator = 'ground_truth'
    needs_joint_velocity = True
    gain_keys: Tuple[str, ...] = ()

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        cls.param_kinds = {k: 'double_or_array' for k in cls.gain_keys}

    @classmethod
    def validate(cls, params: Mapping[str, Any], n_states: Optional[int] = None) -> None:
        require(params, {k: GAIN6_CHECK for k in cls.gain_keys})

    def __init__(self, params: Mapping[str, Any], spec, control_period: float):
        super().__init__(params, spec, control_period)
        for k in self.gain_keys:
            setattr(self, k, gain6(params[k], k))
        self.dyn = BaseInverseDynamics(build_model(spec))
        self.n_joints = spec.n_joints

    def joint_velocity(self, joints) -> np.ndarray:
        """The measured joint velocities (zero where the message has none)."""
        return joints.q_dot if joints.q_dot is not None else np.zeros(self.n_joints)
