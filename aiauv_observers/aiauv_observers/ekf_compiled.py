"""The EKF's compiled fast path: its per-tick algebra as two CasADi kernels (C, ~µs a call).

The reference is :class:`aiauv_observers.ekf.Ekf` with ``compiled: false``: numpy for the
nominal state and filterpy's :class:`~filterpy.kalman.ExtendedKalmanFilter` for the
covariance; the tests run both on the same input sequence and compare them (to 1e-10). The
kernels restate the same equations (the module docstring of :mod:`aiauv_observers.ekf`), in
the same order where it matters:

``ekf_fuse(X, dt, z, par)``
    a fresh pose ``z = [p_m, p_q,m]`` at ``dt`` [s] after the filter's time: the prediction
    (nominal state over ``dt``, ``P <- F P F^T + Q``; nothing when ``dt = 0``), the innovation
    ``y`` and its ``y^T S^{-1} y``, and the update (``K = P H^T S^{-1}``, Joseph form, the
    injection of ``dx`` and the error-state reset ``G P G^T``). Python keeps the predicted
    or the updated filter after the gate.
``ekf_output(X, dt)``
    the tick's projection over ``dt >= 0``: state, symmetrised covariance, ``P_pose`` (attitude
    error about the world axes) and ``P_twist``.

``X = [p (3), p_q (4, x y z w), v (3), w (3), P (12 x 12, row-major)]``.
``S^{-1}`` comes from a Cholesky factor of the (symmetric positive definite) ``S`` where
filterpy uses an LU inverse: the same matrix to rounding.
"""
from __future__ import annotations

import ctypes
from pathlib import Path

from aiauv_description.codegen import CFunction, build_library, ca, default_cache_dir, source_key

_CODE_VERSION = '1'
NX = 13 + 144


def _cholesky_inverse(S):
    """``(S^-1, L^-1)`` of an SX SPD matrix ``S = L L^T``, unrolled (no pivoting)."""
    n = S.shape[0]
    L = [[None] * n for _ in range(n)]
    for j in range(n):
        d = S[j, j] - sum(L[j][k] * L[j][k] for k in range(j))
        L[j][j] = ca.sqrt(d)
        for i in range(j + 1, n):
            L[i][j] = (S[i, j] - sum(L[i][k] * L[j][k] for k in range(j))) / L[j][j]
    Li = [[0.0] * n for _ in range(n)]                       # L^-1, lower triangular
    for i in range(n):
        Li[i][i] = 1.0 / L[i][i]
        for j in range(i):
            Li[i][j] = -sum(L[i][k] * Li[k][j] for k in range(j, i)) / L[i][i]
    Li = ca.vertcat(*[ca.horzcat(*row) for row in Li])
    return Li.T @ Li, Li


def _vec(*xs):
    return ca.vertcat(*xs)


def _skew(a):
    return ca.vertcat(ca.horzcat(0.0, -a[2], a[1]), ca.horzcat(a[2], 0.0, -a[0]),
                      ca.horzcat(-a[1], a[0], 0.0))


def _norm(a):
    return ca.sqrt(ca.dot(a, a))


def _qmul(a, b):
    av, bv = a[0:3], b[0:3]
    return _vec(a[3] * b[0] + b[3] * a[0] + (a[1] * b[2] - a[2] * b[1]),
                a[3] * b[1] + b[3] * a[1] + (a[2] * b[0] - a[0] * b[2]),
                a[3] * b[2] + b[3] * a[2] + (a[0] * b[1] - a[1] * b[0]),
                a[3] * b[3] - ca.dot(av, bv))


def _qrot(p):
    S = _skew(p[0:3])
    return ca.SX.eye(3) + 2.0 * p[3] * S + 2.0 * (S @ S)


def _qexp(phi):
    a = _norm(phi)
    small = _vec(0.5 * phi, 1.0)
    small = small / _norm(small)
    s = ca.sin(0.5 * a) / a
    return ca.if_else(a < 1e-9, small, _vec(phi * s, ca.cos(0.5 * a)))


def _qlog(p):
    p = ca.if_else(p[3] < 0.0, -p, p)
    vn = _norm(p[0:3])
    return ca.if_else(vn < 1e-12, 2.0 * p[0:3], 2.0 * ca.atan2(vn, p[3]) * p[0:3] / vn)


def _unpack(X):
    return X[0:3], X[3:7], X[7:10], X[10:13], ca.reshape(X[13:], 12, 12).T


def _pack(p, q, v, w, P):
    return _vec(p, q, v, w, ca.reshape(P.T, 144, 1))


def _transition(q, v, w, dt, qa, qw):
    SX = ca.SX
    R = _qrot(q)
    I3, Z3 = SX.eye(3), SX.zeros(3, 3)
    F = ca.blockcat([[I3, -(R @ _skew(v)) * dt, R * dt, Z3],
                     [Z3, I3 - _skew(w) * dt, Z3, I3 * dt],
                     [Z3, Z3, I3, Z3], [Z3, Z3, Z3, I3]])
    d3, d2 = dt ** 3 / 3.0, dt ** 2 / 2.0
    Q = ca.blockcat([[qa * d3 * I3, Z3, qa * d2 * R, Z3],
                     [Z3, qw * d3 * I3, Z3, qw * d2 * I3],
                     [qa * d2 * R.T, Z3, qa * dt * I3, Z3],
                     [Z3, qw * d2 * I3, Z3, qw * dt * I3]])
    return F, Q


