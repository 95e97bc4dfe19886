"""The HOSMO's compiled kernels (hosmo_compiled.py) against the numpy references, to 1e-10:
the input term J M^-1 tau of every joint model (pitch clamp included), the Euler angles of a
quaternion, zeta = J^-1 x2 with the estimate's quaternion, and the per-tick estimator."""
import numpy as np
import pytest

from aiauv_description.model import build_model
from aiauv_description.rotations import J_euler_inv, euler_to_quat, quat_to_euler
from aiauv_description.vehicle import load_vehicle, package_config
from aiauv_observers.hosmo import JOINT_MODELS, HosmoEstimator, hosmo_input, load_hosmo_params
from aiauv_observers.hosmo_compiled import compiled_hosmo


@pytest.fixture(scope='module', params=['eelume.yaml', 'small_5link.yaml'])
def am(request):
    return build_model(load_vehicle(package_config('aiauv_description', request.param)))


def _close(a, b, rel=1e-10):
    return np.abs(a - b).max() <= rel * max(np.abs(b).max(), 1e-300)


@pytest.mark.parametrize('joint_model', JOINT_MODELS)
def test_input_term_equals_reference(am, joint_model):
    """Every joint model, random states; pitches near +-90 deg exercise the clamp."""
    k = compiled_hosmo(am, joint_model)
    nj = am.spec.n_joints
    rng = np.random.default_rng(21)
    for i in range(60):
        eta2 = rng.uniform(-np.pi, np.pi, 3)
        eta2[1] = (rng.uniform(-1.5, 1.5), np.pi / 2 - 1e-5, -np.pi / 2 + 1e-9)[i % 3]
        q = rng.uniform(-1.5, 1.5, nj)
        tb, tq, a = rng.normal(size=6) * 40, rng.normal(size=nj) * 5, rng.normal(size=nj)
        ref = hosmo_input(am, eta2, q, tb, tq, joint_model=joint_model, joint_accel=a)
        assert _close(k.input(eta2, q, tb, tq, a), ref)
        ref0 = hosmo_input(am, eta2, q, tb, None, joint_model=joint_model)   # None = zero
        assert _close(k.input(eta2, q, tb), ref0)


def test_euler_and_zeta_equal_the_rotations(am):
    k = compiled_hosmo(am, 'rigid')
    nj = am.spec.n_joints
    rng = np.random.default_rng(22)
    for _ in range(200):
        p = rng.normal(size=4)
        p /= np.linalg.norm(p)
        assert _close(k.euler(p), quat_to_euler(p), 1e-12)
        eta2 = rng.uniform(-3.0, 3.0, 3)
        eta2[1] = rng.uniform(-1.5, 1.5)
        x2 = rng.normal(size=6 + nj)
        zeta, quat = k.zeta(eta2, x2)
        assert _close(zeta, J_euler_inv(eta2, nj) @ x2, 1e-12)
        assert _close(quat, euler_to_quat(eta2), 1e-12) and quat[3] >= 0.0


def test_estimator_compiled_equals_reference_over_a_manoeuvre():
    """The per-tick estimator with compiled_kernels on and off: the same estimates (1e-9) over
    a 3 s manoeuvre with mocap dropouts and a turn through yaw +-pi. (The states, not the z's:
    ``|e1|^(1/3)`` turns a 1e-16 change of a 1e-12 error into 1e-9.)"""
    am = build_model()
    nj = am.spec.n_joints
    ests = [HosmoEstimator(am, load_hosmo_params(overrides={'compiled_kernels': c}))
            for c in (False, True)]
    assert ests[0]._fast is None and ests[1]._fast is not None
    h = 0.01
    for k in range(300):
        t = k * h
        pos = np.array([0.3 * np.sin(t), 0.1 * t, -1.0 + 0.05 * np.cos(2 * t)])
        eta = np.array([0.1 * np.sin(t), 0.2 * np.cos(0.5 * t), np.pi - 0.5 + 0.4 * t])
        meas = None if k % 17 == 5 else (t, pos, euler_to_quat(eta))
        q = 0.3 * np.sin(t + np.arange(nj))
        tau = np.array([5.0, -2.0, 1.0, 0.2, -0.1, 0.3]) * np.cos(t)
        out = [e.step(t, meas, q, 0.1 * q, tau) for e in ests]
        for a, b in ((out[0].position, out[1].position), (out[0].quat_xyzw, out[1].quat_xyzw),
                     (out[0].v_body, out[1].v_body), (out[0].qdot, out[1].qdot),
                     (out[0].hosmo.x3_hat, out[1].hosmo.x3_hat)):
            assert np.abs(a - b).max() <= 1e-9 * max(1.0, np.abs(a).max())
