"""Shared pieces of the per-tick compiled kernels (M(q), the HOSMO's input, law B): loading a
library through :mod:`aiauv_description.codegen` with the numpy fallback, and CasADi SX forms
of the rotations of Eq. (13) and of an SPD solve.

The SX functions mirror :mod:`aiauv_description.rotations` operation for operation (the same
formulas; C's libm may differ from numpy's in the last bit). CasADi is imported only when a
library is generated, so a cached library loads without it.
"""
from __future__ import annotations

import ctypes
import warnings
from pathlib import Path
from typing import Callable, Dict, Optional, Sequence, Tuple

from . import codegen
from .codegen import ca

#: Bump when the generated code changes in a way the source hash does not see.
_CODE_VERSION = 'kernels-1'


def euler_to_rot_sx(e):
    """SX ``R = Rz(psi) Ry(theta) Rx(phi)`` (rotations.euler_to_rot)."""
    cf, sf = ca.cos(e[0]), ca.sin(e[0])
    ct, st = ca.cos(e[1]), ca.sin(e[1])
    cp, sp = ca.cos(e[2]), ca.sin(e[2])
    return ca.vertcat(
        ca.horzcat(cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st),
        ca.horzcat(sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf),
        ca.horzcat(-st, ct * sf, ct * cf))


def J_k_o_inv_sx(e):
    """SX ``J_k,o^{-1}(eta2)`` of Eq. (13) (rotations.J_k_o_inv)."""
    cf, sf = ca.cos(e[0]), ca.sin(e[0])
    ct, tt = ca.cos(e[1]), ca.tan(e[1])
    return ca.vertcat(ca.horzcat(1.0, sf * tt, cf * tt), ca.horzcat(0.0, cf, -sf),
                      ca.horzcat(0.0, sf / ct, cf / ct))


def J_k_o_sx(e):
    """SX ``J_k,o(eta2)``, the inverse of :func:`J_k_o_inv_sx` (rotations.J_k_o)."""
    cf, sf = ca.cos(e[0]), ca.sin(e[0])
    ct, st = ca.cos(e[1]), ca.sin(e[1])
    return ca.vertcat(ca.horzcat(1.0, 0.0, -st), ca.horzcat(0.0, cf, ct * sf),
                      ca.horzcat(0.0, -sf, ct * cf))


def quat_to_euler_sx(p):
    """SX roll, pitch, yaw of a unit quaternion (x, y, z, w) (rotations.quat_to_euler)."""
    eps, eta = p[0:3], p[3]
    S = ca.vertcat(ca.horzcat(0.0, -eps[2], eps[1]), ca.horzcat(eps[2], 0.0, -eps[0]),
                   ca.horzcat(-eps[1], eps[0], 0.0))
    R = ca.SX.eye(3) + 2.0 * eta * S + 2.0 * ca.mtimes(S, S)
    theta = -ca.asin(ca.fmin(ca.fmax(R[2, 0], -1.0), 1.0))
    return ca.vertcat(ca.atan2(R[2, 1], R[2, 2]), theta, ca.atan2(R[1, 0], R[0, 0]))


def euler_to_quat_sx(e):
    """SX quaternion (x, y, z, w), ``w >= 0``, of roll, pitch, yaw (rotations.euler_to_quat)."""
    h = 0.5 * e
    cf, sf = ca.cos(h[0]), ca.sin(h[0])
    ct, st = ca.cos(h[1]), ca.sin(h[1])
    cp, sp = ca.cos(h[2]), ca.sin(h[2])
    q = ca.vertcat(sf * ct * cp - cf * st * sp, cf * st * cp + sf * ct * sp,
                   cf * ct * sp - sf * st * cp, cf * ct * cp + sf * st * sp)
    return ca.if_else(q[3] >= 0.0, q, -q)


def chol_solve_sx(A, B):
    """``A^{-1} B`` for a symmetric positive definite SX ``A`` by an unrolled ``L D L^T``
    factorisation (unit lower ``L``, no square roots); ``B`` an SX matrix of right-hand sides.
    Reads the lower triangle of ``A`` only."""
    n = A.shape[0]
    L = [[ca.SX(1.0) if i == j else ca.SX(0.0) for j in range(n)] for i in range(n)]
    d = [None] * n
    for j in range(n):
        d[j] = A[j, j] - sum((L[j][k] * L[j][k] * d[k] for k in range(j)), ca.SX(0.0))
        for i in range(j + 1, n):
            L[i][j] = (A[i, j] - sum((L[i][k] * L[j][k] * d[k] for k in range(j)),
                                     ca.SX(0.0))) / d[j]
    out = []
    for c in range(B.shape[1]):
        y = []
        for i in range(n):                      # L y = b
            y.append(B[i, c] - sum((L[i][k] * y[k] for k in range(i)), ca.SX(0.0)))
        x = [None] * n
        for i in reversed(range(n)):            # L^T x = D^{-1} y
            x[i] = y[i] / d[i] - sum((L[k][i] * x[k] for k in range(i + 1, n)), ca.SX(0.0))
        out.append(ca.vertcat(*x))
    return ca.horzcat(*out)


_LIBS: Dict[Path, ctypes.CDLL] = {}
WARNED: set = set()


def load_kernels(stem: str, key_parts: Sequence[object], sources: Sequence[Path],
                 functions: Callable[[], Sequence[object]],
                 signatures: Dict[str, Tuple[Sequence[int], Sequence[int]]],
                 cache_dir=None) -> Optional[Dict[str, codegen.CFunction]]:
    """Build (or load from the cache) one library of CasADi functions; ``None`` with one
    warning per ``stem`` when no C compiler works (the caller keeps its numpy reference).

    ``signatures``: name -> (input sizes, output sizes) of each function. A library already
    loaded by this process is shared (one ``CDLL``); each caller gets its own buffers.
    """
    key = codegen.source_key(_CODE_VERSION, [Path(__file__), *sources], stem, *key_parts)
    path = (Path(cache_dir) if cache_dir else codegen.default_cache_dir()) / \
        f'aiauv_{stem}_{key}.so'
    try:
        lib = _LIBS.get(path)
        if lib is None:
            codegen.build_library(path, functions, f'aiauv_{stem}.c')
            lib = _LIBS.setdefault(path, ctypes.CDLL(str(path)))
    except (RuntimeError, OSError) as exc:
        if stem not in WARNED:
            WARNED.add(stem)
            warnings.warn(f'{stem}: compiled kernel unavailable ({exc}); using the numpy '
                          'reference (slower, same results)', RuntimeWarning, stacklevel=2)
        return None
    return {name: codegen.CFunction(lib, name, ins, outs)
            for name, (ins, outs) in signatures.items()}


