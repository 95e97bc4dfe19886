"""Eq. (1) for the whole articulated body, and the fixed-step Lie-group RK4 that integrates it.

    M(q) zeta_dot + C(zeta, q) zeta + D(zeta, q) zeta + g(q, R) = tau(q) = [0; tau_joint] + T(q) f

Two implementations of the same forward dynamics, with the same per-link wrenches:

* :class:`ReferenceDynamics` — numpy + Pinocchio: ``M = crba + sum_i J_i^T s_i M_A,i J_i`` and the
  bias from ``rnea(q, v, 0, f_ext)`` with the added-mass terms ``s_i M_A,i (J_dot_i v -
  nu_c_dot,i) + nu_r,i x* (s_i M_A,i nu_r,i)`` passed as external forces (``nu_r`` relative to the
  current); this is the reference the tests hold the fast path to.
* :class:`CompiledDynamics` (built by :func:`compiled_dynamics`) — the articulated-body
  algorithm (Featherstone) written in CasADi over the same Pinocchio tree, each link's 6x6
  spatial inertia = rigid body + ``s_i M_A,i``, code-generated to C together with the RK4 step
  and the thruster response, compiled with the machine's C compiler, batched over a control
  period and called through ctypes (about 8 us per step, > 150x real time unloaded).

Departures from the printed Eq. (1): none in structure; the paper gives no hydrodynamic
coefficients (the vehicle file chooses them) and no surface model (hydrodynamics.py).

Integration (:func:`rk4_step`): classical RK4 on ``SE(3) x R^(n-1)`` in the Runge-Kutta-Munthe-Kaas
form: the base pose is ``y = y_0 Exp(Theta)`` (Pinocchio's ``integrate``, the SE(3) exponential
map, so the quaternion stays on the unit sphere to round-off), and the stage tangents are
corrected with ``dexp^-1``, ``Theta_dot = nu + 1/2 [Theta, nu] + 1/12 [Theta, [Theta, nu]]``,
which keeps the method fourth order on the group (without it the base attitude would be second
order). Joints are a vector space: plain RK4.

Gravity is applied as a per-link external force at the centre of gravity (the Pinocchio model's
own gravity is set to zero), so gravity and buoyancy share one code path (hydrodynamics.py).
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Callable, Optional, Tuple

import numpy as np
import pinocchio as pin

from aiauv_description.model import AiauvModel

from .actuators import joint_servo_torque
from .hydrodynamics import (HALF_HEIGHT_EPS, LinkHydro, cross3, hydrostatic_potential,
                            link_wrenches)


@dataclass
class DynamicsOptions:
    """What the right-hand side includes (tests switch terms off), and the joint servo."""

    drag: bool = True
    gravity: bool = True         # gravity and buoyancy (hydrostatics)
    emergence: bool = True       # reduce buoyancy, added mass and drag above z = 0
    added_mass: bool = True
    joint_servos: bool = True    # False: free joints (zero joint torque)
    joint_kp: float = 500.0      # [N m/rad]
    joint_kd: float = 30.0       # [N m s/rad]
    joint_torque_limit: float = 100.0   # [N m]
    current_world: np.ndarray = field(default_factory=lambda: np.zeros(3))   # [m/s]


def force_cross(nu: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Spatial force cross product ``nu x* f`` for stacked ``(..., 6)`` arrays, ``[v; w]``, ``[F; M]``.

    ``nu x* f = [w x F; v x F + w x M]``; with ``f = M_A nu`` it is Fossen's ``C_A(nu) nu``.
    """
    v, w = nu[..., 0:3], nu[..., 3:6]
    F, M = f[..., 0:3], f[..., 3:6]
    return np.concatenate([cross3(w, F), cross3(v, F) + cross3(w, M)], axis=-1)


