"""The two GSTA tracking laws of Sec. III and the per-tick controller core around them.

* :class:`GstaLaw` — law A, Sec. III-A: quaternion attitude, measured (or EKF) velocities.
* :class:`GstaHosmoLaw` — law B, Sec. III-B: Euler angles, states from the HOSMO of Eq. (28).
* :class:`Controller` — what the ``gsta_controller`` node and the one-process run call once per
  control tick: input validation (stale / missing inputs), hold-last-output on a short glitch,
  zero wrench past ``input_timeout``, anti-windup from the previous tick's allocation error.

Only the 6 base components of ``tau`` leave the controller (``ControlOutput.tau_base``): the
joints are not torque-controlled by this law. They follow ``q_d`` through the vehicle's own
position servos (Sec. V-A, Sec. VI-A), so the joint rows of ``sigma`` / ``u_gsta`` are computed
and published for monitoring but never applied.

No rclpy here (pure core).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np
import yaml

from aiauv_description.model import AiauvModel, build_model
from aiauv_description.rotations import (EULER_SINGULAR_COS, J_k_o, J_k_o_inv, euler_singular,
                                         euler_to_rot, quat_conj, quat_mul, quat_to_euler,
                                         quat_to_rot, skew, wrap_angle)
from aiauv_description.vehicle import VehicleSpec, load_vehicle, package_config

from .gsta import Gsta, windup_mask
from .trajectory import J_k_o_dot

LAWS = ('gsta', 'gsta_hosmo')

# Per-tick code runs on 3-vectors, where numpy's call overhead dominates: it uses this constant
# for np.eye(3) and broadcasting for np.outer (same values, bit for bit).
_I3 = np.eye(3)
_I3.flags.writeable = False


# --------------------------------------------------------------------------------------------
# Data passed in and out (plain numpy; the node fills them from messages.py's parsers).
# --------------------------------------------------------------------------------------------
@dataclass
class ControlOutput:
    """One tick of a law.

    Attributes
    ----------
    tau_base : (6,) ndarray
        Desired base wrench ``[F; M]`` in ``base_link`` [N, N m] (to allocation).
    sigma : (nv,) ndarray
        Sliding variable, Eq. (18) (law A: attitude rows = quaternion-error components) or
        ``sigma_hat``, Eq. (32) (law B).
    z : (nv,) ndarray
        GSTA integrator state used in this tick's ``u_gsta`` (Eq. 20).
    u_gsta : (nv,) ndarray
        Eq. (20). Joint rows are not applied (the joint servos follow ``q_d``).
    flags : tuple of str
        Events of this tick: ``'antiwindup'`` (an integrator row was held), ``'euler_singular'``
        (law B near theta = +-90 deg), ``'attitude_flip'`` (law A near a 180 deg error),
        ``'held'``, ``'timeout'``, ``'no_data'``, ``'non_finite'``.
    """

    tau_base: np.ndarray
    sigma: np.ndarray
    z: np.ndarray
    u_gsta: np.ndarray
    flags: Tuple[str, ...] = ()


@dataclass
class Estimate:
    """Base state estimate (``estimate/odom``): ``odometry_to_arrays`` order."""

    t: float
    position: np.ndarray      # (3,) [m] world
    quat_xyzw: np.ndarray     # (4,)
    v_body: np.ndarray        # (3,) [m/s] base_link
    w_body: np.ndarray        # (3,) [rad/s] base_link


@dataclass
class BaseReference:
    """Desired base motion (``reference``): ``base_reference_to_arrays`` order."""

    t: float
    position: np.ndarray      # (3,) [m] world
    quat_xyzw: np.ndarray     # (4,)
    zeta_d: np.ndarray        # (6,) [v_d; w_d] in the desired body frame [m/s, rad/s]
    zeta_d_dot: np.ndarray    # (6,) its time derivative [m/s^2, rad/s^2]


@dataclass
class JointReference:
    """Joint reference (``joint_reference``)."""

    t: float
    q_d: np.ndarray           # (n-1,) [rad]
    q_d_dot: np.ndarray       # (n-1,) [rad/s]
    q_d_ddot: np.ndarray      # (n-1,) [rad/s^2]


@dataclass
class JointMeasurement:
    """Measured joints (``joint_states``); ``tau`` None when the vehicle does not report it."""

    t: float
    q: np.ndarray             # (n-1,) [rad]
    q_dot: Optional[np.ndarray]   # (n-1,) [rad/s]
    tau: Optional[np.ndarray] = None  # (n-1,) [N m]


@dataclass
class HosmoState:
    """Observer values of Eq. (28) used by the step k -> k+1 (``estimate/hosmo``)."""

    t: float
    x1_hat: np.ndarray        # (nv,) [eta1, eta2 (Euler), q]
    x2_hat: np.ndarray        # (nv,)
    x3_hat: np.ndarray        # (nv,)
    z1: np.ndarray            # (nv,)
    z2: np.ndarray            # (nv,)


def _vec(a, n: int, what: str) -> np.ndarray:
    a = np.asarray(a, dtype=float).reshape(-1)
    if a.size != n:
        raise ValueError(f'{what}: expected {n} values, got {a.size}')
    if not np.isfinite(a).all():
        raise ValueError(f'{what}: NaN or inf')
    return a


def _gate(a: np.ndarray, threshold: float) -> Optional[np.ndarray]:
    """Allocation-error components above ``threshold`` (others zeroed); None if none."""
    if a is None:
        return None
    e = np.where(np.abs(a) > threshold, a, 0.0)
    return e if (e != 0.0).any() else None


# --------------------------------------------------------------------------------------------
# Law A (Sec. III-A)
# --------------------------------------------------------------------------------------------
def error_quaternion(quat_xyzw: np.ndarray, quat_d_xyzw: np.ndarray) -> Tuple[np.ndarray, bool]:
    """``p_tilde = p_d* ⊗ p`` with ``R(p_tilde) = R_d^T R`` (Eq. 9), scalar part made >= 0.

    Departure from Eq. (10): its printed vector part ``eta eps_d - eta_d eps + S(eps_d) eps`` is
    the NEGATIVE of the vector part of ``p_d* ⊗ p`` (reference README); with Eq. (15) it gives
    positive attitude feedback. This returns the product itself. ``p`` and ``-p`` are the same
    attitude, so the hemisphere with ``eta_tilde >= 0`` (the shorter rotation) is taken; the
    returned flag is True when the sign was flipped.
    """
    pt = quat_mul(quat_conj(quat_d_xyzw), quat_xyzw)
    pt = pt / math.sqrt(pt.dot(pt))          # = np.linalg.norm(pt), bit for bit
    if pt[3] < 0.0:
        return -pt, True
    return pt, False


def law_a_errors(position, quat_xyzw, v_body, w_body, q, q_dot,
                 position_d, quat_d_xyzw, zeta_d, q_d, q_d_dot):
    """Tracking errors of law A: ``x1_tilde`` (Eq. 11 corrected) and ``x2_tilde`` (Eq. 15 corrected).

    ``x1_tilde = [eta1 - eta1_d, eps_tilde, q - q_d]`` with ``eps_tilde`` the vector part of
    ``p_d* ⊗ p`` (see :func:`error_quaternion`).

    ``x2_tilde`` is built so that ``d x1_tilde / dt = x2_tilde`` holds exactly (the paper's own
    reason for Eq. (15)); this departs from the printed Eq. (15) in two places:

    * position: ``R(p) v - R(p_d) v_d`` (world), the derivative of ``eta1 - eta1_d``; the printed
      ``R(p_tilde)(v - v_d)`` is not;
    * attitude: ``1/2 (eta_tilde I + S(eps_tilde)) w_tilde`` with the relative angular velocity
      ``w_tilde = w - R(p_tilde)^T w_d`` (both in base_link); from ``p_dot = 1/2 p ⊗ [w; 0]``,
      ``d/dt (p_d* ⊗ p) = 1/2 p_tilde ⊗ [w - R_tilde^T w_d; 0]``, Eq. (6). The printed
      ``w - w_d`` is only right when the two frames coincide.
    * joints: ``q_dot - q_d_dot`` as printed.

    Returns
    -------
    x1_tilde, x2_tilde : (nv,) ndarray
    p_tilde : (4,) ndarray
    flipped : bool
    """
    x1, x2, p_t, flipped, _ = _law_a_errors(position, quat_xyzw, v_body, w_body, q, q_dot,
                                            position_d, quat_d_xyzw, zeta_d, q_d, q_d_dot)
    return x1, x2, p_t, flipped


def _law_a_errors(position, quat_xyzw, v_body, w_body, q, q_dot,
                  position_d, quat_d_xyzw, zeta_d, q_d, q_d_dot):
    """:func:`law_a_errors` plus ``R(p)``, which :meth:`GstaLaw.compute` reuses."""
    p_t, flipped = error_quaternion(quat_xyzw, quat_d_xyzw)
    eps_t, eta_t = p_t[:3], p_t[3]
    R = quat_to_rot(quat_xyzw)
    Rd = quat_to_rot(quat_d_xyzw)
    Rt = quat_to_rot(p_t)
    v_d, w_d = np.asarray(zeta_d[0:3]), np.asarray(zeta_d[3:6])
    w_tilde = np.asarray(w_body) - Rt.T @ w_d
    x1 = np.concatenate([np.asarray(position) - np.asarray(position_d), eps_t,
                         np.asarray(q) - np.asarray(q_d)])
    x2 = np.concatenate([R @ np.asarray(v_body) - Rd @ v_d,
                         0.5 * (eta_t * _I3 + skew(eps_t)) @ w_tilde,
                         np.asarray(q_dot) - np.asarray(q_d_dot)])
    return x1, x2, p_t, flipped, R


class GstaLaw:
    """Law A, Sec. III-A: ``sigma = x1_tilde + x2_tilde`` (Eq. 18), ``tau = T^{-1} u_gsta`` (Eq. 25).

    ``T`` is the matrix through which the base acceleration enters ``d x2_tilde / dt`` for the
    corrected ``x2_tilde`` of :func:`law_a_errors`: ``T = blockdiag(R(p), G/2, I)`` with
    ``G = eta_tilde I + S(eps_tilde)`` (departure from Eq. 25, whose position block is
    ``R(p_tilde)``, consistent with the printed (15) only). It is inverted block by block in
    closed form: ``R^T`` for the position; for the attitude ``(G/2)^{-1} = 2 (eta~^2 I - eta~ S(eps~)
    + eps~ eps~^T) / eta~`` (exact, from ``G G' = eta~ I``), which is singular only at a
    180 deg error: for ``eta_tilde < eta_min`` the transpose ``2 G^T`` is used instead (exact on the
    directions orthogonal to ``eps_tilde``, still a descent direction) and ``'attitude_flip'`` is
    flagged. Only the 6 base rows are computed (the joints are servoed, Sec. V-A).

    Parameters
    ----------
    n_joints : int
    k1, k2, beta : float or array-like
        Table II gains (size 1 or 6 + n_joints).
    dt : float
        Control period [s].
    antiwindup : bool
        Conditional integration from the allocation error (gsta module docstring).
    windup_threshold : float
        Allocation-error component [N or N m] above which a base DOF counts as saturated.
    eta_min : float
        Scalar part of the error quaternion below which the transpose replaces the inverse.
    """

    def __init__(self, n_joints: int, k1, k2, beta, dt: float, antiwindup: bool = True,
                 windup_threshold: float = 0.01, eta_min: float = 0.1):
        self.n_joints = int(n_joints)
        self.nv = 6 + self.n_joints
        self.gsta = Gsta(k1, k2, beta, dt, n=self.nv)
        self.antiwindup = bool(antiwindup)
        self.windup_threshold = float(windup_threshold)
        self.eta_min = float(eta_min)

    def compute(self, t: float, est: Estimate, ref: BaseReference, jref: JointReference,
                joints: JointMeasurement,
                alloc_error: Optional[np.ndarray] = None) -> ControlOutput:
        """One tick of law A (advances the GSTA integrator).

        Parameters
        ----------
        t : float
            Tick time [s] (unused by the law; kept for a uniform signature).
        est, ref, jref, joints
            Estimate (pose, body twist), base reference, joint reference, measured joints.
        alloc_error : (6,) ndarray, optional
            Desired minus achievable base wrench of the previous tick (anti-windup).
        """
        nj = self.n_joints
        q_dot = joints.q_dot if joints.q_dot is not None else np.zeros(nj)
        x1, x2, p_t, flipped, R = _law_a_errors(
            est.position, est.quat_xyzw, est.v_body, est.w_body, joints.q, q_dot,
            ref.position, ref.quat_xyzw, ref.zeta_d, jref.q_d, jref.q_d_dot)
        sigma = x1 + x2                                        # Eq. (18)
        eps_t, eta_t = p_t[:3], p_t[3]
        S_eps = skew(eps_t)
        G = eta_t * _I3 + S_eps
        flags: List[str] = ['attitude_flip'] if flipped else []
        if eta_t >= self.eta_min:
            G_half_inv = 2.0 * (eta_t ** 2 * _I3 - eta_t * S_eps
                                + eps_t[:, None] * eps_t[None, :]) / eta_t
        else:
            G_half_inv = 2.0 * G.T
            if 'attitude_flip' not in flags:
                flags.append('attitude_flip')
        freeze = None
        e = _gate(alloc_error, self.windup_threshold) if self.antiwindup else None
        if e is not None:
            shortfall = np.zeros(self.nv)                      # in sigma_dot units: T e
            shortfall[0:3] = R @ e[0:3]
            shortfall[3:6] = 0.5 * G @ e[3:6]
            freeze = windup_mask(shortfall, self.gsta.z_dot(sigma), 0.0)
            if freeze.any():
                flags.append('antiwindup')
        z = self.gsta.z.copy()
        u = self.gsta.step(sigma, freeze)                      # Eq. (20)
        tau = np.concatenate([R.T @ u[0:3], G_half_inv @ u[3:6]])  # Eq. (25), base rows
        return ControlOutput(tau, sigma, z, u, tuple(flags))


# --------------------------------------------------------------------------------------------
# Law B (Sec. III-B)
# --------------------------------------------------------------------------------------------
def _clamp_pitch(eta2: np.ndarray, cos_min: float) -> Tuple[np.ndarray, bool]:
    """Pitch moved to where ``|cos(theta)| = cos_min`` if it is closer to +-90 deg."""
    if not euler_singular(eta2, cos_min):
        return np.asarray(eta2, dtype=float), False
    e = np.array(eta2, dtype=float)
    th = np.arccos(cos_min)
    base = np.pi * np.round(e[1] / np.pi)      # nearest multiple of pi (pitch is in [-pi/2, pi/2])
    off = wrap_angle(e[1] - base)
    e[1] = base + np.sign(off if off != 0.0 else 1.0) * th
    return e, True


def desired_x(ref: BaseReference, jref: JointReference, cos_min: float = EULER_SINGULAR_COS):
    """``x_{1,d}``, ``x_{2,d} = J(eta2_d) zeta_d`` and ``x_{2,d} dot = Jdot zeta_d + J zeta_d_dot``.

    ``x_{1,d} = [eta1_d, eta2_d, q_d]`` with ``eta2_d`` the roll-pitch-yaw of the reference
    quaternion. The reference is consistent (``eta1_d dot = R_d v_d``,
    ``eta2_d dot = J_k,o^{-1} w_d``), so ``x_{1,d} dot = x_{2,d}``. Near theta_d = +-90 deg the
    pitch used in ``J`` is clamped (second return value True).

    Returns
    -------
    x1d, x2d, x2d_dot : (nv,) ndarray
    singular : bool
    """
    eta2_d = quat_to_euler(ref.quat_xyzw)
    eta2_j, singular = _clamp_pitch(eta2_d, cos_min)
    Rd = euler_to_rot(eta2_j)
    v_d, w_d = ref.zeta_d[0:3], ref.zeta_d[3:6]
    vd_dot, wd_dot = ref.zeta_d_dot[0:3], ref.zeta_d_dot[3:6]
    Jinv_ko = J_k_o_inv(eta2_j)
    eta1_d_dot = Rd @ v_d
    eta2_d_dot = Jinv_ko @ w_d
    # d/dt J_k,o^{-1} = -J_k,o^{-1} (d/dt J_k,o) J_k,o^{-1}
    Jinv_ko_dot = -Jinv_ko @ J_k_o_dot(eta2_j, eta2_d_dot) @ Jinv_ko
    x1d = np.concatenate([ref.position, eta2_d, jref.q_d])
    x2d = np.concatenate([eta1_d_dot, eta2_d_dot, jref.q_d_dot])
    x2d_dot = np.concatenate([Rd @ skew(w_d) @ v_d + Rd @ vd_dot,
                              Jinv_ko_dot @ w_d + Jinv_ko @ wd_dot,
                              jref.q_d_ddot])
    return x1d, x2d, x2d_dot, singular


class GstaHosmoLaw:
    """Law B, Sec. III-B: ``sigma_hat`` of Eq. (32) and the base wrench that gives Eq. (35).

    Derivation implemented (departs from the printed Eqs. (26), (33), (34)). With
    ``x1 = xi = [eta1, eta2, q]``, ``x2 = J(eta2) zeta`` (Eq. 13) and ``M zeta_dot + C zeta +
    D zeta + g = tau`` (Eq. 1), ``x2_dot = Jdot zeta + J zeta_dot = Jdot J^{-1} x2 +
    J M^{-1} (f + tau)``: the order is ``J M^{-1}``, not the printed ``M^{-1} J`` (26). The
    HOSMO (28) with that order gives ``x1_hat_dot = x2_hat + z1``, ``x2_hat_dot = x3_hat + z2 +
    J M^{-1} tau``. Differentiating (32), ``sigma_hat = (x1_hat - x1d) + (x2_hat - x2d)``::

        sigma_hat_dot = x2_hat + z1 - x1d_dot + x3_hat + z2 + J M^{-1} tau - x2d_dot

    (Eq. 33 with ``x1d_dot`` where the print has ``x1d_hat``). Requiring ``sigma_hat_dot =
    u_gsta`` (35) asks for ``J M^{-1} tau = w``, ``w = u_gsta - x2_hat - z1 + x1d_dot - x3_hat -
    z2 + x2d_dot`` (``x3_hat``, not its derivative as printed in (34)); with every DOF actuated
    ``tau = M J^{-1} w`` (not ``J^{-1} M w``). Here only the base is actuated: ``tau = [tau_b;
    tau_q]`` with the joint torques ``tau_q`` set by the servos (measured, from joint_states, or
    zero). ``J = blockdiag(J_b, I)``, so the base rows read ``J_b [(M^{-1})_bb tau_b + (M^{-1})_bq
    tau_q] = w_b``. With the Schur complement ``S = M_bb - M_bq M_qq^{-1} M_qb``,
    ``(M^{-1})_bb = S^{-1}`` and ``(M^{-1})_bq = -S^{-1} M_bq M_qq^{-1}``, hence::

        tau_b = S J_b^{-1} w_b + M_bq M_qq^{-1} tau_q

    which makes the base rows of ``sigma_hat_dot`` equal ``u_gsta`` exactly (the joint rows are
    left to the servos). ``J_b^{-1} = blockdiag(R^T, J_k,o)`` is finite everywhere; the
    reference's ``J(eta2_d)`` (in ``x2d``, ``x2d_dot``) and the estimate's are evaluated with the
    pitch clamped to ``|cos theta| >= cos_min`` near +-90 deg and ``'euler_singular'`` is flagged
    (the output stays finite).

    ``M`` and ``J_b`` are evaluated at ``x1_hat`` (its joint angles and Euler angles), where the
    HOSMO evaluates its input term ``J(eta2_hat) M(q_hat)^{-1} tau`` for the step k -> k+1, so
    the wrench of tick k is exactly the ``tau`` of that step; the measured joint torques of
    joint_states give ``tau_q``. The angle rows of ``x1_hat - x1d`` are wrapped to (-pi, pi].

    Parameters
    ----------
    model : AiauvModel
        The controller's model (its own vehicle file).
    k1, k2, beta, dt, antiwindup, windup_threshold
        As :class:`GstaLaw`.
    cos_min : float
        ``|cos theta|`` below which the Euler Jacobian counts as singular.
    use_joint_torque : bool
        Use the measured joint torques in ``tau_q`` (else zero); ``joint_model='torque'`` only.
    joint_model : {'rigid', 'torque'}
        How the joints enter, the same choice as the HOSMO's (aiauv_observers.hosmo.hosmo_input)
        so that (35) holds in the observer's model. ``'torque'`` is the derivation above.
        ``'rigid'`` (default) models the joints as held on their references by the vehicle's
        stiff servos: ``sigma_hat_dot`` then has ``J_b M_bb^{-1} tau_b`` in its base rows and
        ``tau_b = M_bb J_b^{-1} w_b`` (``S = M_bb``, no ``tau_q`` term). Why: the servo torque
        measured at tick k is stale within the tick; cancelling it through the small Schur
        complement (the base link's articulated inertia) made the observer/controller loop
        oscillate in yaw (C-shape: 40 deg RMS) while the rigid model tracks (README).
    """

    def __init__(self, model: AiauvModel, k1, k2, beta, dt: float, antiwindup: bool = True,
                 windup_threshold: float = 0.01, cos_min: float = EULER_SINGULAR_COS,
                 use_joint_torque: bool = True, joint_model: str = 'rigid'):
        if joint_model not in JOINT_MODELS:
            raise ValueError(f'joint_model: expected one of {JOINT_MODELS}, got {joint_model!r}')
        self.joint_model = joint_model
        self.am = model
        self._data = model.model.createData()
        self.n_joints = model.spec.n_joints
        self.nv = 6 + self.n_joints
        self.gsta = Gsta(k1, k2, beta, dt, n=self.nv)
        self.antiwindup = bool(antiwindup)
        self.windup_threshold = float(windup_threshold)
        self.cos_min = float(cos_min)
        self.use_joint_torque = bool(use_joint_torque)

    def sigma_hat(self, hs: HosmoState, x1d: np.ndarray, x2d: np.ndarray) -> np.ndarray:
        """Eq. (32) with the Euler-angle rows of ``x1_hat - x1d`` wrapped."""
        e1 = hs.x1_hat - x1d
        e1[3:6] = wrap_angle(e1[3:6])
        return e1 + (hs.x2_hat - x2d)

    def base_gain(self, eta2_hat: np.ndarray, q: np.ndarray):
        """``J_b``, ``S`` (Schur complement of M_qq in M) and ``M_bq M_qq^{-1}`` at ``(eta2, q)``."""
        M = self.am.mass_matrix_q(q, self._data)
        Mbb, Mbq, Mqq = M[:6, :6], M[:6, 6:], M[6:, 6:]
        if self.joint_model == 'rigid':                        # joints held by the servos
            K = np.zeros((6, self.n_joints))
            S = Mbb.copy()
        else:
            K = np.linalg.solve(Mqq, Mbq.T).T                  # M_bq M_qq^{-1}
            S = Mbb - K @ Mbq.T
        eta2_j, singular = _clamp_pitch(eta2_hat, self.cos_min)
        Jb = np.eye(6)
        Jb[0:3, 0:3] = euler_to_rot(eta2_j)
        Jb[3:6, 3:6] = J_k_o_inv(eta2_j)
        Jb_inv = np.eye(6)
        Jb_inv[0:3, 0:3] = Jb[0:3, 0:3].T
        Jb_inv[3:6, 3:6] = J_k_o(eta2_j)
        return Jb, Jb_inv, S, K, singular

    def compute(self, t: float, hs: HosmoState, ref: BaseReference, jref: JointReference,
                joints: JointMeasurement,
                alloc_error: Optional[np.ndarray] = None) -> ControlOutput:
        """One tick of law B (advances the GSTA integrator); arguments as :meth:`GstaLaw.compute`."""
        x1d, x2d, x2d_dot, sing_d = desired_x(ref, jref, self.cos_min)
        x1d_dot = x2d
        sigma = self.sigma_hat(hs, x1d, x2d)                   # Eq. (32)
        Jb, Jb_inv, S, K, sing_e = self.base_gain(hs.x1_hat[3:6], hs.x1_hat[6:])
        flags: List[str] = ['euler_singular'] if (sing_d or sing_e) else []
        freeze = None
        e = _gate(alloc_error, self.windup_threshold) if self.antiwindup else None
        if e is not None:
            shortfall = np.zeros(self.nv)                      # d(sigma_dot_b)/d tau_b = J_b S^{-1}
            shortfall[0:6] = Jb @ np.linalg.solve(S, e)
            freeze = windup_mask(shortfall, self.gsta.z_dot(sigma), 0.0)
            if freeze.any():
                flags.append('antiwindup')
        z = self.gsta.z.copy()
        u = self.gsta.step(sigma, freeze)                      # Eq. (20)
        w = u - hs.x2_hat - hs.z1 + x1d_dot - hs.x3_hat - hs.z2 + x2d_dot   # Eq. (34), corrected
        tau_q = (joints.tau if (self.use_joint_torque and joints.tau is not None)
                 else np.zeros(self.n_joints))
        tau_b = S @ (Jb_inv @ w[0:6]) + K @ tau_q
        return ControlOutput(tau_b, sigma, z, u, tuple(flags))


# --------------------------------------------------------------------------------------------
# Parameters (config/gsta_controller.yaml, section gsta_controller: ros__parameters:)
# --------------------------------------------------------------------------------------------
@dataclass
class ControllerParams:
    """Parameters of the controller core; YAML keys of ``gsta_controller.yaml`` (same names)."""

    law: str = 'gsta'
    k1: List[float] = field(default_factory=lambda: [1.0])
    k2: List[float] = field(default_factory=lambda: [0.0006])
    beta: List[float] = field(default_factory=lambda: [24.0])
    control_period: float = 0.01
    vehicle_file: str = ''
    antiwindup: bool = True
    windup_threshold: float = 0.01
    input_timeout: float = 0.5
    max_input_age: float = 0.05
    attitude_eta_min: float = 0.1
    euler_cos_min: float = EULER_SINGULAR_COS
    use_joint_torque: bool = True
    joint_model: str = 'rigid'


#: How law B's model treats the joints (see :class:`GstaHosmoLaw`).
JOINT_MODELS = ('rigid', 'torque')

#: Keys of gsta_controller.yaml that only the node uses (accepted and ignored by the loader).
NODE_KEYS = ('mode', 'lockstep_timeout', 'use_sim_time')

_TYPES = {'law': str, 'k1': list, 'k2': list, 'beta': list, 'control_period': float,
          'vehicle_file': str, 'antiwindup': bool, 'windup_threshold': float,
          'input_timeout': float, 'max_input_age': float, 'attitude_eta_min': float,
          'euler_cos_min': float, 'use_joint_torque': bool, 'joint_model': str}


def _section(data: Any, node: str, path) -> Dict[str, Any]:
    """``<node>: ros__parameters:`` (or ``/**:``) of a ROS 2 parameter file; {} if absent."""
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ValueError(f'{path}: top level must be a mapping')
    out: Dict[str, Any] = {}
    for key in ('/**', node, '/' + node, '/**/' + node, '/aiauv/' + node):
        sec = data.get(key)
        if sec is None:
            continue
        if not isinstance(sec, dict) or not isinstance(sec.get('ros__parameters'), dict):
            raise ValueError(f'{path}: {key}: expected a ros__parameters mapping')
        out.update(sec['ros__parameters'])
    return out


def read_param_section(path, node: str) -> Dict[str, Any]:
    """The ``ros__parameters`` of ``node`` in a ROS 2 parameter file (``/**`` merged first)."""
    try:
        data = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f'{path}: cannot read: {exc}') from exc
    return _section(data, node, path)


def _coerce(key: str, value: Any, kind: type, where: str):
    if kind is bool:
        if not isinstance(value, bool):
            raise ValueError(f"{where}.{key}: expected true/false, got {value!r}")
        return value
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{where}.{key}: expected a number, got {value!r}")
        if not np.isfinite(value):
            raise ValueError(f"{where}.{key}: not finite")
        return float(value)
    if kind is str:
        if not isinstance(value, str):
            raise ValueError(f"{where}.{key}: expected a string, got {value!r}")
        return value
    if kind is list:
        vals = value if isinstance(value, (list, tuple)) else [value]
        if not vals or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in vals):
            raise ValueError(f"{where}.{key}: expected a list of numbers, got {value!r}")
        arr = np.asarray(vals, dtype=float)
        if not np.isfinite(arr).all() or np.any(arr < 0):
            raise ValueError(f"{where}.{key}: values must be finite and >= 0, got {value!r}")
        return [float(v) for v in arr]
    raise AssertionError(kind)


def load_controller_params(path=None, overrides: Optional[Dict[str, Any]] = None,
                           gains_file=None) -> ControllerParams:
    """Controller parameters from ``gsta_controller.yaml`` (+ a Table II gains file + overrides).

    Parameters
    ----------
    path : path-like, optional
        Parameter file (default ``aiauv_control/config/gsta_controller.yaml``), section
        ``gsta_controller:`` (or ``/**:``) ``ros__parameters:``.
    overrides : dict, optional
        Values that win over the files (e.g. the node's declared parameters).
    gains_file : path-like, optional
        A ``config/gains/*.yaml`` file; its ``gsta_controller`` section is applied after ``path``.

    Raises
    ------
    ValueError
        Naming the key: unknown key, wrong type, bad law, bad gain length, non-positive period.
    """
    path = Path(path) if path else package_config('aiauv_control', 'gsta_controller.yaml')
    merged = dict(read_param_section(path, 'gsta_controller'))
    where = f'{path}: gsta_controller'
    if gains_file:
        merged.update(read_param_section(gains_file, 'gsta_controller'))
    merged.update(overrides or {})
    kw = {}
    for key, value in merged.items():
        if key in NODE_KEYS:
            continue
        if key not in _TYPES:
            raise ValueError(f"{where}.{key}: unknown parameter")
        kw[key] = _coerce(key, value, _TYPES[key], where)
    p = ControllerParams(**kw)
    if p.law not in LAWS:
        raise ValueError(f"{where}.law: expected one of {LAWS}, got {p.law!r}")
    for key in ('control_period', 'input_timeout', 'max_input_age', 'euler_cos_min',
                'attitude_eta_min'):
        if getattr(p, key) <= 0.0:
            raise ValueError(f"{where}.{key}: must be > 0, got {getattr(p, key)}")
    return p


# --------------------------------------------------------------------------------------------
# The per-tick controller core
# --------------------------------------------------------------------------------------------
@dataclass
class ControllerStep:
    """Result of :meth:`Controller.step`.

    ``status``: ``'ok'`` (fresh output), ``'held'`` (an input was missing/stale: last good
    output repeated), ``'timeout'`` (no good input for longer than ``input_timeout``: zero
    wrench), ``'no_data'`` (no good tick yet: zero wrench). ``problems`` names the bad inputs.
    """

    t: float
    output: ControlOutput
    status: str
    problems: Tuple[str, ...] = ()
    timeout_started: bool = False   # True on the first tick of a timeout (log an error once)


class Controller:
    """The ``gsta_controller`` core: one :meth:`step` per control tick.

    Parameters
    ----------
    params : ControllerParams
    spec : VehicleSpec, optional
        The controller's model of the vehicle (default: ``params.vehicle_file`` or Eelume).
    """

    def __init__(self, params: ControllerParams, spec: Optional[VehicleSpec] = None):
        self.params = params
        self.spec = spec or load_vehicle(params.vehicle_file or None)
        self.nv = self.spec.nv
        self.n_joints = self.spec.n_joints
        p = params
        if p.law == 'gsta':
            self.law = GstaLaw(self.n_joints, p.k1, p.k2, p.beta, p.control_period, p.antiwindup,
                               p.windup_threshold, p.attitude_eta_min)
        else:
            self.law = GstaHosmoLaw(build_model(self.spec), p.k1, p.k2, p.beta, p.control_period,
                                    p.antiwindup, p.windup_threshold, p.euler_cos_min,
                                    p.use_joint_torque, p.joint_model)
        self._last_good: Optional[ControlOutput] = None
        self._t_last_good: Optional[float] = None
        self._t_first: Optional[float] = None
        self._t_prev: Optional[float] = None
        self._in_timeout = False

    @property
    def needs_hosmo(self) -> bool:
        return self.params.law == 'gsta_hosmo'

    def _zero(self, flags) -> ControlOutput:
        last = self._last_good
        nv = self.nv
        return ControlOutput(np.zeros(6), last.sigma.copy() if last else np.zeros(nv),
                             self.law.gsta.z.copy(), np.zeros(nv), tuple(flags))

    def _arrays_ok(self, estimate, ref, jref, joints, hosmo) -> bool:
        """True if every array input :meth:`_check` validates has its size and is finite
        (the common case: one finiteness test on all of them; else :meth:`_check` runs the
        checks one by one to name the first bad input)."""
        nj, nv = self.n_joints, self.nv
        items = []
        if jref is not None:
            items += [(jref.q_d, nj), (jref.q_d_dot, nj), (jref.q_d_ddot, nj)]
        if joints is not None:
            items.append((joints.q, nj))
            if joints.q_dot is not None:
                items.append((joints.q_dot, nj))
            if joints.tau is not None:
                items.append((joints.tau, nj))
        if self.needs_hosmo and hosmo is not None:
            items += [(hosmo.x1_hat, nv), (hosmo.x2_hat, nv), (hosmo.x3_hat, nv),
                      (hosmo.z1, nv), (hosmo.z2, nv)]
        if ref is not None:
            items += [(ref.position, 3), (ref.zeta_d, 6), (ref.zeta_d_dot, 6)]
        if not self.needs_hosmo and estimate is not None:
            items += [(estimate.position, 3), (estimate.v_body, 3), (estimate.w_body, 3)]
        if not items:
            return True
        try:
            arrs = [np.asarray(a, dtype=float).reshape(-1) for a, _ in items]
        except (TypeError, ValueError):
            return False
        if any(a.size != n for a, (_, n) in zip(arrs, items)):
            return False
        return bool(np.isfinite(np.concatenate(arrs)).all())

    def _check(self, t: float, estimate, ref, jref, joints, hosmo) -> List[str]:
        """Names of the inputs that are missing, stale or of the wrong size."""
        nj, nv = self.n_joints, self.nv
        age = self.params.max_input_age
        bad: List[str] = []
        stamped = [('reference', ref), ('joint_reference', jref)]
        stamped.append(('hosmo', hosmo) if self.needs_hosmo else ('estimate', estimate))
        for name, item in stamped:
            if item is None:
                bad.append(f'{name}: missing or invalid')
            elif t - item.t > age + 1e-9:
                bad.append(f'{name}: stale ({t - item.t:.3f} s old)')
        if joints is None:
            bad.append('joint_states: missing or invalid')
        if self._arrays_ok(estimate, ref, jref, joints, hosmo):
            if joints is not None and joints.q_dot is None and not self.needs_hosmo:
                bad.append('joint_states: no velocity')
            return bad
        try:
            if jref is not None:
                for a in (jref.q_d, jref.q_d_dot, jref.q_d_ddot):
                    _vec(a, nj, 'joint_reference')
            if joints is not None:
                _vec(joints.q, nj, 'joint_states.position')
                if joints.q_dot is not None:
                    _vec(joints.q_dot, nj, 'joint_states.velocity')
                elif not self.needs_hosmo:
                    bad.append('joint_states: no velocity')
                if joints.tau is not None:
                    _vec(joints.tau, nj, 'joint_states.effort')
            if self.needs_hosmo and hosmo is not None:
                for a in (hosmo.x1_hat, hosmo.x2_hat, hosmo.x3_hat, hosmo.z1, hosmo.z2):
                    _vec(a, nv, 'hosmo')
            if ref is not None:
                _vec(ref.position, 3, 'reference.position')
                _vec(ref.zeta_d, 6, 'reference.zeta_d')
                _vec(ref.zeta_d_dot, 6, 'reference.zeta_d_dot')
            if not self.needs_hosmo and estimate is not None:
                _vec(estimate.position, 3, 'estimate.position')
                _vec(estimate.v_body, 3, 'estimate.v_body')
                _vec(estimate.w_body, 3, 'estimate.w_body')
        except ValueError as exc:
            bad.append(str(exc))
        return bad

    def step(self, t: Optional[float], estimate: Optional[Estimate],
             reference: Optional[BaseReference], joint_reference: Optional[JointReference],
             joints: Optional[JointMeasurement], hosmo: Optional[HosmoState] = None,
             alloc_error: Optional[np.ndarray] = None) -> ControllerStep:
        """One control tick.

        Parameters
        ----------
        t : float or None
            Tick time [s] (the plant's joint_states stamp); None (its message was invalid):
            the previous tick time plus ``control_period``.
        estimate, reference, joint_reference, joints, hosmo
            This tick's inputs; None where the message was rejected (InvalidMessage). ``hosmo``
            is used (and required) by law ``gsta_hosmo`` only, ``estimate`` by law ``gsta``.
        alloc_error : (6,) ndarray, optional
            Previous tick's allocation error (anti-windup); None or non-finite = unknown.

        Returns
        -------
        ControllerStep
            Never contains NaN or inf.
        """
        if t is None:
            t = (self._t_prev + self.params.control_period) if self._t_prev is not None else 0.0
        t = float(t)
        self._t_prev = t
        if self._t_first is None:
            self._t_first = t
        if alloc_error is not None:
            alloc_error = np.asarray(alloc_error, dtype=float).reshape(-1)
            if alloc_error.size != 6 or not np.isfinite(alloc_error).all():
                alloc_error = None
        problems = self._check(t, estimate, reference, joint_reference, joints, hosmo)
        out: Optional[ControlOutput] = None
        if not problems:
            state = hosmo if self.needs_hosmo else estimate
            z_before = self.law.gsta.z.copy()
            out = self.law.compute(t, state, reference, joint_reference, joints, alloc_error)
            if not all(np.isfinite(a).all() for a in (out.tau_base, out.sigma, out.u_gsta)):
                self.law.gsta.z = z_before                     # a non-finite tick changes nothing
                problems = ['non_finite: the law produced NaN/inf']
                out = None
        if out is not None:
            self._last_good, self._t_last_good = out, t
            self._in_timeout = False
            return ControllerStep(t, out, 'ok', ())
        t_ref = self._t_last_good if self._t_last_good is not None else self._t_first
        if t - t_ref > self.params.input_timeout + 1e-9:
            started = not self._in_timeout
            self._in_timeout = True
            return ControllerStep(t, self._zero(('timeout',)), 'timeout', tuple(problems),
                                  started)
        if self._last_good is None:
            return ControllerStep(t, self._zero(('no_data',)), 'no_data', tuple(problems))
        held = replace(self._last_good, flags=('held',))
        return ControllerStep(t, held, 'held', tuple(problems))
