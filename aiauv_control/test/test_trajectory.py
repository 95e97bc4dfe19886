"""Reference trajectory: filter = Fossen's 3rd-order model, consistency, schedule, moving head."""
import math

import numpy as np
import pytest

from aiauv_control.scenario import case
from aiauv_control.trajectory import (
    ReferenceSchedule,
    Trajectory,
    TrajectoryParams,
    load_trajectory_params,
)
from aiauv_description.rotations import euler_to_quat, quat_to_rot


@pytest.fixture(scope='module')
def c_traj():
    return case('c_shape', 'gsta').trajectory()


def test_closed_form_equals_the_third_order_reference_model_ode():
    """x''' = w^3 (r - x) - 3 w^2 x' - 3 w x'' integrated by RK4 gives the same trajectory."""
    sched = ReferenceSchedule(np.zeros(6), [(2.0, {0: 1.0}), (9.0, {0: -0.5})], np.zeros(2))
    tc = 2.0
    tr = Trajectory(sched, TrajectoryParams(tc, tc, tc))
    w = 1.0 / tc
    def f(t, s):
        r = 0.0 if t < 2.0 else (1.0 if t < 9.0 else -0.5)
        return np.array([s[1], s[2], w ** 3 * (r - s[0]) - 3 * w ** 2 * s[1] - 3 * w * s[2]])
    s, h = np.zeros(3), 1e-3
    worst = 0.0
    for k in range(20000):
        t = k * h
        # RK4 with the setpoint of the step's start (steps land on grid points)
        k1 = f(t, s)
        k2 = f(t, s + h / 2 * k1)
        k3 = f(t, s + h / 2 * k2)
        k4 = f(t, s + h * k3)
        s = s + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if k % 100 == 99:
            ref = tr.sample(t + h)
            worst = max(worst, abs(ref.position[0] - s[0]), abs(ref.eta1_d_dot[0] - s[1]),
                        abs(ref.eta1_d_ddot[0] - s[2]))
    assert worst < 1e-6


def test_zeta_d_consistent_with_pose(c_traj):
    """Finite differences: eta1_d' = R_d v_d, R_d^T R_d' = S(w_d), zeta_d' = zeta_d_dot,
    joint rates — at times inside every transition of the schedule."""
    h = 1e-4
    for t in (103.0, 110.0, 305.0, 452.0, 604.0):
        r0, rp, rm = c_traj.sample(t), c_traj.sample(t + h), c_traj.sample(t - h)
        Rd = quat_to_rot(r0.quat_xyzw)
        assert np.allclose((rp.position - rm.position) / (2 * h), Rd @ r0.zeta_d[:3], atol=1e-8)
        dR = (quat_to_rot(rp.quat_xyzw) - quat_to_rot(rm.quat_xyzw)) / (2 * h)
        W = Rd.T @ dR
        assert np.allclose([W[2, 1], W[0, 2], W[1, 0]], r0.zeta_d[3:], atol=1e-8)
        assert np.allclose((rp.zeta_d - rm.zeta_d) / (2 * h), r0.zeta_d_dot, atol=1e-7)


