"""Tracking metrics on synthetic errors of known size (R_dᵀR convention, transient, thrust)."""
import json
import math

import numpy as np
import pytest

from aiauv_allocation.allocation import Allocator
from aiauv_control.tools.report import metrics as M
from aiauv_description.model import build_model
from aiauv_description.thrusters import thruster_configuration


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


def test_change_windows_and_steady_error():
    """A yaw bump after the change at 30 s shows in that window's max, not in the steady RMS."""
    p_d, q_d = _ref()
    yaw = np.where((T >= 30.0) & (T < 35.0), 0.1, 0.001)
    q = _qmul(q_d, _quat_axis([0, 0, 1], yaw))
    m = M.tracking_metrics(T, p_d, q, p_d, q_d, transient_s=5.0, change_times=[50.0, 30.0],
                           window_s=15.0)
    w30, w50 = m['windows']
    assert (w30['t_change'], w30['t_stop'], w50['t_stop']) == (30.0, 45.0, 65.0)
    assert w30['complete'] and not w50['complete']          # the run ends at 59.99 s
    assert w30['attitude_error_deg']['yaw']['max'] == pytest.approx(math.degrees(0.1), rel=1e-6)
    assert m['steady']['attitude_error_deg']['yaw']['rms'] == pytest.approx(
        math.degrees(0.001), rel=1e-6)
    assert m['steady']['samples'] == np.count_nonzero((T >= 5.0) & (T < 30.0)
                                                      | (T >= 45.0 - 1e-9) & (T < 50.0 - 1e-9))
    assert M.change_windows([100.0, 300.0, 450.0, 600.0]) == [
        (100.0, 150.0), (300.0, 350.0), (450.0, 500.0), (600.0, 650.0)]


def test_thrust_rms_and_saturated_ticks():
    p_d, q_d = _ref()
    f = np.zeros((N, 7))
    f[::4, 3] = 50.0                     # one thruster at the limit every 4th tick
    f[:, 0] = 3.0
    m = M.tracking_metrics(T, p_d, q_d, p_d, q_d, thrust=f, transient_s=0.0)['thrust']
    assert m['saturated_tick_fraction'] == pytest.approx(np.mean(np.arange(N) % 4 == 0))
    assert m['saturated_fraction'] == pytest.approx(m['saturated_tick_fraction'] / 7)
    assert m['rms_N'] == pytest.approx(np.sqrt(np.mean(f ** 2)))


