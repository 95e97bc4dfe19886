"""Forward kinematics for drawing the vehicle: link centres and thruster frames in `world`.

The one place where the pose of every link is computed from a base pose and the joint angles,
for the visualizer node, the report's figures and animations, and their tests. It uses the
Pinocchio model of :mod:`aiauv_description.model` (``pin.framesForwardKinematics``), so what is
drawn is the kinematic chain the plant integrates.

Conventions: base pose = position of the base-link frame in ``world`` [m] and its orientation as a
unit quaternion ``(x, y, z, w)`` (REP 103, as in ``nav_msgs/Odometry``); joint angles ``q`` [rad]
in the order ``joint_1 .. joint_n``. Homogeneous transforms are 4x4, ``world_T_frame``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np
import pinocchio as pin

from .model import AiauvModel


@dataclass
class VehicleFrames:
    """Poses of the vehicle's parts at one instant, all in ``world``.

    Attributes
    ----------
    link_centres : (n_links, 4, 4) ndarray
        Frame at each link's geometric centre with the link axes (x along the link).
    link_lengths, link_radii : (n_links,) ndarray
        [m], Table I (the radius from the volume).
    thrusters : (n_thrusters, 4, 4) ndarray
        Thruster frames: origin at the thruster, x axis along positive thrust.
    """

    link_centres: np.ndarray
    link_lengths: np.ndarray
    link_radii: np.ndarray
    thrusters: np.ndarray


def vehicle_frames(model: AiauvModel, position: np.ndarray, quat_xyzw: np.ndarray,
                   q: np.ndarray, data: Optional[pin.Data] = None) -> VehicleFrames:
    """Link-centre and thruster frames in ``world`` from the base pose and the joint angles.

    Parameters
    ----------
    model : AiauvModel
    position : (3,) array_like
        Base position in ``world`` [m].
    quat_xyzw : (4,) array_like
        Base orientation, unit quaternion (x, y, z, w); normalised here.
    q : (n_joints,) array_like
        Joint angles [rad].
    data : pinocchio.Data, optional
        Work space to reuse between calls.

    Returns
    -------
    VehicleFrames

    Raises
    ------
    ValueError
        On a non-finite input, a zero quaternion or a wrong joint count.
    """
    spec = model.spec
    position = np.asarray(position, dtype=float).reshape(3)
    quat = np.asarray(quat_xyzw, dtype=float).reshape(4)
    q = np.asarray(q, dtype=float).ravel()
    if q.size != spec.n_joints:
        raise ValueError(f'{q.size} joint angles for a vehicle with {spec.n_joints} joints')
    if not (np.all(np.isfinite(position)) and np.all(np.isfinite(quat)) and np.all(np.isfinite(q))):
        raise ValueError('non-finite base pose or joint angle')
    norm = float(np.linalg.norm(quat))
    if norm < 1e-9:
        raise ValueError('zero quaternion')
    data = data or model.model.createData()
    pin.framesForwardKinematics(model.model, data,
                                np.concatenate([position, quat / norm, q]))
    centres = np.empty((spec.n_links, 4, 4))
    for i, (fid, lk) in enumerate(zip(model.link_frame_ids, spec.links)):
        T = data.oMf[fid].homogeneous
        centres[i] = T
        centres[i, 0:3, 3] = T[0:3, 3] + T[0:3, 0:3] @ lk.centre
    thrusters = np.stack([data.oMf[fid].homogeneous for fid in model.thruster_frame_ids])
    return VehicleFrames(link_centres=centres,
                         link_lengths=np.array([lk.length for lk in spec.links]),
                         link_radii=np.array([lk.radius for lk in spec.links]),
                         thrusters=thrusters)
