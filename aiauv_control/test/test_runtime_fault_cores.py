"""Faults a tank brings, on the cores (no ROS): the mocap's quaternion sign flips (q and -q
alternating, the same rotation) change nothing in the EKF or law A; a reference that pitches
law B to 85 deg is flagged and clamped, and nothing it outputs is NaN."""
import numpy as np

from aiauv_control.controller import Controller, load_controller_params
from aiauv_control.law_a import GstaLaw
from aiauv_control.law_io import (
    BaseReference,
    Estimate,
    HosmoState,
    JointMeasurement,
    JointReference,
)
from aiauv_description.rotations import euler_to_quat, quat_to_rot
from aiauv_observers.ekf import Ekf, load_ekf_params

NJ = 8


def _poses(n=400, dt=0.01):
    """A base that moves and turns about all three axes (position, quat_xyzw per tick)."""
    t = np.arange(n) * dt
    p = np.stack([0.2 * np.sin(0.7 * t), 0.1 * t, -1.0 + 0.05 * np.cos(t)], axis=1)
    rpy = np.stack([0.3 * np.sin(0.9 * t), 0.2 * np.cos(0.5 * t), 0.8 * t], axis=1)
    q = np.array([euler_to_quat(a) for a in rpy])
    return t, p, q


def _flipped(q):
    out = q.copy()
    out[1::2] *= -1.0            # q, -q, q, -q, ...
    return out


def test_ekf_estimate_is_the_same_with_quaternion_sign_flips():
    t, p, q = _poses()
    rng = np.random.default_rng(3)
    p_meas = p + 0.0005 * rng.standard_normal(p.shape)
    runs, counters = [], []
    for qs in (q, _flipped(q)):
        ekf = Ekf(load_ekf_params(overrides={'position_noise_std': 0.0005,
                                             'orientation_noise_std': 0.001745}))
        runs.append([ekf.step(tk, (tk, pk, qk)) for tk, pk, qk in zip(t, p_meas, qs)])
        counters.append(dict(ekf.counters))
    assert counters[0] == counters[1]          # the same poses gated, the same resets
    for a, b in zip(*runs):
        assert np.allclose(a.position, b.position, atol=1e-12, rtol=0)
        assert np.allclose(quat_to_rot(a.quat_xyzw), quat_to_rot(b.quat_xyzw), atol=1e-12)
        assert np.allclose(a.v_body, b.v_body, atol=1e-12, rtol=0)
        assert np.allclose(a.w_body, b.w_body, atol=1e-12, rtol=0)
        assert np.allclose(a.P_pose, b.P_pose, atol=1e-15, rtol=0)
    # and the filter tracked the rotation (the property is not vacuous)
    err = [np.linalg.norm(quat_to_rot(o.quat_xyzw) - quat_to_rot(qk))
           for o, qk in zip(runs[0][200:], q[200:])]
    assert max(err) < 0.02


def test_law_a_output_is_the_same_with_quaternion_sign_flips():
    t, p, q = _poses(200)
    zero = np.zeros(NJ)
    jref = JointReference(0.0, zero, zero, zero)
    outs = []
    for qs in (q, _flipped(q)):
        law = GstaLaw(NJ, 1.0, 0.0006, 24.0, 0.01)
        row = []
        for tk, pk, qk in zip(t, p, qs):
            est = Estimate(tk, pk, qk, np.array([0.05, 0.0, 0.0]), np.array([0.0, 0.0, 0.1]))
            ref = BaseReference(tk, np.array([0.0, 0.0, -1.0]), euler_to_quat([0.0, 0.0, 0.2]),
                                np.zeros(6), np.zeros(6))
            out = law.compute(tk, est, ref, jref, JointMeasurement(tk, zero, zero, zero))
            row.append(out.tau_base)
        outs.append(np.array(row))
    assert np.abs(outs[0]).max() > 0.1                     # it does act
    assert np.allclose(outs[0], outs[1], atol=1e-12, rtol=0)


def _law_b_tick(c, k, pitch):
    nv = 6 + NJ
    x1 = np.zeros(nv)
    x1[2], x1[4] = -1.0, pitch
    hs = HosmoState(0.01 * k, x1, np.full(nv, 0.01), np.zeros(nv), np.zeros(nv), np.zeros(nv))
    ref = BaseReference(0.01 * k, np.array([0.0, 0.0, -1.0]), euler_to_quat([0.0, pitch, 0.3]),
                        np.array([0.0, 0.0, 0.0, 0.0, 0.05, 0.0]), np.zeros(6))
    zero = np.zeros(NJ)
    return c.step(0.01 * k, None, ref, JointReference(0.01 * k, zero, zero, zero),
                  JointMeasurement(0.01 * k, zero, None, None), hs)


def test_law_b_reference_at_85_deg_pitch_is_flagged_clamped_and_finite():
    p = load_controller_params(overrides={'law': 'gsta_hosmo'})
    assert np.cos(np.radians(85.0)) < p.law_params['euler_cos_min'] < np.cos(np.radians(80.0))
    c = Controller(p)
    taus = []
    for k in range(100):
        r = _law_b_tick(c, k, np.radians(85.0))
        assert r.status == 'ok' and 'euler_singular' in r.output.flags
        for a in (r.output.tau_base, r.output.sigma, r.output.u_gsta, r.output.z):
            assert np.all(np.isfinite(a))
        taus.append(r.output.tau_base)
    # clamped: the Euler Jacobian is evaluated at the limit, so the wrench stays that of a
    # bounded J (|1/cos| <= 10), not the 1/cos(85 deg) = 11.5 of the true pitch. Measured: the
    # clamped run is within 1.7 % of the run at the limit, an unclamped one (euler_cos_min
    # 0.001) 20.7 % off: 5 % tells them apart with margin (20 % did so by a hair)
    c_limit = Controller(load_controller_params(overrides={'law': 'gsta_hosmo'}))
    limit = np.arccos(p.law_params['euler_cos_min'])
    ref_tau = [_law_b_tick(c_limit, k, limit).output.tau_base for k in range(100)]
    assert np.allclose(taus, ref_tau, rtol=0.05, atol=1e-9)
    # 80 deg is not singular: no flag
    r80 = _law_b_tick(Controller(load_controller_params(overrides={'law': 'gsta_hosmo'})), 0,
                      np.radians(80.0))
    assert 'euler_singular' not in r80.output.flags
