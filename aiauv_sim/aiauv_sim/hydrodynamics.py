"""Per-link hydrodynamic and hydrostatic wrenches of Eq. (1): drag, gravity, buoyancy, emergence.

Each link i is a cylinder of length ``L_i`` and radius ``r_i`` (aiauv_description/vehicle.py)
whose frame is its Pinocchio joint frame (origin at the proximal joint; ``base_link`` at the
centre of link 1), x along the link. Every wrench is returned in that frame, about its origin,
as ``[force; moment]`` (Pinocchio's LOCAL convention), so it can be fed to ``rnea``/``aba`` as
an external force and to the compiled ABA of :mod:`aiauv_sim.dynamics` alike.

Terms and the approximations they make (documented choices, not in the paper, which gives no
hydrodynamic model beyond the structure of Eq. (1)):

* **Added mass** ``M_A,i`` (6x6, at the link centre, vehicle file) is part of the link's
  spatial inertia in the dynamics (aiauv_sim/dynamics/aba.py), not computed here. As in Fossen's
  model for an irrotational, constant current, it acts on the velocity relative to the water,
  ``M_A nu_r_dot + C_A(nu_r) nu_r`` with ``C_A(nu_r) nu_r = nu_r x* (M_A nu_r)`` and
  ``nu_r = nu - [R_i^T v_c; 0]`` (so a vehicle drifting with the current feels no Munk moment).
  It is scaled by the link's submerged fraction ``s_i`` (quasi-static: the ``ds_i/dt M_A nu``
  momentum flux of a link crossing the surface is neglected, so energy is conserved only while
  no link crosses the surface).
* **Drag** at the link centre, link axes, on the velocity relative to the water:
  ``f = -s_i (D_l + D_q |nu_r|) nu_r`` elementwise on the 6 components, ``nu_r = nu_centre -
  [R_i^T v_c; 0]`` (``v_c`` the current in ``world``). Scaled by ``s_i`` (air drag of the
  emerged part is neglected). Linear + quadratic form and coefficients: the vehicle file.
* **Gravity** ``m_i g`` at the centre of gravity ``r_g,i``.
* **Buoyancy** ``rho g V_i`` spread over ``K`` Gauss-Legendre slices along the link axis; slice
  k carries ``rho g V_i w_k/2 a(u_k)`` upward at its point on the axis, with ``a(u)`` the
  submerged area fraction of a circular section (circular segment, Eq. below) whose centre is
  at depth ``d_k = -z_k`` and whose vertical half-height is ``h = sqrt(r^2 (1 - c^2) + eps^2)``,
  ``c`` the vertical component of the link axis (the section's projection on the vertical;
  ``eps`` keeps a vertical link differentiable). Fully submerged, the slices sum exactly to
  ``rho g V_i`` at the centre of buoyancy (the link centre) for any ``K``; near the surface the
  pitch moment of a partly emerged link comes out of the slice positions. The slice's own
  centroid offset below the axis (< r) is neglected.

The submerged fraction of a link is ``s_i = sum_k (w_k / 2) a(u_k)``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np

from aiauv_description.model import AiauvModel

#: [m] regularisation of a slice's vertical half-height (a vertical link stays differentiable).
HALF_HEIGHT_EPS = 1e-3


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` over the last axis (length 3), broadcasting; several times faster than np.cross
    on the small stacked arrays of this module."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    shape = a.shape if a.shape == b.shape or b.ndim == 1 else (
        b.shape if a.ndim == 1 else np.broadcast_shapes(a.shape, b.shape))
    out = np.empty(shape)
    out[..., 0] = a1 * b2 - a2 * b1
    out[..., 1] = a2 * b0 - a0 * b2
    out[..., 2] = a0 * b1 - a1 * b0
    return out


def submerged_area_fraction(u: np.ndarray) -> np.ndarray:
    """Submerged fraction ``a(u)`` of a circle whose centre is ``u`` half-heights below the surface.

    ``a(u) = (acos(-u) + u sqrt(1 - u^2)) / pi`` for ``|u| <= 1`` (circular segment), 0 above,
    1 below; ``a`` is C^1 (``a'(+-1) = 0``).
    """
    u = np.clip(u, -1.0, 1.0)
    return (np.arccos(-u) + u * np.sqrt(1.0 - u * u)) / np.pi


@dataclass
class LinkHydro:
    """Per-link data of the hydrodynamic model, stacked over the n links (link frames).

    Built by :func:`link_hydro` from the vehicle spec; arrays have the link index first.
    """

    mass: np.ndarray          # (n,) [kg]
    volume: np.ndarray        # (n,) [m^3] displaced when fully submerged
    radius: np.ndarray        # (n,) [m]
    length: np.ndarray        # (n,) [m]
    centre: np.ndarray        # (n, 3) [m] geometric centre = centre of buoyancy, link frame
    cg: np.ndarray            # (n, 3) [m] centre of gravity, link frame
    drag_linear: np.ndarray   # (n, 6) at the centre [N s/m, N m s/rad]
    drag_quadratic: np.ndarray  # (n, 6) at the centre [N s^2/m^2, N m s^2/rad^2]
    added_mass: np.ndarray    # (n, 6, 6) added mass in the link frame (about its origin)
    nodes: np.ndarray         # (K,) Gauss-Legendre nodes on [-1, 1]
    weights: np.ndarray       # (K,) their weights (sum 2)
    rho: float                # [kg/m^3]
    gravity: float            # [m/s^2]
    added_mass_scale: float = 1.0   # the factors already applied to added_mass / drag_* above
    drag_scale: float = 1.0

    @property
    def n(self) -> int:
        return int(self.mass.size)

    @property
    def slice_points(self) -> np.ndarray:
        """(n, K, 3) slice points on each link axis, link frame [m]."""
        pts = getattr(self, '_slice_points', None)
        if pts is None:
            x = self.centre[:, None, 0] + 0.5 * self.length[:, None] * self.nodes[None, :]
            pts = np.zeros(x.shape + (3,))
            pts[..., 0] = x
            pts[..., 1] = self.centre[:, None, 1]
            pts[..., 2] = self.centre[:, None, 2]
            self._slice_points = pts
        return pts


def link_hydro(am: AiauvModel, quadrature_points: int = 4, added_mass_scale: float = 1.0,
               drag_scale: float = 1.0) -> LinkHydro:
    """Stack the vehicle's per-link hydrodynamic data (optionally a perturbed "true" plant).

    Parameters
    ----------
    am : AiauvModel
        Pinocchio model and the spec it was built from.
    quadrature_points : int
        Gauss-Legendre slices per link for buoyancy near the surface (>= 1).
    added_mass_scale, drag_scale : float
        Factors on every link's added mass and drag (1.0 = the nominal vehicle file).
    """
    if quadrature_points < 1:
        raise ValueError(f'quadrature_points: must be >= 1, got {quadrature_points}')
    links = am.spec.links
    nodes, weights = np.polynomial.legendre.leggauss(int(quadrature_points))
    return LinkHydro(
        mass=np.array([lk.mass for lk in links]),
        volume=np.array([lk.volume for lk in links]),
        radius=np.array([lk.radius for lk in links]),
        length=np.array([lk.length for lk in links]),
        centre=np.array([lk.centre for lk in links], dtype=float),
        cg=np.array([lk.cg for lk in links], dtype=float),
        drag_linear=drag_scale * np.array([lk.drag_linear for lk in links]),
        drag_quadratic=drag_scale * np.array([lk.drag_quadratic for lk in links]),
        added_mass=added_mass_scale * np.array(am.added_mass_local),
        nodes=nodes, weights=weights, rho=float(am.spec.rho), gravity=float(am.spec.gravity),
        added_mass_scale=float(added_mass_scale), drag_scale=float(drag_scale))


def submerged_fractions(lh: LinkHydro, R: np.ndarray, p: np.ndarray,
                        emergence: bool = True) -> Tuple[np.ndarray, np.ndarray]:
    """Per-slice submerged area fractions ``a_ik`` and per-link fractions ``s_i``.

    Parameters
    ----------
    lh : LinkHydro
    R : (n, 3, 3) ndarray
        Link orientations (link → world).
    p : (n, 3) ndarray
        Link frame origins in ``world`` [m] (water where z < 0).
    emergence : bool
        False: every link counts as fully submerged (a deep-water plant).

    Returns
    -------
    a : (n, K) ndarray
    s : (n,) ndarray
    """
    n, K = lh.n, lh.nodes.size
    if not emergence:
        return np.ones((n, K)), np.ones(n)
    z = p[:, None, 2] + np.einsum('ij,ikj->ik', R[:, 2, :], lh.slice_points)   # slice heights [m]
    c = R[:, 2, 0]                                                              # axis . z_world
    h = np.sqrt(lh.radius ** 2 * (1.0 - c * c) + HALF_HEIGHT_EPS ** 2)
    a = submerged_area_fraction(-z / h[:, None])
    s = a @ (0.5 * lh.weights)
    return a, s


def link_wrenches(lh: LinkHydro, R: np.ndarray, p: np.ndarray, nu: np.ndarray,
                  current_world: Optional[np.ndarray] = None, *, drag: bool = True,
                  gravity: bool = True, buoyancy: bool = True,
                  emergence: bool = True) -> Tuple[np.ndarray, np.ndarray]:
    """Drag, gravity and buoyancy on every link, in its frame about its origin (Eq. (1) terms).

    Parameters
    ----------
    lh : LinkHydro
    R : (n, 3, 3) ndarray
        Link orientations (link → world).
    p : (n, 3) ndarray
        Link origins in ``world`` [m].
    nu : (n, 6) ndarray
        Link spatial velocities ``[v; w]`` at the link origin, link axes (Pinocchio LOCAL)
        [m/s, rad/s].
    current_world : (3,) ndarray, optional
        Constant ocean current in ``world`` [m/s]; default zero.
    drag, gravity, buoyancy, emergence : bool
        Switches for the tests (energy conservation needs drag off, etc.).

    Returns
    -------
    f : (n, 6) ndarray
        External wrenches ``[F; M]`` [N, N m] (link frame, about its origin).
    s : (n,) ndarray
        Submerged fractions (they scale the added mass of each link).
    """
    n = lh.n
    a, s = submerged_fractions(lh, R, p, emergence)
    F = np.zeros((n, 3))
    Mo = np.zeros((n, 3))
    ez = R[:, 2, :]                      # world z axis in each link frame, (n, 3)
    if gravity:
        Fg = -(lh.mass * lh.gravity)[:, None] * ez
        F += Fg
        Mo += cross3(lh.cg, Fg)
    if buoyancy:
        fb = (lh.rho * lh.gravity * lh.volume)[:, None] * (0.5 * lh.weights)[None, :] * a  # (n, K)
        Fb = fb[:, :, None] * ez[:, None, :]                                       # (n, K, 3)
        F += Fb.sum(axis=1)
        Mo += cross3(lh.slice_points, Fb).sum(axis=1)
    if drag:
        v_c = nu[:, 0:3] + cross3(nu[:, 3:6], lh.centre)   # velocity of the centre
        nu_r = np.concatenate([v_c, nu[:, 3:6]], axis=1)
        if current_world is not None:
            nu_r[:, 0:3] -= np.einsum('kji,j->ki', R, np.asarray(current_world, float))
        fc = -s[:, None] * (lh.drag_linear + lh.drag_quadratic * np.abs(nu_r)) * nu_r
        F += fc[:, 0:3]
        Mo += fc[:, 3:6] + cross3(lh.centre, fc[:, 0:3])
    return np.concatenate([F, Mo], axis=1), s


def hydrostatic_potential(lh: LinkHydro, R: np.ndarray, p: np.ndarray) -> float:
    """Potential of gravity and buoyancy of a FULLY submerged vehicle [J].

    ``U = sum_i (m_i g z_cg,i - rho g V_i z_cb,i)``; its negative gradient is the gravity and
    buoyancy of :func:`link_wrenches` when no link reaches the surface (energy tests).
    """
    z_cg = p[:, 2] + np.einsum('ij,ij->i', R[:, 2, :], lh.cg)
    z_cb = p[:, 2] + np.einsum('ij,ij->i', R[:, 2, :], lh.centre)
    g = lh.gravity
    return float(np.sum(lh.mass * g * z_cg - lh.rho * g * lh.volume * z_cb))
