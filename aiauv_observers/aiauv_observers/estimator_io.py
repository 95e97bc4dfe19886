"""What an estimator and its users exchange each tick, and the estimator interface
(:class:`Estimator`; the registry is :mod:`aiauv_observers.estimators`). No rclpy here."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, Dict, List, Mapping, Optional, Tuple, Type, Union

import numpy as np

from aiauv_description.model import AiauvModel
from aiauv_description.ros.params import NAMESPACE, load
from aiauv_description.vehicle import package_config


@dataclass
class EstimatorInputs:
    """One tick's inputs (None: missing, rejected or not read)."""

    #: ``ground_truth/odom`` parsed: (stamp, position, quat_xyzw, v_body, w_body)
    ground_truth: Optional[tuple] = None
    #: ``mocap/pose`` parsed: (stamp, position, quat_xyzw); None: no data
    pose: Optional[Tuple[float, np.ndarray, np.ndarray]] = None
    #: ``joint_states`` parsed: {'position', 'velocity', 'effort'} (values may be None)
    joints: Optional[Dict[str, Any]] = None
    #: ``control/wrench`` of tick k-1 (6,) [N, N m]
    wrench_prev: Optional[np.ndarray] = None
    #: law B's ``w_q`` of tick k-1 (Eq. 34), one-process runs only (no topic carries it)
    joint_accel_prev: Optional[np.ndarray] = None


@dataclass
class EstimatorOutput:
    """One tick's estimate: ``estimate/odom`` and, for an estimator with a state topic, its
    points (``None``: before the first estimate, published without points). An estimator may
    return a subclass with its own fields (its :meth:`Estimator.count` reads them)."""

    has_estimate: bool
    position: np.ndarray               # (3,) [m] world
    quat_xyzw: np.ndarray              # (4,)
    v_body: np.ndarray                 # (3,) [m/s] base_link
    w_body: np.ndarray                 # (3,) [rad/s] base_link
    P_pose: Optional[np.ndarray] = None    # (6, 6) nav_msgs order; None: no covariance
    P_twist: Optional[np.ndarray] = None   # (6, 6)
    state: Optional[List[tuple]] = None    # the state topic's points

    def arrays(self) -> Tuple[np.ndarray, ...]:
        """Every array of the estimate (the node publishes only a finite one)."""
        covariances = [a for a in (self.P_pose, self.P_twist) if a is not None]
        points = [a for point in self.state or () for a in point]
        return (self.position, self.quat_xyzw, self.v_body, self.w_body, *covariances, *points)


class Estimator:
    """Base of an estimator of the registry (see the module docstring).

    Parameters
    ----------
    params : mapping
        Its node's parameters (the keys of ``params_file``), resolved and typed.
    model : AiauvModel or None
        The estimator's model of the vehicle (None where ``uses_model`` is False).
    """

    name: ClassVar[str] = ''
    description: ClassVar[str] = ''
    reads: ClassVar[Tuple[str, ...]] = ()
    publishes: ClassVar[Tuple[str, ...]] = ('estimate',)
    node: ClassVar[str] = ''
    node_class: ClassVar[str] = ''
    params_file: ClassVar[Union[Tuple[str, str], str]] = ''
    param_kinds: ClassVar[Mapping[str, str]] = {}
    #: its node's diagnostics counters (:mod:`aiauv_observers.estimator_node`), in order
    node_counters: ClassVar[Tuple[str, ...]] = ()
    #: needs the vehicle model (a node without it passes ``model=None``)
    uses_model: ClassVar[bool] = True

    def __init__(self, params: Mapping[str, Any], model: Optional[AiauvModel]):
        self.params = dict(params)
        self.model = model

    @classmethod
    def from_params(cls, params: Mapping[str, Any], model: Optional[AiauvModel]
                    ) -> 'Estimator':
        return cls(params, model)

    def step(self, t_k: float, inputs: EstimatorInputs) -> EstimatorOutput:
        """One control tick."""
        raise NotImplementedError

    def count(self, out: EstimatorOutput) -> Dict[str, int]:
        """What its node adds to its own counters for this tick's ``out``."""
        return {}

    def counters(self) -> Optional[Dict[str, int]]:
        """Counters its node publishes that a one-process run reports too (None: none)."""
        return None


def no_estimate(cls: Type[EstimatorOutput] = EstimatorOutput, **fields) -> EstimatorOutput:
    """The output before the first estimate (the "no data" Odometry): a ``cls`` (an
    :class:`EstimatorOutput` or an estimator's subclass of it) with zero pose and twist and
    the other ``fields``."""
    zero3 = np.zeros(3)
    return cls(False, zero3, np.array([0.0, 0.0, 0.0, 1.0]), zero3.copy(), zero3.copy(),
               **fields)


def fresh_pose(measurement: Optional[Tuple[float, np.ndarray, np.ndarray]],
               last_stamp: Optional[float]) -> Optional[Tuple[float, np.ndarray, np.ndarray]]:
    """``(stamp, position, quat_xyzw)`` of a new mocap pose (as float arrays; the quaternion
    not normalised); None for none, a wrong size, a non-finite value, a quaternion of norm
    <= 0.5 or a stamp not newer than ``last_stamp``."""
    if measurement is None:
        return None
    stamp, pos, quat = measurement
    pos = np.asarray(pos, dtype=float).reshape(-1)
    quat = np.asarray(quat, dtype=float).reshape(-1)
    fresh = (pos.size == 3 and quat.size == 4 and np.isfinite(pos).all()
             and np.isfinite(quat).all() and np.linalg.norm(quat) > 0.5 and np.isfinite(stamp)
             and (last_stamp is None or stamp > last_stamp))
    return (float(stamp), pos, quat) if fresh else None


def params_file(cls: Type[Estimator]) -> Path:
    f = cls.params_file
    return Path(f) if isinstance(f, str) else package_config(*f)


def load_params(cls: Type[Estimator], overrides: Optional[Mapping[str, Any]] = None
                ) -> Dict[str, Any]:
    """The estimator node's parameters: its file, then ``overrides`` (ParameterError naming
    the key)."""
    return load(params_file(cls), f'{NAMESPACE}/{cls.node}', overrides, kinds=cls.param_kinds)
