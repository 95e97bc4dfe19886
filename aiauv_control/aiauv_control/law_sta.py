"""Laws ``sta`` and ``adaptive_sta``: the conventional and the adaptive-gain super-twisting
algorithm on law A's sliding variable (baselines). No rclpy here (pure core).

Both keep law A's structure (:class:`aiauv_control.law_a.GstaLaw`, Sec. III-A): ``sigma`` of
Eq. (18) on the quaternion errors with measured velocities, ``tau = T^{-1} u`` (Eq. 25), the
same anti-windup; only the algorithm that makes ``u`` from ``sigma`` differs.

``sta``: the super-twisting algorithm (A. Levant, "Sliding order and sliding accuracy in
sliding mode control", Int. J. Control 58(6), 1993, 1247-1263), per DOF::

    u = -k1 [sigma]^(1/2) + z,     z_dot = -(k2/2) sgn(sigma)

which is the GSTA of Eqs. (20)-(21) with its linear terms off (``beta = 0``: ``phi_1 =
[sigma]^(1/2)``, ``phi_2 = 1/2 [sigma]^0``), and so runs on :class:`aiauv_control.gsta.Gsta`.
In Levant's usual notation ``u = -lambda |s|^(1/2) sgn(s) + u1``, ``u1_dot = -alpha sgn(s)``:
``lambda = k1``, ``alpha = k2 / 2``.

``adaptive_sta``: Y. Shtessel, M. Taleb, F. Plestan, "A novel adaptive-gain supertwisting
sliding mode controller: Methodology and application", Automatica 48(5), 2012, 759-769. Their
STA ``u = -alpha |s|^(1/2) sgn(s) + v``, ``v_dot = -beta sgn(s)`` with the gains adapted per
DOF::

    alpha_dot = omega1 sqrt(gamma1 / 2) sgn(|s| - mu)   if alpha > alpha_m
              = eta                                      if alpha <= alpha_m
    beta      = 2 epsilon alpha + lambda + 4 epsilon^2

(``alpha`` grows while ``|s| > mu``, i.e. while the real sliding mode ``|s| <= mu`` is lost,
and decreases inside it, so the gains are not overestimated; ``alpha_m`` keeps it positive).
Here ``k1 = alpha`` and ``k2 = 2 beta`` of the GSTA above; explicit Euler at the controller
period, ``alpha_{k+1} = alpha_k + dt alpha_dot(s_k)`` after ``u_k`` used ``alpha_k`` (as the
integrator ``z``); a DOF whose integrator the anti-windup holds also holds its ``alpha``. The
equations are stated as in the paper's adaptation law (its theorem); their equation numbers
there were not checked against the text.
"""
from __future__ import annotations

import math
from typing import Any, ClassVar, Dict, Mapping, Optional, Tuple

import numpy as np

from aiauv_description.ros.params import require

from .gsta import ArrayLike, Gsta, broadcast_gain
from .law_a import GstaLaw
from .law_io import ControlOutput, Law


class StaLaw(GstaLaw):
    """``sta``: law A with the conventional STA (module docstring); ``k1``, ``k2`` as there."""

    name = 'sta'
    description = 'baseline: conventional super-twisting (GSTA, linear terms off) on law A'
    params_file = ('aiauv_control', 'laws/sta.yaml')
    gains: ClassVar[Mapping[str, str]] = {}
    param_kinds: ClassVar[Mapping[str, str]] = {k: 'double_or_array' for k in ('k1', 'k2')}

    @classmethod
    def from_params(cls, params, spec, control_period: float) -> 'StaLaw':
        p = params
        return cls(spec.n_joints, p['k1'], p['k2'], 0.0, control_period, p['antiwindup'],
                   p['windup_threshold'], p['attitude_eta_min'])

    @classmethod
    def validate(cls, params, n_states=None) -> None:
        super().validate({**params, 'beta': [0.0]}, n_states)


