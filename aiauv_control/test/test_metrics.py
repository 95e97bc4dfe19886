"""Tracking metrics on synthetic errors of known size (R_dᵀR convention, transient, thrust)."""
import json
import math

import numpy as np
import pytest

from aiauv_control.tools import metrics as M


def _quat_axis(axis, angle):
    """Unit quaternions (x, y, z, w) for rotations by ``angle`` (array) about ``axis``."""
    a = np.asarray(angle, dtype=float)
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    return np.column_stack([np.outer(np.sin(a / 2), axis), np.cos(a / 2)])


def _qmul(q1, q2):
    x1, y1, z1, w1 = q1.T
    x2, y2, z2, w2 = q2.T
    return np.column_stack([w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
                            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2])


T = np.arange(0.0, 60.0, 0.01)
N = T.size


def _ref():
    """A reference that moves in position and turns in yaw and pitch."""
    p_d = np.column_stack([0.1 * T, np.sin(0.1 * T), -1.0 - 0.01 * T])
    q_d = _qmul(_qmul(_quat_axis([0, 0, 1], 0.05 * T), _quat_axis([0, 1, 0], 0.2 * np.sin(T))),
                _quat_axis([1, 0, 0], np.full(N, 0.4)))
    return p_d, q_d


def test_constant_yaw_offset_gives_5_73_deg_and_nothing_else():
    p_d, q_d = _ref()
    q = _qmul(q_d, _quat_axis([0, 0, 1], np.full(N, 0.1)))   # R = R_d Rz(0.1)
    m = M.tracking_metrics(T, p_d, q, p_d, q_d)
    att = m['attitude_error_deg']
    assert att['yaw']['rms'] == pytest.approx(math.degrees(0.1), abs=1e-9)   # 5.7296 deg
    assert att['yaw']['max'] == pytest.approx(5.729578, abs=1e-6)
    assert att['roll']['rms'] < 1e-9 and att['pitch']['rms'] < 1e-9
    assert all(v['rms'] < 1e-12 for v in m['position_error_m'].values())


def test_pure_roll_error_shows_only_in_roll_whatever_the_reference_attitude():
    p_d, q_d = _ref()
    roll = 0.2 * np.sin(0.7 * T)
    q = _qmul(q_d, _quat_axis([1, 0, 0], roll))
    e = np.degrees(M.attitude_error_rpy(q, q_d))
    assert np.allclose(e[:, 0], np.degrees(roll), atol=1e-9)
    assert np.max(np.abs(e[:, 1:])) < 1e-9


def test_pure_pitch_error_on_a_rolled_reference_shows_only_in_pitch():
    """The error rotation is taken in the desired body frame; differences of Euler angles
    would smear a body pitch error over roll and yaw when the reference is rolled."""
    p_d, q_d = _ref()
    q = _qmul(q_d, _quat_axis([0, 1, 0], np.full(N, 0.05)))
    e = np.degrees(M.attitude_error_rpy(q, q_d))
    assert np.allclose(e[:, 1], math.degrees(0.05), atol=1e-9)
    assert np.max(np.abs(e[:, [0, 2]])) < 1e-9
    naive = np.degrees(M.rpy_from_quat(q) - M.rpy_from_quat(q_d))
    assert np.max(np.abs(naive[:, 2])) > 1.0


def test_yaw_error_across_pi_is_small():
    q_d = _quat_axis([0, 0, 1], np.full(3, math.radians(179.0)))
    q = _quat_axis([0, 0, 1], np.full(3, math.radians(-179.0)))
    e = np.degrees(M.attitude_error_rpy(q, q_d))
    assert np.allclose(e[:, 2], 2.0, atol=1e-9)


def test_position_error_and_transient():
    p_d, q_d = _ref()
    p = p_d + np.array([0.03, -0.04, 0.0])
    p[T < 20.0] += 5.0                      # a large transient, left out by default
    m = M.tracking_metrics(T, p, q_d, p_d, q_d)
    pe = m['position_error_m']
    assert pe['x']['rms'] == pytest.approx(0.03) and pe['y']['max'] == pytest.approx(0.04)
    assert pe['z']['rms'] == pytest.approx(0.0, abs=1e-12)
    assert m['samples'] == np.count_nonzero(T >= 20.0 - 1e-9)
    m0 = M.tracking_metrics(T, p, q_d, p_d, q_d, transient_s=0.0)
    assert m0['position_error_m']['x']['max'] == pytest.approx(5.03)
    m_all = M.tracking_metrics(T, p, q_d, p_d, q_d, transient_s=100.0)
    assert m_all['samples'] == 0 and m_all['position_error_m']['x']['rms'] is None
    json.dumps(m_all, allow_nan=False)


def test_thrust_and_allocation_error():
    p_d, q_d = _ref()
    f = np.zeros((N, 7))
    f[:, 2] = 60.0 * np.sin(T)              # beyond the limit part of the time
    f = np.clip(f, -50.0, 50.0)
    f[T < 20.0, 4] = -45.0                  # only during the transient
    e = np.zeros((N, 6))
    e[:, 5] = 2.0
    e[:, 0] = np.where(T >= 20.0, 1.0, 100.0)
    m = M.tracking_metrics(T, p_d, q_d, p_d, q_d, thrust=f, alloc_error=e)
    th = m['thrust']
    assert th['peak_N'] == pytest.approx(50.0)
    assert th['per_thruster_peak_N']['thruster_5'] == pytest.approx(45.0)
    sat = np.mean(np.abs(f) >= 50.0)
    assert 0 < th['saturated_fraction'] == pytest.approx(sat)
    ae = m['allocation_error']
    assert ae['tz']['rms'] == pytest.approx(2.0) and ae['fx']['max'] == pytest.approx(1.0)
    assert ae['fy']['rms'] == 0.0
    json.dumps(m, allow_nan=False)


def test_bad_input_is_rejected_naming_the_argument():
    p_d, q_d = _ref()
    bad = p_d.copy()
    bad[10, 1] = np.nan
    with pytest.raises(ValueError, match='p_world'):
        M.tracking_metrics(T, bad, q_d, p_d, q_d)
    with pytest.raises(ValueError, match='q_d_xyzw'):
        M.tracking_metrics(T, p_d, q_d, p_d, q_d[:, :3])
    with pytest.raises(ValueError, match='rows'):
        M.tracking_metrics(T, p_d[:-1], q_d, p_d, q_d)
    with pytest.raises(ValueError, match='zero norm'):
        M.tracking_metrics(T[:2], p_d[:2], np.zeros((2, 4)), p_d[:2], q_d[:2])
