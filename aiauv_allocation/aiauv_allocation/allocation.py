"""Thruster allocation: base wrench tau (6) -> thrusts f (m), using T(q) of Eq. (2).

No rclpy import: the ``allocator`` node and the one-process run call the same
:meth:`Allocator.step` once per control tick.

Methods (parameter ``method``)
------------------------------
``pinv``
    Weighted pseudo-inverse, ``f = W_f^{-1/2} (T W_f^{-1/2})^+ tau`` (Fossen's minimum-norm
    allocation, the usual choice; the paper only says "as proposed in [27]", and its
    Sec. VI-C behaviour is that of an unconstrained pseudo-inverse), with numpy's tiny default
    cut-off (1e-15 of the largest singular value), then clipped to ``±max_thrust``. This is the
    method whose I-shape failure Sec. VI-C shows: once the joints bend by a fraction of a degree
    the roll singular value of ``T(q)`` is 1e-3..1e-5 of the largest instead of 1e-16, the
    cut-off keeps it, and a roll demand is distributed over the thrusters with huge gains,
    saturating them.
``pinv_rank``
    The same pseudo-inverse with the unactuated directions removed: singular values below
    ``rank_rel_tol`` times the largest are dropped (a RELATIVE cut-off, so that a nearly
    singular, slightly bent I-shape loses its roll direction as the straight one does), so the
    unactuated part of tau gets nothing; then clipped.
``qp`` (default)
    Saturation-aware: ``min ||Sigma_r V_r^T g - U_r^T W tau||^2 + eps ||g||^2`` subject to
    ``|f_i| <= max_thrust`` (``g = W_f^{1/2} f``), i.e. the weighted wrench error in the
    actuated subspace only, solved with daqp. When the ``pinv_rank`` solution is inside the
    limits it is the QP's solution up to ``eps`` and is returned as is (exact reproduction of
    any achievable wrench); only a saturating demand runs the QP.

Speed: with ``compiled`` (the default) :meth:`Allocator.allocate` and :meth:`Allocator.step`
run the compiled kernels of :mod:`aiauv_allocation.allocation_compiled` (``T(q)`` and everything but
the SVD in C, numpy's own LAPACK SVD in between); :meth:`Allocator.allocate_reference` is the
readable numpy reference they are tested against (to 1e-10), and the fallback, with one
warning, when no C compiler exists.

Notation: ``A = W T W_f^{-1/2} = U Sigma V^T`` with ``W = diag(wrench_weights)`` (6) and
``W_f = diag(thruster_weights)`` (m); ``r`` = numerical rank of ``A`` under ``rank_rel_tol``.
The rank decision is made on ``A``, so the wrench weights also set the units in which "small"
is judged (N against N m; 1 m is the natural length of a 3.7 m vehicle).
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import daqp
import numpy as np

from aiauv_description.model import AiauvModel
from aiauv_description.ros.params import NAMESPACE, build, load, require
from aiauv_description.thrusters import thruster_configuration
from aiauv_description.vehicle import package_config

from .allocation_compiled import allocation_kernels

METHODS = ('qp', 'pinv', 'pinv_rank')


def _clip(f: np.ndarray, fmax: float) -> np.ndarray:
    """``np.clip(f, -fmax, fmax)`` without its Python wrapper (per tick; same values, NaN kept)."""
    return np.minimum(np.maximum(f, -fmax), fmax)


@dataclass
class AllocationOutput:
    """Result of one allocation.

    Attributes
    ----------
    f : (m,) ndarray
        Thrust commands [N], ``|f_i| <= max_thrust``.
    tau_achieved : (6,) ndarray
        ``T(q) f`` [N, N m] in ``base_link``.
    error : (6,) ndarray
        ``tau_desired - tau_achieved`` (the paper's Fig. 6 quantity).
    saturated : bool
        The unconstrained solution exceeded the limit (clipped, or the QP's bounds active).
    rank : int
        Numerical rank of ``W T W_f^{-1/2}`` under the relative cut-off.
    unactuated : (6, 6 - rank) ndarray
        Orthonormal wrench directions (columns, in ``W``-scaled wrench space) that the thrusters
        cannot produce at this ``q``; the I-shape's is roll ``[0, 0, 0, ±1, 0, 0]``.
    singular_values : (min(6, m),) ndarray
        Singular values of ``W T W_f^{-1/2}``, descending.
    held : bool
        :meth:`Allocator.step` got an invalid input and reused the last good one.
    effectiveness : (m,) ndarray or None
        The thrusters' effectiveness the allocation used (None: all healthy).
    nominal_rank : int
        Rank with healthy thrusters at this ``q`` (= ``rank`` when healthy): a lower ``rank``
        means the faults took directions away (``unactuated`` then names them).
    """

    f: np.ndarray
    tau_achieved: np.ndarray
    error: np.ndarray
    saturated: bool
    rank: int
    unactuated: np.ndarray
    singular_values: np.ndarray
    held: bool = False
    effectiveness: Optional[np.ndarray] = None
    nominal_rank: int = -1

    @property
    def degraded(self) -> bool:
        """A thruster is not fully effective (the allocation was re-solved without it)."""
        return self.effectiveness is not None

    @property
    def slack(self) -> float:
        """``|tau_desired - tau_achieved|`` [N, N m mixed, as W weighs them]: what is left."""
        return float(np.linalg.norm(self.error))


@dataclass
class AllocatorParams:
    """The core's keys of ``config/allocator.yaml`` (values, units and reasons are there)."""

    method: str                        # 'qp' | 'pinv' | 'pinv_rank'
    max_thrust: float                  # [N]; 0 = the vehicle file's thrusters.max_thrust
    rank_rel_tol: float                # [-] relative singular-value cut-off (pinv_rank, qp)
    regularization: float              # [-] eps of the QP's ||g||^2 term
    wrench_weights: Sequence[float]    # [-] (6,)
    thruster_weights: Sequence[float]  # [-] (m,) or (1,) broadcast
    use_thruster_health: bool          # re-solve with the plant's effectiveness (detected faults)
    compiled: bool                     # the C kernels (falls back to numpy with a warning)

    def validate(self) -> None:
        """Ranges the file cannot state; ParameterError naming the key."""
        require(vars(self), {
            'method': (lambda v: v in METHODS, f'is not one of {METHODS}'),
            'max_thrust': (lambda v: 0.0 <= v < np.inf, 'must be >= 0 [N]'),
            'rank_rel_tol': (lambda v: 0.0 < v < 1.0, 'must be in (0, 1)'),
            'regularization': (lambda v: 0.0 <= v < np.inf, 'must be >= 0'),
            'wrench_weights': (lambda v: len(v) == 6 and _positive(v), 'must be 6 numbers > 0'),
            'thruster_weights': (lambda v: len(v) > 0 and _positive(v),
                                 'must be m or 1 numbers > 0'),
        })


def _positive(v: Sequence[float]) -> bool:
    return bool(np.all(np.isfinite(v)) and np.all(np.asarray(v) > 0.0))


def default_allocator_file() -> Path:
    """``aiauv_allocation/config/allocator.yaml``."""
    return package_config('aiauv_allocation', 'allocator.yaml')


def load_allocator_params(path: Union[str, Path, None] = None,
                          overrides: Optional[Dict[str, Any]] = None) -> AllocatorParams:
    """Allocator parameters from ``config/allocator.yaml`` + ``overrides`` (any key of the
    node's file; the node's own keys are checked and left to the node).

    Raises
    ------
    ParameterError
        Unknown key, wrong type or out of range; the message names the key.
    """
    p = build(AllocatorParams,
              load(path or default_allocator_file(), f'{NAMESPACE}/allocator', overrides))
    p.validate()
    return p


class Allocator:
    """Thruster allocation at the current joint angles (see the module docstring).

    Parameters
    ----------
    am : AiauvModel
        Vehicle model (``T(q)`` from :func:`aiauv_description.thrusters.thruster_configuration`).
    method : {'qp', 'pinv', 'pinv_rank'}
    max_thrust : float, optional
        Thrust limit [N]; ``None`` or 0: the vehicle's (50 N, Sec. V-D).
    wrench_weights : (6,) array_like, optional
        ``W``; default ones.
    thruster_weights : (m,) or (1,) array_like, optional
        ``W_f``; default ones.
    rank_rel_tol : float
        Relative singular-value cut-off. 0.02 lies between the Eelume's smallest actuated
        singular value ratio (0.088 in the C-shape, 0.14 in the I-shape) and its roll ratio
        in an I-shape bent by up to a degree (< 3e-3), so both are classified right.
    regularization : float
        ``eps`` of the QP (keeps its Hessian positive definite with m > rank).
    use_thruster_health : bool
        Allocate with the effectiveness :meth:`step` gets (a detected fault).
    compiled : bool
        Use the compiled kernels (:mod:`aiauv_allocation.allocation_compiled`); without a C compiler
        the numpy reference, with one warning.
    """

    def __init__(self, am: AiauvModel, method: str = 'qp', max_thrust: Optional[float] = None,
                 wrench_weights=None, thruster_weights=None, rank_rel_tol: float = 0.02,
                 regularization: float = 1e-6, use_thruster_health: bool = True,
                 compiled: bool = True):
        if method not in METHODS:
            raise ValueError(f"allocator: method must be one of {METHODS}, got {method!r}")
        self.am = am
        self.method = method
        self.m = am.spec.n_thrusters
        self.n_joints = am.spec.n_joints
        self.max_thrust = float(max_thrust) if max_thrust else \
            float(min(t.max_thrust for t in am.spec.thrusters))
        self.W = np.diag(np.ones(6) if wrench_weights is None
                         else np.asarray(wrench_weights, dtype=float).reshape(6))
        wf = np.ones(self.m) if thruster_weights is None else \
            np.broadcast_to(np.asarray(thruster_weights, dtype=float).reshape(-1), (self.m,))
        self.wf_isqrt = 1.0 / np.sqrt(wf)          # W_f^{-1/2} (diagonal)
        self.rank_rel_tol = float(rank_rel_tol)
        self.eps = float(regularization)
        self._data = am.model.createData()
        self._last_tau = np.zeros(6)
        self._last_q = np.zeros(self.n_joints)
        self.use_health = bool(use_thruster_health)
        self._last_health: Optional[tuple] = None
        self.kernels = self._build_kernels() if compiled else None
        if self.kernels is not None:
            self._good = self.kernels.x.copy()     # the last good inputs of step()
            self._gmax = self.max_thrust / self.wf_isqrt
            self._gmin = -self._gmax
            self._no_rows = np.zeros((0, self.m))
            self._sense = np.zeros(self.m, dtype=np.int32)

    def _build_kernels(self):
        try:
            k = allocation_kernels(self.am)
        except (RuntimeError, ValueError, OSError, ImportError) as exc:
            warnings.warn(f'aiauv_allocation: compiled kernels unavailable ({exc}); '
                          'using the numpy reference', RuntimeWarning, stacklevel=3)
            return None
        k.e[:], k.thrust[:] = 1.0, 0.0
        k.set_parameters(np.diag(self.W), self.wf_isqrt, self.rank_rel_tol, self.max_thrust,
                         self.eps)
        return k

    @classmethod
    def from_params(cls, am: AiauvModel, params: AllocatorParams) -> 'Allocator':
        return cls(am, method=params.method, max_thrust=params.max_thrust or None,
                   wrench_weights=params.wrench_weights, thruster_weights=params.thruster_weights,
                   rank_rel_tol=params.rank_rel_tol, regularization=params.regularization,
                   use_thruster_health=params.use_thruster_health, compiled=params.compiled)

    def configuration(self, joint_angles: np.ndarray) -> np.ndarray:
        """``T(q)`` (6 x m) of Eq. (2) [N, N m per N]."""
        return thruster_configuration(self.am, joint_angles, self._data)

    def allocate(self, tau_base: np.ndarray, joint_angles: np.ndarray,
                 effectiveness: Optional[np.ndarray] = None,
                 thrust: Optional[np.ndarray] = None) -> AllocationOutput:
        """Thrusts for the desired base wrench ``tau_base`` [N, N m] at joints ``q`` [rad].

        Fault tolerance: with ``effectiveness`` e (m,), thruster i produces ``e_i f_i``, so the
        allocation solves with the effective configuration ``T(q) diag(e)`` (its columns
        scaled; e_i = 0 removes thruster i, e_i < 0 is a reversed thruster, still useful with
        its sign flipped). A thruster with e_i = 0 gets a zero command, and the thrust it is
        measured to produce (``thrust``, e.g. a stuck value; None = 0) is subtracted from the
        demand as a known disturbance. Rank, unactuated directions and error are those of the
        effective configuration.

        Raises
        ------
        ValueError
            Wrong length or non-finite input.
        """
        k = self.kernels
        if k is None:
            return self.allocate_reference(tau_base, joint_angles, effectiveness, thrust)
        tau, q = self._checked(tau_base, joint_angles)
        k.tau[:], k.q[:] = tau, q
        if effectiveness is None:
            k.e[:], k.thrust[:] = 1.0, 0.0
        else:
            k.e[:] = effectiveness
            k.thrust[:] = 0.0 if thrust is None else thrust
        k.pre()
        return self._finish(effectiveness, thrust)

    def _checked(self, tau_base, joint_angles) -> Tuple[np.ndarray, np.ndarray]:
        tau = np.asarray(tau_base, dtype=float).reshape(-1)
        q = np.asarray(joint_angles, dtype=float).reshape(-1)
        if tau.size != 6 or not np.isfinite(tau).all():
            raise ValueError(f'allocator: tau_base must be 6 finite values, got {tau}')
        if q.size != self.n_joints or not np.isfinite(q).all():
            raise ValueError(f'allocator: joint_angles must be {self.n_joints} finite values')
        return tau, q

    def _finish(self, effectiveness=None, thrust=None) -> AllocationOutput:
        """The SVD and the post kernel on the pre kernel's result (see allocation_compiled.py)."""
        k = self.kernels
        if not k.svd():       # non-finite or no convergence: the reference raises as numpy
            return self.allocate_reference(k.tau.copy(), k.q.copy(), effectiveness, thrust)
        r, sat_clip, sat_qp = k.post()
        healthy = k.flags[4] == 1.0
        if self.method == 'pinv_rank' or (self.method == 'qp' and not sat_qp):
            saturated = sat_clip if self.method == 'pinv_rank' else False
            f, tau_ach, err = k.f.copy(), k.tau_achieved.copy(), k.error.copy()
        else:     # the 'pinv' method, or a saturating demand for the QP: numpy on the kernel's
            fmax = self.max_thrust
            if self.method == 'pinv':
                f = np.linalg.pinv(k.A) @ (self.W @ (k.tau - k.bias)) * self.wf_isqrt
                saturated = bool((np.abs(f) > fmax).any())
            else:
                saturated = True
                f = self._qp_kernel(r)
            f = _clip(f, fmax)
            if not healthy:
                f[k.e == 0.0] = 0.0
            tau_ach = k.T_eff @ f + k.bias
            err = k.tau - tau_ach
        e, nominal = None, r
        if not healthy:
            e = k.e.copy()
            s0 = np.linalg.svd(k.A0, compute_uv=False)
            nominal = int((s0 > self.rank_rel_tol * s0[0]).sum())
        return AllocationOutput(f=f, tau_achieved=tau_ach, error=err, saturated=saturated,
                                rank=r, unactuated=k.U[:, r:].copy(),
                                singular_values=k.s.copy(), effectiveness=e, nominal_rank=nominal)

    def _qp_kernel(self, r: int) -> np.ndarray:
        """:meth:`_qp` with the Hessian and linear term of the post kernel."""
        k = self.kernels
        x, _, exitflag, _ = daqp.solve(k.H, k.lin, self._no_rows, self._gmax, self._gmin,
                                       self._sense)
        if exitflag < 1 or not np.isfinite(x).all():
            x = np.clip(np.linalg.lstsq(k.s[:r, None] * k.Vt[:r], k.c[:r], rcond=None)[0],
                        -self._gmax, self._gmax)
        return np.asarray(x) * self.wf_isqrt

    def allocate_reference(self, tau_base: np.ndarray, joint_angles: np.ndarray,
                           effectiveness: Optional[np.ndarray] = None,
                           thrust: Optional[np.ndarray] = None) -> AllocationOutput:
        """:meth:`allocate` in numpy: the readable reference of the compiled kernels."""
        tau, q = self._checked(tau_base, joint_angles)
        T = self.configuration(q)
        e = None if effectiveness is None or (effectiveness == 1.0).all() else \
            np.asarray(effectiveness, dtype=float)
        bias = np.zeros(6)
        if e is not None:
            failed = e == 0.0
            if thrust is not None and failed.any():
                bias = T[:, failed] @ np.asarray(thrust, dtype=float)[failed]
            A = self.W @ (T * e) * self.wf_isqrt[None, :]
        else:
            A = self.W @ T * self.wf_isqrt[None, :]
        U, s, Vt = np.linalg.svd(A)               # U 6x6, s (min(6,m),), Vt m x m
        smax = s[0] if s.size and s[0] > 0.0 else 1.0
        r = int((s > self.rank_rel_tol * smax).sum())
        b = self.W @ (tau - bias)
        c = U[:, :r].T @ b                        # tau in the actuated subspace
        g_rank = Vt[:r].T @ (c / s[:r])           # truncated pseudo-inverse
        fmax = self.max_thrust
        if self.method == 'pinv':
            g = np.linalg.pinv(A) @ b             # numpy's rcond = 1e-15: the "usual" cut-off
            f = g * self.wf_isqrt
            saturated = bool((np.abs(f) > fmax).any())
            f = _clip(f, fmax)
        elif self.method == 'pinv_rank':
            f = g_rank * self.wf_isqrt
            saturated = bool((np.abs(f) > fmax).any())
            f = _clip(f, fmax)
        else:
            f = g_rank * self.wf_isqrt
            saturated = bool((np.abs(f) > fmax * (1.0 + 1e-12)).any())
            if saturated:
                f = self._qp(s[:r], Vt[:r], c, fmax)
        f = _clip(f, fmax)                        # daqp's primal tolerance is 1e-6 N
        nominal = r
        if e is not None:
            f[failed] = 0.0                       # exactly: not a round-off of the null space
            tau_ach = (T * e) @ f + bias
            s0 = np.linalg.svd(self.W @ T * self.wf_isqrt[None, :], compute_uv=False)
            nominal = int((s0 > self.rank_rel_tol * s0[0]).sum())
        else:
            tau_ach = T @ f
        return AllocationOutput(f=f, tau_achieved=tau_ach, error=tau - tau_ach,
                                saturated=saturated, rank=r, unactuated=U[:, r:].copy(),
                                singular_values=s, effectiveness=e, nominal_rank=nominal)

    def _qp(self, s_r: np.ndarray, Vt_r: np.ndarray, c: np.ndarray, fmax: float) -> np.ndarray:
        """``min ||diag(s_r) V_r^T g - c||^2 + eps ||g||^2``, ``|g_i| <= fmax sqrt(w_f,i)``."""
        B = s_r[:, None] * Vt_r                   # r x m
        H = 2.0 * (B.T @ B + self.eps * np.eye(self.m))
        lin = -2.0 * B.T @ c
        gmax = fmax / self.wf_isqrt
        x, _, exitflag, _ = daqp.solve(H, lin, np.zeros((0, self.m)), gmax, -gmax,
                                       np.zeros(self.m, dtype=np.int32))
        if exitflag < 1 or not np.isfinite(x).all():
            # Not expected for a box-constrained convex QP; fall back to the clipped solution.
            x = np.clip(np.linalg.lstsq(B, c, rcond=None)[0], -gmax, gmax)
        return np.asarray(x) * self.wf_isqrt

    def step(self, tau_base: Optional[np.ndarray], joint_angles: Optional[np.ndarray],
             health: Optional[tuple] = None) -> AllocationOutput:
        """Per-tick call of the node and the one-process run.

        ``None``, a wrong length or a NaN for an input reuses the last good value,
        so a tick always has an output (lockstep) and a glitch holds the last command; the
        output's ``held`` flag says so. Before the first good wrench the held value is zero.
        ``health``: ``(effectiveness (m,), produced thrust (m,))`` of this tick (the plant's
        ``thrusters/state``), used when ``use_thruster_health`` (a detected fault); ignored
        otherwise (an undetected fault: only the plant knows). Before the first good one:
        healthy thrusters.
        """
        k = self.kernels
        if k is None:
            return self._step_reference(tau_base, joint_angles, health)
        ok_tau, ok_q = _put(k.tau, tau_base), _put(k.q, joint_angles)
        ok_h = True
        n = 6 + self.n_joints
        if self.use_health and health is not None:
            ok_h = _put(k.e, health[0]) and _put(k.thrust, health[1])
        else:             # the last good health (healthy before the first; always if unused)
            k.x[n:] = self._good[n:]
        k.pre()
        held = not (ok_tau and ok_q and ok_h and k.flags[0] == 1.0)
        if held:          # restore the last good value of each invalid input, then re-run
            good, n6 = self._good, 6
            if not (ok_tau and k.flags[1] == 1.0):
                k.tau[:] = good[:n6]
            if not (ok_q and k.flags[2] == 1.0):
                k.q[:] = good[n6:n]
            if not (ok_h and k.flags[3] == 1.0):
                k.x[n:] = good[n:]
            k.pre()
        self._good[:] = k.x
        out = self._finish()
        out.held = held
        return out

    def _step_reference(self, tau_base, joint_angles, health=None) -> AllocationOutput:
        """:meth:`step` on :meth:`allocate_reference` (no compiled kernels)."""
        held = False
        tau = self._valid(tau_base, 6)
        q = self._valid(joint_angles, self.n_joints)
        if tau is None:
            held = True
        else:
            self._last_tau = tau
        if q is None:
            held = True
        else:
            self._last_q = q
        if self.use_health and health is not None:
            e, thrust = self._valid(health[0], self.m), self._valid(health[1], self.m)
            if e is None or thrust is None or np.abs(e).max() > 1.0:
                held = True
            else:
                self._last_health = (e, thrust)
        e, thrust = self._last_health if self.use_health and self._last_health else (None, None)
        out = self.allocate_reference(self._last_tau, self._last_q, e, thrust)
        out.held = held
        return out

    @staticmethod
    def _valid(x, n: int) -> Optional[np.ndarray]:
        if x is None:
            return None
        a = np.asarray(x, dtype=float).reshape(-1)
        return a.copy() if a.size == n and np.isfinite(a).all() else None


def _put(buf: np.ndarray, x) -> bool:
    """Write ``x`` into ``buf`` if it has ``buf``'s size (finiteness: the pre kernel's flags)."""
    if x is None:
        return False
    a = np.asarray(x, dtype=float)
    if a.size != buf.size:
        return False
    buf[:] = a if a.ndim == 1 else a.reshape(-1)
    return True


#: Base wrench components, as the directions are named in reports.
WRENCH_NAMES = ('Fx', 'Fy', 'Fz', 'Mx', 'My', 'Mz')


def direction_name(u: np.ndarray) -> str:
    """A wrench direction (unit 6-vector) in words: its components above 0.2, largest first,
    e.g. ``'Mx'`` or ``'0.83 Fy - 0.55 Mz'``."""
    idx = [i for i in np.argsort(-np.abs(u)) if abs(u[i]) > 0.2]
    if len(idx) == 1:
        return WRENCH_NAMES[idx[0]]
    sign = 1.0 if u[idx[0]] > 0 else -1.0          # a direction's sign is arbitrary
    return ' '.join(f'{"-" if sign * u[i] < 0 else ("+" if k else "")} {abs(u[i]):.2f} '
                    f'{WRENCH_NAMES[i]}'.strip() for k, i in enumerate(idx)).replace('  ', ' ')


def degraded_status(out: AllocationOutput, thruster_names: Sequence[str]
                    ) -> Tuple[int, str, List[Tuple[str, str]]]:
    """The allocator's ``/diagnostics`` status of a degraded allocation: ``(level, message,
    values)``; level 1 (WARN) while the faults leave every direction actuated, 2 (ERROR) when
    they took directions away (named in the message and in ``unactuated``)."""
    e = out.effectiveness if out.effectiveness is not None else np.ones(len(thruster_names))
    lost = out.rank < out.nominal_rank
    names = [direction_name(out.unactuated[:, j]) for j in range(out.unactuated.shape[1])]
    weak = [f'{n} {v:g}' for n, v in zip(thruster_names, e) if v != 1.0]
    msg = (f'degraded: {", ".join(weak)}; rank {out.rank} of {out.nominal_rank}'
           + (f', unactuated {"; ".join(names)}' if lost else ''))
    values = [('effectiveness', ' '.join(f'{v:g}' for v in e)), ('rank', str(out.rank)),
              ('nominal_rank', str(out.nominal_rank)),
              ('singular_values', ' '.join(f'{v:.4g}' for v in out.singular_values)),
              ('unactuated', '; '.join(names)), ('slack', f'{out.slack:.6g}'),
              ('error', ' '.join(f'{v:.6g}' for v in out.error))]
    return (2 if lost else 1), msg, values