class AdaptiveSta(Gsta):
    """Super-twisting with the adaptive gains of Shtessel, Taleb & Plestan (2012), per DOF.

    ``evaluate``/``advance``/``step`` as :class:`Gsta` with ``beta = 0``, ``k1 = alpha``,
    ``k2 = 2 beta_sta``; ``advance`` also integrates ``alpha`` with the ``sigma`` of the last
    ``evaluate``.

    Parameters
    ----------
    alpha0, alpha_min : float or array-like
        Initial and minimum ``alpha`` [units of u per sigma^(1/2)].
    omega1, gamma1 : float or array-like
        ``alpha_dot = omega1 sqrt(gamma1/2)`` in magnitude [units of alpha per s].
    mu : float or array-like
        Boundary of the real sliding mode, ``|sigma| <= mu`` [units of sigma].
    epsilon, lam : float or array-like
        ``beta = 2 epsilon alpha + lambda + 4 epsilon^2``.
    eta : float or array-like
        Growth rate of ``alpha`` at or below ``alpha_min`` [units of alpha per s].
    dt : float
        [s] the step.
    n : int
        Number of DOF.
    """

    def __init__(self, alpha0: ArrayLike, alpha_min: ArrayLike, omega1: ArrayLike,
                 gamma1: ArrayLike, mu: ArrayLike, epsilon: ArrayLike, lam: ArrayLike,
                 eta: ArrayLike, dt: float, n: int):
        g = {k: broadcast_gain(v, n, k) for k, v in dict(
            alpha0=alpha0, alpha_min=alpha_min, omega1=omega1, gamma1=gamma1, mu=mu,
            epsilon=epsilon, lam=lam, eta=eta).items()}
        self.alpha0, self.alpha_min, self.mu, self.eta = (g['alpha0'], g['alpha_min'], g['mu'],
                                                          g['eta'])
        self.epsilon, self.lam = g['epsilon'], g['lam']
        self.rate = g['omega1'] * np.sqrt(g['gamma1'] / 2.0)
        self.alpha = self.alpha0.copy()
        super().__init__(self.alpha, 2.0 * self.beta_sta(self.alpha), 0.0, dt, n)
        self._sigma: Optional[np.ndarray] = None

    def beta_sta(self, alpha: np.ndarray) -> np.ndarray:
        """``beta = 2 epsilon alpha + lambda + 4 epsilon^2``."""
        e = self.epsilon
        return 2.0 * e * alpha + self.lam + 4.0 * e * e

    def alpha_dot(self, sigma: np.ndarray) -> np.ndarray:
        """``omega1 sqrt(gamma1/2) sgn(|sigma| - mu)`` above ``alpha_m``, else ``eta``."""
        return np.where(self.alpha > self.alpha_min,
                        self.rate * np.sign(np.abs(sigma) - self.mu), self.eta)

    def evaluate(self, sigma: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        self.k1 = self.alpha.copy()
        self.k2 = 2.0 * self.beta_sta(self.alpha)
        self._sigma = np.asarray(sigma, dtype=float).reshape(-1).copy()
        return super().evaluate(sigma)

    def advance(self, z_dot: np.ndarray, freeze_mask: Optional[np.ndarray] = None) -> None:
        super().advance(z_dot, freeze_mask)
        if self._sigma is None:
            return
        da = self.dt * self.alpha_dot(self._sigma)
        if freeze_mask is not None:
            da = np.where(np.asarray(freeze_mask, dtype=bool), 0.0, da)
        self.alpha = self.alpha + da

    def reset(self) -> None:
        super().reset()
        self.alpha = self.alpha0.copy()
        self._sigma = None


_ADAPT_KEYS = ('alpha0', 'alpha_min', 'omega1', 'gamma1', 'mu', 'epsilon', 'lambda', 'eta')


class AdaptiveStaLaw(GstaLaw):
    """``adaptive_sta``: law A with :class:`AdaptiveSta` (module docstring).

    Diagnostics on ``control/law_state``: ``sigma``, ``z``, ``u_sta`` (per state, as law A's
    ``sliding_surface``), and the gains of this tick ``alpha`` (= k1) and ``beta`` (the
    integrator's, ``z_dot = -beta sgn(sigma)``).
    """

    name = 'adaptive_sta'
    description = ('baseline: adaptive-gain super-twisting (Shtessel, Taleb & Plestan 2012) '
                   'on law A')
    params_file = ('aiauv_control', 'laws/adaptive_sta.yaml')
    gains: ClassVar[Mapping[str, str]] = {}
    diagnostics_topic: ClassVar[str] = 'law_state'
    param_kinds: ClassVar[Mapping[str, str]] = {k: 'double_or_array' for k in _ADAPT_KEYS}
    gsta: AdaptiveSta

    @classmethod
    def from_params(cls, params, spec, control_period: float) -> 'AdaptiveStaLaw':
        p = params
        law = cls(spec.n_joints, p['alpha0'], 0.0, 0.0, control_period, p['antiwindup'],
                  p['windup_threshold'], p['attitude_eta_min'])
        law.gsta = AdaptiveSta(p['alpha0'], p['alpha_min'], p['omega1'], p['gamma1'], p['mu'],
                               p['epsilon'], p['lambda'], p['eta'], control_period, law.nv)
        return law

    @classmethod
    def validate(cls, params, n_states=None) -> None:
        n = n_states
        gain = (lambda v: 0 < len(v) and len(v) in (1, n or len(v))
                and all(0.0 <= x < math.inf for x in v),
                f"must be 1 or {n or '6+(n-1)'} finite numbers >= 0")
        require(params, {k: gain for k in _ADAPT_KEYS})
        require(params, {'windup_threshold': (lambda v: 0.0 <= v < math.inf,
                                              'must be >= 0 and finite'),
                         'attitude_eta_min': (lambda v: 0.0 < v < 1.0, 'must be in (0, 1)')})

    def compute(self, t, est, ref, jref, joints, alloc_error=None) -> ControlOutput:
        alpha = self.gsta.alpha.copy()
        beta = self.gsta.beta_sta(alpha)
        out = super().compute(t, est, ref, jref, joints, alloc_error)
        d = out.diagnostics
        diag: Dict[str, np.ndarray] = {'sigma': d['sigma'], 'z': d['z'], 'u_sta': d['u_gsta'],
                                       'alpha': alpha, 'beta': beta}
        return ControlOutput(out.tau_base, out.flags, diag)

    def save(self) -> Any:
        return self.gsta.z.copy(), self.gsta.alpha.copy()

    def restore(self, state: Any) -> None:
        self.gsta.z, self.gsta.alpha = state

    idle = Law.idle
    diagnostics_message = Law.diagnostics_message
