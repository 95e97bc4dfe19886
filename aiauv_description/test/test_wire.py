"""aiauv_description.messages.wire: the one message layer must be the standard serialization.

Each case builds the same message twice: as wire's bytes, and as a message object field by
field with the generated constructors (the oracle, here in the test). Checked against two
independent implementations: rclpy's own (de)serialization (rmw_fastrtps) both ways, and
mcap_ros2's dynamic encoder (the one behind ``recording.serialize``), byte for byte; the parsers
return the numbers the oracle was built from. The object forms of ``messages.objects`` are wire
behind rclpy's serialization: checked against the same oracles.
"""
import math

import numpy as np
import pytest
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import (
    Point,
    Pose,
    PoseStamped,
    PoseWithCovariance,
    Quaternion,
    Transform,
    Twist,
    TwistWithCovariance,
    Vector3,
    Wrench,
    WrenchStamped,
)
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Header
from trajectory_msgs.msg import (
    JointTrajectory,
    JointTrajectoryPoint,
    MultiDOFJointTrajectory,
    MultiDOFJointTrajectoryPoint,
)

from aiauv_description import recording as R
from aiauv_description.messages import fields as WF
from aiauv_description.messages import wire as W
from aiauv_description.ros import message_objects as M

JOINTS = [f'joint_{i}' for i in range(1, 9)]
THRUSTERS = [f'thruster_{i}' for i in range(1, 8)]


