"""The allocation's compiled fast path: two CasADi kernels around one LAPACK SVD per tick.

The readable reference is :meth:`aiauv_allocation.allocation.Allocator.allocate_reference`
(numpy, the notation of its module docstring); the tests compare the two to 1e-10. Per tick:

1. ``alloc_pre`` (C): the inputs' validity (finite, ``|e_i| <= 1``), ``T(q)`` of Eq. (2)
   (:func:`aiauv_description.thrusters.thruster_configuration_symbolic`), ``T_eff = T diag(e)``,
   ``A = W T_eff W_f^{-1/2}``, the nominal ``A_0 = W T W_f^{-1/2}`` and the failed thrusters'
   known wrench ``bias``;
2. ``A = U Sigma V^T`` by numpy's own LAPACK gufunc (the SVD ``numpy.linalg.svd`` calls, bit
   for bit, without its Python wrapper), written straight into ``alloc_post``'s input buffers;
3. ``alloc_post`` (C): the rank ``r`` under the relative cut-off, the truncated pseudo-inverse
   ``f = W_f^{-1/2} V_r Sigma_r^{-1} U_r^T W (tau - bias)``, the saturation flags, ``f``
   clipped (failed thrusters exactly 0), ``tau_achieved``, the error, and the QP's Hessian and
   linear term for a saturating demand.

The rank is decided on the same singular values as the reference, by the same comparison, so
the branch taken is the reference's; only the order of a few sums differs (~1e-16).
"""
from __future__ import annotations

import ctypes
from pathlib import Path
from typing import Tuple

import numpy as np

from aiauv_description.codegen import CFunction, build_library, default_cache_dir, source_key
from aiauv_description.model import AiauvModel
from aiauv_description.thrusters import thruster_configuration_symbolic

try:
    from numpy.linalg import _umath_linalg  # the gufunc numpy.linalg.svd wraps
except ImportError:      # another numpy: its public svd (slower, the same LAPACK call)
    _umath_linalg = None

_CODE_VERSION = '2'
_DBL_MAX = float(np.finfo(float).max)
_SVD = getattr(_umath_linalg, 'svd_f', None)   # full_matrices=True, as allocate_reference


def _geometry(am: AiauvModel) -> tuple:
    """Everything of the model folded into the C code (the cache key)."""
    mdl = am.model
    joints = tuple((mdl.joints[j].shortname(), int(mdl.parents[j]), int(mdl.joints[j].idx_q),
                    mdl.jointPlacements[j].homogeneous.tobytes()) for j in range(1, mdl.njoints))
    frames = tuple((int(mdl.frames[f].parentJoint), mdl.frames[f].placement.homogeneous.tobytes())
                   for f in am.thruster_frame_ids)
    return joints, frames


def _functions(am: AiauvModel):
    import casadi as ca  # lazy: CasADi only to generate a library
    nj, m = am.spec.n_joints, am.spec.n_thrusters
    k = min(6, m)
    nx, npar = 6 + nj + 2 * m, 6 + m + 3

    def unpack(x, par):
        tau = [x[i] for i in range(6)]
        q = [x[6 + i] for i in range(nj)]
        e = [x[6 + nj + j] for j in range(m)]
        th = [x[6 + nj + m + j] for j in range(m)]
        w = [par[i] for i in range(6)]
        wf = [par[6 + j] for j in range(m)]
        T = thruster_configuration_symbolic(am, q)
        T_eff = [[T[i][j] * e[j] for j in range(m)] for i in range(6)]
        bias = [sum(T[i][j] * ca.if_else(e[j] == 0.0, th[j], 0.0) for j in range(m))
                for i in range(6)]
        return tau, q, e, th, w, wf, T, T_eff, bias

    def finite(v):
        return ca.fabs(v) <= _DBL_MAX          # False for inf and NaN

    def all_of(conds):
        out = 1.0
        for c in conds:
            out = out * c
        return out

    x, par = ca.SX.sym('x', nx), ca.SX.sym('par', npar)
    tau, q, e, th, w, wf, T, T_eff, bias = unpack(x, par)
    ok_tau = all_of(finite(v) for v in tau)
    ok_q = all_of(finite(v) for v in q)
    ok_h = all_of([finite(v) for v in e + th] + [ca.fabs(v) <= 1.0 for v in e])
    healthy = all_of(v == 1.0 for v in e)
    A = ca.vertcat(*[(w[i] * T_eff[i][j]) * wf[j] for i in range(6) for j in range(m)])
    flags = ca.vertcat(ok_tau * ok_q * ok_h, ok_tau, ok_q, ok_h, healthy,
                       all_of(finite(A[i]) for i in range(6 * m)))
    A0 = ca.vertcat(*[(w[i] * T[i][j]) * wf[j] for i in range(6) for j in range(m)])
    Te = ca.vertcat(*[T_eff[i][j] for i in range(6) for j in range(m)])
    pre = ca.Function('alloc_pre', [x, par], [flags, A, A0, Te, ca.vertcat(*bias)])

    # post: U (6x6), s (k), Vt (m x m), all row-major as numpy holds them
    x, par = ca.SX.sym('x', nx), ca.SX.sym('par', npar)
    Us, ss, Vs = ca.SX.sym('U', 36), ca.SX.sym('s', k), ca.SX.sym('Vt', m * m)
    tau, q, e, th, w, wf, T, T_eff, bias = unpack(x, par)
    tol, fmax, eps = par[6 + m], par[7 + m], par[8 + m]
    b = [w[i] * (tau[i] - bias[i]) for i in range(6)]
    U = [[Us[6 * i + j] for j in range(6)] for i in range(6)]
    s = [ss[i] for i in range(k)]
    Vt = [[Vs[m * i + j] for j in range(m)] for i in range(m)]
    smax = ca.if_else(s[0] > 0.0, s[0], 1.0)
    kept = [s[i] > tol * smax for i in range(k)]
    r = sum(ca.if_else(kept[i], 1.0, 0.0) for i in range(k))
    c = [ca.if_else(kept[i], sum(U[a][i] * b[a] for a in range(6)), 0.0) for i in range(k)]
    y = [ca.if_else(kept[i], c[i] / s[i], 0.0) for i in range(k)]
    f_rank = [sum(Vt[i][j] * y[i] for i in range(k)) * wf[j] for j in range(m)]
    sat = ca.vertcat(sum(ca.fabs(v) > fmax for v in f_rank) > 0,
                     sum(ca.fabs(v) > fmax * (1.0 + 1e-12) for v in f_rank) > 0)
    f = [ca.if_else(e[j] == 0.0, 0.0, ca.fmin(ca.fmax(f_rank[j], -fmax), fmax))
         for j in range(m)]
    tau_ach = [sum(T_eff[i][j] * f[j] for j in range(m)) + bias[i] for i in range(6)]
    err = [tau[i] - tau_ach[i] for i in range(6)]
    B = [[ca.if_else(kept[i], s[i] * Vt[i][j], 0.0) for j in range(m)] for i in range(k)]
    H = [2.0 * (sum(B[i][a] * B[i][b_] for i in range(k)) + (eps if a == b_ else 0.0))
         for a in range(m) for b_ in range(m)]
    lin = [sum(-2.0 * B[i][j] * c[i] for i in range(k)) for j in range(m)]
    post = ca.Function('alloc_post', [x, par, Us, ss, Vs],
                       [ca.vertcat(r, sat), ca.vertcat(*c), ca.vertcat(*f_rank),
                        ca.vertcat(*f), ca.vertcat(*tau_ach), ca.vertcat(*err),
                        ca.vertcat(*H), ca.vertcat(*lin)])
    return [pre, post]


