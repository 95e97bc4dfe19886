"""The control laws' interface and their registry (the ``gsta_controller`` node runs any of them).

A law is a class derived from :class:`Law`. It declares, as class attributes, everything the
rest of the project needs to know about it, the way a ros2_control controller declares its
interfaces:

* ``name`` and ``description`` (one line, listed by every ``--help``);
* ``reads``: the contract topics it reads besides the ones every law gets (``reference``,
  ``joint_reference``, ``joint_states``, ``allocation_error``): ``estimate`` (the base state,
  ``estimate/odom``) and/or ``hosmo`` (the observer state, ``estimate/hosmo``). The estimators
  a law accepts are the ones that publish what it reads (:func:`accepts`);
* ``default_estimator``;
* ``params_file``: its own ROS 2 parameter file (section ``/**/gsta_controller``), layered
  under the node's: the law's parameters are parameters of the controller node, named in
  their own file (``aiauv_control/config/laws/<name>.yaml`` for the shipped laws);
* ``gains``: shape -> gains file (relative to ``aiauv_control/config/``), where the law has
  gains of its own per shape (Table II for the GSTA laws);
* ``diagnostics_topic``: ``sliding_surface`` (the GSTA laws: sigma, z, u_gsta per state) or
  ``law_state`` (any other law: its named diagnostics as a JointState).

A law computes the base wrench once a tick (:meth:`Law.compute`) and tells the guard around it
(:class:`aiauv_control.controller.Controller`) what the guard needs: :meth:`Law.save` /
:meth:`Law.restore` (a tick that gives NaN changes nothing), :meth:`Law.idle` (the output of a
tick without a good input), :meth:`Law.reset`.

Registry: the shipped laws, then the entry-point group ``aiauv.laws`` of any installed package
(``name = package.module:Class``), as ros2_control finds a controller by its plugin name.
No rclpy here.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from importlib.metadata import entry_points
from pathlib import Path
from typing import Any, ClassVar, Dict, List, Mapping, Optional, Tuple, Type, Union

import numpy as np

from aiauv_description.ros.params import require
from aiauv_description.vehicle import VehicleSpec, package_config

from .gsta import Gsta
from .law_io import (
    BaseReference,
    ControlOutput,
    Estimate,
    GstaOutput,
    HosmoState,
    JointMeasurement,
    JointReference,
)

#: Entry-point group of the laws of other packages.
ENTRY_POINT_GROUP = 'aiauv.laws'
#: Topics every law gets (the controller node subscribes to them whatever the law).
COMMON_INPUTS = ('reference', 'joint_reference', 'joint_states', 'allocation_error')
#: Topics a law may read on top (:attr:`Law.reads`), each an estimator output.
STATE_INPUTS = ('estimate', 'hosmo')


class RegistryError(ValueError):
    """An unknown name, or a pair the registry refuses; the message names them."""


@dataclass
class LawInputs:
    """One tick's inputs of a law (None: the message was missing or rejected)."""

    estimate: Optional[Estimate]
    hosmo: Optional[HosmoState]
    reference: BaseReference
    joint_reference: JointReference
    joints: JointMeasurement
    #: previous tick's allocation error (6,) [N, N m]; None: unknown
    alloc_error: Optional[np.ndarray] = None


class Law:
    """Base of a control law (see the module docstring for the class attributes).

    Parameters
    ----------
    params : mapping
        The law's parameters (the keys of its ``params_file``), resolved and typed.
    spec : VehicleSpec
        The controller's vehicle model.
    control_period : float
        [s] the tick.
    """

    name: ClassVar[str] = ''
    description: ClassVar[str] = ''
    reads: ClassVar[Tuple[str, ...]] = ('estimate',)
    default_estimator: ClassVar[str] = 'ground_truth'
    #: (package, file under its config/) or an absolute path
    params_file: ClassVar[Union[Tuple[str, str], str]] = ''
    #: element types of keys whose file value cannot say it (params.node_specs ``kinds``)
    param_kinds: ClassVar[Mapping[str, str]] = {}
    gains: ClassVar[Mapping[str, str]] = {}
    diagnostics_topic: ClassVar[str] = 'law_state'
    #: the law needs joint velocities in joint_states (a message without is a bad input)
    needs_joint_velocity: ClassVar[bool] = False

    def __init__(self, params: Mapping[str, Any], spec: VehicleSpec, control_period: float):
        self.params = dict(params)
        self.spec = spec
        self.control_period = float(control_period)

    @classmethod
    def from_params(cls, params: Mapping[str, Any], spec: VehicleSpec,
                    control_period: float) -> 'Law':
        """The law from its parameters (what the controller calls; default: the constructor)."""
        return cls(params, spec, control_period)

    @classmethod
    def validate(cls, params: Mapping[str, Any], n_states: Optional[int] = None) -> None:
        """Ranges the parameter file cannot state; ParameterError naming the key."""

    def step(self, t: float, inputs: LawInputs) -> ControlOutput:
        """One tick: the base wrench and the law's diagnostics (advances its state)."""
        raise NotImplementedError

    def save(self) -> Any:
        """The law's state, for :meth:`restore` (default: none)."""
        return None

    def restore(self, state: Any) -> None:
        """Back to a state of :meth:`save`."""

    def reset(self) -> None:
        """Back to the initial state."""

    def idle(self, last: Optional[ControlOutput], flags: Tuple[str, ...]) -> ControlOutput:
        """The output of a tick without a good input: zero wrench, the last diagnostics."""
        diag = {} if last is None else {k: np.zeros_like(v) for k, v in last.diagnostics.items()}
        return ControlOutput(np.zeros(6), flags=flags, diagnostics=diag)

    def diagnostics_message(self, out: ControlOutput, state_names: List[str]
                            ) -> Tuple[List[str], List[float], List[float], List[float]]:
        """``(name, position, velocity, effort)`` of the JointState on ``diagnostics_topic``:
        here (``law_state``) each diagnostic's values, named ``<key>`` or ``<key>_<i>``."""
        names: List[str] = []
        values: List[float] = []
        for key, v in out.diagnostics.items():
            a = np.asarray(v, dtype=float).reshape(-1)
            names += [key] if a.size == 1 else [f'{key}_{i}' for i in range(a.size)]
            values += a.tolist()
        return names, values, [], []