def _propagate(p, q, v, w, dt):
    q_mid = _qmul(q, _qexp(0.5 * dt * w))
    p_new = p + (_qrot(q_mid) @ v) * dt
    q_new = _qmul(q, _qexp(dt * w))
    return p_new, q_new / _norm(q_new)


def _predicted(X, dt, qa, qw):
    p, q, v, w, P = _unpack(X)
    F, Q = _transition(q, v, w, dt, qa, qw)
    p1, q1 = _propagate(p, q, v, w, dt)
    return ca.if_else(dt > 0.0, _pack(p1, q1, v, w, (F @ P) @ F.T + Q), X)


def _functions():
    SX = ca.SX
    X, dt, z, par = SX.sym('X', NX), SX.sym('dt'), SX.sym('z', 7), SX.sym('par', 8)
    Rm, qa, qw = ca.diag(par[0:6]), par[6], par[7]
    Xp = _predicted(X, dt, qa, qw)
    p, q, v, w, P = _unpack(Xp)
    zq = z[3:7] / _norm(z[3:7])
    qc = _vec(-q[0], -q[1], -q[2], q[3])
    y = _vec(z[0:3] - p, _qlog(_qmul(qc, zq)))
    S = P[0:6, 0:6] + Rm
    SI, Li = _cholesky_inverse(S)
    r = Li @ y
    nis = ca.dot(r, r)
    K = P[:, 0:6] @ SI
    dx = K @ y
    I_KH = SX.eye(12) - ca.horzcat(K, SX.zeros(12, 6))
    Pu = (I_KH @ P) @ I_KH.T + (K @ Rm) @ K.T
    G = SX.eye(12)
    G[3:6, 3:6] = G[3:6, 3:6] - 0.5 * _skew(dx[3:6])
    qn = _qmul(q, _qexp(dx[3:6]))
    Xu = _pack(p + dx[0:3], qn / _norm(qn), v + dx[6:9], w + dx[9:12], (G @ Pu) @ G.T)
    fuse = ca.Function('ekf_fuse', [X, dt, z, par], [Xp, y, nis, Xu])

    X, dt, par = SX.sym('X', NX), SX.sym('dt'), SX.sym('par', 8)
    Xo = _predicted(X, dt, par[6], par[7])
    p, q, v, w, P = _unpack(Xo)
    P = 0.5 * (P + P.T)
    Tm = ca.diagcat(SX.eye(3), _qrot(q))
    P_pose = (Tm @ P[0:6, 0:6]) @ Tm.T
    output = ca.Function('ekf_output', [X, dt, par],
                         [Xo[0:13], ca.reshape(P_pose.T, 36, 1),
                          ca.reshape(P[6:12, 6:12].T, 36, 1)])
    return [fuse, output]


class EkfKernels:
    """The two kernels and their buffers: write ``X``, ``par`` once, call, read the outputs.

    Build with :func:`ekf_kernels`.
    """

    def __init__(self, lib_path: Path):
        lib = ctypes.CDLL(str(lib_path))
        self._fuse = CFunction(lib, 'ekf_fuse', [NX, 1, 7, 8], [NX, 6, 1, NX])
        self._output = CFunction(lib, 'ekf_output', [NX, 1, 8], [13, 36, 36])
        self.X = self._fuse.inp[0]                   # the filter: state and covariance
        self.P = self.X[13:].reshape(12, 12)
        self.X_pred, self.y, self.nis, self.X_upd = self._fuse.out
        self.state, P_pose, P_twist = self._output.out
        self.P_pose, self.P_twist = P_pose.reshape(6, 6), P_twist.reshape(6, 6)

    def set_parameters(self, r_diag, linear_accel_psd: float, angular_accel_psd: float):
        """Measurement noise variances (6) and the process noise densities."""
        for fn in (self._fuse, self._output):
            fn.inp[-1][0:6] = r_diag
            fn.inp[-1][6:8] = linear_accel_psd, angular_accel_psd

    def fuse(self, dt: float, position, quat) -> float:
        """Predict over ``dt`` and compute the update with the pose; returns ``y^T S^-1 y``."""
        inp = self._fuse.inp
        inp[1][0] = dt
        inp[2][0:3] = position
        inp[2][3:7] = quat
        self._fuse()
        return float(self.nis[0])

    def output(self, dt: float) -> None:
        o = self._output
        o.inp[0][:] = self.X
        o.inp[1][0] = dt
        o()


def ekf_kernels(cache_dir=None) -> EkfKernels:
    """Build (or load from the cache) the kernels.

    Raises
    ------
    RuntimeError
        No C compiler or the compilation failed.
    """
    key = source_key(_CODE_VERSION, [Path(__file__)])
    path = Path(cache_dir or default_cache_dir()) / f'aiauv_ekf_{key}.so'
    build_library(path, _functions, c_name='aiauv_ekf.c')
    return EkfKernels(path)
