"""The per-tick fast paths of the loop's cores equal their readable references.

Law A in plain floats against its matrix form (Eqs. 9, 11, 15, 18, 20, 25), the GSTA's
shared evaluation against Eqs. (20)-(21) term by term, the trajectory against its numpy form,
R(p) written out against ``I + 2 eta S + 2 S^2``: over random states, including the branches
(hemisphere flip, eta below eta_min, saturated allocation), to 1e-10 (rounding only).
"""
import numpy as np
import pytest

from aiauv_control.gsta import Gsta, phi_1, phi_2
from aiauv_control.law_a import GstaLaw
from aiauv_control.law_io import BaseReference, Estimate, JointMeasurement, JointReference
from aiauv_control.scenario import load_scenario, shipped_scenarios
from aiauv_control.trajectory import FORGET, Channel, Trajectory, step_sum
from aiauv_description import rotations as r
from aiauv_description.rotations import quat_to_rot, quat_to_rot_rows
from aiauv_sim.mocap import Mocap, load_mocap_params

NJ = 8
TOL = 1e-10


def _unit(rng, n=4):
    q = rng.normal(size=n)
    return q / np.linalg.norm(q)


def test_rotation_rows_are_quat_to_rot():
    rng = np.random.default_rng(0)
    for _ in range(500):
        q = _unit(rng) * rng.uniform(0.9, 1.1)       # R(p) is also defined off the unit sphere
        assert np.allclose(np.reshape(quat_to_rot_rows(*q.tolist()), (3, 3)), quat_to_rot(q),
                           rtol=0, atol=TOL)


def test_gsta_evaluate_is_eqs_20_21():
    rng = np.random.default_rng(1)
    g = Gsta(rng.uniform(0.5, 2, 14), rng.uniform(0, 1e-3, 14), rng.uniform(1, 30, 14), 0.01)
    g.z = rng.normal(size=14)
    for _ in range(100):
        s = rng.normal(size=14) * 10.0 ** rng.uniform(-6, 1, 14)
        s[rng.integers(14)] = 0.0
        u, z_dot = g.evaluate(s)
        assert np.array_equal(u, -g.k1 * phi_1(s, g.beta) + g.z)      # bit for bit
        assert np.array_equal(z_dot, -g.k2 * phi_2(s, g.beta))
    with pytest.raises(ValueError):
        g.evaluate(np.full(14, np.nan))


def _inputs(rng, flip: bool, far: bool):
    p, quat = rng.normal(size=3), _unit(rng)
    qd = _unit(rng) if far else quat + 0.05 * rng.normal(size=4)
    qd /= np.linalg.norm(qd)
    if flip:
        qd = -qd
    est = Estimate(0.0, p, quat, rng.normal(size=3), rng.normal(size=3))
    ref = BaseReference(0.0, p + 0.1 * rng.normal(size=3), qd, rng.normal(size=6),
                        rng.normal(size=6))
    jref = JointReference(0.0, rng.normal(size=NJ), rng.normal(size=NJ), rng.normal(size=NJ))
    jm = JointMeasurement(0.0, rng.normal(size=NJ), rng.normal(size=NJ))
    return est, ref, jref, jm


@pytest.mark.parametrize('antiwindup', [True, False])
def test_law_a_fast_path_is_the_reference(antiwindup):
    """50 ticks per draw on two laws with the same gains: the same outputs and integrator."""
    rng = np.random.default_rng(2)
    seen = set()
    for draw in range(40):
        fast, ref_law = (GstaLaw(NJ, 1.0, 0.0006, 24.0, 0.01, antiwindup, 0.01, 0.1)
                         for _ in range(2))
        for _ in range(50):
            est, ref, jref, jm = _inputs(rng, flip=draw % 2 == 1, far=draw % 4 >= 2)
            err = rng.normal(size=6) * rng.choice([0.0, 0.005, 1.0], size=6)
            a = fast.compute(0.0, est, ref, jref, jm, err if draw % 3 else None)
            b = ref_law.compute_reference(0.0, est, ref, jref, jm, err if draw % 3 else None)
            for x, y in ((a.tau_base, b.tau_base), (a.sigma, b.sigma), (a.z, b.z),
                         (a.u_gsta, b.u_gsta), (fast.gsta.z, ref_law.gsta.z)):
                assert np.allclose(x, y, rtol=TOL, atol=TOL)
            assert a.flags == b.flags
            seen.update(a.flags)
    assert seen == ({'attitude_flip', 'antiwindup'} if antiwindup else {'attitude_flip'})


def test_trajectory_fast_path_is_the_reference():
    """Every field of the reference, across setpoint changes, the moving head's steps and a
    run-time setpoint (a yaw turn the short way)."""
    rng = np.random.default_rng(3)
    for stem in ('c_shape_gsta', 'c_shape_moving_head_gsta', 'i_shape_gsta'):
        sc = load_scenario([p for p in shipped_scenarios() if p.stem == stem][0])
        traj = Trajectory(sc)
        traj.set_setpoint(333.0, [1.0, -2.0, -0.5], [0.0, 0.3, 0.9, 0.3])
        times = np.concatenate([rng.uniform(0, 900, 300), np.arange(95, 115, 0.37),
                                [0.0, 100.0, 150.0, 333.0, 333.01, 899.99]])
        for t in times:
            a, b = traj.sample(t), traj.sample_reference(t)
            for k, v in vars(b).items():
                assert np.allclose(getattr(a, k), v, rtol=0, atol=TOL), (stem, t, k)


