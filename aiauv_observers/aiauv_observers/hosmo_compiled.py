"""The HOSMO's per-tick math as compiled calls: the input term ``J(eta2) M(q)^{-1} tau`` of
Eq. (28), the measured Euler angles, and ``zeta = J^{-1}(eta2_hat) x2_hat`` with the estimate's
quaternion.

The references are numpy: :func:`aiauv_observers.hosmo.hosmo_input` (Pinocchio's ``M``) and
the rotations of :mod:`aiauv_description.rotations`; here the same expressions (the pitch
clamp, ``J`` of Eq. (13), the CRBA ``M(q)`` of :mod:`aiauv_description.model_compiled`, a
Cholesky solve) are generated with CasADi and compiled by :mod:`aiauv_description.codegen`;
tested against the references to 1e-10.
"""
from __future__ import annotations

from pathlib import Path
from typing import Optional, Tuple

import numpy as np

from aiauv_description.codegen import ca
from aiauv_description.model import AiauvModel
from aiauv_description.model_compiled import crba_sx, mass_geometry
from aiauv_description.rotations import EULER_SINGULAR_COS
from aiauv_description.rotations_compiled import (
    J_k_o_inv_sx,
    J_k_o_sx,
    chol_solve_sx,
    euler_to_quat_sx,
    euler_to_rot_sx,
    load_kernels,
    quat_to_euler_sx,
)

#: joint models (hosmo.JOINT_MODELS) -> C function name
_NAMES = {'rigid': 'aiauv_hosmo_input_rigid', 'torque': 'aiauv_hosmo_input_torque',
          'base_rows': 'aiauv_hosmo_input_base_rows'}


def _functions(geom, cos_min: float):
    nj, nv = geom.n_joints, geom.nv
    eta2, q = ca.SX.sym('eta2', 3), ca.SX.sym('q', nj)
    tau, a_q = ca.SX.sym('tau', nv), ca.SX.sym('a_q', nj)
    lim = float(np.arccos(cos_min))
    e = ca.vertcat(eta2[0], ca.fmin(ca.fmax(eta2[1], -lim), lim), eta2[2])   # np.clip
    R, Jinv = euler_to_rot_sx(e), J_k_o_inv_sx(e)
    M = crba_sx(geom, q)
    Mbb = M[0:6, 0:6]
    out = {}
    x = chol_solve_sx(M, tau)                                   # full M^{-1} tau
    out['torque'] = ca.vertcat(ca.mtimes(R, x[0:3]), ca.mtimes(Jinv, x[3:6]), x[6:])
    for model, f_b in (('rigid', tau[0:6]), ('base_rows', tau[0:6] - ca.mtimes(M[0:6, 6:], a_q))):
        xb = chol_solve_sx(Mbb, f_b)
        out[model] = ca.vertcat(ca.mtimes(R, xb[0:3]), ca.mtimes(Jinv, xb[3:6]),
                                ca.SX.zeros(nj))
    fns = [ca.Function(_NAMES[k], [eta2, q, tau, a_q], [v]) for k, v in out.items()]
    p, x2 = ca.SX.sym('p', 4), ca.SX.sym('x2', nv)
    zeta = ca.vertcat(ca.mtimes(euler_to_rot_sx(eta2).T, x2[0:3]),     # J^{-1} x2, Eq. (13)
                      ca.mtimes(J_k_o_sx(eta2), x2[3:6]), x2[6:])
    return fns + [ca.Function('aiauv_hosmo_euler', [p], [quat_to_euler_sx(p)]),
                  ca.Function('aiauv_hosmo_zeta', [eta2, x2], [zeta, euler_to_quat_sx(eta2)])]


def _call(f, *inputs) -> Tuple[np.ndarray, ...]:
    """``f`` on ``inputs`` (one value per input buffer); copies of its outputs."""
    for buf, x in zip(f.inp, inputs):
        buf[:] = x
    f()
    return tuple(o.copy() for o in f.out)


class CompiledHosmo:
    """The HOSMO's kernels of one vehicle and joint model (a few µs a call)."""

    def __init__(self, fns, name: str, nj: int):
        self._fn, self._euler, self._zeta = fns[name], fns['aiauv_hosmo_euler'], \
            fns['aiauv_hosmo_zeta']
        self._tau = np.zeros(6 + nj)
        self._zero_q = np.zeros(nj)

    def euler(self, quat_xyzw: np.ndarray) -> np.ndarray:
        """Roll, pitch, yaw [rad] of a unit quaternion (rotations.quat_to_euler); a new array."""
        return _call(self._euler, quat_xyzw)[0]

    def zeta(self, eta2: np.ndarray, x2: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """``J^{-1}(eta2) x2`` (rotations.J_euler_inv) and the quaternion of ``eta2``
        (rotations.euler_to_quat); new arrays."""
        return _call(self._zeta, eta2, x2)

    def input(self, eta2: np.ndarray, joint_angles: np.ndarray, tau_base: np.ndarray,
              tau_joint: Optional[np.ndarray] = None,
              joint_accel: Optional[np.ndarray] = None) -> np.ndarray:
        """As :func:`aiauv_observers.hosmo.hosmo_input` (``None`` = zero); a new array."""
        self._tau[0:6] = tau_base
        self._tau[6:] = 0.0 if tau_joint is None else tau_joint
        return _call(self._fn, eta2, joint_angles, self._tau,
                     self._zero_q if joint_accel is None else joint_accel)[0]


def compiled_hosmo(am: AiauvModel, joint_model: str, cos_min: float = EULER_SINGULAR_COS,
                   cache_dir=None) -> Optional[CompiledHosmo]:
    """The compiled kernels (None, with one warning, without a C compiler)."""
    geom = mass_geometry(am)
    nj, nv = geom.n_joints, geom.nv
    name = _NAMES[joint_model]
    fns = load_kernels('hosmo_input', [*geom.key_parts(), float(cos_min)],
                       [Path(__file__), Path(crba_sx.__code__.co_filename)],
                       lambda: _functions(geom, cos_min),
                       {name: ([3, nj, nv, nj], [nv]), 'aiauv_hosmo_euler': ([4], [3]),
                        'aiauv_hosmo_zeta': ([3, nv], [nv, 4])}, cache_dir)
    return None if fns is None else CompiledHosmo(fns, name, nj)
