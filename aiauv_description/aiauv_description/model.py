"""Pinocchio model of the vehicle (free-flyer base + revolute joints) and M(q) with added mass.

Pinocchio conventions used throughout (Pinocchio's examples): configuration
``q_pin = [x, y, z, qx, qy, qz, qw, q_1 .. q_{n-1}]`` (base position in ``world``, base
orientation), velocity ``v_pin = zeta = [v_body, w_body, q_dot]`` (LOCAL frame of the base,
the paper's zeta of Eq. (3)); spatial vectors are ``[linear; angular]``.
"""
from __future__ import annotations

import functools
import threading
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional, Tuple

import numpy as np
import pinocchio as pin

from .model_compiled import compiled_mass, geometry_digest
from .rotations import skew
from .vehicle import VehicleSpec, load_vehicle

_JOINT_MODELS = {'x': pin.JointModelRX, 'y': pin.JointModelRY, 'z': pin.JointModelRZ}


def centre_transform(r: np.ndarray) -> np.ndarray:
    """6x6 motion transform ``X`` with ``nu_c = X nu``: twist at a frame origin → at point ``r``.

    ``v_c = v + w x r = v - S(r) w``; a 6x6 inertia given at ``r`` (frame axes) is ``X^T I_c X``
    at the origin.
    """
    X = np.eye(6)
    X[0:3, 3:6] = -skew(r)
    return X


@dataclass
class AiauvModel:
    """Pinocchio model + per-link data the dynamics needs.

    Attributes
    ----------
    spec : VehicleSpec
    model : pinocchio.Model
        Joint 1 is the free flyer (link 1 = ``base_link``); joint k+1 is ``joint_k``.
    link_joint_ids : list of int
        Pinocchio joint id whose body is link i (0-based i).
    added_mass_local : list of (6, 6) ndarray
        Added mass of link i expressed in its link frame (the joint frame), ``X^T M_A X``.
    thruster_frame_ids : list of int
        Operational frames ``thruster_j``, x axis along the thrust.
    """

    spec: VehicleSpec
    model: pin.Model
    link_joint_ids: List[int]
    link_frame_ids: List[int]
    thruster_frame_ids: List[int]
    added_mass_local: List[np.ndarray]
    #: the compiled M(q) (model_compiled.py), built on first use; False: none (no C compiler)
    _mass_fast: Any = field(default=None, init=False, repr=False, compare=False)
    #: digest of what M(q) depends on (model_compiled.geometry_digest), the cache's key
    _geometry: Optional[str] = field(default=None, init=False, repr=False, compare=False)

    @property
    def nq(self) -> int:
        return self.model.nq

    @property
    def nv(self) -> int:
        return self.model.nv

    def neutral(self, joint_angles: Optional[np.ndarray] = None,
                position=(0.0, 0.0, -1.0), quat=(0.0, 0.0, 0.0, 1.0)) -> np.ndarray:
        """A Pinocchio configuration with the base at ``position`` [m], ``quat`` (x,y,z,w)."""
        q = np.zeros(self.model.nq)
        q[0:3] = position
        q[3:7] = quat
        if joint_angles is not None:
            q[7:] = joint_angles
        return q

    def mass_matrix(self, q_pin: np.ndarray, data: Optional[pin.Data] = None) -> np.ndarray:
        """``M(q)`` of Eq. (1): rigid-body CRBA plus ``sum_i J_i^T M_A,i J_i`` (added mass).

        ``J_i`` is the LOCAL Jacobian of link i's frame; the result does not depend on the
        base pose (body-frame velocities), only on the joint angles. Fully submerged links.
        """
        data = data or self.model.createData()
        # crba fills only the upper triangle; "+ 0.0" copies (and turns -0.0 into 0.0, as
        # np.triu(M) + np.triu(M, 1).T did: the same numbers bit for bit, 4x cheaper)
        M = pin.crba(self.model, data, q_pin) + 0.0
        lower = _lower_indices(M.shape[0])
        M[lower] = M.T[lower]
        pin.computeJointJacobians(self.model, data, q_pin)
        for jid, MA in zip(self.link_joint_ids, self.added_mass_local):
            J = pin.getJointJacobian(self.model, data, jid, pin.ReferenceFrame.LOCAL)
            M += J.T @ MA @ J
        return M

    def mass_matrix_q(self, joint_angles: np.ndarray, data: Optional[pin.Data] = None,
                      compiled: bool = False) -> np.ndarray:
        """``M(q)`` from the joint angles only (base at the origin, identity attitude); a new
        array.

        Default: :meth:`mass_matrix` (Pinocchio), remembered for the last few ``q`` of any
        model of the same geometry, so the HOSMO's input term at tick k+1 reuses law B's
        ``M(q_hat)`` of tick k (the same bytes of ``x1_hat``): the same numbers, once a tick.
        ``compiled=True``: the compiled CRBA of :mod:`.model_compiled` (a few µs; equal to the
        reference to ~1e-15, tested to 1e-10; the reference without a C compiler).
        """
        q = np.asarray(joint_angles, dtype=float)
        if compiled:
            if self._mass_fast is None:
                self._mass_fast = compiled_mass(self) or False
            if self._mass_fast:
                return self._mass_fast(q)
        if self._geometry is None:
            self._geometry = geometry_digest(self)
        key = (self._geometry, q.tobytes())
        M = _MASS_CACHE.get(key)
        if M is None:
            M = self.mass_matrix(self.neutral(q, position=(0.0, 0.0, 0.0)), data)
            with _MASS_LOCK:
                if len(_MASS_CACHE) >= _MASS_CACHE_SIZE:
                    _MASS_CACHE.pop(next(iter(_MASS_CACHE)), None)   # the oldest entry
                _MASS_CACHE[key] = M
        return M.copy()


