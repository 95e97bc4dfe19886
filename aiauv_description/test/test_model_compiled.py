"""M(q) fast paths against the Pinocchio reference: the compiled CRBA (to 1e-10), the cheaper
symmetrisation (bit for bit), the cache shared by models of one geometry, the fallback."""
import warnings

import numpy as np
import pinocchio as pin
import pytest

from aiauv_description import codegen, rotations_compiled
from aiauv_description.model import build_model
from aiauv_description.model_compiled import compiled_mass, geometry_digest
from aiauv_description.vehicle import load_vehicle, package_config

VEHICLES = ['eelume.yaml', 'small_5link.yaml']


@pytest.fixture(params=VEHICLES, scope='module')
def am(request):
    return build_model(load_vehicle(package_config('aiauv_description', request.param)))


def _shapes(n, count, seed):
    rng = np.random.default_rng(seed)
    for k in range(count):   # small, moderate and beyond +-pi joint angles
        yield rng.uniform(-1.0, 1.0, n) * (1e-3, 1.0, 4.0)[k % 3]


def test_compiled_mass_matrix_equals_pinocchio_reference(am):
    """The compiled CRBA with I_i + M_A,i equals CRBA + sum J^T M_A J to 1e-10 (relative),
    and is symmetric positive definite (Properties 1-2)."""
    cm = compiled_mass(am)
    assert cm is not None
    data = am.model.createData()
    for q in _shapes(am.spec.n_joints, 60, 11):
        ref = am.mass_matrix(am.neutral(q), data)
        M = cm(q)
        assert np.abs(M - ref).max() <= 1e-10 * np.abs(ref).max()
        assert np.array_equal(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0.0
        np.testing.assert_allclose(am.mass_matrix_q(q, compiled=True), M, rtol=0, atol=0)


def test_symmetrisation_is_the_triu_formula_bit_for_bit(am):
    """mass_matrix fills the lower triangle from the upper one: the same bits (zero signs
    included) as the former ``np.triu(M) + np.triu(M, 1).T``."""
    data = am.model.createData()
    for q in _shapes(am.spec.n_joints, 30, 12):
        qp = am.neutral(q)
        U = pin.crba(am.model, data, qp).copy()
        ref = np.triu(U) + np.triu(U, 1).T
        pin.computeJointJacobians(am.model, data, qp)
        for jid, MA in zip(am.link_joint_ids, am.added_mass_local):
            J = pin.getJointJacobian(am.model, data, jid, pin.ReferenceFrame.LOCAL)
            ref += J.T @ MA @ J
        M = am.mass_matrix(qp)
        assert np.array_equal(M, ref) and np.array_equal(np.signbit(M), np.signbit(ref))


def test_cache_is_shared_by_one_geometry_and_returns_independent_copies():
    spec = load_vehicle()
    a, b = build_model(spec), build_model(load_vehicle())
    q = np.linspace(-0.4, 0.5, spec.n_joints)
    M1 = a.mass_matrix_q(q)
    assert geometry_digest(a) == geometry_digest(b)
    M1[0, 0] = -1.0                                     # a caller's edit stays its own
    M2 = b.mass_matrix_q(q)
    assert np.array_equal(M2, a.mass_matrix(a.neutral(q, position=(0.0, 0.0, 0.0))))
    # another geometry (heavier base link) has another digest and its own M
    heavy = load_vehicle()
    heavy.links[0].mass *= 2.0
    c = build_model(heavy)
    assert geometry_digest(c) != geometry_digest(a)
    assert c.mass_matrix_q(q)[0, 0] > M2[0, 0]


def test_no_compiler_falls_back_to_the_reference_with_one_warning(monkeypatch, tmp_path):
    def no_cc():
        raise RuntimeError('no C compiler found')
    monkeypatch.setattr(codegen, 'compiler', no_cc)
    monkeypatch.setattr(rotations_compiled, 'WARNED', set())
    am = build_model()
    with pytest.warns(RuntimeWarning, match='numpy reference'):
        assert compiled_mass(am, cache_dir=tmp_path) is None
    with warnings.catch_warnings():
        warnings.simplefilter('error')                  # only one warning per kernel
        assert compiled_mass(am, cache_dir=tmp_path) is None