class GstaLawBase(Law):
    """What the two GSTA laws of Sec. III share: the integrator ``z`` of Eq. (20) as their state,
    Table II gains per shape, ``control/sliding_surface`` as their diagnostics."""

    diagnostics_topic: ClassVar[str] = 'sliding_surface'
    gsta: Gsta

    @classmethod
    def validate(cls, params: Mapping[str, Any], n_states: Optional[int] = None) -> None:
        n = n_states
        gain = (lambda v: 0 < len(v) and len(v) in (1, n or len(v))
                and all(0.0 <= x < math.inf for x in v),
                f"must be 1 or {n or '6+(n-1)'} finite numbers >= 0")
        require(params, {'k1': gain, 'k2': gain, 'beta': gain, 'windup_threshold': (
            lambda v: 0.0 <= v < math.inf, 'must be >= 0 and finite')})

    def save(self) -> np.ndarray:
        return self.gsta.z.copy()

    def restore(self, state: np.ndarray) -> None:
        self.gsta.z = state

    def reset(self) -> None:
        self.gsta.reset()

    def idle(self, last: Optional[ControlOutput], flags: Tuple[str, ...]) -> ControlOutput:
        """Zero wrench; the last sigma, the current z, zero u_gsta."""
        nv = self.gsta.z.size
        sigma = last.diagnostics['sigma'].copy() if last is not None else np.zeros(nv)
        return GstaOutput(np.zeros(6), sigma, self.gsta.z.copy(), np.zeros(nv), flags)

    def diagnostics_message(self, out: ControlOutput, state_names: List[str]
                            ) -> Tuple[List[str], List[float], List[float], List[float]]:
        """``control/sliding_surface``: per state, position = sigma, velocity = z, effort =
        u_gsta."""
        d = out.diagnostics
        return state_names, d['sigma'], d['z'], d['u_gsta']


# --------------------------------------------------------------------------------------------
# the registry
# --------------------------------------------------------------------------------------------
def _builtin() -> Dict[str, Type[Law]]:
    from .law_a import GstaLaw
    from .law_b import GstaHosmoLaw
    return {c.name: c for c in (GstaLaw, GstaHosmoLaw)}


_REGISTRY: Dict[str, Type[Law]] = {}


def registry() -> Dict[str, Type[Law]]:
    """Law name -> class: the shipped laws, then those of the ``aiauv.laws`` entry points."""
    if not _REGISTRY:
        laws = _builtin()
        for ep in entry_points(group=ENTRY_POINT_GROUP):
            if ep.name in laws:
                raise RegistryError(f'entry point {ep.value!r} of group {ENTRY_POINT_GROUP}: '
                                    f'law {ep.name!r} exists already')
            cls = ep.load()
            if not (isinstance(cls, type) and issubclass(cls, Law)) or cls.name != ep.name:
                raise RegistryError(f'entry point {ep.name} = {ep.value}: not a Law subclass '
                                    f'named {ep.name!r}')
            laws[ep.name] = cls
        _REGISTRY.update(laws)
    return _REGISTRY


def law_names() -> Tuple[str, ...]:
    return tuple(registry())


def law_class(name: str) -> Type[Law]:
    """The registered law ``name`` (RegistryError naming the known ones)."""
    laws = registry()
    if name not in laws:
        raise RegistryError(f'unknown law {name!r}; one of {", ".join(laws)}')
    return laws[name]


def law_params_file(cls: Type[Law]) -> Path:
    """The law's own parameter file."""
    f = cls.params_file
    return Path(f) if isinstance(f, str) else package_config(*f)


def help_lines() -> str:
    """``name: description (estimators: ...)`` of every law, for ``--help``."""
    from aiauv_observers.estimators import estimator_names
    est = estimator_names()
    return '; '.join(f'{n}: {c.description} (estimators: '
                     f'{", ".join(e for e in est if accepts(n, e))}; default '
                     f'{c.default_estimator})' for n, c in registry().items())


def accepts(law: str, estimator: str) -> bool:
    """Does ``estimator`` publish every topic ``law`` reads?"""
    from aiauv_observers.estimators import estimator_class
    return set(law_class(law).reads) <= set(estimator_class(estimator).publishes)


def check_pair(law: str, estimator: str) -> None:
    """RegistryError naming both when ``estimator`` does not give what ``law`` reads."""
    from aiauv_observers.estimators import estimator_class
    cls, est = law_class(law), estimator_class(estimator)
    missing = [t for t in cls.reads if t not in est.publishes]
    if missing:
        ok = [e for e in _estimators() if accepts(law, e)]
        raise RegistryError(f'law {law!r} reads {", ".join(missing)}, which estimator '
                            f'{estimator!r} does not publish (estimators for {law!r}: '
                            f'{", ".join(ok)})')


def _estimators() -> Tuple[str, ...]:
    from aiauv_observers.estimators import estimator_names
    return estimator_names()

