"""The per-tick controller core around the two laws of Sec. III, and its parameters.

* :class:`Controller` — what the ``gsta_controller`` node and the one-process run call once per
  control tick: input validation (stale / missing inputs), hold-last-output on a short glitch,
  zero wrench past ``input_timeout``, anti-windup from the previous tick's allocation error;
  law A (:class:`~aiauv_control.law_a.GstaLaw`) or law B
  (:class:`~aiauv_control.law_b.GstaHosmoLaw`) inside.
* :func:`load_controller_params` — ``config/gsta_controller.yaml`` + a Table II gains file.

Only the 6 base components of ``tau`` leave the controller (``ControlOutput.tau_base``): the
joints are not torque-controlled by this law. They follow ``q_d`` through the vehicle's own
position servos (Sec. V-A, Sec. VI-A), so the joint rows of ``sigma`` / ``u_gsta`` are computed
and published for monitoring but never applied.

No rclpy here (pure core).
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple

import numpy as np
import yaml

from aiauv_description.model import build_model
from aiauv_description.rotations import EULER_SINGULAR_COS
from aiauv_description.vehicle import VehicleSpec, load_vehicle, package_config

from .law_a import GstaLaw
from .law_b import GstaHosmoLaw
from .law_io import (BaseReference, ControlOutput, Estimate, HosmoState, JointMeasurement,
                     JointReference)

LAWS = ('gsta', 'gsta_hosmo')


# --------------------------------------------------------------------------------------------
# Parameters (config/gsta_controller.yaml, section gsta_controller: ros__parameters:)
# --------------------------------------------------------------------------------------------
@dataclass
class ControllerParams:
    """Parameters of the controller core; YAML keys of ``gsta_controller.yaml`` (same names)."""

    law: str = 'gsta'
    k1: List[float] = field(default_factory=lambda: [1.0])
    k2: List[float] = field(default_factory=lambda: [0.0006])
    beta: List[float] = field(default_factory=lambda: [24.0])
    control_period: float = 0.01
    vehicle_file: str = ''
    antiwindup: bool = True
    windup_threshold: float = 0.01
    input_timeout: float = 0.5
    max_input_age: float = 0.05
    attitude_eta_min: float = 0.1
    euler_cos_min: float = EULER_SINGULAR_COS
    use_joint_torque: bool = True
    joint_model: str = 'rigid'


#: Keys of gsta_controller.yaml that only the node uses (accepted and ignored by the loader).
NODE_KEYS = ('mode', 'lockstep_timeout', 'use_sim_time')

_TYPES = {'law': str, 'k1': list, 'k2': list, 'beta': list, 'control_period': float,
          'vehicle_file': str, 'antiwindup': bool, 'windup_threshold': float,
          'input_timeout': float, 'max_input_age': float, 'attitude_eta_min': float,
          'euler_cos_min': float, 'use_joint_torque': bool, 'joint_model': str}


def _section(data: Any, node: str, path) -> Dict[str, Any]:
    """``<node>: ros__parameters:`` (or ``/**:``) of a ROS 2 parameter file; {} if absent."""
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ValueError(f'{path}: top level must be a mapping')
    out: Dict[str, Any] = {}
    for key in ('/**', node, '/' + node, '/**/' + node, '/aiauv/' + node):
        sec = data.get(key)
        if sec is None:
            continue
        if not isinstance(sec, dict) or not isinstance(sec.get('ros__parameters'), dict):
            raise ValueError(f'{path}: {key}: expected a ros__parameters mapping')
        out.update(sec['ros__parameters'])
    return out


def read_param_section(path, node: str) -> Dict[str, Any]:
    """The ``ros__parameters`` of ``node`` in a ROS 2 parameter file (``/**`` merged first)."""
    try:
        data = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f'{path}: cannot read: {exc}') from exc
    return _section(data, node, path)


