"""The EKF's compiled kernels against the numpy + filterpy reference on one input sequence:
a vehicle turning through every attitude, noisy poses with latency, dropouts, repeated stamps,
sign-flipped quaternions, NaN poses, single outliers (gated) and a burst of them (a reset).
Every output of every tick within 1e-10 (covariances relative to their size), the same
accept / reject / reset decisions and counters."""
import dataclasses

import numpy as np
import pytest

from aiauv_description.rotations import quat_mul, quat_normalize
from aiauv_observers.ekf import Ekf, load_ekf_params, quat_exp

H = 0.01      # [s] control period


def _sequence(n=2000, seed=2):
    """(t_k, measurement) for ``n`` ticks."""
    rng = np.random.default_rng(seed)
    p, q = np.array([0.5, -1.0, -2.0]), quat_normalize(np.array([0.1, -0.2, 0.3, 0.9]))
    v, w = np.array([0.2, 0.05, 0.0]), np.array([0.3, -0.2, 0.6])    # ~5 s a turn
    hist, seq, stamp = [], [], -1.0
    for k in range(n):
        t = k * H
        v = v + rng.normal(0, 0.02, 3) * H
        w = w + rng.normal(0, 0.05, 3) * H
        R_q = quat_mul(q, quat_exp(w * H))
        p, q = p + v * H, R_q / np.linalg.norm(R_q)
        hist.append((t, p.copy(), q.copy()))
        u = rng.random()
        if u < 0.05:
            seq.append((t, None))                              # dropout
            continue
        lag = int(rng.integers(0, 4))                          # 0..30 ms latency
        ts, ps, qs = hist[max(0, k - lag)]
        if ts <= stamp and u < 0.5:
            seq.append((t, (stamp, ps, qs)))                   # a repeated stamp: no new data
            continue
        stamp = max(ts, stamp + 1e-6)
        pm = ps + rng.normal(0, 5e-4, 3)
        qm = quat_mul(qs, quat_exp(rng.normal(0, 1.7e-3, 3)))
        qm = -qm if rng.random() < 0.3 else qm                 # the same rotation
        if 0.05 <= u < 0.07:
            pm = pm + rng.normal(0, 0.3, 3)                    # an outlier
        if 1000 <= k < 1150:
            pm = pm + np.array([1.0, 0.0, 0.0])                # the vehicle "jumped": reset
        if u > 0.995:
            pm = np.full(3, np.nan)
        seq.append((t, (stamp, pm, qm * rng.uniform(0.9, 1.1))))
    return seq


def _pair():
    pr = load_ekf_params()
    return (Ekf(dataclasses.replace(pr, compiled=True)),
            Ekf(dataclasses.replace(pr, compiled=False)))


def test_compiled_ekf_matches_filterpy_on_a_sequence():
    fast, ref = _pair()
    assert fast.kernels is not None and ref.kernels is None
    nis = []
    for t, meas in _sequence():
        a, b = fast.step(t, meas), ref.step(t, meas)
        assert (a.has_estimate, a.accepted, a.rejected, a.reset) == \
            (b.has_estimate, b.accepted, b.rejected, b.reset)
        for f in ('position', 'quat_xyzw', 'v_body', 'w_body'):
            np.testing.assert_allclose(getattr(a, f), getattr(b, f), rtol=0, atol=1e-10)
        for f in ('P_pose', 'P_twist'):
            y = getattr(b, f)
            np.testing.assert_allclose(getattr(a, f), y, rtol=0, atol=1e-10 * np.abs(y).max())
        assert (np.isnan(a.nis) and np.isnan(b.nis)) or a.nis == pytest.approx(b.nis, rel=1e-9)
        nis.append(b.nis)
        if a.has_estimate and round(t / H) % 10 == 0:
            Pa, Pb = fast.covariance_at(t + 0.05), ref.covariance_at(t + 0.05)
            np.testing.assert_allclose(Pa, Pb, rtol=0, atol=1e-10 * np.abs(Pb).max())
    assert fast.counters == ref.counters
    c = ref.counters
    assert c['resets'] >= 1 and c['rejected'] > 50 and c['accepted'] > 1000   # all paths ran


def test_without_a_compiler_the_reference_with_one_warning(monkeypatch, tmp_path):
    monkeypatch.setenv('AIAUV_CACHE', str(tmp_path))
    monkeypatch.setenv('CC', str(tmp_path / 'no-such-cc'))
    with pytest.warns(RuntimeWarning, match='compiled kernels unavailable'):
        ekf = Ekf()
    assert ekf.kernels is None
    assert ekf.step(0.0, (0.0, np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0]))).has_estimate