# --- oracles: message objects from the generated constructors -------------------------------
def _stamp(t):
    ns = int(round(t * 1e9))
    return Time(sec=ns // 10**9, nanosec=ns % 10**9)


def _sec(t):
    """The stamp time [s] a parser gives back for a message built at ``t``."""
    st = _stamp(t)
    return st.sec + st.nanosec * 1e-9


def _v3(v):
    return Vector3(x=float(v[0]), y=float(v[1]), z=float(v[2]))


def _pose(p, q):
    return Pose(position=Point(x=float(p[0]), y=float(p[1]), z=float(p[2])),
                orientation=Quaternion(x=float(q[0]), y=float(q[1]), z=float(q[2]),
                                       w=float(q[3])))


def _odometry(t, p, q, v, w, covariance_pose=None, covariance_twist=None, frame_id='world',
              child_frame_id='base_link'):
    msg = Odometry(header=Header(stamp=_stamp(t), frame_id=frame_id),
                   child_frame_id=child_frame_id,
                   pose=PoseWithCovariance(pose=_pose(p, q)),
                   twist=TwistWithCovariance(twist=Twist(linear=_v3(v), angular=_v3(w))))
    if covariance_pose is not None:
        msg.pose.covariance = [float(c) for c in covariance_pose]
    if covariance_twist is not None:
        msg.twist.covariance = [float(c) for c in covariance_twist]
    return msg


def _pose_stamped(t, p, q, frame_id='world'):
    return PoseStamped(header=Header(stamp=_stamp(t), frame_id=frame_id), pose=_pose(p, q))


def _joint_state(t, names, position=None, velocity=None, effort=None):
    f = lambda v: [] if v is None else [float(x) for x in v]  # noqa: E731
    return JointState(header=Header(stamp=_stamp(t)), name=list(names), position=f(position),
                      velocity=f(velocity), effort=f(effort))


def _wrench(t, tau, frame_id='base_link'):
    return WrenchStamped(header=Header(stamp=_stamp(t), frame_id=frame_id),
                         wrench=Wrench(force=_v3(tau[0:3]), torque=_v3(tau[3:6])))


def _reference(t, p, q, zeta, zeta_dot):
    tr = Transform(translation=_v3(p), rotation=_pose(p, q).orientation)
    pt = MultiDOFJointTrajectoryPoint(
        transforms=[tr], velocities=[Twist(linear=_v3(zeta[0:3]), angular=_v3(zeta[3:6]))],
        accelerations=[Twist(linear=_v3(zeta_dot[0:3]), angular=_v3(zeta_dot[3:6]))],
        time_from_start=Duration())
    return MultiDOFJointTrajectory(header=Header(stamp=_stamp(t), frame_id='world'),
                                   joint_names=['base_link'], points=[pt])


def _trajectory(t, names, points):
    f = lambda v: [float(x) for x in v]  # noqa: E731
    return JointTrajectory(header=Header(stamp=_stamp(t)), joint_names=list(names), points=[
        JointTrajectoryPoint(positions=f(a), velocities=f(b), accelerations=f(c))
        for a, b, c in points])


def _quat(rng):
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def _cases(rng, frame):
    """(name, wire builder, args, kwargs, oracle message, wire parser, parser args, expected
    parse) for every hot-path type; ``frame`` varies the alignment after the header."""
    n = int(rng.integers(1, 9))
    names = list(rng.permutation(JOINTS))[:n]
    order = [names.index(x) for x in sorted(names)]      # parsers reorder to the asked names
    t = abs(rng.normal())
    p, q, v, w = rng.normal(size=3), _quat(rng), rng.normal(size=3), rng.normal(size=3)
    cp, ct = rng.normal(size=36), rng.normal(size=36)
    js = [rng.normal(size=n) for _ in range(3)]
    f7, tau, z, zd = rng.normal(size=7), rng.normal(size=6), rng.normal(size=6), rng.normal(size=6)
    pts = [tuple(rng.normal(size=n) for _ in range(3)) for _ in range(2)]
    odo_kw = dict(covariance_pose=cp, covariance_twist=ct, frame_id=frame,
                  child_frame_id=frame[::-1] + 'x')
    return [
        ('odometry', W.odometry, (t, p, q, v, w), odo_kw, _odometry(t, p, q, v, w, **odo_kw),
         W.odometry_to_arrays, (), (_sec(t), p, q, v, w)),
        ('pose', W.pose_stamped, (t, p, q), dict(frame_id=frame), _pose_stamped(t, p, q, frame),
         W.pose_stamped_to_arrays, (), (_sec(t), p, q)),
        ('joint_state', W.joint_state, (t, names, *js), {}, _joint_state(t, names, *js),
         W.joint_state_to_arrays, (sorted(names),),
         dict(zip(('position', 'velocity', 'effort'), (a[order] for a in js)))),
        ('joint_state_effort_only', W.joint_state, (t, THRUSTERS, None, None, f7), {},
         _joint_state(t, THRUSTERS, effort=f7), W.joint_state_to_arrays, (THRUSTERS,),
         dict(position=None, velocity=None, effort=f7)),
        ('wrench', W.wrench_stamped, (t, tau), dict(frame_id=frame), _wrench(t, tau, frame),
         W.wrench_to_array, (), (_sec(t), tau)),
        ('reference', W.base_reference, (t, p, q, z, zd), {}, _reference(t, p, q, z, zd),
         W.base_reference_to_arrays, (), (_sec(t), p, q, z, zd)),
        ('joint_trajectory', W.joint_trajectory, (t, names, pts), {}, _trajectory(t, names, pts),
         W.joint_trajectory_to_arrays, (sorted(names), 2),
         (_sec(t), [tuple(a[order] for a in pt) for pt in pts])),
    ]


def _equal(a, b) -> bool:
    """Exact equality of nested results; quaternions (unit, renormalised) to 1 ulp."""
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_equal(a[k], b[k]) for k in a)
    if isinstance(a, (tuple, list)):
        return len(a) == len(b) and all(_equal(x, y) for x, y in zip(a, b))
    if a is None or b is None:
        return a is None and b is None
    a, b = np.asarray(a, float), np.asarray(b, float)
    return a.shape == b.shape and np.allclose(a, b, rtol=2.3e-16, atol=0.0)


