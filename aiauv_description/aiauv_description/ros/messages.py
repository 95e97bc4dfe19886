"""Message ↔ numpy conversions of the contract's topics (INTERFACES.md, "Topics").

No rclpy import: the message classes are plain Python, so the one-process run builds the very
same messages the nodes publish (and records them with the same writer). Every ``*_to_arrays``
validates: wrong length, unknown or missing names and NaN/inf raise :class:`InvalidMessage`
with the reason, so a node can reject and count the message.

The nodes themselves go through :mod:`aiauv_description.ros.wire` (the same conversions, from and
to CDR bytes, without message objects); this module serves the one-process run, the tests and
whoever wants message objects. Speed: the one-process run builds several of these per 0.01 s
tick, so the builders fill the message slots directly (the generated ``__init__`` eagerly builds a
default for every nested field, about 17 us for an Odometry) and the parsers check finiteness
on Python floats (``math.isfinite`` of their sum, then element by element only when that sum
is not finite) instead of numpy calls on 3-vectors. The messages are equal (``==``) to those
the generated constructors give; with ``ROS_PYTHON_CHECK_FIELDS=1`` the generated
constructors and their field checks are used instead.
"""
from __future__ import annotations

import array
import math
import os
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
from builtin_interfaces.msg import Duration, Time
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import (Point, Pose, PoseStamped, PoseWithCovariance, Quaternion,
                               Transform, Twist, TwistWithCovariance, Vector3, Wrench,
                               WrenchStamped)
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Header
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


# --- fast construction (see the module docstring) ---------------------------------------------
#: The generated classes' own switch: field checks on (then the generated constructors are used).
_CHECK_FIELDS = os.getenv('ROS_PYTHON_CHECK_FIELDS', default='') == '1'
_new = object.__new__


def _time(sec: int, nanosec: int, cls=Time):
    if _CHECK_FIELDS:
        return cls(sec=sec, nanosec=nanosec)
    o = _new(cls)
    o._sec, o._nanosec, o._check_fields = sec, nanosec, False
    return o


def _header(stamp: Time, frame_id: str) -> Header:
    if _CHECK_FIELDS:
        return Header(stamp=stamp, frame_id=frame_id)
    o = _new(Header)
    o._stamp, o._frame_id, o._check_fields = stamp, frame_id, False
    return o


def _xyz(cls, x: float, y: float, z: float):
    """A Point or Vector3."""
    if _CHECK_FIELDS:
        return cls(x=x, y=y, z=z)
    o = _new(cls)
    o._x, o._y, o._z, o._check_fields = x, y, z, False
    return o


def _pair(cls, a_name: str, a, b_name: str, b):
    """A message of two message fields (Pose, Twist, Wrench, Transform, ...)."""
    if _CHECK_FIELDS:
        return cls(**{a_name: a, b_name: b})
    o = _new(cls)
    setattr(o, '_' + a_name, a)
    setattr(o, '_' + b_name, b)
    o._check_fields = False
    return o


def _darray(v) -> array.array:
    """A float64 sequence field (``array.array('d')``) from None, a sequence or an ndarray."""
    if v is None:
        return array.array('d')
    if isinstance(v, np.ndarray) and v.ndim == 1:
        return array.array('d', np.ascontiguousarray(v, dtype=np.float64).tobytes())
    return array.array('d', [float(x) for x in v])


def _cov36(c) -> np.ndarray:
    """A covariance field (36 float64, row-major), a fresh array."""
    if c is None:
        return np.zeros(36, dtype=np.float64)
    return np.array(np.asarray(c, dtype=np.float64).reshape(36), dtype=np.float64)


def _all_finite(vals) -> bool:
    """True if every value of a short float sequence is finite (NaN/inf make the sum
    non-finite; an overflowing sum of finite values is checked element by element)."""
    return math.isfinite(sum(vals)) or all(map(math.isfinite, vals))


