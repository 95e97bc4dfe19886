"""Thrusters (delay, rate limit, lag, saturation) and joint servos, in the running plant."""
import math

import numpy as np
import pytest

from aiauv_description.vehicle import load_vehicle, package_config
from aiauv_sim.plant import Plant, load_plant_params

VEHICLES = ['eelume.yaml', 'small_5link.yaml']


def _plant(vehicle='eelume.yaml', **over):
    # the torque-level servo's laws (the position reading: test_plant_joint_model.py)
    over.setdefault('joint_model', 'torque_pd')
    return Plant(load_vehicle(package_config('aiauv_description', vehicle)),
                 load_plant_params(overrides=over))


@pytest.mark.parametrize('vehicle', VEHICLES)
def test_thrust_arrives_after_the_delay_and_saturates_at_50_N(vehicle):
    pl = _plant(vehicle)                       # defaults: 0.02 s delay, 0.1 s lag, 1000 N/s
    assert pl.max_thrust == 50.0
    pl.reset([0.0, 0.0, -3.0], [0.0, 0.0, 0.0, 1.0], np.zeros(pl.nj))
    dt, delay = pl.params.dt, pl.params.thruster_delay
    cmd = np.full(pl.m, 80.0)
    cmd[0] = -80.0
    thrust, speed = [], []
    for _ in range(500):                       # 1 s, one integration step at a time
        pl.advance(cmd, np.zeros(pl.nj), None, dt)
        thrust.append(pl.state().thrust)
        speed.append(np.abs(pl.v).max())
    thrust, speed = np.array(thrust), np.array(speed)
    n_d = int(round(delay / dt))
    # nothing before the delay: no thrust and the vehicle has not moved (round-off aside)
    assert np.all(thrust[:n_d] == 0.0) and speed[:n_d].max() < 1e-12
    assert np.all(np.abs(thrust[n_d]) > 0.0) and speed[n_d + 5] > 1e-5
    # saturated, never beyond 50 N, with the command's sign
    assert np.abs(thrust).max() <= 50.0
    assert np.allclose(thrust[-1], np.sign(cmd) * 50.0)


def test_thruster_lag_and_rate_limit_follow_their_laws():
    """No rate limit: f(t) = F (1 - exp(-(t - delay)/T)) exactly at the steps. Rate limit only:
    a reversal -40 -> +40 N takes 80 N / rate."""
    pl = _plant(thruster_rate_limit=math.inf, thruster_time_constant=0.15, thruster_delay=0.01)
    pl.reset([0.0, 0.0, -3.0], [0.0, 0.0, 0.0, 1.0], np.zeros(pl.nj))
    dt, T, d = 0.002, 0.15, 0.01
    F = 20.0
    for k in range(1, 201):
        pl.advance(np.full(pl.m, F), np.zeros(pl.nj), None, dt)
        t = k * dt                               # thrust acting during the step ending at t
        t_on = t - dt - d                        # time since the delayed command arrived
        want = 0.0 if t_on < -1e-12 else F * (1 - math.exp(-(round(t_on / dt) + 1) * dt / T))
        assert abs(pl.state().thrust[0] - want) < 1e-12, (k, pl.state().thrust[0], want)

    pl = _plant(thruster_rate_limit=800.0, thruster_time_constant=0.0, thruster_delay=0.0)
    pl.reset([0.0, 0.0, -3.0], [0.0, 0.0, 0.0, 1.0], np.zeros(pl.nj))
    pl.advance(np.full(pl.m, -40.0), np.zeros(pl.nj), None, 0.2)
    assert np.allclose(pl.state().thrust, -40.0)
    hist = []
    for _ in range(60):
        pl.advance(np.full(pl.m, 40.0), np.zeros(pl.nj), None, 0.002)
        hist.append(pl.state().thrust[0])
    hist = np.array(hist)
    assert np.allclose(np.diff(hist[:49]), 800.0 * 0.002)     # slews at the limit
    steps_to_reach = np.argmax(hist >= 40.0 - 1e-9) + 1
    assert steps_to_reach == round(80.0 / 800.0 / 0.002)


