"""Law B's compiled kernels (law_b_compiled.py) against the numpy references, to 1e-10:
desired_x, the base gains J_b S^-1, S J_b^-1 and K of every joint model, and whole ticks of
GstaHosmoLaw (anti-windup and the Euler-singular fallback included)."""
import numpy as np
import pytest

from aiauv_control.law_b import JOINT_MODELS, GstaHosmoLaw, desired_x
from aiauv_control.law_b_compiled import compiled_law_b
from aiauv_control.law_io import BaseReference, HosmoState, JointMeasurement, JointReference
from aiauv_description.model import build_model
from aiauv_description.rotations import euler_to_quat
from aiauv_description.vehicle import load_vehicle, package_config


@pytest.fixture(scope='module', params=['eelume.yaml', 'small_5link.yaml'])
def am(request):
    return build_model(load_vehicle(package_config('aiauv_description', request.param)))


def _close(a, b, rel=1e-10):
    return np.abs(np.asarray(a) - b).max() <= rel * max(np.abs(b).max(), 1e-300)


def _reference(rng, nj, pitch):
    eta = rng.uniform(-np.pi, np.pi, 3)
    eta[1] = pitch
    ref = BaseReference(0.0, rng.normal(size=3), euler_to_quat(eta), rng.normal(size=6),
                        rng.normal(size=6))
    return ref, JointReference(0.0, rng.normal(size=nj), rng.normal(size=nj),
                               rng.normal(size=nj))


def test_desired_x_equals_reference(am):
    nj = am.spec.n_joints
    k = compiled_law_b(am, 'rigid')
    rng = np.random.default_rng(31)
    for _ in range(100):
        ref, jref = _reference(rng, nj, rng.uniform(-1.4, 1.4))
        x1d, x2d, x2d_dot, singular = desired_x(ref, jref, 0.1)
        assert not singular
        got = k.desired(ref.position, ref.quat_xyzw, ref.zeta_d, ref.zeta_d_dot, jref.q_d,
                        jref.q_d_dot, jref.q_d_ddot)
        for a, b in zip(got, (x1d, x2d, x2d_dot)):
            assert _close(a, b)


@pytest.mark.parametrize('joint_model', JOINT_MODELS)
def test_base_gains_equal_reference(am, joint_model):
    nj = am.spec.n_joints
    law = GstaHosmoLaw(am, 1.0, 0.0006, 24.0, 0.01, joint_model=joint_model)
    k = compiled_law_b(am, joint_model)
    rng = np.random.default_rng(32)
    for _ in range(40):
        eta2, q = rng.uniform(-1.4, 1.4, 3), rng.uniform(-1.5, 1.5, nj)
        Jb, Jb_inv, S, K, singular = law.base_gain(eta2, q)
        G1, G2, Kc = k.gain(eta2, q)
        assert not singular
        assert _close(G1, Jb @ np.linalg.inv(S)) and _close(G2, S @ Jb_inv)
        assert _close(Kc, K) if np.any(K) else not np.any(Kc)


@pytest.mark.parametrize('joint_model', JOINT_MODELS)
def test_law_ticks_compiled_equal_reference(am, joint_model):
    """60 ticks of both laws on the same inputs: the same wrench, sigma, u, w and flags; every
    5th tick saturated (anti-windup), the last ones at pitch ~90 deg (the compiled law falls
    back to the reference there, flagged)."""
    nj, nv = am.spec.n_joints, am.spec.nv
    laws = [GstaHosmoLaw(am, 1.0, 0.0006, 24.0, 0.01, cos_min=0.1, joint_model=joint_model,
                         compiled=c) for c in (False, True)]
    assert laws[0]._fast is None and laws[1]._fast is not None
    rng = np.random.default_rng(33)
    for k in range(60):
        singular = k >= 55
        ref, jref = _reference(rng, nj, 1.5 if singular and k % 2 else rng.uniform(-1.2, 1.2))
        x1 = rng.normal(size=nv)
        x1[4] = 1.55 if singular and not k % 2 else rng.uniform(-1.2, 1.2)
        hs = HosmoState(0.0, x1, *(rng.normal(size=nv) for _ in range(4)))
        joints = JointMeasurement(0.0, rng.normal(size=nj), None, rng.normal(size=nj))
        err = rng.normal(size=6) if k % 5 == 0 else np.zeros(6)
        a, b = (law.compute(0.0, hs, ref, jref, joints, err) for law in laws)
        assert a.flags == b.flags and ('euler_singular' in a.flags) == singular
        for u, v in ((b.tau_base, a.tau_base), (b.sigma, a.sigma), (b.u_gsta, a.u_gsta),
                     (b.w, a.w), (b.z, a.z)):
            assert _close(u, v)