class AllocationKernels:
    """The two compiled kernels with their buffers, as numpy views in numpy's shapes.

    Write ``tau, q, e, thrust`` (views into ``x``), call :meth:`pre`, :meth:`svd`,
    :meth:`post`; read the views. Build with :func:`allocation_kernels`.
    """

    def __init__(self, lib_path: Path, nj: int, m: int):
        lib = ctypes.CDLL(str(lib_path))
        k = min(6, m)
        nx, npar = 6 + nj + 2 * m, 6 + m + 3
        self.lib_path = lib_path
        self._pre = CFunction(lib, 'alloc_pre', [nx, npar], [6, 6 * m, 6 * m, 6 * m, 6])
        self._post = CFunction(lib, 'alloc_post', [nx, npar, 36, k, m * m],
                               [3, k, m, m, 6, 6, m * m, m])
        x = self._pre.inp[0]
        self.x, self._x_post = x, self._post.inp[0]
        self.tau, self.q = x[0:6], x[6:6 + nj]
        self.e, self.thrust = x[6 + nj:6 + nj + m], x[6 + nj + m:]
        self.flags, A, A0, Te, self.bias = self._pre.out
        self.A, self.A0, self.T_eff = A.reshape(6, m), A0.reshape(6, m), Te.reshape(6, m)
        _, _, Us, self.s, Vs = self._post.inp
        self.U, self.Vt = Us.reshape(6, 6), Vs.reshape(m, m)
        self._usv = (self.U, self.s, self.Vt)
        (self.r_sat, self.c, self.f_rank, self.f, self.tau_achieved, self.error, H,
         self.lin) = self._post.out
        self.H = H.reshape(m, m)

    def set_parameters(self, w: np.ndarray, wf_isqrt: np.ndarray, rank_rel_tol: float,
                       max_thrust: float, eps: float) -> None:
        """``W`` diagonal (6), ``W_f^{-1/2}`` (m), the cut-off, the limit [N], the QP's eps."""
        par = np.concatenate([w, wf_isqrt, [rank_rel_tol, max_thrust, eps]])
        self._pre.inp[1][:] = par
        self._post.inp[1][:] = par

    def pre(self) -> None:
        self._pre()

    def svd(self) -> bool:
        """``A = U Sigma V^T`` into the post kernel's inputs; False for a non-finite ``A`` or
        if LAPACK failed (NaN: the reference then raises numpy's LinAlgError)."""
        if self.flags[5] != 1.0:
            return False
        if _SVD is None:
            for buf, val in zip(self._usv, np.linalg.svd(self.A)):
                buf[:] = val
        else:
            _SVD(self.A, out=self._usv, signature='d->ddd')
        return bool(self.s[0] == self.s[0])

    def post(self) -> Tuple[int, bool, bool]:
        """``(r, saturated beyond max_thrust, beyond max_thrust (1 + 1e-12))``."""
        self._x_post[:] = self.x
        self._post()
        r, s0, s1 = self.r_sat.tolist()
        return int(r), s0 != 0.0, s1 != 0.0


def allocation_kernels(am: AiauvModel, cache_dir=None) -> AllocationKernels:
    """Build (or load from the cache) the kernels of this vehicle.

    Raises
    ------
    RuntimeError
        No C compiler or the compilation failed.
    ValueError
        A joint type the symbolic ``T(q)`` does not know.
    """
    here = Path(__file__)
    thr = Path(thruster_configuration_symbolic.__code__.co_filename)
    key = source_key(_CODE_VERSION, [here, thr], _geometry(am))
    path = Path(cache_dir or default_cache_dir()) / f'aiauv_alloc_{key}.so'
    build_library(path, lambda: _functions(am), c_name='aiauv_alloc.c')
    return AllocationKernels(path, am.spec.n_joints, am.spec.n_thrusters)