@pytest.mark.parametrize('seed', range(6))
def test_bytes_equal_the_standard_serialization_both_ways(seed):
    rng = np.random.default_rng(seed)
    frame = 'abcdefghi'[:seed + 1] if seed else ''   # header string lengths 0..6: every padding
    for name, wb, args, kw, msg, wp, pargs, expected in _cases(rng, frame):
        data = wb(*args, **kw)
        assert data == R.serialize(msg), name                       # mcap_ros2, byte for byte
        assert deserialize_message(data, type(msg)) == msg, name    # rmw reads ours
        theirs = serialize_message(msg)                              # we read rmw's
        assert _equal(wp(theirs, *pargs), expected), name
        assert _equal(wp(data, *pargs), expected), name
        # every byte rmw initialised equals ours (rmw leaves padding and slack uninitialised)
        assert len(theirs) >= len(data), name
        assert all(x == y for x, y in zip(data, theirs) if x), name
        assert W.stamp_ns(data) == M.stamp_ns(msg.header.stamp), name
        assert W.stamp(data) == M.from_stamp(msg.header.stamp), name  # the same float
        assert W.header(theirs)[1] == msg.header.frame_id, name


def test_message_objects_are_wire_behind_rclpy():
    """messages.objects' object forms: the oracle's message, and the oracle's numbers."""
    rng = np.random.default_rng(9)
    forms = {'odometry': (M.odometry, M.odometry_to_arrays),
             'pose': (M.pose_stamped, M.pose_stamped_to_arrays),
             'joint_state': (M.joint_state, M.joint_state_to_arrays),
             'joint_state_effort_only': (M.joint_state, M.joint_state_to_arrays),
             'wrench': (M.wrench_stamped, M.wrench_to_array),
             'reference': (M.base_reference, M.base_reference_to_arrays),
             'joint_trajectory': (M.joint_trajectory, M.joint_trajectory_to_arrays)}
    for name, _wb, args, kw, msg, _wp, pargs, expected in _cases(rng, 'frame'):
        build, parse = forms[name]
        assert build(*args, **kw) == msg, name
        assert _equal(parse(msg, *pargs), expected), name
    assert M.clock(12.345) == Clock(clock=_stamp(12.345))
    with pytest.raises(M.InvalidMessage, match='wrench: NaN or inf'):
        M.wrench_to_array(_wrench(0.0, [0, 0, 0, 0, 0, -np.inf]))


def test_clock_and_empty_trajectory():
    assert W.clock(12.345) == R.serialize(Clock(clock=_stamp(12.345)))
    assert W.stamp(W.clock(12.345)) == _sec(12.345)
    msg = deserialize_message(W.joint_trajectory(1.5, JOINTS, []), JointTrajectory)
    assert list(msg.joint_names) == JOINTS and len(msg.points) == 0
    assert M.from_stamp(msg.header.stamp) == 1.5


def test_invalid_content_is_rejected():
    q = [0.0, 0.0, 0.0, 1.0]
    bad = [
        (W.odometry(0.0, [np.nan, 0, 0], q, [0] * 3, [0] * 3), W.odometry_to_arrays, ()),
        (W.odometry(0.0, [0, 0, 0], [0, 0, 0, 2.0], [0] * 3, [0] * 3), W.odometry_to_arrays, ()),
        (W.pose_stamped(0.0, [0, math.inf, 0], q), W.pose_stamped_to_arrays, ()),
        (W.wrench_stamped(0.0, [0, 0, 0, 0, 0, np.nan]), W.wrench_to_array, ()),
        (W.joint_state(0.0, JOINTS, np.zeros(8), [np.inf, -np.inf] * 4), W.joint_state_to_arrays,
         (JOINTS,)),                                                          # non-finite
        (W.joint_state(0.0, THRUSTERS[:6], effort=np.zeros(6)), W.joint_state_to_arrays,
         (THRUSTERS,)),                                                       # missing name
        (W.joint_state(0.0, THRUSTERS + ['x'], effort=np.zeros(8)), W.joint_state_to_arrays,
         (THRUSTERS,)),                                                       # unknown name
        (W.joint_state(0.0, THRUSTERS, effort=np.zeros(6)), W.joint_state_to_arrays,
         (THRUSTERS,)),                                                       # wrong length
        (W.joint_state(0.0, THRUSTERS, position=np.zeros(7)), W.joint_state_to_arrays,
         (THRUSTERS, ('effort',), ('effort',))),                              # required empty
        (W.joint_trajectory(0.0, JOINTS, [(np.zeros(8), np.zeros(8), np.zeros(7))]),
         W.joint_trajectory_to_arrays, (JOINTS, 1)),
        (W.joint_trajectory(0.0, JOINTS, []), W.joint_trajectory_to_arrays, (JOINTS, 1)),
    ]
    for data, parse, args in bad:
        with pytest.raises(M.InvalidMessage):
            parse(data, *args)
    # finite values whose sum overflows are accepted (the finiteness check sums first)
    big = W.joint_state(0.0, JOINTS, [1e308] * 8)
    assert np.all(W.joint_state_to_arrays(big, JOINTS)['position'] == 1e308)


