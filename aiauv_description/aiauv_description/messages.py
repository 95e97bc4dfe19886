"""Message ↔ numpy conversions of the contract's topics (INTERFACES.md, "Topics").

No rclpy import: the message classes are plain Python, so the one-process run builds the very
same messages the nodes publish (and records them with the same writer). Every ``*_to_arrays``
validates: wrong length, unknown or missing names and NaN/inf raise :class:`InvalidMessage`
with the reason, so a node can reject and count the message.
"""
from __future__ import annotations

from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
from builtin_interfaces.msg import Duration, Time
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import (Point, Pose, PoseStamped, Quaternion, Transform, Twist,
                               Vector3, Wrench, WrenchStamped)
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import (JointTrajectory, JointTrajectoryPoint,
                                 MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint)

WORLD_FRAME = 'world'
BASE_FRAME = 'base_link'

#: Contract topics relative to the vehicle namespace (default ``/aiauv``): key → (name, type).
TOPICS: Dict[str, Tuple[str, type]] = {
    'ground_truth': ('ground_truth/odom', Odometry),
    'joint_states': ('joint_states', JointState),
    'thruster_state': ('thrusters/state', JointState),
    'mocap': ('mocap/pose', PoseStamped),
    'estimate': ('estimate/odom', Odometry),
    'hosmo': ('estimate/hosmo', JointTrajectory),
    'reference': ('reference', MultiDOFJointTrajectory),
    'joint_reference': ('joint_reference', JointTrajectory),
    'wrench': ('control/wrench', WrenchStamped),
    'sliding_surface': ('control/sliding_surface', JointState),
    'thruster_command': ('thrusters/command', JointState),
    'allocation_error': ('allocation/error', WrenchStamped),
    'setpoint': ('setpoint', PoseStamped),
}
#: Global topics.
CLOCK_TOPIC = ('/clock', Clock)
DIAGNOSTICS_TOPIC = ('/diagnostics', DiagnosticArray)


class InvalidMessage(ValueError):
    """A message that breaks the contract (wrong length, names, NaN/inf); the text says how."""


def type_name(msg_type: type) -> str:
    """``nav_msgs/msg/Odometry`` for the class ``Odometry``."""
    mod = msg_type.__module__.split('.')[0]
    return f'{mod}/msg/{msg_type.__name__}'


def to_stamp(t: float) -> Time:
    """Seconds → ``builtin_interfaces/Time``, rounded to the nanosecond."""
    ns = int(round(float(t) * 1e9))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def from_stamp(stamp: Time) -> float:
    """``builtin_interfaces/Time`` → seconds."""
    return stamp.sec + stamp.nanosec * 1e-9


