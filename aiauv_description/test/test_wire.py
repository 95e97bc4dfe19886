"""aiauv_description.ros.wire: the nodes' raw CDR path must be the standard serialization.

Checked against two independent implementations: rclpy's own (de)serialization (rmw_fastrtps)
and the project's introspection-based CdrEncoder (byte for byte); and against the message-object
parsers of aiauv_description.ros.messages (same numbers, same rejections).
"""
import math

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message

from aiauv_description.ros import messages as M
from aiauv_description import recording as R
from aiauv_description.ros import wire as W

JOINTS = [f'joint_{i}' for i in range(1, 9)]
THRUSTERS = [f'thruster_{i}' for i in range(1, 8)]


def _quat(rng):
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def _cases(rng, frame):
    """(name, messages builder, wire builder, args, kwargs, messages parser, wire parser,
    parser args) for every hot-path type; ``frame`` varies the alignment after the header."""
    n = int(rng.integers(1, 9))
    names = list(rng.permutation(JOINTS))[:n]
    return [
        ('odometry', M.odometry, W.odometry,
         (rng.normal(), rng.normal(size=3), _quat(rng), rng.normal(size=3), rng.normal(size=3)),
         dict(covariance_pose=rng.normal(size=36), covariance_twist=rng.normal(size=36),
              frame_id=frame, child_frame_id=frame[::-1] + 'x'),
         M.odometry_to_arrays, W.odometry_to_arrays, ()),
        ('pose', M.pose_stamped, W.pose_stamped, (abs(rng.normal()), rng.normal(size=3),
                                                  _quat(rng)), dict(frame_id=frame),
         M.pose_stamped_to_arrays, W.pose_stamped_to_arrays, ()),
        ('joint_state', M.joint_state, W.joint_state,
         (abs(rng.normal()), names, rng.normal(size=n), rng.normal(size=n), rng.normal(size=n)),
         {}, M.joint_state_to_arrays, W.joint_state_to_arrays, (sorted(names),)),
        ('joint_state_effort_only', M.joint_state, W.joint_state,
         (abs(rng.normal()), THRUSTERS, None, None, rng.normal(size=7)), {},
         M.joint_state_to_arrays, W.joint_state_to_arrays, (THRUSTERS,)),
        ('wrench', M.wrench_stamped, W.wrench_stamped, (abs(rng.normal()), rng.normal(size=6)),
         dict(frame_id=frame), M.wrench_to_array, W.wrench_to_array, ()),
        ('reference', M.base_reference, W.base_reference,
         (abs(rng.normal()), rng.normal(size=3), _quat(rng), rng.normal(size=6),
          rng.normal(size=6)), {}, M.base_reference_to_arrays, W.base_reference_to_arrays, ()),
        ('joint_trajectory', M.joint_trajectory, W.joint_trajectory,
         (abs(rng.normal()), names, [tuple(rng.normal(size=n) for _ in range(3))
                                     for _ in range(2)]), {},
         M.joint_trajectory_to_arrays, W.joint_trajectory_to_arrays, (sorted(names), 2)),
    ]


def _equal(a, b) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_equal(a[k], b[k]) for k in a)
    if isinstance(a, (tuple, list)):
        return len(a) == len(b) and all(_equal(x, y) for x, y in zip(a, b))
    if a is None or b is None:
        return a is None and b is None
    return np.array_equal(np.asarray(a), np.asarray(b))


@pytest.mark.parametrize('seed', range(6))
def test_bytes_equal_the_standard_serialization_both_ways(seed):
    rng = np.random.default_rng(seed)
    frame = 'abcdefghi'[:seed + 1] if seed else ''   # header string lengths 0..6: every padding
    for name, mb, wb, args, kw, mp, wp, pargs in _cases(rng, frame):
        msg = mb(*args, **kw)
        data = wb(*args, **kw)
        assert data == R.serialize(msg), name                   # byte for byte
        assert deserialize_message(data, type(msg)) == msg, name    # rmw reads ours
        theirs = serialize_message(msg)                          # we read rmw's
        assert _equal(wp(theirs, *pargs), mp(msg, *pargs)), name
        assert _equal(wp(data, *pargs), mp(msg, *pargs)), name
        assert W.stamp_ns(data) == M.stamp_ns(msg.header.stamp), name
        assert W.stamp(data) == M.from_stamp(msg.header.stamp), name  # the same float
        assert W.header(theirs)[1] == msg.header.frame_id, name


def test_clock_and_empty_trajectory():
    assert W.clock(12.345) == R.serialize(M.clock(12.345))
    assert W.stamp(W.clock(12.345)) == M.from_stamp(M.clock(12.345).clock)
    from trajectory_msgs.msg import JointTrajectory
    msg = deserialize_message(W.joint_trajectory(1.5, JOINTS, []), JointTrajectory)
    assert list(msg.joint_names) == JOINTS and len(msg.points) == 0
    assert M.from_stamp(msg.header.stamp) == 1.5


def test_invalid_content_is_rejected_like_the_message_parsers():
    q = [0.0, 0.0, 0.0, 1.0]
    bad = [
        (W.odometry(0.0, [np.nan, 0, 0], q, [0] * 3, [0] * 3), W.odometry_to_arrays, ()),
        (W.odometry(0.0, [0, 0, 0], [0, 0, 0, 2.0], [0] * 3, [0] * 3), W.odometry_to_arrays, ()),
        (W.pose_stamped(0.0, [0, math.inf, 0], q), W.pose_stamped_to_arrays, ()),
        (W.wrench_stamped(0.0, [0, 0, 0, 0, 0, np.nan]), W.wrench_to_array, ()),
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


def test_malformed_bytes_raise_invalid_message_at_every_cut():
    rng = np.random.default_rng(7)
    for name, _mb, wb, args, kw, _mp, wp, pargs in _cases(rng, 'frame'):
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
    odo = serialize_message(M.odometry(1.0, p, q, np.zeros(3), np.zeros(3)))
    ns, pq = W.odometry_pose(odo)
    assert ns == 1_000_000_000 and np.array_equal(pq, np.r_[p, q], equal_nan=True)
    w = rng.normal(size=6)
    assert W.wrench_values(serialize_message(M.wrench_stamped(2.0, w)))[1] == tuple(w)
    js = serialize_message(M.joint_state(3.0, THRUSTERS, None, None, np.arange(7.0)))
    assert W.joint_state_fields(js) == (3_000_000_000, THRUSTERS, (), (), tuple(np.arange(7.0)))
    ref = serialize_message(M.base_reference(4.0, p, q, np.zeros(6), np.zeros(6)))
    assert np.array_equal(W.base_reference_pose(ref)[1], np.r_[p, q], equal_nan=True)
    jt = serialize_message(M.joint_trajectory(5.0, JOINTS, [(np.arange(8.0),) * 3]))
    assert W.joint_trajectory_positions(jt) == (5_000_000_000, JOINTS, tuple(np.arange(8.0)))
    assert W.joint_trajectory_positions(W.joint_trajectory(5.0, JOINTS, []))[2] is None
    with pytest.raises(M.InvalidMessage):
        W.odometry_pose(odo[:40])