def _effective_inertia(pl, j, q):
    """Inertia seen by joint j with the base free and the other joints locked [kg m^2]."""
    M = pl.reference.mass_matrix(pl.am.neutral(q, position=(0.0, 0.0, -3.0)))
    idx = list(range(6)) + [6 + j]
    return 1.0 / np.linalg.inv(M[np.ix_(idx, idx)])[6, 6]


def _linear_servo_response(pl, j, step, t):
    """Small-step prediction from the servo gains and M(q) alone: M x'' + Kd x' + Kp x = Kp step e_j
    on the joints (base free, no stiffness), solved with the matrix exponential."""
    from scipy.linalg import expm  # lazy: scipy only for this test's reference
    nv, nj = pl.nv, pl.nj
    M = pl.reference.mass_matrix(pl.q_pin)
    K = np.zeros((nv, nv))
    D = np.zeros((nv, nv))
    K[6:, 6:] = pl.params.joint_kp * np.eye(nj)
    D[6:, 6:] = pl.params.joint_kd * np.eye(nj)
    Minv = np.linalg.inv(M)
    A = np.zeros((2 * nv + 1, 2 * nv + 1))
    A[0:nv, nv:2 * nv] = np.eye(nv)
    A[nv:2 * nv, 0:nv] = -Minv @ K
    A[nv:2 * nv, nv:2 * nv] = -Minv @ D
    A[nv:2 * nv, 2 * nv] = Minv @ K[:, 6 + j] * step      # constant input as an extra state
    x = np.zeros(2 * nv + 1)
    x[-1] = 1.0
    Phi = expm(A * (t[1] - t[0]))             # exact transition over one (uniform) sample
    out = []
    for _ in t:
        x = Phi @ x
        out.append(x[6 + j])
    return np.array(out)


@pytest.mark.parametrize('vehicle', VEHICLES)
def test_joint_step_settles_as_the_servo_gains_predict(vehicle):
    """Last yaw joint (no hydrostatic load), 0.05 rad step (within the torque limit), drag off.

    The response follows the linear servo model M x'' + Kd x' + Kp x = Kp q_d (within 3 % of
    the step) and settles on q_d. Single-joint reading of the gains (config/plant.yaml):
    omega_n = sqrt(Kp/I), zeta = Kd / (2 sqrt(Kp I)), I the joint's inertia with the base free
    and the other joints locked; a light Kd = 8 N m s/rad (zeta < 0.5) overshoots by > 20 %,
    the default Kd (zeta > 0.7) by < 5 %. (The single-joint formula only approximates the
    overshoot: the other joints are not rigid, which the linear model includes.)
    """
    for kd in (8.0, None):
        over = {'enable_drag': False}
        if kd is not None:
            over['joint_kd'] = kd
        pl = _plant(vehicle, **over)
        kp, kd_ = pl.params.joint_kp, pl.params.joint_kd
        j = max(k for k, jt in enumerate(pl.spec.joints) if jt.axis == 'z')
        q0 = np.zeros(pl.nj)
        pl.reset([0.0, 0.0, -3.0], [0.0, 0.0, 0.0, 1.0], q0)
        I = _effective_inertia(pl, j, q0)
        zeta = kd_ / (2 * math.sqrt(kp * I))
        step = 0.05
        qd = q0.copy()
        qd[j] = step
        y_lin = _linear_servo_response(pl, j, step, np.arange(1, 301) * 0.01)   # t_k = k 0.01 s
        y = []
        for _ in range(300):
            pl.advance(np.zeros(pl.m), qd, None, 0.01)
            y.append(pl.state().q[j])
        y = np.array(y)
        assert np.abs(y - y_lin).max() < 0.03 * step, np.abs(y - y_lin).max() / step
        if kd is not None:                     # light damping: a marked overshoot, as predicted
            assert zeta < 0.5
            assert y.max() / step - 1 > 0.2 and y_lin.max() / step - 1 > 0.2
            assert abs(y[-1] - step) < 0.02 * step
        else:                                  # default gains: well damped, settled on q_d
            assert zeta > 0.7
            assert y.max() < step * 1.05
            assert abs(y[-1] - step) < 2e-3 * step


