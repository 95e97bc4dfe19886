"""The per-tick fast paths against their references (speed work must not change a number).

* message builders (slots filled directly) == the generated constructors, and survive a CDR
  round trip through rclpy's own serializer;
* parsers reject NaN/inf and accept a finite vector whose sum overflows;
* T(q) from joint placements and plain floats == Pinocchio's framesForwardKinematics +
  numpy.cross, bit for bit, on both vehicles;
* quat_mul without np.cross == the numpy expression, bit for bit.
"""
import numpy as np
import pinocchio as pin
import pytest
from geometry_msgs.msg import Point, Pose, PoseStamped, Quaternion, Vector3, Wrench, WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState

from aiauv_description.ros import messages as m
from aiauv_description.model import build_model
from aiauv_description.rotations import quat_mul
from aiauv_description.thrusters import thruster_configuration
from aiauv_description.vehicle import load_vehicle, package_config

NAMES = [f'joint_{i}' for i in range(1, 9)]


def _unit(rng):
    p = rng.normal(size=4)
    return p / np.linalg.norm(p)


def test_builders_equal_generated_constructors_and_round_trip():
    rng = np.random.default_rng(3)
    for _ in range(20):
        t = float(rng.uniform(0, 900))
        p, q, v, w = rng.normal(size=3), _unit(rng), rng.normal(size=3), rng.normal(size=3)
        cov = rng.normal(size=(6, 6))
        ref = Odometry()
        ref.header.stamp = m.to_stamp(t)
        ref.header.frame_id, ref.child_frame_id = 'world', 'base_link'
        ref.pose.pose.position = Point(x=p[0], y=p[1], z=p[2])
        ref.pose.pose.orientation = Quaternion(x=q[0], y=q[1], z=q[2], w=q[3])
        ref.twist.twist.linear = Vector3(x=v[0], y=v[1], z=v[2])
        ref.twist.twist.angular = Vector3(x=w[0], y=w[1], z=w[2])
        ref.pose.covariance = [float(c) for c in cov.reshape(36)]
        fast = m.odometry(t, p, q, v, w, covariance_pose=cov)
        assert fast == ref
        js_ref = JointState(name=NAMES, position=[float(x) for x in p.tolist() * 2 + [1.0, 2.0]])
        js_ref.header.stamp = m.to_stamp(t)
        js = m.joint_state(t, NAMES, js_ref.position)
        assert js == js_ref
        wr = WrenchStamped(wrench=Wrench(force=Vector3(x=v[0], y=v[1], z=v[2]),
                                         torque=Vector3(x=w[0], y=w[1], z=w[2])))
        wr.header.stamp, wr.header.frame_id = m.to_stamp(t), 'base_link'
        assert m.wrench_stamped(t, np.concatenate([v, w])) == wr
        ps = PoseStamped(pose=Pose(position=Point(x=p[0], y=p[1], z=p[2]),
                                   orientation=Quaternion(x=q[0], y=q[1], z=q[2], w=q[3])))
        ps.header.stamp, ps.header.frame_id = m.to_stamp(t), 'world'
        assert m.pose_stamped(t, p, q) == ps
        for msg in (fast, js, m.wrench_stamped(t, np.concatenate([v, w])), m.pose_stamped(t, p, q),
                    m.base_reference(t, p, q, rng.normal(size=6), rng.normal(size=6)),
                    m.joint_trajectory(t, NAMES, [(rng.normal(size=8),) * 3]), m.clock(t)):
            assert deserialize_message(serialize_message(msg), type(msg)) == msg


def test_parsers_reject_non_finite_and_accept_overflowing_sums():
    bad = m.odometry(0.0, [0.0, np.nan, 0.0], [0, 0, 0, 1], [0, 0, 0], [0, 0, 0])
    with pytest.raises(m.InvalidMessage, match='odometry position: NaN or inf'):
        m.odometry_to_arrays(bad)
    with pytest.raises(m.InvalidMessage, match='wrench: NaN or inf'):
        m.wrench_to_array(m.wrench_stamped(0.0, [0, 0, 0, 0, 0, -np.inf]))
    with pytest.raises(m.InvalidMessage, match='joint state velocity: NaN or inf'):
        m.joint_state_to_arrays(m.joint_state(0.0, NAMES, np.zeros(8), [np.inf, -np.inf] * 4),
                                NAMES)
    big = m.joint_state(0.0, NAMES, [1e308] * 8)         # finite values, their sum overflows
    assert np.all(m.joint_state_to_arrays(big, NAMES)['position'] == 1e308)
    # reordering by name still works after the order cache has seen the identity order
    rev = m.joint_state(0.0, NAMES[::-1], np.arange(8.0))
    assert list(m.joint_state_to_arrays(rev, NAMES)['position']) == list(np.arange(8.0)[::-1])


@pytest.mark.parametrize('vehicle', [None, 'small_5link.yaml'])
def test_thruster_configuration_matches_pinocchio_frames_bit_for_bit(vehicle):
    spec = load_vehicle(package_config('aiauv_description', vehicle) if vehicle else None)
    am = build_model(spec)
    data = am.model.createData()
    rng = np.random.default_rng(5)
    for _ in range(200):
        q = rng.normal(size=spec.n_joints) * rng.choice([0.01, 0.5, 2.0])
        pin.framesForwardKinematics(am.model, data, am.neutral(q, position=(0.0, 0.0, 0.0)))
        ref = np.empty((6, spec.n_thrusters))
        for j, fid in enumerate(am.thruster_frame_ids):
            d = data.oMf[fid].rotation[:, 0]
            ref[0:3, j], ref[3:6, j] = d, np.cross(data.oMf[fid].translation, d)
        T = thruster_configuration(am, q)
        assert T.flags.c_contiguous and np.array_equal(T, ref)


def test_quat_mul_matches_the_numpy_expression_bit_for_bit():
    rng = np.random.default_rng(7)
    for _ in range(2000):
        a, b = rng.normal(size=4) * 10.0 ** rng.uniform(-3, 3), rng.normal(size=4)
        av, bv = a[:3], b[:3]
        v = a[3] * bv + b[3] * av + np.cross(av, bv)
        ref = np.array([v[0], v[1], v[2], a[3] * b[3] - av @ bv])
        assert np.array_equal(quat_mul(a, b), ref)
