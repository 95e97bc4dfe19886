"""Law B's per-tick math (Sec. III-B) as compiled calls: the desired states ``x_{1,d}``,
``x_{2,d}``, ``x_{2,d} dot`` from the reference, and the base gains of ``tau_b``.

The references are numpy, in law_b.py: :func:`aiauv_control.law_b.desired_x` and
:meth:`GstaHosmoLaw.base_gain` (Pinocchio's ``M``). Here the same expressions, away from the
Euler singularity (the law falls back to the references where the pitch is clamped), are
generated with CasADi (``M(q)`` by the CRBA of :mod:`aiauv_description.model_compiled`, SPD
solves by Cholesky) and compiled by :mod:`aiauv_description.codegen`; tested against the
references to 1e-10. The gain kernel returns the products the law applies,
``G1 = J_b S^{-1}`` (anti-windup) and ``G2 = S J_b^{-1}`` (``tau_b = G2 w_b + K x_q``).
"""
from __future__ import annotations

from pathlib import Path
from typing import Optional, Tuple

import numpy as np

from aiauv_description.model import AiauvModel
from aiauv_description.model_compiled import crba_sx, mass_geometry
from aiauv_description.rotations_compiled import (
    J_k_o_inv_sx,
    J_k_o_sx,
    chol_solve_sx,
    euler_to_rot_sx,
    load_kernels,
    quat_to_euler_sx,
)

_GAIN = {'rigid': 'aiauv_lawb_gain_rigid', 'torque': 'aiauv_lawb_gain_torque',
         'base_rows': 'aiauv_lawb_gain_base_rows'}
_DESIRED = 'aiauv_lawb_desired'


def _skew(ca, a):
    return ca.vertcat(ca.horzcat(0.0, -a[2], a[1]), ca.horzcat(a[2], 0.0, -a[0]),
                      ca.horzcat(-a[1], a[0], 0.0))


def _J_k_o_dot(ca, e, de):
    """rotations.J_k_o_dot on SX."""
    cf, sf = ca.cos(e[0]), ca.sin(e[0])
    ct, st = ca.cos(e[1]), ca.sin(e[1])
    return ca.vertcat(ca.horzcat(0.0, 0.0, -ct * de[1]),
                      ca.horzcat(0.0, -sf * de[0], -st * sf * de[1] + ct * cf * de[0]),
                      ca.horzcat(0.0, -cf * de[0], -st * cf * de[1] - ct * sf * de[0]))


def _functions(geom):
    import casadi as ca  # lazy: CasADi only to generate a library
    nj = geom.n_joints
    # desired_x without the pitch clamp
    pos, p = ca.SX.sym('position', 3), ca.SX.sym('quat', 4)
    zd, zdd = ca.SX.sym('zeta_d', 6), ca.SX.sym('zeta_d_dot', 6)
    qd, qdd, qddd = (ca.SX.sym(n, nj) for n in ('q_d', 'q_d_dot', 'q_d_ddot'))
    eta2 = quat_to_euler_sx(p)
    Rd, Jinv = euler_to_rot_sx(eta2), J_k_o_inv_sx(eta2)
    v_d, w_d = zd[0:3], zd[3:6]
    eta2_dot = ca.mtimes(Jinv, w_d)
    Jinv_dot = -ca.mtimes([Jinv, _J_k_o_dot(ca, eta2, eta2_dot), Jinv])
    x2d_dot_b = ca.vertcat(ca.mtimes(ca.mtimes(Rd, _skew(ca, w_d)), v_d)
                           + ca.mtimes(Rd, zdd[0:3]),
                           ca.mtimes(Jinv_dot, w_d) + ca.mtimes(Jinv, zdd[3:6]))
    desired = ca.Function(_DESIRED, [pos, p, zd, zdd, qd, qdd, qddd],
                          [ca.vertcat(pos, eta2, qd),
                           ca.vertcat(ca.mtimes(Rd, v_d), eta2_dot, qdd),
                           ca.vertcat(x2d_dot_b, qddd)])
    # base gains per joint model
    e, q = ca.SX.sym('eta2', 3), ca.SX.sym('q', nj)
    M = crba_sx(geom, q)
    Mbb, Mbq, Mqq = M[0:6, 0:6], M[0:6, 6:], M[6:, 6:]
    R = euler_to_rot_sx(e)
    Jb = ca.diagcat(R, J_k_o_inv_sx(e))
    Jb_inv = ca.diagcat(R.T, J_k_o_sx(e))
    fns = [desired]
    K_t = chol_solve_sx(Mqq, Mbq.T).T                        # M_bq M_qq^{-1}
    for model, S, K in (('rigid', Mbb, ca.SX.zeros(6, nj)), ('base_rows', Mbb, Mbq),
                        ('torque', Mbb - ca.mtimes(K_t, Mbq.T), K_t)):
        G1 = chol_solve_sx(S, Jb.T).T                        # J_b S^{-1} (S symmetric)
        fns.append(ca.Function(_GAIN[model], [e, q], [G1, ca.mtimes(S, Jb_inv), K]))
    return fns


class CompiledLawB:
    """Law B's kernels of one vehicle and joint model (a few µs a call)."""

    def __init__(self, fns, gain: str, nj: int):
        self._desired, self._gain, self.nj = fns[_DESIRED], fns[gain], nj

    def desired(self, position, quat_xyzw, zeta_d, zeta_d_dot, q_d, q_d_dot, q_d_ddot
                ) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``x_{1,d}``, ``x_{2,d}``, ``x_{2,d} dot`` as :func:`~aiauv_control.law_b.desired_x`
        without the pitch clamp (the caller checks the singularity); new arrays."""
        f = self._desired
        i = f.inp
        i[0][:], i[1][:], i[2][:], i[3][:] = position, quat_xyzw, zeta_d, zeta_d_dot
        i[4][:], i[5][:], i[6][:] = q_d, q_d_dot, q_d_ddot
        f()
        return f.out[0].copy(), f.out[1].copy(), f.out[2].copy()

    def gain(self, eta2: np.ndarray, q: np.ndarray
             ) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``G1 = J_b S^{-1}``, ``G2 = S J_b^{-1}`` (6x6) and ``K`` (6 x n-1) at ``(eta2, q)``
        without the pitch clamp: views of the kernel's buffers, valid until the next call."""
        f = self._gain
        f.inp[0][:] = eta2
        f.inp[1][:] = q
        f()
        o = f.out
        return (o[0].reshape((6, 6), order='F'), o[1].reshape((6, 6), order='F'),
                o[2].reshape((6, self.nj), order='F'))


def compiled_law_b(am: AiauvModel, joint_model: str, cache_dir=None) -> Optional[CompiledLawB]:
    """The compiled kernels (None, with one warning, without a C compiler)."""
    geom = mass_geometry(am)
    nj, nv = geom.n_joints, geom.nv
    gain = _GAIN[joint_model]
    fns = load_kernels('law_b', geom.key_parts(),
                       [Path(__file__), Path(crba_sx.__code__.co_filename)],
                       lambda: _functions(geom),
                       {_DESIRED: ([3, 4, 6, 6, nj, nj, nj], [nv, nv, nv]),
                        gain: ([3, nj], [36, 36, 6 * nj])}, cache_dir)
    return None if fns is None else CompiledLawB(fns, gain, nj)