def _coerce(key: str, value: Any, kind: type, where: str):
    if kind is bool:
        if not isinstance(value, bool):
            raise ValueError(f"{where}.{key}: expected true/false, got {value!r}")
        return value
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"{where}.{key}: expected a number, got {value!r}")
        if not np.isfinite(value):
            raise ValueError(f"{where}.{key}: not finite")
        return float(value)
    if kind is str:
        if not isinstance(value, str):
            raise ValueError(f"{where}.{key}: expected a string, got {value!r}")
        return value
    if kind is list:
        vals = value if isinstance(value, (list, tuple)) else [value]
        if not vals or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in vals):
            raise ValueError(f"{where}.{key}: expected a list of numbers, got {value!r}")
        arr = np.asarray(vals, dtype=float)
        if not np.isfinite(arr).all() or np.any(arr < 0):
            raise ValueError(f"{where}.{key}: values must be finite and >= 0, got {value!r}")
        return [float(v) for v in arr]
    raise AssertionError(kind)


def load_controller_params(path=None, overrides: Optional[Dict[str, Any]] = None,
                           gains_file=None) -> ControllerParams:
    """Controller parameters from ``gsta_controller.yaml`` (+ a Table II gains file + overrides).

    Parameters
    ----------
    path : path-like, optional
        Parameter file (default ``aiauv_control/config/gsta_controller.yaml``), section
        ``gsta_controller:`` (or ``/**:``) ``ros__parameters:``.
    overrides : dict, optional
        Values that win over the files (e.g. the node's declared parameters).
    gains_file : path-like, optional
        A ``config/gains/*.yaml`` file; its ``gsta_controller`` section is applied after ``path``.

    Raises
    ------
    ValueError
        Naming the key: unknown key, wrong type, bad law, bad gain length, non-positive period.
    """
    path = Path(path) if path else package_config('aiauv_control', 'gsta_controller.yaml')
    merged = dict(read_param_section(path, 'gsta_controller'))
    where = f'{path}: gsta_controller'
    if gains_file:
        merged.update(read_param_section(gains_file, 'gsta_controller'))
    merged.update(overrides or {})
    kw = {}
    for key, value in merged.items():
        if key in NODE_KEYS:
            continue
        if key not in _TYPES:
            raise ValueError(f"{where}.{key}: unknown parameter")
        kw[key] = _coerce(key, value, _TYPES[key], where)
    p = ControllerParams(**kw)
    if p.law not in LAWS:
        raise ValueError(f"{where}.law: expected one of {LAWS}, got {p.law!r}")
    for key in ('control_period', 'input_timeout', 'max_input_age', 'euler_cos_min',
                'attitude_eta_min'):
        if getattr(p, key) <= 0.0:
            raise ValueError(f"{where}.{key}: must be > 0, got {getattr(p, key)}")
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
        self.nv = self.spec.nv
        self.n_joints = self.spec.n_joints
        p = params
        if p.law == 'gsta':
            self.law = GstaLaw(self.n_joints, p.k1, p.k2, p.beta, p.control_period, p.antiwindup,
                               p.windup_threshold, p.attitude_eta_min)
        else:
            self.law = GstaHosmoLaw(build_model(self.spec), p.k1, p.k2, p.beta, p.control_period,
                                    p.antiwindup, p.windup_threshold, p.euler_cos_min,
                                    p.use_joint_torque, p.joint_model)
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
        if not items:
            return True
        try:
            arrs = [np.asarray(a, dtype=float).reshape(-1) for a, _ in items]
        except (TypeError, ValueError):
            return False
        if any(a.size != n for a, (_, n) in zip(arrs, items)):
            return False
        return bool(np.isfinite(np.concatenate(arrs)).all())

    def _check(self, t: float, estimate, ref, jref, joints, hosmo) -> List[str]:
        """Names of the inputs that are missing, stale or of the wrong size."""
        nj, nv = self.n_joints, self.nv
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
        except ValueError as exc:
            bad.append(str(exc))
        return bad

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
            if alloc_error.size != 6 or not np.isfinite(alloc_error).all():
                alloc_error = None
        problems = self._check(t, estimate, reference, joint_reference, joints, hosmo)
        out: Optional[ControlOutput] = None
        if not problems:
            state = hosmo if self.needs_hosmo else estimate
            z_before = self.law.gsta.z.copy()
            out = self.law.compute(t, state, reference, joint_reference, joints, alloc_error)
            if not all(np.isfinite(a).all() for a in (out.tau_base, out.sigma, out.u_gsta)):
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