def stamp_ns(stamp: Time) -> int:
    """``builtin_interfaces/Time`` → integer nanoseconds (exact)."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def _finite(a: np.ndarray, what: str) -> np.ndarray:
    if not np.all(np.isfinite(a)):
        raise InvalidMessage(f'{what}: NaN or inf')
    return a


def _vec3(v) -> Vector3:
    return Vector3(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def _quat(p) -> Quaternion:
    return Quaternion(x=float(p[0]), y=float(p[1]), z=float(p[2]), w=float(p[3]))


def _quat_arr(q: Quaternion, what: str) -> np.ndarray:
    p = _finite(np.array([q.x, q.y, q.z, q.w]), what)
    n = np.linalg.norm(p)
    if not 0.9 < n < 1.1:
        raise InvalidMessage(f'{what}: quaternion norm {n:.3g} is not 1')
    return p / n


# --- clock ---------------------------------------------------------------------------------
def clock(t: float) -> Clock:
    return Clock(clock=to_stamp(t))


# --- odometry (ground truth, estimate) -----------------------------------------------------
def odometry(t: float, position, quat_xyzw, v_body, w_body, covariance_pose=None,
             covariance_twist=None, frame_id: str = WORLD_FRAME,
             child_frame_id: str = BASE_FRAME) -> Odometry:
    """``nav_msgs/Odometry``: base pose in ``world``, body twist ``zeta[0:6]`` in ``base_link``."""
    msg = Odometry()
    msg.header.stamp = to_stamp(t)
    msg.header.frame_id = frame_id
    msg.child_frame_id = child_frame_id
    msg.pose.pose.position = Point(x=float(position[0]), y=float(position[1]), z=float(position[2]))
    msg.pose.pose.orientation = _quat(quat_xyzw)
    msg.twist.twist.linear = _vec3(v_body)
    msg.twist.twist.angular = _vec3(w_body)
    if covariance_pose is not None:
        msg.pose.covariance = [float(c) for c in np.asarray(covariance_pose).reshape(36)]
    if covariance_twist is not None:
        msg.twist.covariance = [float(c) for c in np.asarray(covariance_twist).reshape(36)]
    return msg


def odometry_to_arrays(msg: Odometry):
    """``(t, position, quat_xyzw, v_body, w_body)`` of an Odometry; raises InvalidMessage."""
    p = msg.pose.pose.position
    pos = _finite(np.array([p.x, p.y, p.z]), 'odometry position')
    quat = _quat_arr(msg.pose.pose.orientation, 'odometry orientation')
    tl, ta = msg.twist.twist.linear, msg.twist.twist.angular
    v = _finite(np.array([tl.x, tl.y, tl.z]), 'odometry linear twist')
    w = _finite(np.array([ta.x, ta.y, ta.z]), 'odometry angular twist')
    return from_stamp(msg.header.stamp), pos, quat, v, w


# --- pose (mocap, setpoint) ----------------------------------------------------------------
def pose_stamped(t: float, position, quat_xyzw, frame_id: str = WORLD_FRAME) -> PoseStamped:
    msg = PoseStamped()
    msg.header.stamp = to_stamp(t)
    msg.header.frame_id = frame_id
    msg.pose.position = Point(x=float(position[0]), y=float(position[1]), z=float(position[2]))
    msg.pose.orientation = _quat(quat_xyzw)
    return msg


def pose_stamped_to_arrays(msg: PoseStamped):
    """``(t, position, quat_xyzw)``; raises InvalidMessage."""
    p = msg.pose.position
    pos = _finite(np.array([p.x, p.y, p.z]), 'pose position')
    return from_stamp(msg.header.stamp), pos, _quat_arr(msg.pose.orientation, 'pose orientation')


# --- joint states (joints, thrusters, sliding surface) -------------------------------------
def joint_state(t: float, names: Sequence[str], position=None, velocity=None,
                effort=None) -> JointState:
    msg = JointState()
    msg.header.stamp = to_stamp(t)
    msg.name = list(names)
    msg.position = [] if position is None else [float(x) for x in position]
    msg.velocity = [] if velocity is None else [float(x) for x in velocity]
    msg.effort = [] if effort is None else [float(x) for x in effort]
    return msg


def joint_state_to_arrays(msg: JointState, names: Sequence[str],
                          fields: Sequence[str] = ('position', 'velocity', 'effort'),
                          required: Sequence[str] = ()) -> Dict[str, Optional[np.ndarray]]:
    """Reorder a JointState to ``names``; fields that are empty come back as ``None``.

    Raises InvalidMessage on unknown or missing names, wrong field length, NaN/inf, or an empty
    field listed in ``required``.
    """
    got = list(msg.name)
    if len(set(got)) != len(got):
        raise InvalidMessage(f'joint state: duplicate names {got}')
    unknown = [n for n in got if n not in names]
    if unknown:
        raise InvalidMessage(f'joint state: unknown names {unknown}')
    missing = [n for n in names if n not in got]
    if missing:
        raise InvalidMessage(f'joint state: missing names {missing}')
    order = [got.index(n) for n in names]
    out: Dict[str, Optional[np.ndarray]] = {}
    for f in fields:
        vals = getattr(msg, f)
        if len(vals) == 0:
            if f in required:
                raise InvalidMessage(f'joint state: field {f} is empty')
            out[f] = None
            continue
        if len(vals) != len(got):
            raise InvalidMessage(f'joint state: {f} has {len(vals)} values for {len(got)} names')
        out[f] = _finite(np.asarray(vals, dtype=float)[order], f'joint state {f}')
    return out


# --- wrench ---------------------------------------------------------------------------------
def wrench_stamped(t: float, tau6, frame_id: str = BASE_FRAME) -> WrenchStamped:
    """``geometry_msgs/WrenchStamped`` from ``[Fx, Fy, Fz, Mx, My, Mz]`` [N, N m]."""
    msg = WrenchStamped()
    msg.header.stamp = to_stamp(t)
    msg.header.frame_id = frame_id
    msg.wrench = Wrench(force=_vec3(tau6[0:3]), torque=_vec3(tau6[3:6]))
    return msg


def wrench_to_array(msg: WrenchStamped) -> Tuple[float, np.ndarray]:
    f, m = msg.wrench.force, msg.wrench.torque
    return from_stamp(msg.header.stamp), _finite(np.array([f.x, f.y, f.z, m.x, m.y, m.z]),
                                                 'wrench')


# --- reference (base) -------------------------------------------------------------------------
def base_reference(t: float, position, quat_xyzw, zeta_d, zeta_d_dot) -> MultiDOFJointTrajectory:
    """``/aiauv/reference``: desired pose in ``world``, ``zeta_d`` and its derivative in the
    desired body frame (6 base components each)."""
    msg = MultiDOFJointTrajectory()
    msg.header.stamp = to_stamp(t)
    msg.header.frame_id = WORLD_FRAME
    msg.joint_names = [BASE_FRAME]
    pt = MultiDOFJointTrajectoryPoint()
    pt.transforms = [Transform(translation=_vec3(position), rotation=_quat(quat_xyzw))]
    pt.velocities = [Twist(linear=_vec3(zeta_d[0:3]), angular=_vec3(zeta_d[3:6]))]
    pt.accelerations = [Twist(linear=_vec3(zeta_d_dot[0:3]), angular=_vec3(zeta_d_dot[3:6]))]
    pt.time_from_start = Duration(sec=0, nanosec=0)
    msg.points = [pt]
    return msg


def base_reference_to_arrays(msg: MultiDOFJointTrajectory):
    """``(t, position, quat_xyzw, zeta_d[6], zeta_d_dot[6])``; raises InvalidMessage."""
    if len(msg.points) != 1 or len(msg.points[0].transforms) != 1:
        raise InvalidMessage('reference: expected one point with one transform')
    pt = msg.points[0]
    if len(pt.velocities) != 1 or len(pt.accelerations) != 1:
        raise InvalidMessage('reference: expected one velocity and one acceleration')
    tr = pt.transforms[0]
    pos = _finite(np.array([tr.translation.x, tr.translation.y, tr.translation.z]),
                  'reference position')
    quat = _quat_arr(tr.rotation, 'reference orientation')

    def tw(t: Twist, what):
        return _finite(np.array([t.linear.x, t.linear.y, t.linear.z,
                                 t.angular.x, t.angular.y, t.angular.z]), what)
    return (from_stamp(msg.header.stamp), pos, quat, tw(pt.velocities[0], 'reference velocity'),
            tw(pt.accelerations[0], 'reference acceleration'))


# --- joint reference and observer state (JointTrajectory) ---------------------------------
def _traj_point(pos, vel, acc) -> JointTrajectoryPoint:
    pt = JointTrajectoryPoint()
    pt.positions = [float(x) for x in pos]
    pt.velocities = [float(x) for x in vel]
    pt.accelerations = [float(x) for x in acc]
    pt.time_from_start = Duration(sec=0, nanosec=0)
    return pt


def joint_trajectory(t: float, names: Sequence[str], points) -> JointTrajectory:
    """A JointTrajectory with ``points = [(pos, vel, acc), ...]``, all ``time_from_start = 0``."""
    msg = JointTrajectory()
    msg.header.stamp = to_stamp(t)
    msg.joint_names = list(names)
    msg.points = [_traj_point(*p) for p in points]
    return msg


def joint_trajectory_to_arrays(msg: JointTrajectory, names: Sequence[str], n_points: int = 1):
    """``(t, [(pos, vel, acc), ...])`` reordered to ``names``; raises InvalidMessage."""
    got = list(msg.joint_names)
    if sorted(got) != sorted(names) or len(set(got)) != len(got):
        raise InvalidMessage(f'joint trajectory: names {got} do not match {list(names)}')
    if len(msg.points) != n_points:
        raise InvalidMessage(f'joint trajectory: expected {n_points} point(s), got {len(msg.points)}')
    order = [got.index(n) for n in names]
    pts = []
    for k, pt in enumerate(msg.points):
        arrs = []
        for f in ('positions', 'velocities', 'accelerations'):
            vals = getattr(pt, f)
            if len(vals) != len(got):
                raise InvalidMessage(f'joint trajectory: point {k} {f} has {len(vals)} values')
            arrs.append(_finite(np.asarray(vals, dtype=float)[order], f'point {k} {f}'))
        pts.append(tuple(arrs))
    return from_stamp(msg.header.stamp), pts
