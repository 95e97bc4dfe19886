"""Compiled ``M(q)`` with added mass (Eq. 1), and the CasADi pieces the per-tick kernels of the
cores (the HOSMO's input term, law B) build on.

:meth:`AiauvModel.mass_matrix` (Pinocchio's CRBA plus ``sum_i J_i^T M_A,i J_i``) stays the
readable reference; here the same ``M(q)`` is the composite-rigid-body algorithm written on
CasADi SX with each link's inertia ``I_i + M_A,i`` (rigid plus added mass, both in the link
frame: ``sum_i J_i^T (I_i + M_A,i) J_i`` is the CRBA of those 6x6 inertias), compiled to C by
:mod:`aiauv_description.codegen` and tested against the reference to 1e-10.

Conventions as Pinocchio's (model.py): ``[linear; angular]`` spatial vectors, the free flyer's
velocity in the base frame (LOCAL), so ``M`` depends on the joint angles only.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import List, Optional, Tuple

import numpy as np

from . import codegen
from .codegen import ca
from .rotations_compiled import load_kernels

_AXES = {'JointModelRX': 0, 'JointModelRY': 1, 'JointModelRZ': 2}


@dataclass(frozen=True)
class MassGeometry:
    """The constants ``M(q)`` is folded from (numpy only, so a cached library loads without
    CasADi): the tree, the joint placements and axes, each link's 6x6 inertia incl. added mass.

    ``parent[i]`` is link i's parent link (-1 for the base); ``axis[i]`` 0/1/2 for x/y/z
    (None for the base); ``placement[i] = (E, p)``: joint i's frame in its parent's at
    ``q_i = 0`` (rotation, translation [m]); ``inertia[i]`` [kg, kg m, kg m^2] about link i's
    origin in its frame.
    """

    parent: Tuple[int, ...]
    axis: Tuple[Optional[int], ...]
    placement: Tuple[Optional[Tuple[np.ndarray, np.ndarray]], ...]
    inertia: Tuple[np.ndarray, ...]

    @property
    def n_joints(self) -> int:
        return len(self.parent) - 1

    @property
    def nv(self) -> int:
        return 6 + self.n_joints

    def key_parts(self) -> List[object]:
        """What the cache key hashes (everything folded into the C code)."""
        # each joint's (rotation, translation); the base has no placement
        return [self.parent, self.axis, *(a for pl in self.placement[1:] for a in pl),
                *self.inertia]


def mass_geometry(am) -> MassGeometry:
    """:class:`MassGeometry` of an :class:`~aiauv_description.model.AiauvModel`."""
    mdl = am.model
    ids = list(am.link_joint_ids)
    if ids != list(range(1, len(ids) + 1)):
        raise ValueError('mass kernel: expected link i on Pinocchio joint i+1')
    parent, axis, placement, inertia = [], [], [], []
    for i, j in enumerate(ids):
        parent.append(int(mdl.parents[j]) - 1)
        if i == 0:
            axis.append(None)
            placement.append(None)
        else:
            axis.append(_AXES[mdl.joints[j].shortname()])
            pl = mdl.jointPlacements[j]
            placement.append((pl.rotation.copy(), pl.translation.copy()))
            if parent[i] >= i:
                raise ValueError('mass kernel: parents must precede children')
        inertia.append(np.asarray(mdl.inertias[j].matrix(), float)
                       + np.asarray(am.added_mass_local[i], float))
    return MassGeometry(tuple(parent), tuple(axis), tuple(placement), tuple(inertia))


def geometry_digest(am) -> str:
    """A digest of everything ``M(q)`` of ``am`` depends on (equal geometries, equal digest)."""
    return codegen.source_key('mass-geometry', [], *mass_geometry(am).key_parts())


# --- CasADi SX pieces (imported only when a library is generated) ----------------------------
def _rot_axis(ca, axis: int, q):
    c, s = ca.cos(q), ca.sin(q)
    o, z = ca.SX(1), ca.SX(0)
    rows = {0: [(o, z, z), (z, c, -s), (z, s, c)],
            1: [(c, z, s), (z, o, z), (-s, z, c)],
            2: [(c, -s, z), (s, c, z), (z, z, o)]}[axis]
    return ca.vertcat(*[ca.horzcat(*r) for r in rows])


def _motion_transform(ca, E, p):
    """``X`` with ``nu_child = X nu_parent`` ([v; w]) for a child frame (axes E, origin p)."""
    Et = E.T
    S = ca.DM(np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]]))
    return ca.vertcat(ca.horzcat(Et, -ca.mtimes(Et, S)), ca.horzcat(ca.SX.zeros(3, 3), Et))


def crba_sx(geom: MassGeometry, q):
    """``M(q)`` (nv x nv SX) by the composite-rigid-body algorithm on ``q`` (SX, n-1).

    Composite inertias ``Ic_i = I_i + sum_children X_c^T Ic_c X_c``; with the motion subspace
    ``S_i`` (identity for the base, the unit ``[0; a_i]`` for a revolute joint),
    ``M_ii = S_i^T Ic_i S_i`` and ``M_ji = S_j^T (X^T ... Ic_i S_i)`` up the chain.
    """
    n = len(geom.parent)
    X = [None] * n
    Ic = [ca.SX(ca.DM(geom.inertia[i])) for i in range(n)]
    for i in range(1, n):
        E0, p = geom.placement[i]
        E = ca.mtimes(ca.DM(E0), _rot_axis(ca, geom.axis[i], q[i - 1]))
        X[i] = _motion_transform(ca, E, p)
    for i in range(n - 1, 0, -1):
        Ic[geom.parent[i]] = Ic[geom.parent[i]] + ca.mtimes([X[i].T, Ic[i], X[i]])
    nv = geom.nv

    def block(i):                       # link i's columns of M
        return slice(0, 6) if i == 0 else slice(5 + i, 6 + i)

    def s_t(i, F):                      # S_i^T F
        return F if i == 0 else F[3 + geom.axis[i], :]

    M = ca.SX.zeros(nv, nv)
    for i in range(n):
        F = Ic[i] if i == 0 else Ic[i][:, 3 + geom.axis[i]]          # Ic_i S_i
        M[block(i), block(i)] = s_t(i, F)
        j = i
        while j > 0:
            F = ca.mtimes(X[j].T, F)
            j = geom.parent[j]
            Mji = s_t(j, F)
            M[block(j), block(i)] = Mji
            M[block(i), block(j)] = Mji.T
    for r in range(nv):                 # exactly symmetric: the lower triangle from the upper
        for c in range(r + 1, nv):
            M[c, r] = M[r, c]
    return M


class CompiledMass:
    """``M(q)`` of a geometry as one compiled call (a few µs instead of ~90 µs)."""

    def __init__(self, fn: codegen.CFunction, nv: int):
        self._fn, self.nv = fn, nv

    def __call__(self, joint_angles: np.ndarray) -> np.ndarray:
        """``M(q)`` (nv x nv, a new array) at the joint angles ``q`` [rad]."""
        f = self._fn
        f.inp[0][:] = joint_angles
        f()
        return f.out[0].reshape(self.nv, self.nv).copy()   # symmetric: CasADi's column order


def compiled_mass(am, cache_dir=None) -> Optional[CompiledMass]:
    """The compiled ``M(q)`` of ``am`` (None, with one warning, without a C compiler)."""
    geom = mass_geometry(am)
    nv, nj = geom.nv, geom.n_joints

    def functions():
        q = ca.SX.sym('q', nj)
        return [ca.Function('aiauv_mass', [q], [crba_sx(geom, q)])]

    fns = load_kernels('mass', geom.key_parts(), [Path(__file__)], functions,
                       {'aiauv_mass': ([nj], [nv * nv])}, cache_dir)
    return None if fns is None else CompiledMass(fns['aiauv_mass'], nv)
