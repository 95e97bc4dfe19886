"""The control laws' interface and their registry (the ``gsta_controller`` node runs any of them).

A law is a class derived from :class:`Law`. It declares, as class attributes, everything the
rest of the project needs to know about it, the way a ros2_control controller declares its
interfaces:

* ``name`` and ``description`` (one line, listed by every ``--help``);
* ``reads``: the contract topics it reads besides the ones every law gets (``reference``,
  ``joint_reference``, ``joint_states``, ``allocation_error``): ``estimate`` (the base state,
  ``estimate/odom``) and/or an observer's state (``hosmo``: ``estimate/hosmo``;
  ``hosmo_quaternion``: ``estimate/hosmo_quaternion``, the same layout). The estimators
  a law accepts are the ones that publish what it reads (:func:`accepts`);
* ``default_estimator``;
* ``params_file``: its own ROS 2 parameter file (section ``/**/gsta_controller``), layered
  under the node's: the law's parameters are parameters of the controller node, named in
  their own file (``aiauv_control/config/laws/<name>.yaml`` for the shipped laws);
* ``gains``: shape -> gains file (relative to ``aiauv_control/config/``), where the law has
  gains of its own per shape (Table II for the GSTA laws);
* ``diagnostics_topic``: ``sliding_surface`` (the GSTA laws: sigma, z, u_gsta per state) or
  ``law_state`` (any other law: its named diagnostics as a JointState).

A law computes the base wrench once a tick (:meth:`Law.step`) and tells the guard around it
(:class:`aiauv_control.controller.Controller`) what the guard needs: :meth:`Law.save` /
:meth:`Law.restore` (a tick that gives NaN changes nothing), :meth:`Law.idle` (the output of a
tick without a good input), :meth:`Law.reset`.

Registry: the shipped laws, then the entry-point group ``aiauv.laws`` of any installed package
(``name = package.module:Class``), as ros2_control finds a controller by its plugin name.
No rclpy here.
"""
from __future__ import annotations

from pathlib import Path
from typing import Dict, Tuple, Type

from aiauv_description.plugins import RegistryError, load_registry
from aiauv_description.vehicle import package_config
from aiauv_observers.estimators import estimator_class, estimator_names

from .law_a import GstaLaw
from .law_b import GstaHosmoLaw
from .law_hosmo_quaternion import GstaHosmoQuaternionLaw
from .law_io import COMMON_INPUTS, ControlOutput, GstaLawBase, Law, LawInputs
from .law_ismc import IsmcLaw
from .law_pd import PdLaw
from .law_sta import AdaptiveStaLaw, StaLaw

#: What a law's package needs (``from aiauv_control.laws import Law``).
__all__ = ['COMMON_INPUTS', 'ControlOutput', 'GstaLawBase', 'Law', 'LawInputs', 'RegistryError',
           'registry', 'law_names', 'law_class', 'law_params_file', 'help_lines', 'accepts',
           'check_pair']

#: Entry-point group of the laws of other packages.
ENTRY_POINT_GROUP = 'aiauv.laws'



# --------------------------------------------------------------------------------------------
# the registry
# --------------------------------------------------------------------------------------------
_REGISTRY: Dict[str, Type[Law]] = {}


def registry() -> Dict[str, Type[Law]]:
    """Law name -> class: the shipped laws, then those of the ``aiauv.laws`` entry points."""
    if not _REGISTRY:
        shipped = (GstaLaw, GstaHosmoLaw, GstaHosmoQuaternionLaw, PdLaw, StaLaw,
                   AdaptiveStaLaw, IsmcLaw)
        _REGISTRY.update(load_registry(ENTRY_POINT_GROUP, shipped, Law, 'law'))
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
    return (Path(cls.params_file) if isinstance(cls.params_file, str)
            else package_config(*cls.params_file))


def help_lines() -> str:
    """``name: description (estimators: ...)`` of every law, for ``--help``."""
    est = estimator_names()
    return '; '.join(f'{n}: {c.description} (estimators: '
                     f'{", ".join(e for e in est if accepts(n, e))}; default '
                     f'{c.default_estimator})' for n, c in registry().items())


def accepts(law: str, estimator: str) -> bool:
    """Does ``estimator`` publish every topic ``law`` reads?"""
    return set(law_class(law).reads) <= set(estimator_class(estimator).publishes)


def check_pair(law: str, estimator: str) -> None:
    """RegistryError naming both when ``estimator`` does not give what ``law`` reads."""
    cls, est = law_class(law), estimator_class(estimator)
    missing = [t for t in cls.reads if t not in est.publishes]
    if missing:
        ok = [e for e in estimator_names() if accepts(law, e)]
        raise RegistryError(f'law {law!r} reads {", ".join(missing)}, which estimator '
                            f'{estimator!r} does not publish (estimators for {law!r}: '
                            f'{", ".join(ok)})')

