"""Spatial algebra on CasADi SX for the compiled path: 3-vectors, ``[v; w]`` twists, ``[F; M]``
wrenches, rotations, and spatial inertias as symmetric blocks ``[[A, B], [B^T, C]]``.

Written out element by element (no generic 6x6 products) so that the structural zeros of the
vehicle's constants fold away when the expression graph is built.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from aiauv_description.rotations import skew as np_skew


def cross(a, b):
    """``a x b`` on SX 3-vectors."""
    return ca.vertcat(a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                      a[0] * b[1] - a[1] * b[0])


def skew(a):
    """SX ``S(a)`` with ``S(a) b = a x b``."""
    z = ca.SX(0)
    return ca.vertcat(ca.horzcat(z, -a[2], a[1]), ca.horzcat(a[2], z, -a[0]),
                      ca.horzcat(-a[1], a[0], z))


def force_cross(nu, f):
    """``nu x* f`` on SX 6-vectors."""
    v, w, F, M = nu[0:3], nu[3:6], f[0:3], f[3:6]
    return ca.vertcat(cross(w, F), cross(v, F) + cross(w, M))


def motion_cross(a, b):
    """``a x b`` (Lie bracket of se(3)) on SX 6-vectors."""
    return ca.vertcat(cross(a[3:6], b[0:3]) + cross(a[0:3], b[3:6]), cross(a[3:6], b[3:6]))


def quat_to_rot(qx, qy, qz, qw):
    """Rotation matrix of a unit quaternion (x, y, z, w)."""
    return ca.vertcat(
        ca.horzcat(1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)),
        ca.horzcat(2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw)),
        ca.horzcat(2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)))


def axis_rotation(axis: int, q):
    """Rotation by angle ``q`` [rad] about the frame axis ``axis`` (0 = x, 1 = y, 2 = z)."""
    c, s = ca.cos(q), ca.sin(q)
    o, z = ca.SX(1), ca.SX(0)
    if axis == 0:
        rows = [(o, z, z), (z, c, -s), (z, s, c)]
    elif axis == 1:
        rows = [(c, z, s), (z, o, z), (-s, z, c)]
    else:
        rows = [(c, -s, z), (s, c, z), (z, z, o)]
    return ca.vertcat(*[ca.horzcat(*r) for r in rows])


def chol_solve(A, b):
    """Solve ``A x = b`` for a symmetric positive definite SX 6x6 (unrolled Cholesky)."""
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


def sym_from(upper):
    """Symmetric SX 3x3 from a function ``upper(i, j)`` evaluated for i <= j only."""
    M = ca.SX.zeros(3, 3)
    for i in range(3):
        for j in range(i, 3):
            M[i, j] = upper(i, j)
            M[j, i] = M[i, j]
    return M


def sym_update(A, U, Ud):
    """``A - U Ud^T`` for symmetric A and ``Ud`` parallel to U (upper triangle computed)."""
    return sym_from(lambda i, j: A[i, j] - U[i] * Ud[j])


def to_parent(E, r, A, B, C):
    """Blocks of ``X^T I X``: a spatial inertia of the child frame in its parent's frame.

    The child frame has axes ``E`` and origin ``r`` [m] in the parent. Rotate,
    ``A1 = E A E^T`` etc., then shift the reference point from ``r`` to the parent origin:
    ``A' = A1``, ``B' = B1 - A1 S(r)``, ``C' = C1 - S(r) A1 S(r) + S(r) B1 - B1^T S(r)``.
    """
    EA = ca.mtimes(E, A)
    A1 = sym_from(lambda i, j: ca.dot(EA[i, :].T, E[j, :].T))
    EC = ca.mtimes(E, C)
    C1 = sym_from(lambda i, j: ca.dot(EC[i, :].T, E[j, :].T))
    B1 = ca.mtimes([E, B, E.T])
    if not np.any(r):
        return A1, B1, C1
    S = ca.DM(np_skew(np.asarray(r, float)))
    A1S = ca.mtimes(A1, S)
    SB1 = ca.mtimes(S, B1)
    SA1S = ca.mtimes(S, A1S)
    C2 = sym_from(lambda i, j: C1[i, j] - SA1S[i, j] + SB1[i, j] + SB1[j, i])
    return A1, B1 - A1S, C2
