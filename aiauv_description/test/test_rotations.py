"""Rotation conventions and the kinematic Jacobians of Eqs. (6), (13), checked by their laws."""
import numpy as np
import pytest

from aiauv_description import rotations as r

rng = np.random.default_rng(1)


def _rand_quat():
    return r.quat_normalize(rng.normal(size=4))


def test_quat_rot_euler_round_trips():
    for _ in range(200):
        p = _rand_quat()
        R = r.quat_to_rot(p)
        assert np.allclose(R @ R.T, np.eye(3)) and np.linalg.det(R) == pytest.approx(1.0)
        p2 = r.rot_to_quat(R)
        assert min(np.abs(p2 - p).max(), np.abs(p2 + p).max()) < 1e-12
        e = r.rot_to_euler(R)
        assert np.allclose(r.euler_to_rot(e), R, atol=1e-12)
        assert np.allclose(r.quat_to_rot(r.euler_to_quat(e)), R, atol=1e-12)


def test_quat_product_composes_rotations():
    a, b = _rand_quat(), _rand_quat()
    assert np.allclose(r.quat_to_rot(r.quat_mul(a, b)), r.quat_to_rot(a) @ r.quat_to_rot(b))


def test_euler_convention_is_zyx():
    phi, theta, psi = 0.1, -0.2, 0.3
    Rx = np.array([[1, 0, 0], [0, np.cos(phi), -np.sin(phi)], [0, np.sin(phi), np.cos(phi)]])
    Ry = np.array([[np.cos(theta), 0, np.sin(theta)], [0, 1, 0],
                   [-np.sin(theta), 0, np.cos(theta)]])
    Rz = np.array([[np.cos(psi), -np.sin(psi), 0], [np.sin(psi), np.cos(psi), 0], [0, 0, 1]])
    assert np.allclose(r.euler_to_rot([phi, theta, psi]), Rz @ Ry @ Rx)


def _integrate_body_rate(R, w, h):
    """Exact rotation update R exp(S(w) h) (Rodrigues)."""
    th = np.linalg.norm(w) * h
    K = r.skew(w / np.linalg.norm(w))
    return R @ (np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K)


def test_eq6_quaternion_rate_by_finite_differences():
    p, w, h = _rand_quat(), rng.normal(size=3), 1e-6
    R1 = _integrate_body_rate(r.quat_to_rot(p), w, h)
    p1 = r.rot_to_quat(R1)
    p1 = p1 if p1 @ p > 0 else -p1
    assert np.allclose((p1 - p) / h, r.J_k_oq(p) @ w, atol=1e-5)


def test_eq13_euler_rate_by_finite_differences():
    e = np.array([0.3, -0.4, 2.0])
    w, h = rng.normal(size=3), 1e-6
    R1 = _integrate_body_rate(r.euler_to_rot(e), w, h)
    e1 = r.rot_to_euler(R1)
    assert np.allclose(r.wrap_angle(e1 - e) / h, r.J_k_o_inv(e) @ w, atol=1e-5)
    assert np.allclose(r.J_k_o(e) @ r.J_k_o_inv(e), np.eye(3))
    n = 8
    assert np.allclose(r.J_euler(e, n) @ r.J_euler_inv(e, n), np.eye(6 + n))


def test_J_dot_by_finite_differences():
    e, ed, h = np.array([0.3, -0.4, 2.0]), np.array([0.2, -0.1, 0.5]), 1e-6
    num = (r.J_k_o_inv(e + h * ed) - r.J_k_o_inv(e - h * ed)) / (2 * h)
    assert np.allclose(r.J_k_o_inv_dot(e, ed), num, atol=1e-7)


def test_J_k_o_dot_by_finite_differences_and_inverse_rule():
    """d/dt J_k,o by central differences, and d/dt (J_k,o J_k,o^{-1}) = 0 (its inverse's rule)."""
    e, ed, h = np.array([0.3, -0.4, 2.0]), np.array([0.2, -0.1, 0.5]), 1e-6
    num = (r.J_k_o(e + h * ed) - r.J_k_o(e - h * ed)) / (2 * h)
    assert np.allclose(r.J_k_o_dot(e, ed), num, atol=1e-7)
    J = r.J_k_o(e)
    assert np.allclose(r.J_k_o_dot(e, ed), -J @ r.J_k_o_inv_dot(e, ed) @ J, atol=1e-12)


def test_singularity_detected():
    assert r.euler_singular([0, np.pi / 2 - 1e-5, 0])
    assert not r.euler_singular([0, np.deg2rad(80), 0])


def test_wrap():
    assert r.wrap_angle(3 * np.pi / 2) == pytest.approx(-np.pi / 2)
    assert r.wrap_angle(-np.pi / 4) == pytest.approx(-np.pi / 4)
