"""Thruster configuration matrix ``T(q)`` of Eq. (2), in ``base_link``.

Column j maps thruster j's force [N] to the base wrench ``[F; M]`` it produces, expressed in
``base_link`` about its origin: ``t_j = [d_j; r_j x d_j]`` with ``d_j`` the thrust direction and
``r_j`` the thruster position, both in ``base_link`` at the joint angles ``q``.
"""
from __future__ import annotations

from typing import Optional

import numpy as np
import pinocchio as pin

from .model import AiauvModel


def thruster_configuration(am: AiauvModel, joint_angles: np.ndarray,
                           data: Optional[pin.Data] = None) -> np.ndarray:
    """``T(q)`` (6 x m) of Eq. (2) at the joint angles ``q`` [rad].

    Parameters
    ----------
    am : AiauvModel
    joint_angles : (n-1,) ndarray
        Joint angles [rad].
    data : pinocchio.Data, optional
        Work space reused between calls.

    Returns
    -------
    (6, m) ndarray
        Rows ``[Fx, Fy, Fz, Mx, My, Mz]`` in ``base_link`` [N, N m] per newton of thrust.
    """
    data = data or am.model.createData()
    q = am.neutral(joint_angles, position=(0.0, 0.0, 0.0))   # base frame = world frame
    pin.framesForwardKinematics(am.model, data, q)
    T = np.empty((6, len(am.thruster_frame_ids)))
    for j, fid in enumerate(am.thruster_frame_ids):
        oMf = data.oMf[fid]
        d = oMf.rotation[:, 0]
        T[0:3, j] = d
        T[3:6, j] = np.cross(oMf.translation, d)
    return T


def thruster_poses(am: AiauvModel, joint_angles: np.ndarray,
                   data: Optional[pin.Data] = None):
    """Positions [m] and unit directions of the thrusters in ``base_link``: two (m, 3) arrays."""
    data = data or am.model.createData()
    q = am.neutral(joint_angles, position=(0.0, 0.0, 0.0))
    pin.framesForwardKinematics(am.model, data, q)
    pos = np.array([data.oMf[f].translation for f in am.thruster_frame_ids])
    dirs = np.array([data.oMf[f].rotation[:, 0] for f in am.thruster_frame_ids])
    return pos, dirs