#: M(q) of the last few (geometry, q) (AiauvModel.mass_matrix_q): entries never change
_MASS_CACHE: Dict[Tuple[str, bytes], np.ndarray] = {}
_MASS_CACHE_SIZE = 8
_MASS_LOCK = threading.Lock()


@functools.lru_cache(maxsize=None)
def _lower_indices(n: int) -> Tuple[np.ndarray, np.ndarray]:
    return np.tril_indices(n, -1)


def build_model(spec: Optional[VehicleSpec] = None) -> AiauvModel:
    """Build the Pinocchio model of a vehicle spec (default: the paper's Eelume).

    Link inertias are rigid-body only (``pin.Inertia`` cannot hold added mass, which is a
    general symmetric 6x6); added mass is kept per link in :attr:`AiauvModel.added_mass_local`.
    """
    spec = spec or load_vehicle()
    model = pin.Model()
    model.name = spec.name
    link_joint_ids: List[int] = []
    link_frame_ids: List[int] = []
    for i, lk in enumerate(spec.links):
        if i == 0:
            jid = model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), 'root_joint')
        else:
            jt = spec.joints[i - 1]
            jid = model.addJoint(link_joint_ids[jt.parent], _JOINT_MODELS[jt.axis](),
                                 pin.SE3(np.eye(3), jt.placement), jt.name,
                                 max_effort=np.array([1e3]), max_velocity=np.array([10.0]),
                                 min_config=np.array([jt.lower]), max_config=np.array([jt.upper]))
        model.appendBodyToJoint(jid, pin.Inertia(lk.mass, lk.cg, lk.inertia_cg),
                                pin.SE3.Identity())
        fid = model.addFrame(pin.Frame('base_link' if i == 0 else lk.name, jid, 0,
                                       pin.SE3.Identity(), pin.FrameType.BODY))
        link_joint_ids.append(jid)
        link_frame_ids.append(fid)

    thruster_frame_ids = []
    for th in spec.thrusters:
        placement = pin.SE3(rotation_with_x(th.direction), th.position)
        thruster_frame_ids.append(model.addFrame(pin.Frame(
            th.name, link_joint_ids[th.link], 0, placement, pin.FrameType.OP_FRAME)))

    added_local = []
    for lk in spec.links:
        X = centre_transform(lk.centre)
        added_local.append(X.T @ lk.added_mass @ X)
    return AiauvModel(spec=spec, model=model, link_joint_ids=link_joint_ids,
                      link_frame_ids=link_frame_ids, thruster_frame_ids=thruster_frame_ids,
                      added_mass_local=added_local)


def rotation_with_x(d: np.ndarray) -> np.ndarray:
    """A rotation whose x axis is the unit vector ``d``."""
    d = d / np.linalg.norm(d)
    helper = np.array([0.0, 0.0, 1.0]) if abs(d[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    y = np.cross(helper, d)
    y /= np.linalg.norm(y)
    z = np.cross(d, y)
    return np.column_stack([d, y, z])