def motion_cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Lie bracket of se(3) ``[a, b] = a x b`` (motion cross product), ``[v; w]`` order."""
    va, wa = a[0:3], a[3:6]
    vb, wb = b[0:3], b[3:6]
    return np.concatenate([cross3(wa, vb) + cross3(va, wb), cross3(wa, wb)])


def dexpinv_tangent(theta: np.ndarray, v: np.ndarray) -> np.ndarray:
    """RKMK stage tangent: ``dexp^-1_{-Theta}(nu)`` on the base twist (to 2nd order), joints as is."""
    out = v.copy()
    th, nu = theta[0:6], v[0:6]
    b1 = motion_cross(th, nu)
    out[0:6] = nu + 0.5 * b1 + motion_cross(th, b1) / 12.0
    return out


def rk4_step(model: pin.Model, q: np.ndarray, v: np.ndarray, h: float,
             acc: Callable[[np.ndarray, np.ndarray], np.ndarray]) -> Tuple[np.ndarray, np.ndarray]:
    """One RK4 (Munthe-Kaas) step of ``(q, v)`` on the configuration Lie group.

    Parameters
    ----------
    model : pinocchio.Model
        For ``integrate`` (the exponential map of the free flyer, vector addition for joints).
    q, v : ndarray
        Configuration (nq) and velocity zeta (nv).
    h : float
        Step [s].
    acc : callable
        ``acc(q, v) -> zeta_dot`` (nv).
    """
    a1 = acc(q, v)
    k1 = v
    th2 = 0.5 * h * k1
    v2 = v + 0.5 * h * a1
    a2 = acc(pin.integrate(model, q, th2), v2)
    k2 = dexpinv_tangent(th2, v2)
    th3 = 0.5 * h * k2
    v3 = v + 0.5 * h * a2
    a3 = acc(pin.integrate(model, q, th3), v3)
    k3 = dexpinv_tangent(th3, v3)
    th4 = h * k3
    v4 = v + h * a3
    a4 = acc(pin.integrate(model, q, th4), v4)
    k4 = dexpinv_tangent(th4, v4)
    theta = (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return pin.integrate(model, q, theta), v + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4)


class ReferenceDynamics:
    """Forward dynamics of Eq. (1) with numpy + Pinocchio (the reference of the compiled path).

    Parameters
    ----------
    am : AiauvModel
        Pinocchio model of the vehicle (rigid-body inertias).
    lh : LinkHydro
        Per-link hydrodynamic data (possibly a perturbed "true" plant).
    options : DynamicsOptions
    """

    def __init__(self, am: AiauvModel, lh: LinkHydro, options: DynamicsOptions):
        self.am = am
        self.lh = lh
        self.opt = options
        self.model = pin.Model(am.model)
        self.model.gravity = pin.Motion.Zero()      # gravity is a per-link external force
        self.data = self.model.createData()
        self.ids = list(am.link_joint_ids)
        self.nv = self.model.nv
        self.nj = self.nv - 6
        sp = am.spec
        self.thr_link = np.array([t.link for t in sp.thrusters], dtype=int)
        d = np.array([t.direction for t in sp.thrusters], dtype=float).reshape(-1, 3)
        r = np.array([t.position for t in sp.thrusters], dtype=float).reshape(-1, 3)
        self.thr_wrench = np.concatenate([d, cross3(r, d)], axis=1)   # (m, 6) per newton
        self._zero = np.zeros(self.nv)

    # -- kinematics -------------------------------------------------------------------------
    def link_states(self, q: np.ndarray, v: np.ndarray):
        """Link poses (R (n,3,3), p (n,3)) in world, LOCAL twists nu (n,6) and bias accelerations.

        ``data.a[i]`` after ``forwardKinematics(q, v, 0)`` is ``J_dot_i v`` in LOCAL (the frame
        body hydrodynamics needs).
        """
        pin.forwardKinematics(self.model, self.data, q, v, self._zero)
        d = self.data
        R = np.array([d.oMi[j].rotation for j in self.ids])
        p = np.array([d.oMi[j].translation for j in self.ids])
        nu = np.array([d.v[j].vector for j in self.ids])
        ab = np.array([d.a[j].vector for j in self.ids])
        return R, p, nu, ab

    def external_wrenches(self, q: np.ndarray, v: np.ndarray, thrust: np.ndarray):
        """Hydro/hydrostatic + thrust wrenches per link (link frames), the fractions s, and kinematics."""
        R, p, nu, ab = self.link_states(q, v)
        self._R = R
        o = self.opt
        f, s = link_wrenches(self.lh, R, p, nu, o.current_world, drag=o.drag, gravity=o.gravity,
                             buoyancy=o.gravity, emergence=o.emergence)
        if thrust.size:
            np.add.at(f, self.thr_link, thrust[:, None] * self.thr_wrench)
        return f, s, nu, ab

    def added_mass(self, s: np.ndarray) -> np.ndarray:
        """(n, 6, 6) added mass in effect: ``s_i M_A,i`` (zero when switched off)."""
        if not self.opt.added_mass:
            return np.zeros_like(self.lh.added_mass)
        return s[:, None, None] * self.lh.added_mass

    def mass_matrix(self, q: np.ndarray, s: Optional[np.ndarray] = None) -> np.ndarray:
        """``M(q)`` (Properties 1-2): ``crba`` (upper triangle, symmetrised) + ``sum J_i^T s_i M_A,i J_i``."""
        if s is None:
            R, p, _, _ = self.link_states(q, self._zero)
            s = link_wrenches(self.lh, R, p, np.zeros((len(self.ids), 6)),
                              emergence=self.opt.emergence, drag=False, gravity=False,
                              buoyancy=False)[1]
        M = pin.crba(self.model, self.data, q)
        M = np.triu(M) + np.triu(M, 1).T
        pin.computeJointJacobians(self.model, self.data, q)
        for jid, MA in zip(self.ids, self.added_mass(s)):
            J = pin.getJointJacobian(self.model, self.data, jid, pin.ReferenceFrame.LOCAL)
            M += J.T @ MA @ J
        return M

    def joint_torque(self, q: np.ndarray, v: np.ndarray, q_d: np.ndarray,
                     q_d_dot: Optional[np.ndarray]) -> np.ndarray:
        """Servo torque [N m] at the state (zero with free joints)."""
        o = self.opt
        if not o.joint_servos:
            return np.zeros(self.nj)
        return joint_servo_torque(q[7:], v[6:], q_d, q_d_dot, o.joint_kp, o.joint_kd,
                                  o.joint_torque_limit)

    def acceleration(self, q: np.ndarray, v: np.ndarray, thrust: np.ndarray,
                     tau_joint: np.ndarray) -> np.ndarray:
        """``zeta_dot`` of Eq. (1) for given joint torques [N m] and thrusts [N]."""
        f, s, nu, ab = self.external_wrenches(q, v, thrust)
        MA = self.added_mass(s)
        # added mass acts on the velocity relative to the (constant, uniform) current:
        # M_A (a - nu_c_dot) + nu_r x* (M_A nu_r), nu_c = [R^T v_c; 0], nu_c_dot = [-w x nu_c; 0]
        nu_c = np.zeros_like(nu)
        nu_c[:, 0:3] = np.einsum('kji,j->ki', self._R, np.asarray(self.opt.current_world, float))
        nu_r = nu - nu_c
        nuc_dot = np.zeros_like(nu)
        nuc_dot[:, 0:3] = -cross3(nu[:, 3:6], nu_c[:, 0:3])
        m_nu = np.einsum('ijk,ik->ij', MA, nu_r)
        f_net = f - np.einsum('ijk,ik->ij', MA, ab - nuc_dot) - force_cross(nu_r, m_nu)
        fext = pin.StdVec_Force()
        fext.extend([pin.Force.Zero() for _ in range(self.model.njoints)])
        for jid, fi in zip(self.ids, f_net):
            fext[jid] = pin.Force(fi)
        b = pin.rnea(self.model, self.data, q, v, self._zero, fext)
        tau = np.zeros(self.nv)
        tau[6:] = tau_joint
        M = self.mass_matrix(q, s)
        return np.linalg.solve(M, tau - b)

    def step(self, q: np.ndarray, v: np.ndarray, thrust: np.ndarray, q_d: np.ndarray,
             q_d_dot: Optional[np.ndarray], h: float) -> Tuple[np.ndarray, np.ndarray]:
        """One RK4 step [s] with thrust [N] held and the servo evaluated at every stage."""
        def acc(qq, vv):
            return self.acceleration(qq, vv, thrust, self.joint_torque(qq, vv, q_d, q_d_dot))
        return rk4_step(self.model, q, v, h, acc)

    def energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """Total mechanical energy [J]: ``1/2 zeta^T M zeta`` + hydrostatic potential (submerged)."""
        R, p, _, _ = self.link_states(q, v)
        M = self.mass_matrix(q)
        return float(0.5 * v @ M @ v) + hydrostatic_potential(self.lh, R, p)


# =============================================================================================
# Compiled path: the articulated-body algorithm in CasADi, RK4 on the group, C via gcc.
# =============================================================================================
#
# Build-time constants (folded into the C code, so their zeros vanish): the tree, joint
# placements and axes, rigid-body inertias, the vehicle file's added mass and drag, link geometry
# (centres, radii, slices), thruster placements, rho, g, dt, the batch length, and whether there
# is a current at all. Run-time parameters (the vector P, :func:`parameter_vector`): the "true"
# plant's factors on added mass and drag, the physics switches, servo gains, the current, the
# thruster response. One library per vehicle geometry and step, cached on disk under a hash of
# all of the above and of the source of this file and hydrodynamics.py (a code change
# recompiles, about 2 s).

import ctypes
import hashlib
import shutil
import subprocess
import tempfile
from pathlib import Path

_CODE_VERSION = '1'


def _p_layout(n: int):
    """Offsets of the run-time parameter vector P: (name, size) in order."""
    return [('scales', 2), ('switches', 5), ('servo', 3), ('current', 3), ('thruster', 3)]


def parameter_vector(lh: LinkHydro, opt: DynamicsOptions,
                     thruster=(1.0, np.inf, np.inf)) -> np.ndarray:
    """The run-time parameter vector P of the compiled functions (layout :func:`_p_layout`).

    ``thruster`` = (lag factor ``1 - exp(-dt/T)``, rate limit per step [N], saturation [N]).
    """
    sw = [float(opt.drag), float(opt.gravity), float(opt.emergence), float(opt.added_mass),
          float(opt.joint_servos)]
    return np.concatenate([
        [lh.added_mass_scale, lh.drag_scale], sw,
        [opt.joint_kp, opt.joint_kd, opt.joint_torque_limit],
        np.asarray(opt.current_world, float).reshape(3), np.asarray(thruster, float)])


def _ca():
    import casadi as ca
    return ca


def _cross(a, b):
    ca = _ca()
    return ca.vertcat(a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                      a[0] * b[1] - a[1] * b[0])


def _skew(a):
    ca = _ca()
    z = ca.SX(0)
    return ca.vertcat(ca.horzcat(z, -a[2], a[1]), ca.horzcat(a[2], z, -a[0]),
                      ca.horzcat(-a[1], a[0], z))


def _force_cross(nu, f):
    """``nu x* f`` on SX 6-vectors."""
    ca = _ca()
    v, w, F, M = nu[0:3], nu[3:6], f[0:3], f[3:6]
    return ca.vertcat(_cross(w, F), _cross(v, F) + _cross(w, M))


def _motion_cross(a, b):
    ca = _ca()
    return ca.vertcat(_cross(a[3:6], b[0:3]) + _cross(a[0:3], b[3:6]), _cross(a[3:6], b[3:6]))


def _quat_to_rot(qx, qy, qz, qw):
    ca = _ca()
    return ca.vertcat(
        ca.horzcat(1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)),
        ca.horzcat(2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw)),
        ca.horzcat(2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)))


def _axis_rotation(axis: int, q):
    ca = _ca()
    c, s = ca.cos(q), ca.sin(q)
    o, z = ca.SX(1), ca.SX(0)
    if axis == 0:
        rows = [(o, z, z), (z, c, -s), (z, s, c)]
    elif axis == 1:
        rows = [(c, z, s), (z, o, z), (-s, z, c)]
    else:
        rows = [(c, -s, z), (s, c, z), (z, z, o)]
    return ca.vertcat(*[ca.horzcat(*r) for r in rows])


def _chol_solve(A, b):
    """Solve ``A x = b`` for a symmetric positive definite SX 6x6 (unrolled Cholesky)."""
    ca = _ca()
    n = A.shape[0]
    L = [[None] * n for _ in range(n)]
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s = s - L[j][k] * L[j][k]
        L[j][j] = ca.sqrt(s)
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s = s - L[i][k] * L[j][k]
            L[i][j] = s / L[j][j]
    y = [None] * n
    for i in range(n):
        s = b[i]
        for k in range(i):
            s = s - L[i][k] * y[k]
        y[i] = s / L[i][i]
    x = [None] * n
    for i in reversed(range(n)):
        s = y[i]
        for k in range(i + 1, n):
            s = s - L[k][i] * x[k]
        x[i] = s / L[i][i]
    return ca.vertcat(*x)


def _p_size(n: int) -> int:
    return sum(s for _, s in _p_layout(n))


def _p_parts(P, n: int):
    off, parts = 0, {}
    for name, size in _p_layout(n):
        parts[name] = P[off:off + size]
        off += size
    return parts


def _sym_from(upper):
    """Symmetric SX 3x3 from a function ``upper(i, j)`` evaluated for i <= j only."""
    ca = _ca()
    M = ca.SX.zeros(3, 3)
    for i in range(3):
        for j in range(i, 3):
            M[i, j] = upper(i, j)
            M[j, i] = M[i, j]
    return M


def _sym_update(A, U, Ud):
    """``A - U Ud^T`` for symmetric A and ``Ud`` parallel to U (upper triangle computed)."""
    return _sym_from(lambda i, j: A[i, j] - U[i] * Ud[j])


def _to_parent(E, r, A, B, C):
    """Blocks of ``X^T I X``: a spatial inertia of the child frame in its parent's frame.

    The child frame has axes ``E`` and origin ``r`` in the parent. Rotate,
    ``A1 = E A E^T`` etc., then shift the reference point from ``r`` to the parent origin:
    ``A' = A1``, ``B' = B1 - A1 S(r)``, ``C' = C1 - S(r) A1 S(r) + S(r) B1 - B1^T S(r)``.
    """
    ca = _ca()
    EA = ca.mtimes(E, A)
    A1 = _sym_from(lambda i, j: ca.dot(EA[i, :].T, E[j, :].T))
    EC = ca.mtimes(E, C)
    C1 = _sym_from(lambda i, j: ca.dot(EC[i, :].T, E[j, :].T))
    B1 = ca.mtimes([E, B, E.T])
    if not np.any(r):
        return A1, B1, C1
    S = ca.DM(_np_skew(r))
    A1S = ca.mtimes(A1, S)
    SB1 = ca.mtimes(S, B1)
    SA1S = ca.mtimes(S, A1S)
    C2 = _sym_from(lambda i, j: C1[i, j] - SA1S[i, j] + SB1[i, j] + SB1[j, i])
    return A1, B1 - A1S, C2



def _rigid_inertia(m: float, c: np.ndarray, Ic: np.ndarray) -> np.ndarray:
    """6x6 rigid-body spatial inertia about the frame origin, ``[v; w]`` order."""
    from aiauv_description.rotations import skew
    S = skew(c)
    out = np.zeros((6, 6))
    out[0:3, 0:3] = m * np.eye(3)
    out[0:3, 3:6] = -m * S
    out[3:6, 0:3] = m * S
    out[3:6, 3:6] = Ic - m * S @ S
    return out


class _Symbolic:
    """Builds the CasADi functions of one vehicle geometry (see the section comment)."""

    def __init__(self, am: AiauvModel, lh: LinkHydro, dt: float, batch: int,
                 current: bool = False):
        self.am, self.lh, self.dt, self.batch = am, lh, float(dt), int(batch)
        self.current = bool(current)      # False: the current terms are compiled out
        # nominal added mass (link frames) and drag of the vehicle file, compiled in (their
        # zeros fold away); the "true" plant's factors on them are run-time parameters
        self.MA = [np.asarray(M, float) for M in am.added_mass_local]
        self.Dl = [np.asarray(lk.drag_linear, float) for lk in am.spec.links]
        self.Dq = [np.asarray(lk.drag_quadratic, float) for lk in am.spec.links]
        mdl = am.model
        self.nq, self.nv, self.n = mdl.nq, mdl.nv, lh.n
        self.nj = self.nv - 6
        self.m = am.spec.n_thrusters
        ids = list(am.link_joint_ids)
        if ids != list(range(1, self.n + 1)):
            raise ValueError('compiled dynamics: expected link i on Pinocchio joint i+1')
        self.parent = [int(mdl.parents[j]) - 1 for j in ids]     # link index of the parent
        self.axis, self.placement = [], []
        for i, j in enumerate(ids):
            if i == 0:
                self.axis.append(None)
                self.placement.append(None)
                continue
            sc = mdl.joints[j].shortname()
            self.axis.append({'JointModelRX': 0, 'JointModelRY': 1, 'JointModelRZ': 2}[sc])
            pl = mdl.jointPlacements[j]
            self.placement.append((pl.rotation.copy(), pl.translation.copy()))
            if self.parent[i] >= i:
                raise ValueError('compiled dynamics: parents must precede children')
        self.I_rb = [_rigid_inertia(mdl.inertias[j].mass, mdl.inertias[j].lever,
                                    mdl.inertias[j].inertia) for j in ids]
        sp = am.spec
        self.thr = [(t.link, np.asarray(t.direction, float),
                     cross3(np.asarray(t.position, float), np.asarray(t.direction, float)))
                    for t in sp.thrusters]

    def key(self) -> str:
        """Hash of everything folded into the C code, and of this source file."""
        h = hashlib.sha256()
        h.update(_CODE_VERSION.encode())
        h.update(Path(__file__).read_bytes())
        h.update((Path(__file__).parent / 'hydrodynamics.py').read_bytes())   # HALF_HEIGHT_EPS
        h.update(repr(HALF_HEIGHT_EPS).encode())
        lh = self.lh
        for a in (lh.mass, lh.volume, lh.radius, lh.length, lh.centre, lh.cg, lh.nodes,
                  lh.weights, np.array([lh.rho, lh.gravity, self.dt, self.batch])):
            h.update(np.ascontiguousarray(a, dtype=float).tobytes())
        h.update(repr((self.parent, self.axis, self.current)).encode())
        for a in self.MA + self.Dl + self.Dq:
            h.update(a.tobytes())
        for pl in self.placement[1:]:
            h.update(pl[0].tobytes())
            h.update(pl[1].tobytes())
        for I in self.I_rb:
            h.update(I.tobytes())
        for li, d, rd in self.thr:
            h.update(repr(li).encode())
            h.update(d.tobytes())
            h.update(rd.tobytes())
        return h.hexdigest()[:20]

    # -- the right-hand side --------------------------------------------------------------------
    def acceleration(self):
        """SX function ``acc(q, v, f, q_d, q_d_dot, P) -> zeta_dot`` (ABA, Featherstone).

        Spatial inertias are kept as symmetric blocks ``[[A, B], [B^T, C]]`` (about the link
        origin, ``[v; w]`` order) and moved to the parent with the block formulas of
        :func:`_to_parent`, which exploit the symmetry and the sparse joint transforms.
        """
        ca = _ca()
        n, nj, m, lh = self.n, self.nj, self.m, self.lh
        q = ca.SX.sym('q', self.nq)
        v = ca.SX.sym('v', self.nv)
        f = ca.SX.sym('f', m)
        qd = ca.SX.sym('q_d', nj)
        qdd = ca.SX.sym('q_d_dot', nj)
        P = ca.SX.sym('P', _p_size(n))
        parts = _p_parts(P, n)
        sw = parts['switches']
        on_drag, on_hydro, on_emerg, on_am, on_servo = (sw[k] for k in range(5))
        kp, kd, lim = parts['servo'][0], parts['servo'][1], parts['servo'][2]
        cur = parts['current']
        am_scale, drag_scale = parts['scales'][0], parts['scales'][1]
        g, rho = lh.gravity, lh.rho
        pts = lh.slice_points
        wk = [float(w) for w in 0.5 * lh.weights]

        # Pass 1: kinematics, link inertias, bias forces.
        R, pw, vel, cc, IA, pA, E = ([None] * n for _ in range(7))
        for i in range(n):
            if i == 0:
                R[0] = _quat_to_rot(q[3], q[4], q[5], q[6])
                pw[0] = q[0:3]
                vel[0] = v[0:6]
            else:
                lam = self.parent[i]
                Rp, r = self.placement[i]
                Ei = ca.mtimes(ca.DM(Rp), _axis_rotation(self.axis[i], q[6 + i]))
                E[i] = Ei
                vl = vel[lam]
                lin = ca.mtimes(Ei.T, vl[0:3] + _cross(vl[3:6], ca.DM(r)))
                ang = ca.mtimes(Ei.T, vl[3:6])
                sq = ca.SX.zeros(3)
                sq[self.axis[i]] = v[5 + i]
                vel[i] = ca.vertcat(lin, ang + sq)
                cc[i] = ca.vertcat(_cross(lin, sq), _cross(ang, sq))
                R[i] = ca.mtimes(R[lam], Ei)
                pw[i] = pw[lam] + ca.mtimes(R[lam], ca.DM(r))
            # hydrostatics and emergence (the model of hydrodynamics.py, per link)
            ez = R[i][2, :].T
            c_ax = R[i][2, 0]
            rad = float(lh.radius[i])
            inv_h = 1.0 / ca.sqrt(rad * rad * (1 - c_ax * c_ax) + HALF_HEIGHT_EPS ** 2)
            s_link = 0
            fb_sum = 0            # sum of slice buoyancy fractions
            fb_mom = ca.SX.zeros(3)   # sum of slice point * fraction
            for k in range(pts.shape[1]):
                zk = pw[i][2] + ca.dot(ez, ca.DM(pts[i, k]))
                u = ca.fmin(ca.fmax(-zk * inv_h, -1.0), 1.0)
                ak = (ca.acos(-u) + u * ca.sqrt(1 - u * u)) * (1.0 / np.pi)
                ak = on_emerg * (ak - 1) + 1
                s_link = s_link + wk[k] * ak
                fb_sum = fb_sum + wk[k] * ak
                fb_mom = fb_mom + (wk[k] * ak) * ca.DM(pts[i, k])
            B0 = rho * g * float(lh.volume[i]) * on_hydro
            Fb = (B0 * fb_sum) * ez
            Fg = (-float(lh.mass[i]) * g * on_hydro) * ez
            F = Fb + Fg
            Mo = _cross(B0 * fb_mom, ez) + _cross(ca.DM(lh.cg[i]), Fg)
            # drag at the centre, relative to the current
            ctr = ca.DM(lh.centre[i])
            nu = vel[i]
            vc = nu[0:3] + _cross(nu[3:6], ctr)
            if self.current:
                cur_i = ca.mtimes(R[i].T, cur)             # current in link axes
                vc = vc - cur_i
            nur = ca.vertcat(vc, nu[3:6])
            Dl, Dq = ca.DM(self.Dl[i]), ca.DM(self.Dq[i])
            fc = -(on_drag * drag_scale * s_link) * (Dl + Dq * ca.fabs(nur)) * nur
            F = F + fc[0:3]
            Mo = Mo + fc[3:6] + _cross(ctr, fc[0:3])
            for j, (li, d, rd) in enumerate(self.thr):
                if li == i:
                    F = F + f[j] * ca.DM(d)
                    Mo = Mo + f[j] * ca.DM(rd)
            # inertia: rigid body + s_i M_A,i (21 independent entries of the symmetric 6x6)
            MA = self.MA[i]
            sa = on_am * am_scale * s_link
            Irb = self.I_rb[i]
            blk = []
            for (r0, c0) in ((0, 0), (0, 3), (3, 3)):
                M3 = ca.SX.zeros(3, 3)
                for a_ in range(3):
                    for b_ in range(3):
                        ii, jj = r0 + a_, c0 + b_
                        if r0 == c0 and b_ < a_:
                            M3[a_, b_] = M3[b_, a_]
                            continue
                        M3[a_, b_] = float(Irb[ii, jj]) + sa * float(MA[ii, jj]) \
                            if MA[ii, jj] != 0.0 else float(Irb[ii, jj])
                blk.append(M3)
            IA[i] = blk
            A_, B_, C_ = blk
            # bias: nu x* (I_RB nu) + nu_r x* (s M_A nu_r) - s M_A nu_c_dot (Fossen's C_A(nu_r)
            # nu_r and M_A nu_r_dot, relative to the current; nu_c_dot = [-w x nu_c; 0])
            Irb_d, MA_d = ca.DM(Irb), ca.DM(MA)
            if self.current:
                nu_rel = ca.vertcat(nu[0:3] - cur_i, nu[3:6])
                nuc_dot = ca.vertcat(-_cross(nu[3:6], cur_i), ca.SX.zeros(3))
                pA[i] = (_force_cross(nu, ca.mtimes(Irb_d, nu))
                         + sa * (_force_cross(nu_rel, ca.mtimes(MA_d, nu_rel))
                                 - ca.mtimes(MA_d, nuc_dot)) - ca.vertcat(F, Mo))
            else:
                h = ca.mtimes(Irb_d, nu) + sa * ca.mtimes(MA_d, nu)
                pA[i] = _force_cross(nu, h) - ca.vertcat(F, Mo)

        # joint torques: the servo
        tau = on_servo * ca.fmin(ca.fmax(kp * (qd - q[7:]) + kd * (qdd - v[6:]), -lim), lim)

        # Pass 2: articulated inertias, leaves to root.
        Ucol, Dinv, uu = [None] * n, [None] * n, [None] * n
        for i in reversed(range(1, n)):
            k = self.axis[i]
            A_, B_, C_ = IA[i]
            Ua, Uc = B_[:, k], C_[:, k]
            Dinv[i] = 1.0 / C_[k, k]
            Ucol[i] = ca.vertcat(Ua, Uc)
            uu[i] = tau[i - 1] - pA[i][3 + k]
            Uad, Ucd = Ua * Dinv[i], Uc * Dinv[i]
            Aa = _sym_update(A_, Ua, Uad)
            Ba = B_ - ca.mtimes(Ua, Ucd.T)
            Ca = _sym_update(C_, Uc, Ucd)
            c_ = cc[i]
            pa = pA[i] + ca.vertcat(ca.mtimes(Aa, c_[0:3]) + ca.mtimes(Ba, c_[3:6]),
                                    ca.mtimes(Ba.T, c_[0:3]) + ca.mtimes(Ca, c_[3:6])) \
                + ca.vertcat(Uad, Ucd) * uu[i]
            lam = self.parent[i]
            r = self.placement[i][1]
            A2, B2, C2 = _to_parent(E[i], r, Aa, Ba, Ca)
            Al, Bl, Cl = IA[lam]
            IA[lam] = [Al + A2, Bl + B2, Cl + C2]
            Fp = ca.mtimes(E[i], pa[0:3])
            pA[lam] = pA[lam] + ca.vertcat(Fp, ca.mtimes(E[i], pa[3:6]) + _cross(ca.DM(r), Fp))

        # Pass 3: accelerations, root to leaves (the free-flying base: I^A a = -p^A).
        A0, B0_, C0 = IA[0]
        I0 = ca.vertcat(ca.horzcat(A0, B0_), ca.horzcat(B0_.T, C0))
        acc = [None] * n
        acc[0] = _chol_solve(I0, -pA[0])
        qdd_out = []
        for i in range(1, n):
            al = acc[self.parent[i]]
            r = self.placement[i][1]
            Et = E[i].T
            ai = ca.vertcat(ca.mtimes(Et, al[0:3] + _cross(al[3:6], ca.DM(r))),
                            ca.mtimes(Et, al[3:6])) + cc[i]
            qi = (uu[i] - ca.dot(Ucol[i], ai)) * Dinv[i]
            k = 3 + self.axis[i]
            ai[k] = ai[k] + qi
            acc[i] = ai
            qdd_out.append(qi)
        zeta_dot = ca.vertcat(acc[0], *qdd_out)
        return ca.Function('aiauv_acc', [q, v, f, qd, qdd, P], [zeta_dot],
                           ['q', 'v', 'f', 'q_d', 'q_d_dot', 'P'], ['zeta_dot'])

    def group_integrate(self):
        """SX ``integrate(q, theta)``: SE(3) exponential for the base (as ``pin.integrate``)."""
        ca = _ca()
        q = ca.SX.sym('q', self.nq)
        th = ca.SX.sym('theta', self.nv)
        rho_, phi = th[0:3], th[3:6]
        t2 = ca.dot(phi, phi)
        t = ca.sqrt(t2 + 1e-300)
        small = t2 < 1e-6
        # series below |phi| = 1e-3 rad (truncation < 1e-18)
        cos_c = ca.if_else(small, 0.5 - t2 / 24 + t2 * t2 / 720, (1 - ca.cos(t)) / t2)
        sin3 = ca.if_else(small, 1.0 / 6 - t2 / 120 + t2 * t2 / 5040, (t - ca.sin(t)) / (t2 * t))
        half = ca.if_else(small, 0.5 - t2 / 48 + t2 * t2 / 3840, ca.sin(0.5 * t) / t)
        S = _skew(phi)
        V = ca.SX.eye(3) + cos_c * S + sin3 * ca.mtimes(S, S)
        R0 = _quat_to_rot(q[3], q[4], q[5], q[6])
        p1 = q[0:3] + ca.mtimes(R0, ca.mtimes(V, rho_))
        # quaternion of the increment: [sin(t/2) phi / t, cos(t/2)]
        ex = half * phi
        ew = ca.cos(0.5 * t)
        av, aw = q[3:6], q[6]
        qv = aw * ex + ew * av + _cross(av, ex)
        qw = aw * ew - ca.dot(av, ex)
        quat = ca.vertcat(qv, qw)
        # same hemisphere as the input (as Pinocchio; only a rotation beyond pi flips it), then
        # first-order renormalisation (as Pinocchio)
        quat = quat * ca.if_else(ca.dot(quat, q[3:7]) < 0, -1.0, 1.0)
        quat = quat * (3 - ca.dot(quat, quat)) / 2
        out = ca.vertcat(p1, quat, q[7:] + th[6:])
        return ca.Function('aiauv_integrate', [q, th], [out])

    def dexpinv(self):
        ca = _ca()
        th = ca.SX.sym('theta', self.nv)
        v = ca.SX.sym('v', self.nv)
        b1 = _motion_cross(th[0:6], v[0:6])
        out = ca.vertcat(v[0:6] + 0.5 * b1 + _motion_cross(th[0:6], b1) / 12.0, v[6:])
        return ca.Function('aiauv_dexpinv', [th, v], [out])

    def functions(self):
        """``acc``, ``integrate``, ``step`` (one step) and ``batch`` (``batch`` steps).

        ``step(x, u, q_d, q_d_dot, P)`` with the extended state ``x = [q, v, r, f]`` (``r`` the
        thrusters' rate-limiter outputs, ``f`` their thrust, actuators.py) and ``u`` the delayed
        thruster command of the step: the thrusters respond first (rate limit, lag,
        saturation), then one RK4 step with that thrust held. ``batch`` takes ``u`` as an
        (m, batch) matrix, column k = step k.
        """
        ca = _ca()
        acc = self.acceleration()
        integ = self.group_integrate()
        dexp = self.dexpinv()
        nq, nv, m, nj = self.nq, self.nv, self.m, self.nj
        nx = nq + nv + 2 * m
        x = ca.MX.sym('x', nx)
        u = ca.MX.sym('u', m)
        qd = ca.MX.sym('q_d', nj)
        qdd = ca.MX.sym('q_d_dot', nj)
        P = ca.MX.sym('P', _p_size(self.n))
        th = _p_parts(P, self.n)['thruster']
        alpha, du, fmax = th[0], th[1], th[2]
        h = self.dt
        q, v, r, f = x[0:nq], x[nq:nq + nv], x[nq + nv:nq + nv + m], x[nq + nv + m:]
        r = r + ca.fmin(ca.fmax(u - r, -du), du)
        f = ca.fmin(ca.fmax(f + alpha * (r - f), -fmax), fmax)
        a1 = acc(q, v, f, qd, qdd, P)
        k1 = v
        th2 = 0.5 * h * k1
        v2 = v + 0.5 * h * a1
        a2 = acc(integ(q, th2), v2, f, qd, qdd, P)
        k2 = dexp(th2, v2)
        th3 = 0.5 * h * k2
        v3 = v + 0.5 * h * a2
        a3 = acc(integ(q, th3), v3, f, qd, qdd, P)
        k3 = dexp(th3, v3)
        th4 = h * k3
        v4 = v + h * a3
        a4 = acc(integ(q, th4), v4, f, qd, qdd, P)
        k4 = dexp(th4, v4)
        qn = integ(q, (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4))
        vn = v + (h / 6.0) * (a1 + 2 * a2 + 2 * a3 + a4)
        step = ca.Function('aiauv_step', [x, u, qd, qdd, P], [ca.vertcat(qn, vn, r, f)])
        U = ca.MX.sym('U', m, self.batch)
        xb = ca.MX.sym('x', nx)
        xk = xb
        for k in range(self.batch):
            xk = step(xk, U[:, k], qd, qdd, P)
        batch = ca.Function('aiauv_batch', [xb, U, qd, qdd, P], [xk])
        return acc, integ, step, batch


def _np_skew(r):
    from aiauv_description.rotations import skew
    return skew(np.asarray(r, float))



def default_cache_dir() -> Path:
    """``$AIAUV_CACHE`` (scripts/bootstrap.sh sets it to the repo's .cache) or ``~/.cache/aiauv``."""
    env = os.environ.get('AIAUV_CACHE')
    return Path(env) if env else Path.home() / '.cache' / 'aiauv'


def _compiler() -> str:
    cc = os.environ.get('CC') or shutil.which('gcc') or shutil.which('cc')
    if not cc:
        raise RuntimeError('no C compiler found (gcc/cc, or set CC)')
    return cc


class _CFunction:
    """Direct ctypes call of a CasADi-generated C function, with preallocated dense buffers."""

    def __init__(self, lib: ctypes.CDLL, name: str, in_sizes, out_sizes):
        ci = ctypes.c_longlong
        self._f = getattr(lib, name)
        self._f.restype = ctypes.c_int
        self._f.argtypes = [ctypes.c_void_p] * 4 + [ctypes.c_int]
        work = getattr(lib, name + '_work')
        sz = [ci(0) for _ in range(4)]
        work(*[ctypes.byref(s) for s in sz])
        n_arg, n_res, n_iw, n_w = (max(int(s.value), 1) for s in sz)
        self.inp = [np.zeros(s) for s in in_sizes]
        self.out = [np.zeros(s) for s in out_sizes]
        self._iw = np.zeros(n_iw, dtype=np.int64)
        self._w = np.zeros(n_w)
        self._arg = (ctypes.c_void_p * n_arg)(*([a.ctypes.data for a in self.inp]
                                                + [None] * (n_arg - len(self.inp))))
        self._res = (ctypes.c_void_p * n_res)(*([a.ctypes.data for a in self.out]
                                                + [None] * (n_res - len(self.out))))
        self._ptrs = (ctypes.addressof(self._arg), ctypes.addressof(self._res),
                      self._iw.ctypes.data, self._w.ctypes.data)
        self._lib = lib   # keep the library loaded

    def __call__(self) -> int:
        """Evaluate on the current contents of ``inp``; results in ``out``."""
        rc = self._f(*self._ptrs, 0)
        if rc != 0:
            raise RuntimeError(f'compiled dynamics: evaluation failed (code {rc})')
        return rc


class CompiledDynamics:
    """The compiled fast path: ``acc`` (Eq. (1)), one RK4 step and a batch of steps.

    Use :func:`compiled_dynamics` to build (or load from the cache) one.
    """

    def __init__(self, sym: _Symbolic, lib_path: Path, P: np.ndarray):
        lib = ctypes.CDLL(str(lib_path))
        nq, nv, m, nj, N = sym.nq, sym.nv, sym.m, sym.nj, sym.batch
        self.nq, self.nv, self.m, self.batch, self.lib_path = nq, nv, m, N, lib_path
        nx = nq + nv + 2 * m
        self.P = np.asarray(P, float).copy()
        self._acc = _CFunction(lib, 'aiauv_acc', [nq, nv, m, nj, nj, P.size], [nv])
        self._step = _CFunction(lib, 'aiauv_step', [nx, m, nj, nj, P.size], [nx])
        self._batch = _CFunction(lib, 'aiauv_batch', [nx, m * N, nj, nj, P.size], [nx])
        self._integ = _CFunction(lib, 'aiauv_integrate', [nq, nv], [nq])
        self.set_parameters(self.P)

    def set_parameters(self, P: np.ndarray) -> None:
        """Replace the run-time parameter vector (see :func:`parameter_vector`)."""
        self.P[:] = P
        for fn in (self._acc, self._step, self._batch):
            fn.inp[-1][:] = self.P

    def acceleration(self, q, v, thrust, q_d, q_d_dot) -> np.ndarray:
        """``zeta_dot`` of Eq. (1) with the servo evaluated at (q, v) (as the integrator does)."""
        a = self._acc
        a.inp[0][:], a.inp[1][:], a.inp[2][:], a.inp[3][:], a.inp[4][:] = q, v, thrust, q_d, q_d_dot
        a()
        return a.out[0].copy()

    def group_integrate(self, q, theta) -> np.ndarray:
        """The compiled ``integrate(q, theta)`` (tested against ``pin.integrate``)."""
        g = self._integ
        g.inp[0][:], g.inp[1][:] = q, theta
        g()
        return g.out[0].copy()

    def integrate(self, x: np.ndarray, delayed: np.ndarray, q_d, q_d_dot) -> np.ndarray:
        """Integrate ``len(delayed)`` steps of the extended state ``x = [q, v, r, f]``.

        ``delayed`` is (n_steps, m): the delayed thruster command of each step (row k = step
        k, actuators.ThrusterBank.delayed). Returns the new extended state (a new array).
        """
        n_steps = delayed.shape[0]
        N = self.batch
        b, s = self._batch, self._step
        bi = b.inp
        bi[2][:] = q_d
        bi[3][:] = q_d_dot
        k = 0
        if n_steps == N:                                    # one control period: one call
            bi[0][:] = x
            bi[1][:] = delayed.reshape(-1)                  # C-order rows = CasADi columns
            b()
            return b.out[0].copy()
        while n_steps - k >= N:
            bi[0][:] = x
            bi[1][:] = delayed[k:k + N].reshape(-1)
            b()
            x = b.out[0]
            k += N
        if k < n_steps:
            s.inp[2][:] = q_d
            s.inp[3][:] = q_d_dot
        while k < n_steps:
            s.inp[0][:] = x
            s.inp[1][:] = delayed[k]
            s()
            x = s.out[0]
            k += 1
        return x.copy()


def _build_library(sym: _Symbolic, path: Path) -> None:
    ca = _ca()
    cc = _compiler()
    acc, integ, step, batch = sym.functions()
    path.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=path.parent) as tmp:
        gen = ca.CodeGenerator('aiauv_dyn.c', {'with_header': False})
        for fn in (acc, integ, step, batch):
            gen.add(fn)
        gen.generate(tmp + os.sep)
        src = Path(tmp) / 'aiauv_dyn.c'
        out = Path(tmp) / path.name
        cmd = [cc, '-O2', '-fPIC', '-shared', '-fno-math-errno', str(src), '-o', str(out), '-lm']
        res = subprocess.run(cmd, capture_output=True, text=True)
        if res.returncode != 0:
            raise RuntimeError(f'C compilation failed ({" ".join(cmd)}): {res.stderr[-2000:]}')
        os.replace(out, path)            # atomic: concurrent builders cannot see a partial file


def compiled_dynamics(am: AiauvModel, lh: LinkHydro, options: DynamicsOptions, dt: float,
                      batch: int = 5, cache_dir=None,
                      thruster=(1.0, np.inf, np.inf)) -> CompiledDynamics:
    """The compiled dynamics of a vehicle, from the disk cache or freshly generated and compiled.

    Parameters
    ----------
    am, lh, options
        Model, per-link hydrodynamics, switches and servo gains (the last two are run-time).
    dt : float
        Integration step [s] (compiled in).
    batch : int
        Steps per batched call (one control period).
    thruster : tuple
        (lag factor, rate limit per step [N], saturation [N]) of actuators.ThrusterBank.
    cache_dir : path-like, optional
        Default :func:`default_cache_dir`.

    Raises
    ------
    RuntimeError
        No C compiler, or the compilation failed (the plant then falls back to Pinocchio).
    """
    sym = _Symbolic(am, lh, dt, batch,
                    current=bool(np.any(np.asarray(options.current_world) != 0.0)))
    cache = Path(cache_dir) if cache_dir else default_cache_dir()
    path = cache / f'aiauv_dyn_{sym.key()}.so'
    if not path.exists():
        _build_library(sym, path)
    return CompiledDynamics(sym, path, parameter_vector(lh, options, thruster))
