"""The per-tick controller core around the two laws of Sec. III, and its parameters.

* :class:`Controller` — what the ``gsta_controller`` node and the one-process run call once per
  control tick: input validation (stale / missing inputs), hold-last-output on a short glitch,
  zero wrench past ``input_timeout``, anti-windup from the previous tick's allocation error;
  law A (:class:`~aiauv_control.law_a.GstaLaw`) or law B
  (:class:`~aiauv_control.law_b.GstaHosmoLaw`) inside.
* :func:`load_controller_params` — ``config/gsta_controller.yaml`` + a Table II gains file,
  through the one parameter layer (:mod:`aiauv_description.ros.params`).

Only the 6 base components of ``tau`` leave the controller (``ControlOutput.tau_base``): the
joints are not torque-controlled by this law. They follow ``q_d`` through the vehicle's own
position servos (Sec. V-A, Sec. VI-A), so the joint rows of ``sigma`` / ``u_gsta`` are computed
and published for monitoring but never applied.

No rclpy here (pure core).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple, Union

import numpy as np

from aiauv_description.model import build_model
from aiauv_description.ros.params import NAMESPACE, build, load, require
from aiauv_description.vehicle import VehicleSpec, load_vehicle, package_config

from .law_a import GstaLaw
from .law_b import JOINT_MODELS, GstaHosmoLaw
from .law_io import (
    BaseReference,
    ControlOutput,
    Estimate,
    HosmoState,
    JointMeasurement,
    JointReference,
)

LAWS = ('gsta', 'gsta_hosmo')

#: Types of ``config/gsta_controller.yaml`` keys that the file's value cannot say: a GSTA gain is
#: one number for all 6+(n-1) states or one per state; a gains file may write ``k1: 1.0``.
PARAM_KINDS = {'k1': 'double_or_array', 'k2': 'double_or_array', 'beta': 'double_or_array'}


# --------------------------------------------------------------------------------------------
# Parameters (config/gsta_controller.yaml, section /**/gsta_controller)
# --------------------------------------------------------------------------------------------
@dataclass
class ControllerParams:
    """The core's keys of ``config/gsta_controller.yaml`` (values, units and reasons are there)."""

    law: str                     # LAWS
    k1: List[float]              # Eq. (20); 1 value or 6+(n-1)
    k2: List[float]              # Eq. (20); 1 value or 6+(n-1)
    beta: List[float]            # Eq. (21); 1 value or 6+(n-1)
    control_period: float        # [s] h
    vehicle_file: str            # '' = eelume.yaml
    antiwindup: bool
    windup_threshold: float      # [N, N m]
    input_timeout: float         # [s] tick time
    max_input_age: float         # [s]
    attitude_eta_min: float      # [-] law A
    euler_cos_min: float         # [-] law B
    use_joint_torque: bool       # law B
    joint_model: str             # JOINT_MODELS, law B
    compiled_kernels: bool       # law B: law_b_compiled.py instead of the numpy references

    def validate(self, n_states: Optional[int] = None) -> None:
        """Ranges the file cannot state (gain lengths against ``n_states = 6+(n-1)`` once the
        vehicle is known); ParameterError naming the key."""
        n = n_states
        gain = (lambda v: 0 < len(v) and len(v) in (1, n or len(v))
                and all(0.0 <= x < math.inf for x in v),
                f"must be 1 or {n or '6+(n-1)'} finite numbers >= 0")
        positive = (lambda v: 0.0 < v < math.inf, 'must be > 0 and finite')
        require(vars(self), {
            'law': (lambda v: v in LAWS, f'is not one of {LAWS}'),
            'k1': gain, 'k2': gain, 'beta': gain,
            'control_period': positive, 'input_timeout': positive, 'max_input_age': positive,
            'windup_threshold': (lambda v: 0.0 <= v < math.inf, 'must be >= 0 and finite'),
            'attitude_eta_min': (lambda v: 0.0 < v < 1.0, 'must be in (0, 1)'),
            'euler_cos_min': (lambda v: 0.0 < v < 1.0, 'must be in (0, 1)'),
            'joint_model': (lambda v: v in JOINT_MODELS, f'is not one of {JOINT_MODELS}'),
        })