@pytest.mark.parametrize('overrides', [
    {'outlier_probability': 0.3, 'sign_flip': True, 'latency': 0.02, 'rate': 50.0},
    {'orientation_noise_std': 0.0, 'volume_enabled': False},      # the exp map's small branch
])
def test_mocap_fast_path_is_the_reference(overrides):
    """The same frames (stamps, dropouts, outliers) and poses to rounding, in and out of the
    working volume and the water."""
    p = load_mocap_params(overrides=overrides)
    fast, ref = Mocap(p, 7), Mocap(p, 7)
    ref._measure = ref._measure_reference
    rng = np.random.default_rng(4)
    for k in range(3000):
        pos = np.array([4.0 * np.sin(k / 300), 0.8 * np.cos(k / 200), -2.0 + 2.5 * np.sin(k / 500)])
        q = _unit(rng)
        a, b = fast.step(k * 0.01, pos, q), ref.step(k * 0.01, pos, q)
        assert (a.fresh, a.stamp, a.has_data, a.outlier, a.dropout) == \
            (b.fresh, b.stamp, b.has_data, b.outlier, b.dropout)
        assert np.allclose(a.position, b.position, rtol=0, atol=TOL)
        assert np.allclose(a.quat, b.quat, rtol=0, atol=TOL)
    assert fast.dropouts == ref.dropouts > 100 and fast.outliers == ref.outliers
    assert fast.outliers > 50 or overrides.get('outlier_probability') is None


def test_rotations_equal_their_numpy_expressions_bit_for_bit():
    """The Euler-angle functions on plain floats give numpy's numbers exactly (the observers,
    law B and the trajectory call them every tick; their results must not move)."""
    rng = np.random.default_rng(5)
    for _ in range(2000):
        e = rng.uniform(-3.2, 3.2, 3) * np.array([1.0, 0.5, 1.0])
        ed = rng.normal(size=3)
        phi, th, psi = e
        cf, sf, ct, st, cp, sp = np.cos(phi), np.sin(phi), np.cos(th), np.sin(th), \
            np.cos(psi), np.sin(psi)
        tt = np.tan(th)
        R = np.array([[cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st],
                      [sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf],
                      [-st, ct * sf, ct * cf]])
        assert np.array_equal(r.euler_to_rot(e), R)
        assert np.array_equal(r.J_k_o(e), np.array([[1.0, 0.0, -st], [0.0, cf, ct * sf],
                                                   [0.0, -sf, ct * cf]]))
        assert np.array_equal(r.J_k_o_inv(e), np.array([[1.0, sf * tt, cf * tt],
                                                       [0.0, cf, -sf],
                                                       [0.0, sf / ct, cf / ct]]))
        sec2 = 1.0 / ct ** 2
        dphi, dth = ed[0], ed[1]
        assert np.array_equal(r.J_k_o_inv_dot(e, ed), np.array([
            [0.0, cf * tt * dphi + sf * sec2 * dth, -sf * tt * dphi + cf * sec2 * dth],
            [0.0, -sf * dphi, -cf * dphi],
            [0.0, cf / ct * dphi + sf * st * sec2 * dth, -sf / ct * dphi + cf * st * sec2 * dth]]))
        h = 0.5 * e
        c1, s1, c2, s2, c3, s3 = np.cos(h[0]), np.sin(h[0]), np.cos(h[1]), np.sin(h[1]), \
            np.cos(h[2]), np.sin(h[2])
        q = np.array([s1 * c2 * c3 - c1 * s2 * s3, c1 * s2 * c3 + s1 * c2 * s3,
                      c1 * c2 * s3 - s1 * s2 * c3, c1 * c2 * c3 + s1 * s2 * s3])
        assert np.array_equal(r.euler_to_quat(e), q if q[3] >= 0.0 else -q)
        assert np.array_equal(r.rot_to_euler(R), np.array([
            np.arctan2(R[2, 1], R[2, 2]), -np.arcsin(np.clip(R[2, 0], -1.0, 1.0)),
            np.arctan2(R[1, 0], R[0, 0])]))
        assert r.euler_singular(e, 0.3) == (abs(np.cos(e[1])) < 0.3)


def test_quat_to_rot_is_its_numpy_expression_bit_for_bit():
    rng = np.random.default_rng(6)
    for _ in range(2000):
        p = _unit(rng) * rng.uniform(0.9, 1.1)
        S = r.skew(p[:3])
        assert np.array_equal(r.quat_to_rot(p), np.eye(3) + 2.0 * float(p[3]) * S + 2.0 * S @ S)
        assert np.array_equal(r.quat_to_rot(list(p)), r.quat_to_rot(p))


def test_filter_channel_is_the_step_sum_bit_for_bit():
    """A channel's value, rate and acceleration are r(t) minus Fossen's step-response deficit
    summed over its steps (``step_sum``), exactly, before, between, at and long after them."""
    rng = np.random.default_rng(7)
    changes = sorted((float(t), float(v)) for t, v in zip(rng.uniform(0, 500, 12),
                                                          rng.normal(size=12)))
    ch = Channel(0.3, changes, 4.0)
    for t in np.concatenate([rng.uniform(-10, 900, 2000), [c[0] for c in changes]]):
        i = sum(1 for c in changes if c[0] <= t)
        r = 0.3 if i == 0 else changes[i - 1][1]
        x, xd, xdd = step_sum(t, ch.steps, ch.omega)
        assert ch.sample(t) == (r - x, xd, xdd)
    assert ch.sample(500 + 60 * 4.0 + 1.0) == (changes[-1][1], 0.0, 0.0)
    assert FORGET == 60.0