def test_malformed_bytes_raise_invalid_message_at_every_cut():
    rng = np.random.default_rng(7)
    for _name, wb, args, kw, _msg, wp, pargs, _exp in _cases(rng, 'frame'):
        data = wb(*args, **kw)
        for cut in range(len(data)):
            with pytest.raises(M.InvalidMessage):
                wp(data[:cut], *pargs)
        with pytest.raises(M.InvalidMessage):
            wp(b'\x01\x00' + data[2:], *pargs)    # big endian / not CDR
    # a corrupt string count cannot make the parser allocate or loop for long
    data = bytearray(W.joint_state(0.0, THRUSTERS, effort=np.zeros(7)))
    data[20:24] = (2 ** 31).to_bytes(4, "little")   # the name count (after the empty frame id)
    with pytest.raises(M.InvalidMessage):
        W.joint_state_to_arrays(bytes(data), THRUSTERS)


def test_reordered_names_are_reordered():
    rng = np.random.default_rng(3)
    values = rng.normal(size=8)
    assert np.array_equal(W.joint_state_to_arrays(W.joint_state(0.0, JOINTS, values), JOINTS)[
        'position'], values)                         # the identity order, now cached
    shuffled = list(rng.permutation(8))
    data = W.joint_state(0.0, [JOINTS[i] for i in shuffled], position=values[shuffled])
    got = W.joint_state_to_arrays(data, JOINTS, fields=('position',))['position']
    assert np.array_equal(got, values)
    data = W.joint_trajectory(0.0, [JOINTS[i] for i in shuffled],
                              [(values[shuffled], 2 * values[shuffled], 3 * values[shuffled])])
    _t, pts = W.joint_trajectory_to_arrays(data, JOINTS, 1)
    assert np.array_equal(pts[0][0], values) and np.array_equal(pts[0][2], 3 * values)


def test_unchecked_fields_for_reports_pass_nan_through():
    """The report's accessors return the raw fields (NaN kept: the report counts them)."""
    rng = np.random.default_rng(11)
    p, q = rng.normal(size=3), _quat(rng)
    p[1] = np.nan
    odo = serialize_message(_odometry(1.0, p, q, np.zeros(3), np.zeros(3)))
    ns, pq = WF.odometry_pose(odo)
    assert ns == 1_000_000_000 and np.array_equal(pq, np.r_[p, q], equal_nan=True)
    w = rng.normal(size=6)
    assert WF.wrench_values(serialize_message(_wrench(2.0, w)))[1] == tuple(w)
    js = serialize_message(_joint_state(3.0, THRUSTERS, effort=np.arange(7.0)))
    assert WF.joint_state_fields(js) == (3_000_000_000, THRUSTERS, (), (), tuple(np.arange(7.0)))
    ref = serialize_message(_reference(4.0, p, q, np.zeros(6), np.zeros(6)))
    assert np.array_equal(WF.base_reference_pose(ref)[1], np.r_[p, q], equal_nan=True)
    jt = serialize_message(_trajectory(5.0, JOINTS, [(np.arange(8.0),) * 3]))
    assert WF.joint_trajectory_positions(jt) == (5_000_000_000, JOINTS, tuple(np.arange(8.0)))
    assert WF.joint_trajectory_positions(W.joint_trajectory(5.0, JOINTS, []))[2] is None
    with pytest.raises(M.InvalidMessage):
        WF.odometry_pose(odo[:40])