def default_controller_file() -> Path:
    """``aiauv_control/config/gsta_controller.yaml``."""
    return package_config('aiauv_control', 'gsta_controller.yaml')


def load_controller_params(path: Union[str, Path, None] = None,
                           overrides: Optional[Dict[str, Any]] = None,
                           gains_file: Union[str, Path, None] = None) -> ControllerParams:
    """Controller parameters: ``gsta_controller.yaml``, then a Table II gains file, then
    ``overrides`` (any key of the node's file; the node's own keys are checked and left to the
    node). Gain lengths are checked against the vehicle by :class:`Controller`.

    Raises
    ------
    ParameterError
        Unknown key, wrong type or out of range; the message names the key (and the file).
    """
    values = load(path or default_controller_file(), f'{NAMESPACE}/gsta_controller', overrides,
                  files=[gains_file] if gains_file else (), kinds=PARAM_KINDS)
    p = build(ControllerParams, values)
    p.validate()
    return p


# --------------------------------------------------------------------------------------------
# The per-tick controller core
# --------------------------------------------------------------------------------------------
@dataclass
class ControllerStep:
    """Result of :meth:`Controller.step`.

    ``status``: ``'ok'`` (fresh output), ``'held'`` (an input was missing/stale: last good
    output repeated), ``'timeout'`` (no good input for longer than ``input_timeout``: zero
    wrench), ``'no_data'`` (no good tick yet: zero wrench). ``problems`` names the bad inputs.
    """

    t: float
    output: ControlOutput
    status: str
    problems: Tuple[str, ...] = ()
    timeout_started: bool = False   # True on the first tick of a timeout (log an error once)


def _finite(a: np.ndarray) -> bool:
    """``np.isfinite(a).all()`` of a float array (a sum of Python floats first)."""
    x = a.ravel().tolist()
    return math.isfinite(sum(x)) or all(map(math.isfinite, x))


def _vec(a, n: int, what: str) -> np.ndarray:
    a = np.asarray(a, dtype=float).reshape(-1)
    if a.size != n:
        raise ValueError(f'{what}: expected {n} values, got {a.size}')
    if not np.isfinite(a).all():
        raise ValueError(f'{what}: NaN or inf')
    return a