def test_thrust_energy_is_power_times_time_and_sees_only_after_the_transient():
    """A thruster held at 3 N for the run's last T seconds and another at 4 N: the energy
    int sum f^2 dt is (9 + 16) N^2 x T; thrust before the transient does not count."""
    p_d, q_d = _ref()
    f = np.zeros((N, 7))
    f[:, 0], f[:, 1] = 3.0, 4.0
    dt = float(T[1] - T[0])
    m = M.tracking_metrics(T, p_d, q_d, p_d, q_d, thrust=f, transient_s=0.0)['thrust']
    assert m['energy_N2s'] == pytest.approx(25.0 * N * dt)
    f[: N // 2] *= 10.0                                         # the transient's thrust
    t_half = float(T[N // 2] - T[0])
    m2 = M.tracking_metrics(T, p_d, q_d, p_d, q_d, thrust=f, transient_s=t_half)['thrust']
    assert m2['energy_N2s'] == pytest.approx(25.0 * (N - N // 2) * dt)


def _configurations(n, seed=0, straight=False):
    """T(q) stacks: the straight I-shape, or C-shapes (Sec. V-B1) bent by up to 0.2 rad."""
    am = build_model()
    rng = np.random.default_rng(seed)
    c_shape = np.radians([-45.0, 0.0] * 4)
    q = np.zeros((n, 8)) if straight else c_shape + rng.uniform(-0.2, 0.2, (n, 8))
    return am, q, np.stack([thruster_configuration(am, qi) for qi in q])


def test_truncated_pinv_is_the_allocators_solution_before_clipping():
    am, q, T = _configurations(20)
    tau = np.random.default_rng(1).normal(0.0, 40.0, (20, 6))
    f, rank, unreach = M.truncated_pinv_thrust(T, tau)
    alloc = Allocator(am, method='pinv_rank', max_thrust=1e9)    # no limit in effect
    for i in range(20):
        out = alloc.allocate(tau[i], q[i])
        assert np.allclose(f[i], out.f, atol=1e-9) and rank[i] == out.rank
        assert np.allclose(unreach[i], out.error, atol=1e-9)


def test_unconstrained_peak_exceeds_50_n_where_the_produced_thrust_cannot():
    """The claim "forces below 50 N" judged on the produced thrust cannot fail (it is clipped);
    on the unconstrained thrust it can: a demand of 3x the wrench a 50 N thrust set gives."""
    am, q, T = _configurations(50, seed=2)
    f_big = np.full((50, 7), 60.0)               # beyond the limit on every thruster
    tau = np.einsum('nij,nj->ni', T, f_big)      # reachable: T T^+ tau = tau
    t = np.arange(50) * 0.01
    d = M.demand_metrics(t, tau, T, transient_s=0.0)
    produced = np.clip(np.einsum('nij,nj->ni', np.linalg.pinv(T), tau), -50.0, 50.0)
    th = M.tracking_metrics(t, np.zeros((50, 3)), np.tile([0, 0, 0, 1.0], (50, 1)),
                            np.zeros((50, 3)), np.tile([0, 0, 0, 1.0], (50, 1)),
                            transient_s=0.0, thrust=produced)['thrust']
    assert th['peak_N'] <= 50.0
    assert d['unconstrained_thrust']['peak_N'] > 50.0
    assert d['unconstrained_thrust']['over_limit_tick_fraction'] == 1.0
    assert d['thruster_rank'] == {'min': 6, 'max': 6}
    assert all(v['rms'] < 1e-9 for v in d['unreachable_wrench'].values())
    json.dumps(d, allow_nan=False)


def test_straight_i_shape_roll_is_unreachable_and_gets_no_thrust():
    """Rank 5: a pure roll demand is unreachable whole, and the relative cut-off gives it no
    thrust (numpy's default cut-off would give it thousands of newtons)."""
    _, _, T = _configurations(10, straight=True)
    tau = np.tile([0.0, 0.0, 0.0, 2.0, 0.0, 0.0], (10, 1))
    d = M.demand_metrics(np.arange(10.0), tau, T, transient_s=0.0)
    assert d['thruster_rank'] == {'min': 5, 'max': 5}
    assert d['unconstrained_thrust']['peak_N'] < 1e-9
    assert d['unreachable_wrench']['tx']['rms'] == pytest.approx(2.0)


def test_chattering_total_variation_and_power_share_as_the_signals_predict():
    """A smooth manoeuvre against chatter, on 100 Hz ticks over 60 s: the total variation of a
    sine of amplitude A and frequency f is 4 A f per second; a tick-rate alternation of +-a
    travels 2 a a tick; the power share above the corner splits a sum of the two by their
    powers (A^2/2 against a^2)."""
    t = np.arange(0.0, 60.0, 0.01)
    slow = 4.0 * np.sin(2 * np.pi * 0.05 * t)                       # A = 4 N, 0.05 Hz
    fast = 0.5 * (-1.0) ** np.arange(t.size)                        # +-0.5 N at 50 Hz
    c = M.chattering(t, np.stack([slow, slow], axis=1))
    assert c['total_variation_N_per_s'] == pytest.approx(4 * 4.0 * 0.05, rel=0.01)
    assert c['hf_power_share'] < 1e-3
    c = M.chattering(t, fast[:, None])
    assert c['total_variation_N_per_s'] == pytest.approx(2 * 0.5 / 0.01, rel=0.01)
    assert c['hf_power_share'] > 0.999
    c = M.chattering(t, np.stack([slow + fast, slow], axis=1))
    share = 0.5 ** 2 / (0.5 ** 2 + 2 * 4.0 ** 2 / 2)                # pooled over both thrusters
    assert c['hf_power_share'] == pytest.approx(share, rel=0.02)
    assert c['total_variation_max_N_per_s'] > 50 * c['total_variation_N_per_s'] / 51
    assert M.chattering(t[:5], slow[:5, None])['hf_power_share'] is None
    assert M.chattering(t, np.zeros((t.size, 2)))['hf_power_share'] is None
