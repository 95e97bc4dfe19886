"""EKF on the kinematic model: NEES consistency, outlier gating, dropouts, latency, attitude
far from the Euler-friendly region."""
import math

import numpy as np
import pytest
from scipy.stats import chi2

from aiauv_description.ros.params import ParameterError
from aiauv_description.rotations import (
    euler_to_quat,
    quat_conj,
    quat_mul,
    quat_normalize,
    quat_to_rot,
)
from aiauv_observers.ekf import Ekf, load_ekf_params, quat_exp, quat_log

H = 0.01      # [s] control period


class Truth:
    """A vehicle that moves as the filter's process model says (random-walk body
    accelerations of the configured spectral densities), integrated with 10 substeps."""

    def __init__(self, rng, params, p0=(0.0, 0.0, -1.0), eta2=(0.0, -0.17, 0.3),
                 v=(0.1, 0.0, 0.0), w=(0.0, 0.0, 0.05), noise=True):
        self.rng, self.pr = rng, params
        self.p = np.array(p0, dtype=float)
        self.q = euler_to_quat(eta2)
        self.v, self.w = np.array(v, dtype=float), np.array(w, dtype=float)
        self.noise = noise

    def advance(self, dt, sub=10):
        d = dt / sub
        for _ in range(sub):
            if self.noise:
                self.v = self.v + self.rng.normal(0, math.sqrt(self.pr.linear_accel_psd / d), 3) * d
                self.w = self.w + self.rng.normal(
                    0, math.sqrt(self.pr.angular_accel_psd / d), 3) * d
            self.p = self.p + quat_to_rot(self.q) @ self.v * d
            self.q = quat_normalize(quat_mul(self.q, quat_exp(self.w * d)))

    def measure(self, t):
        pm = self.p + self.rng.normal(0, self.pr.position_noise_std, 3)
        qm = quat_mul(self.q, quat_exp(self.rng.normal(0, self.pr.orientation_noise_std, 3)))
        return (t, pm, qm)

    def error(self, out):
        return np.concatenate([self.p - out.position,
                               quat_log(quat_mul(quat_conj(out.quat_xyzw), self.q)),
                               self.v - out.v_body, self.w - out.w_body])


def test_nees_inside_95_percent_bounds():
    # Consistency: with the truth moving as the process model and the mocap noise as
    # configured, NEES ~ chi2(12); at least 90 % of the samples inside the two-sided 95 % bounds.
    pr = load_ekf_params()
    rng = np.random.default_rng(7)
    truth, ekf = Truth(rng, pr), Ekf(pr)
    lo, hi = chi2.ppf([0.025, 0.975], 12)
    frames, nees = [], []
    for k in range(1500):
        t = k * H
        frames.append(truth.measure(t))
        out = ekf.step(t, frames[-2] if k >= 1 else None)    # one tick of latency
        if k > 100:
            e = truth.error(out)
            nees.append(e @ np.linalg.solve(ekf.covariance_at(t), e))
        truth.advance(H)
    nees = np.array(nees)
    inside = np.mean((nees > lo) & (nees < hi))
    assert inside >= 0.90, (inside, nees.mean())
    assert 10.0 < nees.mean() < 14.0            # E[chi2(12)] = 12
    # The published pose covariance is the world-axes version of the same matrix.
    assert np.trace(out.P_pose) == pytest.approx(np.trace(ekf.covariance_at(t)[:6, :6]), rel=1e-9)


def test_outlier_rejected_and_counted():
    pr = load_ekf_params()
    rng = np.random.default_rng(1)
    truth, ekf = Truth(rng, pr, noise=False), Ekf(pr)
    rejected_at = []
    for k in range(400):
        t = k * H
        meas = truth.measure(t)
        if k == 250:
            meas = (t, meas[1] + np.array([0.15, -0.1, 0.05]), meas[2])   # a 0.19 m jump
        out = ekf.step(t, meas)
        if out.rejected:
            rejected_at.append(k)
        if k >= 250:
            assert np.linalg.norm(out.position - truth.p) < 0.005    # estimate did not jump
        truth.advance(H)
    assert rejected_at == [250]
    assert ekf.counters['rejected'] == 1 and ekf.counters['resets'] == 0


