"""Fault-tolerant allocation: with T(q) diag(e) a failed thruster gets nothing, the wrench is
still achieved while the remaining thrusters span it, and the direction they no longer span is
reported (and is exactly where the error goes)."""
import numpy as np
import pytest

from aiauv_allocation.allocation import Allocator, degraded_status, load_allocator_params
from aiauv_description.model import build_model
from aiauv_description.vehicle import load_vehicle

SPEC = load_vehicle()
AM = build_model(SPEC)
Q_C = np.radians([-45.0, 0.0, -45.0, 0.0, -45.0, 0.0, -45.0, 0.0])   # the C-shape
M = SPEC.n_thrusters


def _alloc(**over) -> Allocator:
    return Allocator.from_params(AM, load_allocator_params(overrides=over))


def _e(*failed, value=0.0):
    e = np.ones(M)
    e[[i - 1 for i in failed]] = value
    return e


def _wrench(seed=0, scale=5.0):
    return np.random.default_rng(seed).normal(0.0, scale, 6)   # small: no thruster saturates


@pytest.mark.parametrize('method', ['qp', 'pinv_rank'])
def test_a_failed_thruster_gets_nothing_and_the_rest_achieve_the_wrench(method):
    al = _alloc(method=method)
    tau = _wrench()
    healthy = al.allocate(tau, Q_C)
    assert abs(healthy.f[1]) > 0.1                       # thruster_2 works when healthy
    out = al.allocate(tau, Q_C, _e(2), np.zeros(M))
    assert out.f[1] == 0.0
    assert out.rank == out.nominal_rank == 6             # 2, 3, 4, 6: three horizontal DOFs
    np.testing.assert_allclose(out.error, 0.0, atol=1e-9)
    np.testing.assert_allclose(al.configuration(Q_C) @ (out.f * _e(2)), tau, atol=1e-9)
    assert degraded_status(out, SPEC.thruster_names)[0] == 1     # WARN: degraded, all actuated


def test_a_lost_direction_is_reported_and_takes_the_error():
    """The three vertical thrusters (1, 5, 7) are exactly three for Fz, Mx, My: without
    thruster_1 one combination of them is unactuated, and the allocation error is tau's
    projection onto it (the rest is achieved)."""
    al = _alloc()
    tau = _wrench(1)
    out = al.allocate(tau, Q_C, _e(1), np.zeros(M))
    assert (out.rank, out.nominal_rank) == (5, 6) and out.unactuated.shape == (6, 1)
    u = out.unactuated[:, 0]
    T_eff = al.configuration(Q_C) * _e(1)
    np.testing.assert_allclose(u @ T_eff, 0.0, atol=1e-12)        # no thruster left acts on it
    assert np.abs(u[[0, 1, 5]]).max() < 1e-9                      # a vertical-plane direction
    np.testing.assert_allclose(out.error, u * (u @ tau), atol=1e-9)
    assert out.slack == pytest.approx(abs(u @ tau), abs=1e-9)
    level, msg, values = degraded_status(out, SPEC.thruster_names)
    assert level == 2 and 'unactuated' in msg and 'Fz' in dict(values)['unactuated']


def test_two_failed_lose_two_directions():
    out = _alloc().allocate(_wrench(2), Q_C, _e(1, 5), np.zeros(M))
    assert (out.rank, out.nominal_rank) == (4, 6) and out.unactuated.shape == (6, 2)
    assert out.f[0] == 0.0 and out.f[4] == 0.0


def test_loss_and_reversal_are_compensated():
    al = _alloc()
    tau = _wrench(3)
    T = al.configuration(Q_C)
    healthy = al.allocate(tau, Q_C)
    for e in (_e(3, value=0.5), _e(3, value=-1.0)):
        out = al.allocate(tau, Q_C, e, np.zeros(M))
        np.testing.assert_allclose(T @ (e * out.f), tau, atol=1e-9)   # what is produced
        assert out.rank == 6
    # a reversed thruster is as useful as a healthy one: the same thrust, commanded backwards
    rev = al.allocate(tau, Q_C, _e(3, value=-1.0), np.zeros(M))
    np.testing.assert_allclose(rev.f * _e(3, value=-1.0), healthy.f, atol=1e-9)


def test_a_stuck_thrust_is_taken_as_known():
    al = _alloc()
    tau = _wrench(4)
    thrust = np.zeros(M)
    thrust[3] = 6.0                                      # thruster_4 jammed at 6 N
    out = al.allocate(tau, Q_C, _e(4), thrust)
    T = al.configuration(Q_C)
    np.testing.assert_allclose(T @ (out.f * _e(4)) + T[:, 3] * 6.0, tau, atol=1e-9)
    assert out.f[3] == 0.0 and np.abs(out.error).max() < 1e-9


def test_undetected_faults_and_bad_health_messages():
    tau = _wrench(5)
    health = (_e(2), np.zeros(M))
    blind = _alloc(use_thruster_health=False)
    np.testing.assert_array_equal(blind.step(tau, Q_C, health).f, blind.allocate(tau, Q_C).f)
    al = _alloc()
    first = al.step(tau, Q_C, health)
    assert first.f[1] == 0.0 and first.degraded and not first.held
    # a NaN or an effectiveness beyond 1 is rejected: held, the last good health kept
    for bad in ((np.full(M, np.nan), np.zeros(M)), (np.full(M, 2.0), np.zeros(M))):
        out = al.step(tau, Q_C, bad)
        assert out.held and out.f[1] == 0.0
        np.testing.assert_array_equal(out.f, first.f)