def test_joint_torque_limit_and_state_report():
    """A 45 deg step saturates the servo: the reported torque is the limit, with its sign."""
    pl = _plant()
    pl.reset([0.0, 0.0, -3.0], [0.0, 0.0, 0.0, 1.0], np.zeros(pl.nj))
    qd = np.zeros(pl.nj)
    qd[0] = math.radians(45)
    qd[1] = -math.radians(45)
    pl.advance(np.zeros(pl.m), qd, None, 0.002)
    tau = pl.state().tau_joint
    lim = pl.params.joint_torque_limit
    assert tau[0] == lim and tau[1] == -lim
    for _ in range(300):
        pl.advance(np.zeros(pl.m), qd, None, 0.01)
    s = pl.state()
    # the P(D) servo holds its hydrostatic load with tau = Kp (q_d - q): a small error
    assert np.abs(s.q - qd).max() < 0.01
    assert np.abs(s.tau_joint).max() < lim
    assert np.allclose(s.tau_joint, pl.params.joint_kp * (qd - s.q) - pl.params.joint_kd * s.q_dot)


def test_bad_input_is_rejected_and_leaves_the_state_unchanged():
    pl = _plant()
    pl.reset([0.0, 0.0, -3.0], [0.0, 0.0, 0.0, 1.0], np.zeros(pl.nj))
    pl.advance(np.ones(pl.m), np.zeros(pl.nj), None, 0.01)
    q, v, t = pl.q_pin, pl.v, pl.t
    bad = [(np.full(pl.m, np.nan), np.zeros(pl.nj), None, 0.01),
           (np.ones(pl.m - 1), np.zeros(pl.nj), None, 0.01),
           (np.ones(pl.m), np.zeros(pl.nj + 1), None, 0.01),
           (np.ones(pl.m), np.zeros(pl.nj), np.full(pl.nj, np.inf), 0.01),
           (np.ones(pl.m), np.zeros(pl.nj), None, 0.003),
           (np.ones(pl.m), np.zeros(pl.nj), None, float('nan'))]
    for args in bad:
        with pytest.raises(ValueError):
            pl.advance(*args)
        assert np.array_equal(pl.q_pin, q) and np.array_equal(pl.v, v) and pl.t == t
    with pytest.raises(ValueError):
        pl.reset([0.0, 0.0], [0.0, 0.0, 0.0, 1.0], np.zeros(pl.nj))


def test_fallback_without_c_compiler(tmp_path, monkeypatch):
    """No compiler: a clear warning, and the numpy + Pinocchio path gives the same numbers."""
    monkeypatch.setenv('CC', str(tmp_path / 'no-such-compiler'))
    spec = load_vehicle(package_config('aiauv_description', 'small_5link.yaml'))
    with pytest.warns(RuntimeWarning, match='compiled dynamics unavailable'):
        pl = Plant(spec, load_plant_params(overrides={'cache_dir': str(tmp_path)}))
    assert pl.compiled is None
    monkeypatch.delenv('CC')
    fast = Plant(spec, load_plant_params())
    assert fast.compiled is not None
    for p in (pl, fast):
        p.reset([0.0, 0.0, -2.0], [0.0, 0.0, 0.0, 1.0], np.full(p.nj, 0.3))
        for _ in range(20):
            p.advance(np.full(p.m, 30.0), np.zeros(p.nj), None, 0.01)
    assert np.abs(pl.q_pin - fast.q_pin).max() < 1e-10
