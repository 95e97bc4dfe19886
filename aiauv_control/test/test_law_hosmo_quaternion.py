"""The law gsta_hosmo_quaternion: Eq. (35) in the quaternion observer's model at pitch 90 deg;
the six cases' shapes no worse than law B with the thrust property (short runs; the 900 s
figures: docs/results.md); the steep-pitch scenario tracked, law B clamped."""
from __future__ import annotations

import math

import numpy as np
import pytest

from aiauv_control.law_hosmo_quaternion import GstaHosmoQuaternionLaw
from aiauv_control.law_io import BaseReference, HosmoState, JointMeasurement, JointReference
from aiauv_control.tools.studies import quaternion_hosmo as study
from aiauv_description.model import build_model
from aiauv_description.rotations import euler_to_quat, quat_mul, quat_to_rot, skew
from aiauv_description.vehicle import load_vehicle
from aiauv_observers.hosmo_quaternion import QuaternionHosmo, quat_exp


def _advance_reference(ref: BaseReference, h: float) -> BaseReference:
    """The reference's pose and twist ``h`` later (second order in h)."""
    Rd = quat_to_rot(ref.quat_xyzw)
    v, w = ref.zeta_d[0:3], ref.zeta_d[3:6]
    a = Rd @ (skew(w) @ v + ref.zeta_d_dot[0:3])
    w_mid = w + 0.5 * h * ref.zeta_d_dot[3:6]
    return BaseReference(ref.t + h, ref.position + h * Rd @ v + 0.5 * h * h * a,
                         quat_mul(ref.quat_xyzw, quat_exp(h * w_mid)),
                         ref.zeta_d + h * ref.zeta_d_dot, ref.zeta_d_dot)


def test_sigma_hat_dot_is_u_gsta_in_the_observers_model_at_pitch_90_deg():
    """The wrench of one tick, fed to the observer's input term, moves the base rows of
    sigma_hat at exactly u_gsta (Eq. 35), with the estimate and the reference at theta =
    90 deg, a 25 deg attitude error, rates, a disturbance and measurement injections."""
    am = build_model(load_vehicle())
    nj = am.spec.n_joints
    h = 1e-5                       # [s] a short step: the finite difference to O(h)
    rng = np.random.default_rng(5)
    obs = QuaternionHosmo(nj, 0.01, 'homogeneous', h)
    quat = euler_to_quat(np.radians([0.0, 90.0, 0.0]))
    q = np.radians(rng.uniform(-30, 30, nj))
    obs.reset([0.2, -0.1, -2.0], quat, q)
    obs.x2_hat = rng.uniform(-0.3, 0.3, 6 + nj)
    obs.x3_hat = rng.uniform(-0.2, 0.2, 6 + nj)
    out = obs.observe(np.array([0.21, -0.1, -2.0]),
                      quat_mul(quat, quat_exp(np.array([0.01, -0.02, 0.01]))), q + 0.01)
    ref = BaseReference(0.0, np.array([0.0, 0.3, -2.2]),
                        euler_to_quat(np.radians([10.0, 90.0, -15.0])),
                        np.array([0.1, -0.05, 0.02, 0.2, -0.1, 0.3]),
                        np.array([0.02, 0.01, -0.03, 0.05, 0.04, -0.02]))
    jref = JointReference(0.0, np.zeros(nj), np.zeros(nj), np.zeros(nj))
    law = GstaHosmoQuaternionLaw(am, [1.0], [0.0006], [24.0], 0.01, antiwindup=False)
    hs0 = HosmoState(0.0, out.x1_hat, out.x2_hat, out.x3_hat, out.z1, out.z2)
    res = law.compute(0.0, hs0, ref, jref, JointMeasurement(0.0, q, None))
    assert not res.flags and np.isfinite(res.tau_base).all()
    obs.advance(obs.input_term(am, res.tau_base))
    out1 = obs.observe(None, None, None)
    hs1 = HosmoState(h, out1.x1_hat, out1.x2_hat, out1.x3_hat, out1.z1, out1.z2)
    ref1 = _advance_reference(ref, h)
    sigma_dot = (law.errors(hs1, ref1, jref)[0] - res.sigma)[0:6] / h
    u = res.u_gsta[0:6]
    assert np.abs(u).max() > 0.1                      # a real demand
    assert np.allclose(sigma_dot, u, atol=1e-4), np.abs(sigma_dot - u).max()


@pytest.fixture(scope='module')
def cases():
    """Both laws on the C- and the I-shape (one gain set each), 110 s: the first reference
    change (x, y, yaw) at 100 s. The moving-head case: the study."""
    return study.six_cases(110.0, ('c_shape', 'i_shape'))


@pytest.mark.slow
def test_six_cases_no_worse_than_law_b_and_thrust_below_the_limit(cases):
    for c in cases:
        assert c['no_worse'] and all(c['no_worse'].values()), (c['shape'], c['no_worse'])
        assert c['thrust_ok'] and not c['new']['flags'].get('euler_singular')
        assert study.peaks(c['new']['summary'])[1] < study.THRUST_LIMIT_N
    # the verdict can fail: a law 2.5x as bad as law B on a DOF above the floor is "worse"
    # (law B's own y error may sit below the 0.1 mm floor: 0.008 mm in the C-shape)
    b = max(cases[0]['law_b']['summary']['position_error_m']['y']['rms'], 2 * study.POS_FLOOR_M)
    assert not study.no_worse(2.5 * b, b, 'y') and study.no_worse(b, b, 'y')


@pytest.mark.slow
def test_steep_pitch_tracked_and_law_b_clamped():
    """The new law there and back (130 s: 50 s level again); law B up to 45 s, past the
    clamp (the reference beyond 84.3 deg from ~40 s)."""
    new, law_b = study.steep(130.0, 45.0)
    assert new['law'] == 'gsta_hosmo_quaternion' and law_b['law'] == 'gsta_hosmo'
    assert new['max_pitch_d_deg'] > 89.9 and new['max_pitch_deg'] > 89.0
    assert new['ok'] and new['pitch_error_max_deg'] < study.PITCH_TOL_DEG
    assert not new['nan'] and not new['flags'].get('euler_singular')
    assert law_b['flags']['euler_singular'] > 100          # clamped and flagged
    assert math.isfinite(law_b['pitch_error_max_deg'])