def test_dropout_predicts_and_covariance_grows():
    pr = load_ekf_params()
    rng = np.random.default_rng(2)
    truth, ekf = Truth(rng, pr, noise=False), Ekf(pr)
    traces, positions = [], []
    for k in range(500):
        t = k * H
        dropout = 300 <= k < 350
        out = ekf.step(t, None if dropout else truth.measure(t))
        if 299 <= k < 350:
            traces.append(np.trace(out.P_pose) + np.trace(out.P_twist))
            positions.append(out.position.copy())
            assert not out.accepted and not out.rejected or k == 299
        if k == 350:
            assert out.accepted                     # first pose after the dropout is fused
            assert np.trace(out.P_pose) < 0.5 * traces[-1]
        truth.advance(H)
    assert np.all(np.diff(traces) > 0.0)            # covariance grows every tick
    travelled = np.linalg.norm(positions[-1] - positions[0])
    assert travelled == pytest.approx(0.1 * 0.5, rel=0.05)   # kept moving at ~0.1 m/s
    # A repeated stamp (the mocap's "last pose again") is no new data either.
    same = truth.measure(5.0)
    ekf2 = Ekf(pr)
    ekf2.step(0.0, same)
    o = ekf2.step(0.01, same)
    assert not o.accepted and not o.rejected


def test_latency_compensated():
    # Poses 5 ticks old: projecting to the tick removes the lag v * 5 h = 5 mm.
    pr = load_ekf_params()
    rng = np.random.default_rng(4)
    truth, ekf = Truth(rng, pr, noise=False, w=(0.0, 0.0, 0.0)), Ekf(pr)
    frames, err = [], []
    for k in range(600):
        t = k * H
        frames.append(truth.measure(t))
        out = ekf.step(t, frames[-6] if k >= 5 else None)
        if k > 300:
            err.append(truth.p - out.position)
        truth.advance(H)
    bias = np.linalg.norm(np.mean(err, axis=0))
    assert bias < 0.0005 < 0.1 * 5 * H


def test_no_singularity_through_vertical_pitch():
    # Pitching at 0.5 rad/s through +-90 deg: a quaternion filter has no Euler singularity.
    pr = load_ekf_params()
    rng = np.random.default_rng(5)
    truth = Truth(rng, pr, eta2=(0.0, 1.2, 0.0), v=(0.0, 0.0, 0.0), w=(0.0, 0.5, 0.0),
                  noise=False)
    ekf = Ekf(pr)
    gate = chi2.ppf(0.9999, 12)
    for k in range(300):
        out = ekf.step(k * H, truth.measure(k * H))
        e = truth.error(out)
        assert np.linalg.norm(e[3:6]) < 0.01                  # attitude within 0.6 deg
        assert e @ np.linalg.solve(ekf.covariance_at(k * H), e) < gate   # and consistent
        truth.advance(H)
    assert ekf.counters['rejected'] == 0


def test_reinitialises_after_a_real_jump():
    pr = load_ekf_params()
    rng = np.random.default_rng(6)
    truth, ekf = Truth(rng, pr, noise=False), Ekf(pr)
    for k in range(300):
        if k == 100:
            truth.p = truth.p + np.array([0.5, 0.0, 0.0])      # the vehicle is somewhere else
        out = ekf.step(k * H, truth.measure(k * H))
        truth.advance(H)
    assert ekf.counters['resets'] == 1
    assert ekf.counters['rejected'] == pr.max_consecutive_rejections
    assert np.linalg.norm(out.position - truth.p) < 0.005


def test_params_file_and_bad_keys():
    p = load_ekf_params()
    assert p.position_noise_std == 0.0005 and p.max_consecutive_rejections == 50
    with pytest.raises(ValueError, match="'gate_probabilty'"):
        load_ekf_params(overrides={'gate_probabilty': 0.99})
    with pytest.raises(ParameterError, match="'linear_accel_psd'"):
        load_ekf_params(overrides={'linear_accel_psd': -1.0})
    with pytest.raises(ParameterError, match="'max_consecutive_rejections': expected an int"):
        load_ekf_params(overrides={'max_consecutive_rejections': 2.5})
    with pytest.raises(ParameterError, match="'gate_probability'"):
        load_ekf_params(overrides={'gate_probability': 1.0})
