"""The compiled allocation kernels against the numpy reference (speed must not change a number).

* the compiled T(q) == thruster_configuration (Pinocchio's kinematics) to 1e-12, both vehicles,
  and the kernels' SVD == numpy.linalg.svd bit for bit;
* allocate == allocate_reference to 1e-10 for every method, over random shapes (bent, straight
  I-shape: rank 5, random), demands from tiny to saturating, faults (failed with a stuck
  thrust, weak, reversed), both vehicles (m = 7 > 6 and m = 3 < 6): same rank, same branch
  (saturated), same unactuated subspace, same singular values;
* step == the reference step on a sequence with invalid inputs (held, last good value kept);
* no C compiler: one warning and the reference.
"""
import numpy as np
import pytest

from aiauv_allocation.allocation import METHODS, Allocator
from aiauv_description.model import build_model
from aiauv_description.thrusters import thruster_configuration
from aiauv_description.vehicle import load_vehicle, package_config

VEHICLES = [None, 'small_5link.yaml']


def _am(vehicle):
    return build_model(load_vehicle(package_config('aiauv_description', vehicle)
                                    if vehicle else None))


def _shape(rng, nj):
    kind = rng.integers(4)
    if kind == 0:
        return np.zeros(nj)                                   # straight: roll unactuated
    if kind == 1:
        return rng.normal(size=nj) * np.radians(0.5)          # slightly bent
    if kind == 2:
        return np.radians(45.0) * np.tile([1.0, 0.0], nj // 2) * rng.choice([-1, 1])
    return rng.uniform(-1.5, 1.5, nj)


def _health(rng, m):
    e, thrust = np.ones(m), np.zeros(m)
    kind = rng.integers(4)
    if kind == 0:
        return None, None
    idx = rng.choice(m, size=rng.integers(1, min(3, m) + 1), replace=False)
    if kind == 1:
        e[idx], thrust[idx] = 0.0, rng.uniform(-20, 20, idx.size)   # failed, stuck thrust
    elif kind == 2:
        e[idx] = rng.uniform(0.1, 0.9, idx.size)                      # weak
    else:
        e[idx[0]] = -1.0                                              # reversed
    return e, thrust


def _projector(U):
    return U @ U.T


def _assert_thrusts(a, b, method):
    """f to 1e-10, but a saturated QP's thrusts along the null space of T diag(e) are fixed
    only by eps ||g||^2, conditioned by s_max^2 / eps (~1e7): a last-bit change of T(q) moves
    them by ~1e-9 of |f| in the reference itself (the wrench they give does not move)."""
    qp_sat = method == 'qp' and b.saturated
    np.testing.assert_allclose(a.f, b.f, rtol=0, atol=(1e-8 if qp_sat else 1e-10)
                               * max(1.0, np.abs(b.f).max()))


@pytest.mark.parametrize('vehicle', VEHICLES)
def test_compiled_configuration_matches_the_reference(vehicle):
    am = _am(vehicle)
    k = Allocator(am).kernels
    rng = np.random.default_rng(3)
    for _ in range(300):
        q = rng.normal(size=am.spec.n_joints) * rng.choice([0.01, 0.5, 2.0])
        k.q[:], k.e[:] = q, 1.0
        k.pre()
        np.testing.assert_allclose(k.T_eff, thruster_configuration(am, q), rtol=0, atol=1e-12)
        assert k.svd()                        # numpy's own SVD, without its wrapper
        for x, y in zip((k.U, k.s, k.Vt), np.linalg.svd(k.A)):
            np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize('vehicle', VEHICLES)
@pytest.mark.parametrize('method', METHODS)
def test_allocate_matches_the_reference(vehicle, method):
    am = _am(vehicle)
    al = Allocator(am, method=method, wrench_weights=[1.0, 2.0, 1.0, 0.5, 1.0, 3.0])
    assert al.kernels is not None
    rng = np.random.default_rng(11)
    n_sat = n_def = 0
    for _ in range(250):
        q = _shape(rng, am.spec.n_joints)
        tau = rng.normal(size=6) * 10.0 ** rng.uniform(-3, 2.5)     # up to saturating
        e, thrust = _health(rng, am.spec.n_thrusters)
        a = al.allocate(tau, q, e, thrust)
        b = al.allocate_reference(tau, q, e, thrust)
        assert (a.rank, a.nominal_rank, a.saturated) == (b.rank, b.nominal_rank, b.saturated)
        for x, y in ((a.tau_achieved, b.tau_achieved), (a.error, b.error),
                     (a.singular_values, b.singular_values),
                     (_projector(a.unactuated), _projector(b.unactuated))):
            np.testing.assert_allclose(x, y, rtol=0, atol=1e-10 * max(1.0, np.abs(y).max()))
        _assert_thrusts(a, b, method)
        assert (a.effectiveness is None) == (b.effectiveness is None)
        if e is not None and (e == 0).any():
            assert (a.f[e == 0] == 0.0).all()
        n_sat += a.saturated
        n_def += a.rank < 6
    assert n_sat > 20 and n_def > 20          # both branches were exercised


def test_step_matches_the_reference_step_with_invalid_inputs():
    am = _am(None)
    fast, ref = Allocator(am), Allocator(am, compiled=False)
    assert fast.kernels is not None and ref.kernels is None
    rng = np.random.default_rng(5)
    nj, m = am.spec.n_joints, am.spec.n_thrusters
    bad = [None, np.full(6, np.nan), np.zeros(5)]
    for i in range(400):
        tau = rng.normal(size=6) * 30.0
        q = _shape(rng, nj)
        e, thrust = _health(rng, m)
        health = None if e is None else (e, thrust)
        if rng.random() < 0.2:
            tau = bad[rng.integers(3)]
        if rng.random() < 0.2:
            q = [None, np.full(nj, np.inf), np.zeros(nj + 1)][rng.integers(3)]
        if health is not None and rng.random() < 0.2:
            health = [(e * 2.0, thrust), (e, np.full(m, np.nan)), (e[:-1], thrust)][
                rng.integers(3)]
        if i % 50 == 7:                        # a direct call must not disturb step()'s state
            fast.allocate(np.ones(6), np.ones(nj), np.zeros(m))
        a, b = fast.step(tau, q, health), ref.step(tau, q, health)
        assert (a.held, a.rank, a.saturated) == (b.held, b.rank, b.saturated)
        _assert_thrusts(a, b, 'qp')
        np.testing.assert_allclose(a.error, b.error, rtol=0,
                                   atol=1e-10 * max(1.0, np.abs(b.error).max()))


def test_without_a_compiler_the_reference_with_one_warning(monkeypatch, tmp_path):
    monkeypatch.setenv('AIAUV_CACHE', str(tmp_path))        # nothing cached
    monkeypatch.setenv('CC', str(tmp_path / 'no-such-cc'))
    with pytest.warns(RuntimeWarning, match='compiled kernels unavailable'):
        al = Allocator(_am(None))
    assert al.kernels is None
    out = al.step(np.ones(6), np.zeros(8))
    np.testing.assert_array_equal(out.f, al.allocate_reference(np.ones(6), np.zeros(8)).f)


def test_a_non_finite_effectiveness_raises_as_the_reference():
    al = Allocator(_am(None))
    e = np.ones(7)
    e[2] = np.nan
    for fn in (al.allocate, al.allocate_reference):
        with pytest.raises(np.linalg.LinAlgError):
            fn(np.ones(6), np.zeros(8), e, np.zeros(7))