def test_schedule_switching_times_and_values(c_traj):
    """Fig. 1: nothing moves before 100 s; x, y, yaw change at 100 s; z, pitch at 300 s (to the
    paper's 10 deg nose up = -10 deg FLU pitch); x, yaw, pitch at 450 s; x, y, z at 600 s."""
    r = c_traj.sample(99.99)
    assert np.allclose(r.position, [0, 0, -0.6]) and np.allclose(r.zeta_d, 0)
    r = c_traj.sample(299.0)
    assert np.allclose(r.position, [1.0, -0.5, -0.6], atol=1e-9)
    assert np.allclose(np.degrees(r.eta2_d), [0, 0, -30], atol=1e-7)
    r = c_traj.sample(449.0)
    assert np.allclose(r.position[2], -0.9, atol=1e-8)
    assert math.isclose(np.degrees(r.eta2_d[1]), -10.0, abs_tol=1e-6)
    # nose up in world: the body x axis points upwards
    assert quat_to_rot(r.quat_xyzw)[2, 0] > 0.17
    r = c_traj.sample(599.0)
    assert np.allclose(r.position, [0.5, -0.5, -0.9], atol=1e-8) and abs(r.eta2_d[1]) < 1e-8
    r = c_traj.sample(899.0)
    assert np.allclose(r.position, [0.0, 0.0, -0.6], atol=1e-8)
    # continuity across a switching time (position, velocity and acceleration)
    a, b = c_traj.sample(100.0 - 1e-9), c_traj.sample(100.0 + 1e-9)
    assert np.allclose(a.position, b.position, atol=1e-9)
    assert np.allclose(a.zeta_d, b.zeta_d, atol=1e-9)
    assert np.allclose(a.zeta_d_dot, b.zeta_d_dot, atol=1e-8)


def test_sample_is_a_pure_function_of_t(c_traj):
    a = c_traj.sample(612.34)
    for t in (5.0, 800.0, 100.0, 612.0):
        c_traj.sample(t)
    b = c_traj.sample(612.34)
    assert np.array_equal(a.position, b.position) and np.array_equal(a.zeta_d_dot, b.zeta_d_dot)


def test_moving_head_cycle():
    """Sec. V-B2: q7, q8 start at the C-shape values, step every 50 s from 50 s through their
    four setpoints (repeated); the other joints stay; rates are finite differences of q."""
    tr = case('c_shape_moving_head', 'gsta').trajectory()
    sp = np.array([[0.0, -45.0], [-45.0, 0.0], [0.0, 45.0], [45.0, 0.0]])
    assert np.allclose(np.degrees(tr.sample(49.9).q_d), [-45, 0, -45, 0, -45, 0, -45, 0])
    for k in range(10):
        q = np.degrees(tr.sample(50.0 + 50.0 * k + 49.0).q_d)
        assert np.allclose(q[6:], sp[k % 4], atol=1e-3), (k, q)
        assert np.allclose(q[:6], [-45, 0, -45, 0, -45, 0])
    h = 1e-4
    for t in (52.0, 101.0, 260.0):
        r = tr.sample(t)
        assert np.allclose((tr.sample(t + h).q_d - tr.sample(t - h).q_d) / (2 * h), r.q_d_dot,
                           atol=1e-8)
        assert np.allclose((tr.sample(t + h).q_d_dot - tr.sample(t - h).q_d_dot) / (2 * h),
                           r.q_d_ddot, atol=1e-7)


def test_runtime_setpoint_is_filtered_and_turns_the_short_way():
    sched = ReferenceSchedule(np.array([0, 0, -1.0, 0, 0, math.radians(170)]), [], np.zeros(8))
    tr = Trajectory(sched)
    tr.set_setpoint(10.0, [1.0, 2.0, -1.5], euler_to_quat([0, 0, math.radians(-170)]))
    assert np.allclose(tr.sample(9.99).position, [0, 0, -1.0])
    r = tr.sample(10.0 + 1e-6)
    assert np.allclose(r.position, [0, 0, -1.0], atol=1e-9)      # continuous
    end = tr.sample(200.0)
    assert np.allclose(end.position, [1.0, 2.0, -1.5], atol=1e-9)
    assert math.isclose(np.degrees(end.eta2_d[2]), 190.0, abs_tol=1e-6)   # +20 deg, not -340
    with pytest.raises(ValueError, match='setpoint'):
        tr.set_setpoint(20.0, [np.nan, 0, 0], [0, 0, 0, 1])


def test_params_file_and_bad_values():
    p = load_trajectory_params()
    assert p.time_constant_position > 0
    with pytest.raises(ValueError, match='time_constant_joints'):
        load_trajectory_params(overrides={'time_constant_joints': -1.0})
    with pytest.raises(ValueError, match='time_constnt'):
        load_trajectory_params(overrides={'time_constnt': 1.0})
