"""Pinocchio model, M(q) with added mass, T(q) and the URDF: laws and Properties 1-2."""
import numpy as np
import pinocchio as pin
import pytest

from aiauv_description.model import build_model
from aiauv_description.thrusters import thruster_configuration
from aiauv_description.urdf import vehicle_to_urdf
from aiauv_description.vehicle import load_vehicle, package_config

VEHICLES = ['eelume.yaml', 'small_5link.yaml']


@pytest.fixture(params=VEHICLES)
def am(request):
    return build_model(load_vehicle(package_config('aiauv_description', request.param)))


def test_dimensions(am):
    n = am.spec.n_joints
    assert am.model.nq == 7 + n and am.model.nv == 6 + n
    assert am.model.njoints == 2 + n          # universe + free flyer + revolute joints


def test_mass_matrix_spd_random_shapes(am):
    """Properties 1-2: M = M^T > 0 for any shape, and it does not depend on the base pose."""
    rng = np.random.default_rng(0)
    for _ in range(20):
        qj = rng.uniform(-1.5, 1.5, am.spec.n_joints)
        M = am.mass_matrix_q(qj)
        assert np.allclose(M, M.T, atol=1e-12)
        assert np.linalg.eigvalsh(M).min() > 0
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        M2 = am.mass_matrix(am.neutral(qj, position=rng.normal(size=3), quat=quat))
        assert np.allclose(M, M2, atol=1e-10)


def test_added_mass_kinetic_energy_of_a_translating_link(am):
    """Straight vehicle moving sideways: the added mass is the sum of the links' lateral terms."""
    M = am.mass_matrix_q(np.zeros(am.spec.n_joints))
    lateral = sum(lk.mass + lk.added_mass[1, 1] for lk in am.spec.links)
    assert M[1, 1] == pytest.approx(lateral)
    axial = sum(lk.mass + lk.added_mass[0, 0] for lk in am.spec.links)
    assert M[0, 0] == pytest.approx(axial)


def test_rigid_part_matches_urdf_model(am):
    urdf_model = pin.buildModelFromXML(vehicle_to_urdf(am.spec), pin.JointModelFreeFlyer())
    rng = np.random.default_rng(3)
    q = am.neutral(rng.uniform(-1, 1, am.spec.n_joints))
    M1 = pin.crba(urdf_model, urdf_model.createData(), q)
    M2 = pin.crba(am.model, am.model.createData(), q)
    assert np.allclose(np.triu(M1), np.triu(M2), atol=1e-9)


def test_T_straight_shape_eelume():
    """Eq. (2) in the I-shape: columns [d; r x d] by hand; rank 5 with roll missing."""
    am = build_model()
    T = thruster_configuration(am, np.zeros(8))
    # thruster_1: Z on link 3 at 0.15 m from its start; link 3 starts at 0.31 + 0.10 = 0.41 m.
    x1 = 0.31 + 0.10 + 0.15
    assert np.allclose(T[:, 0], [0, 0, 1, 0, -x1, 0])
    # thruster_3: X on link 5, y = +0.13 -> yaw moment -0.13, no roll.
    assert np.allclose(T[:, 2], [1, 0, 0, 0, 0, -0.13])
    s = np.linalg.svd(T, compute_uv=False)
    assert s[-1] < 1e-12 * s[0]
    assert np.allclose(T[3], 0.0)


def test_T_c_shape_full_rank():
    am = build_model()
    T = thruster_configuration(am, np.deg2rad([45, 0, 45, 0, 45, 0, 45, 0]))
    s = np.linalg.svd(T, compute_uv=False)
    assert s[-1] > 0.05 * s[0]
    # Thrust directions are unit vectors; a pure force column has |moment| = |r x d| <= |r|.
    assert np.allclose(np.linalg.norm(T[0:3], axis=0), 1.0)
