"""The vehicle as a 3D scene: the marker set of one tick (pure core, no rclpy).

From the base pose, the joint angles, the produced thrust and the reference it builds the
markers that the ``visualizer`` node publishes as ``visualization_msgs/MarkerArray`` on
``/aiauv/visualization/vehicle`` and that the one-process run (``simulate.sh --visualize``)
records: the same function, so the same bytes. Poses come from the forward kinematics of
:mod:`aiauv_description.kinematics` (the Pinocchio model the plant integrates):

* ``links`` (id i): a CYLINDER per link, its real length and radius (Table I), centred on the
  link; a marker cylinder lies along its z axis, so the link frame is turned by +90 deg about
  y (link x onto marker z, as the URDF's visuals do);
* ``thrusters`` (id j): an ARROW at thruster j along the direction of its thrust, length
  ``arrow_scale`` |f_j| [m/N], coloured from green (0) to orange (the limit), red when
  saturated (|f_j| >= ``saturated_fraction`` ``max_thrust``: the produced thrust nears the
  clipped command's limit only through the thrusters' lag);
* ``reference``: a translucent ghost, the whole vehicle at the reference base pose and the
  reference joint angles q_d (the base link alone when there is no q_d);
* ``trail`` (id 0): a LINE_STRIP of the base positions of the last ``trail_length`` drawn ticks,
  fading (alpha rising linearly from the oldest to the newest point).

Every marker has a fixed ns/id, so a viewer updates it in place; frame ``world`` (REP 103).
:func:`tf_tree` gives the same tick as the transforms of the URDF's joints (``/tf``), so that a
viewer can pose the URDF itself.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import List, Optional, Sequence, Tuple, Union

import numpy as np

from aiauv_description.kinematics import vehicle_frames
from aiauv_description.model import AiauvModel
from aiauv_description.ros.params import build, load, require
from aiauv_description.rotations import rot_to_quat
from aiauv_description.vehicle import package_config

# visualization_msgs/Marker type constants
ARROW, CYLINDER, LINE_STRIP = 0, 3, 4

HULL = (0.9, 0.75, 0.1, 1.0)         # RGBA, the URDF's hull colour
GHOST = (0.3, 0.6, 1.0)              # RGB of the reference ghost (alpha: ghost_alpha)
TRAIL = (0.2, 0.8, 1.0)              # RGB of the trail
LOW, HIGH, SATURATED = (0.1, 0.8, 0.1), (1.0, 0.55, 0.0), (1.0, 0.0, 0.0)

#: Marker z axis onto link x: rotation by +90 deg about y (R_y(90) e_z = e_x).
_Z_ON_X = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
#: An arrow reversed (negative thrust): rotation by 180 deg about z.
_FLIP = np.diag([-1.0, -1.0, 1.0])


@dataclass
class Marker:
    """One ``visualization_msgs/Marker`` (action ADD, lifetime 0, frame ``world``).

    Attributes
    ----------
    ns, id, type
        Namespace, id, Marker type constant.
    pose : (7,) ndarray
        Position [m] and orientation quaternion (x, y, z, w) in ``world``.
    scale : (3,) ndarray
        [m]; CYLINDER: diameters and height; ARROW (defined by its pose): length, width and
        height of the whole arrow (viewers scale their unit arrow by it: y = z keeps it round,
        the head is then twice the shaft's diameter);
        LINE_STRIP: x is the line width.
    color : (4,) ndarray
        RGBA in [0, 1].
    points : (n, 3) ndarray, optional
        LINE_STRIP vertices [m].
    colors : (n, 4) ndarray, optional
        Per-vertex RGBA.
    """

    ns: str
    id: int
    type: int
    pose: np.ndarray
    scale: np.ndarray
    color: np.ndarray
    points: Optional[np.ndarray] = None
    colors: Optional[np.ndarray] = None


@dataclass
class VisualizerParams:
    """The core's keys of ``config/visualizer.yaml`` (values, units and reasons are there)."""

    every_n_ticks: int
    trail_length: int
    arrow_scale: float
    arrow_diameter: float
    saturated_fraction: float
    max_thrust: float
    trail_width: float
    ghost_alpha: float


def default_visualizer_file() -> Path:
    return package_config('aiauv_description', 'visualizer.yaml')


def load_visualizer_params(path: Union[str, Path, None] = None,
                           overrides: Optional[dict] = None) -> VisualizerParams:
    """``config/visualizer.yaml``, then ``path``, then ``overrides`` (any key of the node's
    file; the node keys stay with the node). Raises ParameterError naming the key."""
    values = load(default_visualizer_file(), '/aiauv/visualizer', overrides,
                  files=() if path is None else (path,))
    require(values, {'every_n_ticks': (lambda v: v >= 1, 'must be >= 1'),
                     'trail_length': (lambda v: v >= 0, 'must be >= 0'),
                     'arrow_scale': (lambda v: v > 0, 'must be > 0 [m/N]'),
                     'arrow_diameter': (lambda v: v > 0, 'must be > 0 [m]'),
                     'saturated_fraction': (lambda v: 0 < v <= 1, 'must be in (0, 1]'),
                     'max_thrust': (lambda v: v >= 0 and math.isfinite(v), 'must be >= 0 [N]'),
                     'trail_width': (lambda v: v > 0, 'must be > 0 [m]'),
                     'ghost_alpha': (lambda v: 0 < v <= 1, 'must be in (0, 1]')})
    return build(VisualizerParams, values)


def _pose(T: np.ndarray, R: Optional[np.ndarray] = None) -> np.ndarray:
    """(7,) position + quaternion of the homogeneous ``T`` (rotation ``R`` instead if given)."""
    return np.concatenate([T[0:3, 3], rot_to_quat(T[0:3, 0:3] if R is None else R)])


class VehicleVisualizer:
    """The marker set of each drawn tick, and the trail across ticks (module docstring).

    Parameters
    ----------
    model : AiauvModel
    params : VisualizerParams
    """

    def __init__(self, model: AiauvModel, params: VisualizerParams):
        self.model, self.p = model, params
        self.spec = model.spec
        self._data = model.model.createData()
        self._trail: deque = deque(maxlen=max(params.trail_length, 1))
        # the plant's saturation (its max_thrust, passed by the pipeline and the one-process run;
        # 0: the vehicle file's per thruster, as the plant does)
        self.max_thrust = (np.full(self.spec.n_thrusters, params.max_thrust)
                           if params.max_thrust > 0
                           else np.array([th.max_thrust for th in self.spec.thrusters]))
        self.last = None          # (frames, position, quat) of the last drawn tick

    def transforms(self) -> List[Tuple[str, str, np.ndarray]]:
        """:func:`tf_tree` of the last drawn tick (ValueError before the first)."""
        if self.last is None:
            raise ValueError('no tick drawn yet')
        return tf_tree(self.model, *self.last)

    def draws(self, k: int) -> bool:
        """Is tick ``k`` (0, 1, ...) one that is drawn (every ``every_n_ticks``-th)?"""
        return k % self.p.every_n_ticks == 0

    def _links(self, ns: str, frames, rgba) -> List[Marker]:
        out = []
        for i in range(self.spec.n_links):
            T = frames.link_centres[i]
            d = 2.0 * frames.link_radii[i]
            out.append(Marker(ns, i, CYLINDER, _pose(T, T[0:3, 0:3] @ _Z_ON_X),
                              np.array([d, d, frames.link_lengths[i]]), np.asarray(rgba, float)))
        return out

    def thrust_color(self, f: float, f_max: float) -> np.ndarray:
        """RGBA of a thruster arrow: green (0) to orange (the limit), red when saturated."""
        s = abs(f) / f_max
        if s >= self.p.saturated_fraction - 1e-12:
            return np.array([*SATURATED, 1.0])
        return np.array([*(np.array(LOW) + s * (np.array(HIGH) - np.array(LOW))), 1.0])

    def draw(self, position: Sequence[float], quat_xyzw: Sequence[float], q: Sequence[float],
             thrust: Sequence[float], ref_position: Optional[Sequence[float]] = None,
             ref_quat_xyzw: Optional[Sequence[float]] = None,
             ref_q: Optional[Sequence[float]] = None) -> List[Marker]:
        """The markers of one tick, and the tick's base position added to the trail.

        Parameters
        ----------
        position, quat_xyzw : array_like
            Base pose in ``world`` [m], unit quaternion (x, y, z, w).
        q : array_like
            Joint angles [rad], ``joint_1 .. joint_n``.
        thrust : array_like
            Produced thrust f [N] of each thruster.
        ref_position, ref_quat_xyzw : array_like, optional
            Reference base pose eta_d (no ghost without it).
        ref_q : array_like, optional
            Reference joint angles q_d [rad]: the ghost is the whole vehicle; without: the
            base link alone.

        Raises
        ------
        ValueError
            Non-finite values, a zero quaternion, a wrong joint or thruster count; nothing
            is drawn and the trail is unchanged.
        """
        frames = vehicle_frames(self.model, position, quat_xyzw, q, self._data)
        self.last = None
        f = np.asarray(thrust, dtype=float).ravel()
        if f.size != self.spec.n_thrusters or not np.all(np.isfinite(f)):
            raise ValueError(f'thrust: {f.size} finite values expected for '
                             f'{self.spec.n_thrusters} thrusters')
        ghost = None
        if ref_position is not None and ref_quat_xyzw is not None:
            rq = np.zeros(self.spec.n_joints) if ref_q is None else ref_q
            ghost = vehicle_frames(self.model, ref_position, ref_quat_xyzw, rq, self._data)
        self.last = (frames, position, quat_xyzw)
        markers = self._links('links', frames, HULL)
        for j in range(self.spec.n_thrusters):
            T = frames.thrusters[j]
            R = T[0:3, 0:3] if f[j] >= 0.0 else T[0:3, 0:3] @ _FLIP
            d = self.p.arrow_diameter
            markers.append(Marker('thrusters', j, ARROW, _pose(T, R),
                                  np.array([self.p.arrow_scale * abs(f[j]), d, d]),
                                  self.thrust_color(f[j], self.max_thrust[j])))
        if ghost is not None:
            g = self._links('reference', ghost, (*GHOST, self.p.ghost_alpha))
            markers += g if ref_q is not None else g[:1]
        if self.p.trail_length > 0:
            self._trail.append(np.asarray(position, float).reshape(3))
            pts = np.array(self._trail)
            alpha = np.arange(1, len(pts) + 1, dtype=float) / len(pts)
            colors = np.column_stack([np.tile(TRAIL, (len(pts), 1)), alpha])
            markers.append(Marker('trail', 0, LINE_STRIP, np.array([0, 0, 0, 0, 0, 0, 1.0]),
                                  np.array([self.p.trail_width, 0.0, 0.0]),
                                  np.array([*TRAIL, 1.0]), pts, colors))
        return markers


def tf_tree(model: AiauvModel, frames, position: Sequence[float],
            quat_xyzw: Sequence[float]) -> List[Tuple[str, str, np.ndarray]]:
    """The URDF's frames at one tick: ``(parent, child, parent_T_child)`` for ``world`` to
    ``base_link``, every joint (link i to link i+1 at its angle) and every thruster mount.

    Parameters
    ----------
    model : AiauvModel
    frames : VehicleFrames
        :func:`~aiauv_description.kinematics.vehicle_frames` of the same pose and angles.
    position, quat_xyzw : array_like
        The base pose it was computed from.
    """
    spec = model.spec
    names = ['base_link'] + [lk.name for lk in spec.links[1:]]
    T_link = frames.link_centres.copy()     # link frames: the centre moved back to the origin
    for i, lk in enumerate(spec.links):
        T_link[i, 0:3, 3] -= T_link[i, 0:3, 0:3] @ lk.centre
    inv = [np.linalg.inv(T) for T in T_link]
    T0 = np.eye(4)
    T0[0:3, 3] = np.asarray(position, float).reshape(3)
    T0[0:3, 0:3] = T_link[0, 0:3, 0:3]
    out = [('world', 'base_link', T0)]
    out += [(names[jt.parent], names[jt.child], inv[jt.parent] @ T_link[jt.child])
            for jt in spec.joints]
    out += [(names[th.link], th.name, inv[th.link] @ frames.thrusters[j])
            for j, th in enumerate(spec.thrusters)]
    return out