def to_stamp(t: float) -> Time:
    """Seconds → ``builtin_interfaces/Time``, rounded to the nanosecond."""
    ns = int(round(float(t) * 1e9))
    return _time(ns // 1_000_000_000, ns % 1_000_000_000)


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


def _arr(vals, what: str) -> np.ndarray:
    """float64 array of a short sequence of Python floats; InvalidMessage on NaN/inf."""
    if not _all_finite(vals):
        raise InvalidMessage(f'{what}: NaN or inf')
    return np.array(vals, dtype=float)


def _vec3(v) -> Vector3:
    return _xyz(Vector3, float(v[0]), float(v[1]), float(v[2]))


def _point(v) -> Point:
    return _xyz(Point, float(v[0]), float(v[1]), float(v[2]))


def _quat(p) -> Quaternion:
    x, y, z, w = float(p[0]), float(p[1]), float(p[2]), float(p[3])
    if _CHECK_FIELDS:
        return Quaternion(x=x, y=y, z=z, w=w)
    o = _new(Quaternion)
    o._x, o._y, o._z, o._w, o._check_fields = x, y, z, w, False
    return o


def _quat_arr(q: Quaternion, what: str) -> np.ndarray:
    p = _arr((q.x, q.y, q.z, q.w), what)
    n = math.sqrt(p.dot(p))      # = np.linalg.norm(p), bit for bit
    if not 0.9 < n < 1.1:
        raise InvalidMessage(f'{what}: quaternion norm {n:.3g} is not 1')
    return p / n


# --- clock ---------------------------------------------------------------------------------
def clock(t: float) -> Clock:
    if _CHECK_FIELDS:
        return Clock(clock=to_stamp(t))
    o = _new(Clock)
    o._clock, o._check_fields = to_stamp(t), False
    return o


# --- odometry (ground truth, estimate) -----------------------------------------------------
def odometry(t: float, position, quat_xyzw, v_body, w_body, covariance_pose=None,
             covariance_twist=None, frame_id: str = WORLD_FRAME,
             child_frame_id: str = BASE_FRAME) -> Odometry:
    """``nav_msgs/Odometry``: base pose in ``world``, body twist ``zeta[0:6]`` in ``base_link``."""
    pose = _pair(PoseWithCovariance, 'pose',
                 _pair(Pose, 'position', _point(position), 'orientation', _quat(quat_xyzw)),
                 'covariance', _cov36(covariance_pose))
    twist = _pair(TwistWithCovariance, 'twist',
                  _pair(Twist, 'linear', _vec3(v_body), 'angular', _vec3(w_body)),
                  'covariance', _cov36(covariance_twist))
    if _CHECK_FIELDS:
        return Odometry(header=_header(to_stamp(t), frame_id), child_frame_id=child_frame_id,
                        pose=pose, twist=twist)
    msg = _new(Odometry)
    msg._header, msg._child_frame_id = _header(to_stamp(t), frame_id), child_frame_id
    msg._pose, msg._twist, msg._check_fields = pose, twist, False
    return msg


def odometry_to_arrays(msg: Odometry):
    """``(t, position, quat_xyzw, v_body, w_body)`` of an Odometry; raises InvalidMessage."""
    pose = msg.pose.pose
    p = pose.position
    pos = _arr((p.x, p.y, p.z), 'odometry position')
    quat = _quat_arr(pose.orientation, 'odometry orientation')
    tw = msg.twist.twist
    tl, ta = tw.linear, tw.angular
    v = _arr((tl.x, tl.y, tl.z), 'odometry linear twist')
    w = _arr((ta.x, ta.y, ta.z), 'odometry angular twist')
    return from_stamp(msg.header.stamp), pos, quat, v, w


# --- pose (mocap, setpoint) ----------------------------------------------------------------
def pose_stamped(t: float, position, quat_xyzw, frame_id: str = WORLD_FRAME) -> PoseStamped:
    return _pair(PoseStamped, 'header', _header(to_stamp(t), frame_id), 'pose',
                 _pair(Pose, 'position', _point(position), 'orientation', _quat(quat_xyzw)))


def pose_stamped_to_arrays(msg: PoseStamped):
    """``(t, position, quat_xyzw)``; raises InvalidMessage."""
    pose = msg.pose
    p = pose.position
    pos = _arr((p.x, p.y, p.z), 'pose position')
    return from_stamp(msg.header.stamp), pos, _quat_arr(pose.orientation, 'pose orientation')


# --- joint states (joints, thrusters, sliding surface) -------------------------------------
def joint_state(t: float, names: Sequence[str], position=None, velocity=None,
                effort=None) -> JointState:
    if _CHECK_FIELDS:
        return JointState(header=_header(to_stamp(t), ''), name=list(names),
                          position=_darray(position), velocity=_darray(velocity),
                          effort=_darray(effort))
    msg = _new(JointState)
    msg._header, msg._name = _header(to_stamp(t), ''), list(names)
    msg._position, msg._velocity = _darray(position), _darray(velocity)
    msg._effort, msg._check_fields = _darray(effort), False
    return msg


#: (received names, wanted names) -> index order (None: same order), for names already checked.
_ORDER_CACHE: Dict[Tuple[Tuple[str, ...], Tuple[str, ...]], Optional[List[int]]] = {}


def name_order(got: Sequence[str], names: Sequence[str], kind: str) -> Optional[List[int]]:
    """Indices that reorder fields named ``got`` into ``names`` (None: already in order).

    ``kind`` 'joint state': every name once, none unknown, none missing (each reason said);
    'joint trajectory': the same set of names. Raises InvalidMessage. Cached per layout, so a
    publisher that sends the same names every tick pays for one dict lookup.
    """
    key = (tuple(got), tuple(names))
    if key in _ORDER_CACHE:
        return _ORDER_CACHE[key]
    got = list(got)
    if kind == 'joint state':
        if len(set(got)) != len(got):
            raise InvalidMessage(f'joint state: duplicate names {got}')
        unknown = [n for n in got if n not in names]
        if unknown:
            raise InvalidMessage(f'joint state: unknown names {unknown}')
        missing = [n for n in names if n not in got]
        if missing:
            raise InvalidMessage(f'joint state: missing names {missing}')
    elif sorted(got) != sorted(names) or len(set(got)) != len(got):
        raise InvalidMessage(f'{kind}: names {got} do not match {list(names)}')
    order = [got.index(n) for n in names]
    if len(_ORDER_CACHE) > 256:      # many different layouts: a misbehaving publisher
        _ORDER_CACHE.clear()
    _ORDER_CACHE[key] = None if order == list(range(len(order))) else order
    return _ORDER_CACHE[key]


def joint_fields(values, n_got: int, order: Optional[List[int]], fields: Sequence[str],
                 required: Sequence[str]) -> Dict[str, Optional[np.ndarray]]:
    """The JointState ``fields`` (``values[f]``: a float sequence) checked and reordered;
    empty ones are None (InvalidMessage if listed in ``required``)."""
    out: Dict[str, Optional[np.ndarray]] = {}
    for f in fields:
        vals = values[f]
        if len(vals) == 0:
            if f in required:
                raise InvalidMessage(f'joint state: field {f} is empty')
            out[f] = None
            continue
        if len(vals) != n_got:
            raise InvalidMessage(f'joint state: {f} has {len(vals)} values for {n_got} names')
        a = _arr(vals, f'joint state {f}')
        out[f] = a if order is None else a[order]
    return out


class _Fields:
    """``values[f]`` = ``getattr(msg, f)`` (for :func:`joint_fields`)."""
    __slots__ = ('msg',)

    def __init__(self, msg):
        self.msg = msg

    def __getitem__(self, f):
        return getattr(self.msg, f)


def joint_state_to_arrays(msg: JointState, names: Sequence[str],
                          fields: Sequence[str] = ('position', 'velocity', 'effort'),
                          required: Sequence[str] = ()) -> Dict[str, Optional[np.ndarray]]:
    """Reorder a JointState to ``names``; fields that are empty come back as ``None``.

    Raises InvalidMessage on unknown or missing names, wrong field length, NaN/inf, or an empty
    field listed in ``required``.
    """
    got = msg.name
    order = name_order(got, names, 'joint state')
    return joint_fields(_Fields(msg), len(got), order, fields, required)


# --- wrench ---------------------------------------------------------------------------------
def wrench_stamped(t: float, tau6, frame_id: str = BASE_FRAME) -> WrenchStamped:
    """``geometry_msgs/WrenchStamped`` from ``[Fx, Fy, Fz, Mx, My, Mz]`` [N, N m]."""
    f = [float(x) for x in tau6[0:6]]
    return _pair(WrenchStamped, 'header', _header(to_stamp(t), frame_id), 'wrench',
                 _pair(Wrench, 'force', _xyz(Vector3, f[0], f[1], f[2]),
                       'torque', _xyz(Vector3, f[3], f[4], f[5])))


def wrench_to_array(msg: WrenchStamped) -> Tuple[float, np.ndarray]:
    w = msg.wrench
    f, m = w.force, w.torque
    return from_stamp(msg.header.stamp), _arr((f.x, f.y, f.z, m.x, m.y, m.z), 'wrench')


# --- reference (base) -------------------------------------------------------------------------
def base_reference(t: float, position, quat_xyzw, zeta_d, zeta_d_dot) -> MultiDOFJointTrajectory:
    """``/aiauv/reference``: desired pose in ``world``, ``zeta_d`` and its derivative in the
    desired body frame (6 base components each)."""
    v = [float(x) for x in zeta_d[0:6]]
    a = [float(x) for x in zeta_d_dot[0:6]]
    transforms = [_pair(Transform, 'translation', _vec3(position), 'rotation', _quat(quat_xyzw))]
    velocities = [_pair(Twist, 'linear', _xyz(Vector3, v[0], v[1], v[2]),
                        'angular', _xyz(Vector3, v[3], v[4], v[5]))]
    accelerations = [_pair(Twist, 'linear', _xyz(Vector3, a[0], a[1], a[2]),
                           'angular', _xyz(Vector3, a[3], a[4], a[5]))]
    if _CHECK_FIELDS:
        pt = MultiDOFJointTrajectoryPoint(transforms=transforms, velocities=velocities,
                                          accelerations=accelerations,
                                          time_from_start=Duration(sec=0, nanosec=0))
        return MultiDOFJointTrajectory(header=_header(to_stamp(t), WORLD_FRAME),
                                       joint_names=[BASE_FRAME], points=[pt])
    pt = _new(MultiDOFJointTrajectoryPoint)
    pt._transforms, pt._velocities, pt._accelerations = transforms, velocities, accelerations
    pt._time_from_start, pt._check_fields = _time(0, 0, Duration), False
    msg = _new(MultiDOFJointTrajectory)
    msg._header, msg._joint_names = _header(to_stamp(t), WORLD_FRAME), [BASE_FRAME]
    msg._points, msg._check_fields = [pt], False
    return msg


def base_reference_to_arrays(msg: MultiDOFJointTrajectory):
    """``(t, position, quat_xyzw, zeta_d[6], zeta_d_dot[6])``; raises InvalidMessage."""
    if len(msg.points) != 1 or len(msg.points[0].transforms) != 1:
        raise InvalidMessage('reference: expected one point with one transform')
    pt = msg.points[0]
    if len(pt.velocities) != 1 or len(pt.accelerations) != 1:
        raise InvalidMessage('reference: expected one velocity and one acceleration')
    tr = pt.transforms[0]
    p = tr.translation
    pos = _arr((p.x, p.y, p.z), 'reference position')
    quat = _quat_arr(tr.rotation, 'reference orientation')

    def tw(t: Twist, what):
        lin, ang = t.linear, t.angular
        return _arr((lin.x, lin.y, lin.z, ang.x, ang.y, ang.z), what)
    return (from_stamp(msg.header.stamp), pos, quat, tw(pt.velocities[0], 'reference velocity'),
            tw(pt.accelerations[0], 'reference acceleration'))


# --- joint reference and observer state (JointTrajectory) ---------------------------------
def _traj_point(pos, vel, acc) -> JointTrajectoryPoint:
    if _CHECK_FIELDS:
        return JointTrajectoryPoint(positions=_darray(pos), velocities=_darray(vel),
                                    accelerations=_darray(acc),
                                    time_from_start=Duration(sec=0, nanosec=0))
    pt = _new(JointTrajectoryPoint)
    pt._positions, pt._velocities = _darray(pos), _darray(vel)
    pt._accelerations, pt._effort = _darray(acc), array.array('d')
    pt._time_from_start, pt._check_fields = _time(0, 0, Duration), False
    return pt


def joint_trajectory(t: float, names: Sequence[str], points) -> JointTrajectory:
    """A JointTrajectory with ``points = [(pos, vel, acc), ...]``, all ``time_from_start = 0``."""
    if _CHECK_FIELDS:
        return JointTrajectory(header=_header(to_stamp(t), ''), joint_names=list(names),
                               points=[_traj_point(*p) for p in points])
    msg = _new(JointTrajectory)
    msg._header, msg._joint_names = _header(to_stamp(t), ''), list(names)
    msg._points, msg._check_fields = [_traj_point(*p) for p in points], False
    return msg


def joint_trajectory_to_arrays(msg: JointTrajectory, names: Sequence[str], n_points: int = 1):
    """``(t, [(pos, vel, acc), ...])`` reordered to ``names``; raises InvalidMessage."""
    got = msg.joint_names
    order = name_order(got, names, 'joint trajectory')
    points = msg.points
    if len(points) != n_points:
        raise InvalidMessage(f'joint trajectory: expected {n_points} point(s), got {len(points)}')
    n_got = len(got)
    pts = []
    for k, pt in enumerate(points):
        arrs = []
        for f in ('positions', 'velocities', 'accelerations'):
            vals = getattr(pt, f)
            if len(vals) != n_got:
                raise InvalidMessage(f'joint trajectory: point {k} {f} has {len(vals)} values')
            a = _arr(vals, f'point {k} {f}')
            arrs.append(a if order is None else a[order])
        pts.append(tuple(arrs))
    return from_stamp(msg.header.stamp), pts
