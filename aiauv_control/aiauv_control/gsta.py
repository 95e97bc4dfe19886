"""Generalized super-twisting algorithm (GSTA), Eqs. (20)-(21), discrete at the controller rate.

The GSTA of Moreno's ref. [23] drives a sliding variable ``sigma`` to zero in finite time::

    u_gsta = -k1 phi_1(sigma) + z                                          Eq. (20)
    z_dot  = -k2 phi_2(sigma)
    phi_1(sigma) = [sigma]^(1/2) + beta sigma                              Eq. (21)
    phi_2(sigma) = 1/2 [sigma]^0 + 3/2 beta [sigma]^(1/2) + beta^2 sigma

with ``[a]^b = |a|^b sgn(a)``, applied element-wise with per-DOF gains (vectors of size
6 + (n-1)). No rclpy here: the gsta_controller node and the one-process run call this class.

Discretisation
--------------
The controller runs at a fixed period ``dt`` (0.01 s) and holds its output between ticks
(zero-order hold), so the integrator is advanced by explicit Euler with the same ``sigma_k``
that produced ``u_k``::

    u_k     = -k1 phi_1(sigma_k) + z_k
    z_{k+1} = z_k - dt k2 phi_2(sigma_k)

``z_k`` (the value used in ``u_k``) is what :meth:`Gsta.step` reports as ``z``.

Anti-windup (conditional integration, per DOF)
----------------------------------------------
When the thrusters saturate, the demanded ``u`` is not delivered and ``sigma`` stops shrinking;
the integrator would then keep growing (wind up) and overshoot once the saturation ends. The
rule used here: the caller passes ``freeze_mask`` (one bool per DOF, True where that DOF's
demand is not achievable *and* the integrator update points further into the unachievable
direction, see :func:`windup_mask`); on those rows ``z`` is held, on the others it integrates.
An update that reduces the demand (unwinding) is never blocked. This is conditional
integration ("clamping"); back-calculation would need a tracking gain that Table II does not
give, so it is not used.
"""
from __future__ import annotations

import math
from typing import Optional, Sequence, Tuple, Union

import numpy as np

ArrayLike = Union[float, Sequence[float], np.ndarray]


def sig(a: np.ndarray, b: float) -> np.ndarray:
    """``[a]^b = |a|^b sgn(a)`` element-wise (Eq. 21); ``[0]^0 = 0``."""
    a = np.asarray(a, dtype=float)
    return np.abs(a) ** b * np.sign(a)