class Controller:
    """The ``gsta_controller`` core: one :meth:`step` per control tick.

    Parameters
    ----------
    params : ControllerParams
    spec : VehicleSpec, optional
        The controller's model of the vehicle (default: ``params.vehicle_file`` or Eelume).
    """

    def __init__(self, params: ControllerParams, spec: Optional[VehicleSpec] = None):
        self.params = params
        self.spec = spec or load_vehicle(params.vehicle_file or None)
        params.validate(self.spec.nv)
        self.nv = self.spec.nv
        self.n_joints = self.spec.n_joints
        p = params
        if p.law == 'gsta':
            self.law = GstaLaw(self.n_joints, p.k1, p.k2, p.beta, p.control_period, p.antiwindup,
                               p.windup_threshold, p.attitude_eta_min)
        else:
            self.law = GstaHosmoLaw(build_model(self.spec), p.k1, p.k2, p.beta, p.control_period,
                                    p.antiwindup, p.windup_threshold, p.euler_cos_min,
                                    p.use_joint_torque, p.joint_model, p.compiled_kernels)
        self._last_good: Optional[ControlOutput] = None
        self._t_last_good: Optional[float] = None
        self._t_first: Optional[float] = None
        self._t_prev: Optional[float] = None
        self._in_timeout = False

    @property
    def needs_hosmo(self) -> bool:
        return self.params.law == 'gsta_hosmo'

    def _zero(self, flags) -> ControlOutput:
        last = self._last_good
        nv = self.nv
        return ControlOutput(np.zeros(6), last.sigma.copy() if last else np.zeros(nv),
                             self.law.gsta.z.copy(), np.zeros(nv), tuple(flags))

    def _arrays_ok(self, estimate, ref, jref, joints, hosmo) -> bool:
        """True if every array input :meth:`_check` validates has its size and is finite
        (the common case: one finiteness test on all of them; else :meth:`_check` runs the
        checks one by one to name the first bad input)."""
        items = self._array_items(estimate, ref, jref, joints, hosmo)
        if not items:
            return True
        vals: List[float] = []
        for a, n in items:
            if type(a) is np.ndarray and a.shape == (n,):    # the common case, no conversion
                vals += a.tolist()
                continue
            try:
                a = np.asarray(a, dtype=float).reshape(-1)
            except (TypeError, ValueError):
                return False
            if a.size != n:
                return False
            vals += a.tolist()
        # one sum of Python floats (cheaper than numpy here); an overflowing sum is checked
        # value by value
        return math.isfinite(sum(vals)) or all(map(math.isfinite, vals))

    def _array_items(self, estimate, ref, jref, joints, hosmo) -> List[Tuple[Any, int]]:
        """``(array, expected size)`` of every array input :meth:`_check` validates."""
        nj, nv = self.n_joints, self.nv
        items = []
        if jref is not None:
            items += [(jref.q_d, nj), (jref.q_d_dot, nj), (jref.q_d_ddot, nj)]
        if joints is not None:
            items.append((joints.q, nj))
            if joints.q_dot is not None:
                items.append((joints.q_dot, nj))
            if joints.tau is not None:
                items.append((joints.tau, nj))
        if self.needs_hosmo and hosmo is not None:
            items += [(hosmo.x1_hat, nv), (hosmo.x2_hat, nv), (hosmo.x3_hat, nv),
                      (hosmo.z1, nv), (hosmo.z2, nv)]
        if ref is not None:
            items += [(ref.position, 3), (ref.zeta_d, 6), (ref.zeta_d_dot, 6)]
        if not self.needs_hosmo and estimate is not None:
            items += [(estimate.position, 3), (estimate.v_body, 3), (estimate.w_body, 3)]
        return items

    def _check(self, t: float, estimate, ref, jref, joints, hosmo) -> List[str]:
        """Names of the inputs that are missing, stale or of the wrong size."""
        age = self.params.max_input_age
        bad: List[str] = []
        stamped = [('reference', ref), ('joint_reference', jref)]
        stamped.append(('hosmo', hosmo) if self.needs_hosmo else ('estimate', estimate))
        for name, item in stamped:
            if item is None:
                bad.append(f'{name}: missing or invalid')
            elif t - item.t > age + 1e-9:
                bad.append(f'{name}: stale ({t - item.t:.3f} s old)')
        if joints is None:
            bad.append('joint_states: missing or invalid')
        if self._arrays_ok(estimate, ref, jref, joints, hosmo):
            if joints is not None and joints.q_dot is None and not self.needs_hosmo:
                bad.append('joint_states: no velocity')
            return bad
        try:
            self._check_joint_arrays(jref, joints, bad)
            self._check_state_arrays(estimate, ref, hosmo)
        except ValueError as exc:
            bad.append(str(exc))
        return bad

    def _check_joint_arrays(self, jref, joints, bad: List[str]) -> None:
        """The joint reference's and the joint states' arrays, one by one (ValueError naming
        the first bad one); a missing velocity is appended to ``bad``."""
        nj = self.n_joints
        if jref is not None:
            for a in (jref.q_d, jref.q_d_dot, jref.q_d_ddot):
                _vec(a, nj, 'joint_reference')
        if joints is not None:
            _vec(joints.q, nj, 'joint_states.position')
            if joints.q_dot is not None:
                _vec(joints.q_dot, nj, 'joint_states.velocity')
            elif not self.needs_hosmo:
                bad.append('joint_states: no velocity')
            if joints.tau is not None:
                _vec(joints.tau, nj, 'joint_states.effort')

    def _check_state_arrays(self, estimate, ref, hosmo) -> None:
        """The HOSMO's (or the estimate's) and the reference's arrays, one by one (ValueError
        naming the first bad one)."""
        nv = self.nv
        if self.needs_hosmo and hosmo is not None:
            for a in (hosmo.x1_hat, hosmo.x2_hat, hosmo.x3_hat, hosmo.z1, hosmo.z2):
                _vec(a, nv, 'hosmo')
        if ref is not None:
            _vec(ref.position, 3, 'reference.position')
            _vec(ref.zeta_d, 6, 'reference.zeta_d')
            _vec(ref.zeta_d_dot, 6, 'reference.zeta_d_dot')
        if not self.needs_hosmo and estimate is not None:
            _vec(estimate.position, 3, 'estimate.position')
            _vec(estimate.v_body, 3, 'estimate.v_body')
            _vec(estimate.w_body, 3, 'estimate.w_body')

    def step(self, t: Optional[float], estimate: Optional[Estimate],
             reference: Optional[BaseReference], joint_reference: Optional[JointReference],
             joints: Optional[JointMeasurement], hosmo: Optional[HosmoState] = None,
             alloc_error: Optional[np.ndarray] = None) -> ControllerStep:
        """One control tick.

        Parameters
        ----------
        t : float or None
            Tick time [s] (the plant's joint_states stamp); None (its message was invalid):
            the previous tick time plus ``control_period``.
        estimate, reference, joint_reference, joints, hosmo
            This tick's inputs; None where the message was rejected (InvalidMessage). ``hosmo``
            is used (and required) by law ``gsta_hosmo`` only, ``estimate`` by law ``gsta``.
        alloc_error : (6,) ndarray, optional
            Previous tick's allocation error (anti-windup); None or non-finite = unknown.

        Returns
        -------
        ControllerStep
            Never contains NaN or inf.
        """
        if t is None:
            t = (self._t_prev + self.params.control_period) if self._t_prev is not None else 0.0
        t = float(t)
        self._t_prev = t
        if self._t_first is None:
            self._t_first = t
        if alloc_error is not None:
            alloc_error = np.asarray(alloc_error, dtype=float).reshape(-1)
            if alloc_error.size != 6 or not _finite(alloc_error):
                alloc_error = None
        problems = self._check(t, estimate, reference, joint_reference, joints, hosmo)
        out: Optional[ControlOutput] = None
        if not problems:
            state = hosmo if self.needs_hosmo else estimate
            z_before = self.law.gsta.z.copy()
            out = self.law.compute(t, state, reference, joint_reference, joints, alloc_error)
            if not all(_finite(a) for a in (out.tau_base, out.sigma, out.u_gsta)):
                self.law.gsta.z = z_before                     # a non-finite tick changes nothing
                problems = ['non_finite: the law produced NaN/inf']
                out = None
        if out is not None:
            self._last_good, self._t_last_good = out, t
            self._in_timeout = False
            return ControllerStep(t, out, 'ok', ())
        t_ref = self._t_last_good if self._t_last_good is not None else self._t_first
        if t - t_ref > self.params.input_timeout + 1e-9:
            started = not self._in_timeout
            self._in_timeout = True
            return ControllerStep(t, self._zero(('timeout',)), 'timeout', tuple(problems),
                                  started)
        if self._last_good is None:
            return ControllerStep(t, self._zero(('no_data',)), 'no_data', tuple(problems))
        held = replace(self._last_good, flags=('held',))
        return ControllerStep(t, held, 'held', tuple(problems))