def phi_1(sigma: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """``phi_1(sigma) = [sigma]^(1/2) + beta sigma``, Eq. (21)."""
    return sig(sigma, 0.5) + beta * sigma


def phi_2(sigma: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """``phi_2(sigma) = 1/2 [sigma]^0 + 3/2 beta [sigma]^(1/2) + beta^2 sigma``, Eq. (21)."""
    return 0.5 * np.sign(sigma) + 1.5 * beta * sig(sigma, 0.5) + beta ** 2 * sigma


def broadcast_gain(value: ArrayLike, n: int, name: str) -> np.ndarray:
    """A gain vector of size ``n`` from a scalar, a length-1 or a length-``n`` sequence.

    Raises
    ------
    ValueError
        Naming the gain, on a wrong length, a non-finite or a negative value.
    """
    a = np.atleast_1d(np.array(value, dtype=float)).reshape(-1)   # a copy: the GSTA's own
    if a.size == 1:
        a = np.full(n, float(a[0]))
    if a.size != n:
        raise ValueError(f"gain '{name}': expected 1 or {n} values, got {a.size}")
    if not np.isfinite(a).all() or np.any(a < 0.0):
        raise ValueError(f"gain '{name}': values must be finite and >= 0, got {a.tolist()}")
    return a


def windup_mask(shortfall: Optional[np.ndarray], z_dot: np.ndarray,
                threshold: ArrayLike) -> np.ndarray:
    """Rows whose integrator must be held (conditional integration).

    Parameters
    ----------
    shortfall : (nv,) ndarray or None
        Demanded minus achieved ``u`` per DOF (the allocation error mapped into the sliding
        variable's coordinates); ``None`` = no information, nothing frozen.
    z_dot : (nv,) ndarray
        The integrator rate ``-k2 phi_2(sigma)`` of this tick.
    threshold : float or (nv,) ndarray
        ``|shortfall|`` above which a row counts as saturated.

    Returns
    -------
    (nv,) bool ndarray
        True where the row is saturated and ``z_dot`` has the sign of the shortfall (the
        integrator would push further into the unachievable demand).
    """
    if shortfall is None:
        return np.zeros_like(z_dot, dtype=bool)
    s = np.asarray(shortfall, dtype=float)
    return (np.abs(s) > threshold) & (np.sign(z_dot) == np.sign(s)) & (s != 0.0)


def saturated_part(a: Optional[np.ndarray], threshold: float) -> Optional[np.ndarray]:
    """Allocation-error components above ``threshold`` (others zeroed); None if none."""
    if a is None:
        return None
    e = np.where(np.abs(a) > threshold, a, 0.0)
    return e if (e != 0.0).any() else None


class Gsta:
    """Per-DOF GSTA of Eqs. (20)-(21) with an explicit-Euler integrator at period ``dt``.

    Parameters
    ----------
    k1, k2, beta : float or array-like
        Gains (Table II); scalars and length-1 sequences broadcast to ``n``.
    dt : float
        Controller period [s] (the integrator step).
    n : int, optional
        Number of DOF; default: the length of the longest gain vector.
    z0 : array-like, optional
        Initial integrator state (default zero).
    """

    def __init__(self, k1: ArrayLike, k2: ArrayLike, beta: ArrayLike, dt: float,
                 n: Optional[int] = None, z0: Optional[ArrayLike] = None):
        if n is None:
            n = max(np.atleast_1d(np.asarray(g)).size for g in (k1, k2, beta))
        if not (np.isfinite(dt) and dt > 0.0):
            raise ValueError(f"GSTA: dt must be > 0, got {dt}")
        self.n = int(n)
        self.k1 = broadcast_gain(k1, self.n, 'k1')
        self.k2 = broadcast_gain(k2, self.n, 'k2')
        self.beta = broadcast_gain(beta, self.n, 'beta')
        self.dt = float(dt)
        self.z = np.zeros(self.n) if z0 is None else broadcast_gain_any(z0, self.n)
        for g in (self.k1, self.k2, self.beta):
            g.flags.writeable = False      # evaluate() caches products of these: set, not mutate
        self._consts: Optional[tuple] = None   # gain products of evaluate(), per gain arrays

    def reset(self) -> None:
        """Integrator back to zero."""
        self.z = np.zeros(self.n)

    def z_dot(self, sigma: np.ndarray) -> np.ndarray:
        """``z_dot = -k2 phi_2(sigma)``, Eq. (20)."""
        return -self.k2 * phi_2(np.asarray(sigma, dtype=float), self.beta)

    def output(self, sigma: np.ndarray) -> np.ndarray:
        """``u_gsta = -k1 phi_1(sigma) + z`` with the current ``z`` (no state change)."""
        return -self.k1 * phi_1(np.asarray(sigma, dtype=float), self.beta) + self.z

    def evaluate(self, sigma: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """``(u_gsta, z_dot)`` of :meth:`output` and :meth:`z_dot` at once (no state change).

        The same operations in the same order, bit for bit, with ``[sigma]^(1/2)``,
        ``sgn(sigma)`` and the gain products computed once (the per-tick path).
        """
        sigma = self._checked(sigma)
        c = self._consts
        if c is None or c[0] is not self.k1 or c[1] is not self.k2 or c[2] is not self.beta:
            c = self._consts = (self.k1, self.k2, self.beta, -self.k1, -self.k2,
                                1.5 * self.beta, self.beta ** 2)
        _k1, _k2, beta, neg_k1, neg_k2, beta15, beta2 = c
        sgn = np.sign(sigma)
        half = np.abs(sigma) ** 0.5 * sgn                          # [sigma]^(1/2)
        u = neg_k1 * (half + beta * sigma) + self.z                # Eq. (20)
        z_dot = neg_k2 * (0.5 * sgn + beta15 * half + beta2 * sigma)
        return u, z_dot

    def advance(self, z_dot: np.ndarray, freeze_mask: Optional[np.ndarray] = None) -> None:
        """``z_{k+1} = z_k + dt z_dot``, held on the ``freeze_mask`` rows (anti-windup)."""
        dz = self.dt * z_dot
        if freeze_mask is not None:
            dz = np.where(np.asarray(freeze_mask, dtype=bool), 0.0, dz)
        self.z = self.z + dz

    def _checked(self, sigma) -> np.ndarray:
        sigma = np.asarray(sigma, dtype=float)
        if sigma.ndim != 1:
            sigma = sigma.reshape(-1)
        if sigma.shape[0] != self.n:
            raise ValueError(f"GSTA: sigma has {sigma.size} values, expected {self.n}")
        x = sigma.tolist()
        if not (math.isfinite(sum(x)) or all(map(math.isfinite, x))):
            raise ValueError("GSTA: sigma is not finite")
        return sigma

    def step(self, sigma: np.ndarray, freeze_mask: Optional[np.ndarray] = None) -> np.ndarray:
        """One control tick: return ``u_k`` (Eq. 20), then advance ``z`` to ``z_{k+1}``.

        Parameters
        ----------
        sigma : (n,) ndarray
            Sliding variable at this tick.
        freeze_mask : (n,) bool ndarray, optional
            Rows whose integrator is held this tick (anti-windup, see the module docstring).

        Returns
        -------
        (n,) ndarray
            ``u_gsta`` computed with ``z_k``.
        """
        u, z_dot = self.evaluate(sigma)
        self.advance(z_dot, freeze_mask)
        return u


def broadcast_gain_any(value: ArrayLike, n: int) -> np.ndarray:
    """Like :func:`broadcast_gain` but signed values allowed (initial states)."""
    a = np.atleast_1d(np.asarray(value, dtype=float)).reshape(-1)
    if a.size == 1:
        a = np.full(n, float(a[0]))
    if a.size != n or not np.isfinite(a).all():
        raise ValueError(f"expected 1 or {n} finite values, got {a.tolist()}")
    return a
