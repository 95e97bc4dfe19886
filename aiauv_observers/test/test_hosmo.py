"""HOSMO of Eq. (28): finite-time convergence, Levant's accuracy law, homogeneity in L, yaw
wrap, the input term J M^-1 tau, and the per-tick estimator's step semantics."""
import numpy as np
import pytest
import yaml

from aiauv_description.model import build_model
from aiauv_description.ros import params as P
from aiauv_description.ros.params import ParameterError
from aiauv_description.rotations import J_euler, euler_to_quat, wrap_angle
from aiauv_description.vehicle import default_vehicle_file, load_vehicle, package_config
from aiauv_observers.hosmo import (
    PARAM_KINDS,
    Hosmo,
    HosmoEstimator,
    hosmo_gains,
    hosmo_input,
    load_hosmo_params,
)

# Known signal f = A sin(w t) with |f'''| = A w^3 = 1 <= L: Levant's condition.
A, W, L = 1.0, 1.0, 2.0

HOSMO_FILE = package_config('aiauv_observers', 'hosmo.yaml')


def f(t):
    return A * np.sin(W * t)


def run_scalar(h, gains='homogeneous', disc='taylor', T=25.0, t_window=15.0, x1_0=0.5):
    """Observer on f from a wrong initial state; returns (t, e1, e2, e3) arrays."""
    obs = Hosmo(1, L, gains, h, wrap=(), discretization=disc)
    obs.reset([x1_0], [0.0], [0.0])
    n = int(round(T / h))
    t = np.arange(n) * h
    e = np.empty((n, 3))
    for k in range(n):
        out = obs.step([f(t[k])], [0.0])
        e[k] = (out.x1_hat[0] - f(t[k]), out.x2_hat[0] - A * W * np.cos(W * t[k]),
                out.x3_hat[0] + A * W * W * np.sin(W * t[k]))
    return t, e


def settle_time(t, err, tol):
    """Last time the error was above ``tol`` (the error stays below it afterwards)."""
    above = np.nonzero(np.abs(err) > tol)[0]
    return t[above[-1]] if above.size else 0.0


def test_errors_converge_in_finite_time():
    # From an error of 0.5 the errors reach the discretisation floor after a time that does not
    # depend on how small the floor is: a 4x smaller step (64x smaller e1 floor) settles at the
    # same time. An asymptotic (exponential) observer would need ln(64)/rate longer.
    res = {}
    for h in (0.001, 0.004):
        t, e = run_scalar(h)
        floor = 4.0 * np.abs(e[t > 15.0, 0]).max()
        res[h] = (settle_time(t, e[:, 0], floor), floor)
        assert np.abs(e[t > 10.0, 1]).max() < 200.0 * h ** 2     # e2 converged as well
        assert np.abs(e[t > 10.0, 2]).max() < 20.0 * h           # e3 too
    (ts1, fl1), (ts4, fl4) = res[0.001], res[0.004]
    assert fl4 / fl1 > 30.0                 # floors ~ h^3 apart
    assert ts1 < 6.0 and ts4 < 6.0
    assert abs(ts1 - ts4) < 0.5, res


def test_paper_gains_converge():
    t, e = run_scalar(0.002, gains='paper', disc='euler')
    assert np.abs(e[t > 8.0, 0]).max() < 1e-5
    assert np.abs(e[t > 8.0, 1]).max() < 5e-3


def _slopes(disc):
    hs = np.array([0.001, 0.002, 0.004, 0.008])
    err = []
    for h in hs:
        t, e = run_scalar(h, disc=disc, T=20.0)
        err.append(np.abs(e[t > 12.0]).max(axis=0))
    err = np.array(err)
    return hs, err, [np.polyfit(np.log(hs), np.log(err[:, j]), 1)[0] for j in range(3)]


def test_levant_accuracy_law_homogeneous_gains():
    # Levant (2003): with sampling step h, |e1| <= mu0 L h^3, |e2| <= mu1 L h^2, |e3| <= mu2 L h.
    # Livne-Levant's proper discretisation reaches these orders.
    hs, err, s = _slopes('taylor')
    assert s[0] == pytest.approx(3.0, abs=0.3), (s, err)
    assert s[1] == pytest.approx(2.0, abs=0.3), (s, err)
    assert s[2] == pytest.approx(1.0, abs=0.3), (s, err)


def test_euler_step_has_half_step_lag_in_x2():
    # Explicit Euler keeps |e1| ~ h^3 but x2_hat is the mean slope of the step: e2 ~ (h/2) f''.
    hs, err, s = _slopes('euler')
    assert s[0] == pytest.approx(3.0, abs=0.35), s
    assert s[1] == pytest.approx(1.0, abs=0.2), s
    np.testing.assert_allclose(err[:, 1], 0.5 * hs * A * W ** 2, rtol=0.25)


def test_homogeneous_gains_scale_with_L_paper_gains_do_not():
    # Homogeneity: the observer with gains for c L on c f is c times the one for L on f.
    c, h = 8.0, 0.002
    for gains, scales in (('homogeneous', True), ('paper', False)):
        o1, o2 = Hosmo(1, L, gains, h, wrap=()), Hosmo(1, c * L, gains, h, wrap=())
        o1.reset([0.5]), o2.reset([c * 0.5])
        dev = 0.0
        for k in range(3000):
            a = o1.step([f(k * h)], [0.0])
            b = o2.step([c * f(k * h)], [0.0])
            dev = max(dev, abs(b.x2_hat[0] - c * a.x2_hat[0]))
        assert (dev < 1e-9) == scales, (gains, dev)
    k1, k2, k3 = hosmo_gains(0.1, 2, 'paper')
    assert k1.shape == (2,) and np.all(k3 == pytest.approx(0.6))


def test_yaw_error_wrapped_estimate_continuous():
    # Yaw turning at 0.5 rad/s through +-pi: the measurement jumps by -2 pi, the estimate must
    # not (continuous x1_hat, rate estimate without a spike).
    h, rate = 0.01, 0.5
    obs = Hosmo(6, 1.0, 'homogeneous', h, wrap=(5,))
    raw = Hosmo(6, 1.0, 'homogeneous', h, wrap=())
    yaw0 = 2.5
    peak_wrapped = peak_raw = 0.0
    yaw_hat = []
    for k in range(1500):
        t = k * h
        x1 = np.zeros(6)
        x1[5] = wrap_angle(yaw0 + rate * t)
        o = obs.step(x1, np.zeros(6))
        r = raw.step(x1, np.zeros(6))
        if t > 3.0:
            peak_wrapped = max(peak_wrapped, abs(o.x2_hat[5] - rate))
            peak_raw = max(peak_raw, abs(r.x2_hat[5] - rate))
            assert abs(wrap_angle(o.x1_hat[5] - x1[5])) < 1e-3
        yaw_hat.append(o.x1_hat[5])
    assert peak_wrapped < 0.01
    assert peak_raw > 1.0                                 # unwrapped error: a spike
    assert max(yaw_hat) > np.pi + 1.0                      # x1_hat yaw kept continuous
    assert np.max(np.abs(np.diff(yaw_hat))) < 0.02


def test_input_term_is_J_Minv_tau():
    # Straight vehicle, surge force: only the surge row moves, a = F / (sum m_i + axial added
    # mass). Yawed by 90 deg the same body force accelerates the vehicle along world y. With the
    # printed order M^-1 J tau the world-y force would meet the sway mass (twice as large).
    # CG on the CB (cg_below_cb = 0), so that surge does not couple into pitch.
    data = yaml.safe_load(default_vehicle_file().read_text())
    data['/**']['ros__parameters']['vehicle']['links']['cg_below_cb'] = [0.0] * 9
    spec = load_vehicle(data=data)
    am = build_model(spec)
    q = np.zeros(spec.n_joints)
    F = 10.0
    m_surge = sum(lk.mass + lk.added_mass[0, 0] for lk in spec.links)
    u0 = hosmo_input(am, np.zeros(3), q, np.array([F, 0, 0, 0, 0, 0]))
    assert u0[0] == pytest.approx(F / m_surge, rel=1e-9)
    assert np.all(np.abs(u0[1:]) < 1e-9)
    u90 = hosmo_input(am, np.array([0.0, 0.0, np.pi / 2]), q, np.array([F, 0, 0, 0, 0, 0]))
    assert u90[1] == pytest.approx(F / m_surge, rel=1e-9)
    assert abs(u90[0]) < 1e-9
    # Near the Euler singularity the term stays finite.
    u_s = hosmo_input(am, np.array([0.3, np.pi / 2, 0.1]), q, np.ones(6))
    assert np.all(np.isfinite(u_s))


@pytest.mark.parametrize('joint_model', ['rigid', 'torque', 'base_rows'])
def test_estimator_step_uses_wrench_of_previous_tick_at_previous_state(joint_model):
    # Published x2_hat(k) - x2_hat(k-1) = h (x3_hat + z2 + J M^-1 tau_{k-1}) with J, M at
    # x1_hat(k-1): the wrench computed at tick k-1 drives exactly the step k-1 -> k (Eq. 35).
    spec = load_vehicle()
    am = build_model(spec)
    h = 0.01
    est = HosmoEstimator(am, load_hosmo_params(overrides={'L': [0.1], 'control_period': h,
                                                          'joint_model': joint_model}))
    q = np.radians([45, 0, 45, 0, 45, 0, 45, 0])
    tq = np.full(spec.n_joints, 0.3)
    first = est.step(0.0, None, q, tq, np.zeros(6))
    assert not first.has_estimate                       # no pose yet: the "no data" marker
    rng = np.random.default_rng(3)
    prev = None
    for k in range(1, 30):
        pos = np.array([0.01 * k * h, 0.0, -1.0])
        quat = euler_to_quat([0.0, -0.17, 0.02 * k * h])
        tau_prev = rng.normal(0.0, 5.0, 6)
        w_q_prev = rng.normal(0.0, 0.1, spec.n_joints)     # law B's w_q ('base_rows' only)
        out = est.step(k * h, (k * h - h, pos, quat), q + 1e-3 * k, tq, tau_prev, w_q_prev)
        assert out.has_estimate
        if prev is not None:
            u = hosmo_input(am, prev.x1_hat[3:6], prev.x1_hat[6:], tau_prev, tq,
                            joint_model=joint_model, joint_accel=w_q_prev)
            np.testing.assert_allclose(out.hosmo.x2_hat,
                                       prev.x2_hat + h * (prev.x3_hat + prev.z2 + u), atol=1e-12)
            np.testing.assert_allclose(out.hosmo.x1_hat, prev.x1_hat + h * (prev.x2_hat + prev.z1),
                                       atol=1e-12)
        prev = out.hosmo


def test_params_file_and_bad_keys():
    p = load_hosmo_params()
    assert p.gains == 'paper' and list(p.L) == [0.1] and p.control_period == 0.01
    with pytest.raises(ValueError, match="'Lx'"):
        load_hosmo_params(overrides={'Lx': 1.0})
    with pytest.raises(ValueError, match="'gains'"):
        load_hosmo_params(overrides={'gains': 'levant'})
    with pytest.raises(ValueError, match="'L'"):
        load_hosmo_params(overrides={'L': [0.1, -1.0]})
    with pytest.raises(ParameterError, match="'substeps': expected an integer"):
        load_hosmo_params(overrides={'substeps': 1.5})
    with pytest.raises(ParameterError, match="'L'"):       # 2 values for 6+(n-1) = 14 states
        HosmoEstimator(build_model(load_vehicle()), load_hosmo_params(overrides={'L': [0.1, 0.2]}))


def test_L_is_one_number_or_a_list(tmp_path):
    # A gain file may write `L: 0.01` or `L: [0.01]` (or one value per state): the core and
    # the node get a list either way (params kind 'double_or_array').
    gains = tmp_path / 'gains.yaml'
    for text, want in (('0.01', [0.01]), ('[0.01]', [0.01]), ('2', [2.0]),
                       (str([0.1] * 14), [0.1] * 14)):
        gains.write_text(f'/**/hosmo:\n  ros__parameters:\n    L: {text}\n')
        values = P.load(HOSMO_FILE, '/hosmo', files=[gains], kinds=PARAM_KINDS)
        assert values['L'] == want and all(isinstance(x, float) for x in values['L'])
    assert load_hosmo_params(overrides={'L': 0.02}).L == [0.02]
    for bad in ('fast', 'true', '[0.1, fast]'):
        gains.write_text(f'/**/hosmo:\n  ros__parameters:\n    L: {bad}\n')
        with pytest.raises(ParameterError, match="'L'"):
            P.load(HOSMO_FILE, '/hosmo', files=[gains], kinds=PARAM_KINDS)
    spec = P.node_specs(HOSMO_FILE, '/aiauv/hosmo', PARAM_KINDS)['L']
    assert spec.kind == 'double_array' and spec.scalar_ok       # declared as a ROS double array
    # The scenarios' Table II gain files load (the I-shape law A file has no hosmo section).
    for name in ('c_shape.yaml', 'i_shape_gsta_hosmo.yaml'):
        f = package_config('aiauv_control', 'gains/' + name)
        assert P.load(HOSMO_FILE, '/hosmo', files=[f], kinds=PARAM_KINDS)['L'] == [0.0003]


def test_rigid_joint_model_moves_only_the_base_with_its_own_inertia():
    """joint_model 'rigid': a base wrench accelerates the base as the rigid body M_bb (all
    joints held), e.g. a pure surge force gives F / M_bb[0, 0] along x; the joint rows are
    zero. 'torque' lets the joints yield, so the same yaw moment turns the base faster."""
    spec = load_vehicle()
    am = build_model(spec)
    q = np.deg2rad([-45, 0, -45, 0, -45, 0, -45, 0])
    M = am.mass_matrix_q(q)
    F = np.array([10.0, 0, 0, 0, 0, 0])
    u = hosmo_input(am, np.zeros(3), q, F, None, joint_model='rigid')
    np.testing.assert_allclose(u[0:6], np.linalg.solve(M[:6, :6], F), atol=1e-12)
    assert np.all(u[6:] == 0.0)
    Mz = np.array([0, 0, 0, 0, 0, 5.0])
    yaw_rigid = hosmo_input(am, np.zeros(3), q, Mz, None, joint_model='rigid')[5]
    yaw_free = hosmo_input(am, np.zeros(3), q, Mz, None, joint_model='torque')[5]
    assert yaw_free > 2.0 * yaw_rigid > 0.0
    with pytest.raises(ValueError, match='joint_model'):
        hosmo_input(am, np.zeros(3), q, F, None, joint_model='soft')


def test_base_rows_joint_model_is_the_rigid_base_less_the_joint_reaction():
    """joint_model 'base_rows' (Eq. 34 read literally): the joints accelerate by law B's w_q, so
    the base rows are J_b M_bb^-1 (tau_b - M_bq w_q), the joint rows zero; without w_q it is
    'rigid'. Law B's tau_b = M_bb J_b^-1 w_b + M_bq w_q then gives back w_b exactly."""
    spec = load_vehicle()
    am = build_model(spec)
    q = np.deg2rad([-45, 0, -45, 0, -45, 0, -45, 0])
    eta2 = np.array([0.1, -0.2, 0.4])
    M = am.mass_matrix_q(q)
    rng = np.random.default_rng(5)
    tau_b, w_q = rng.normal(0, 5.0, 6), rng.normal(0, 0.1, spec.n_joints)
    rigid = hosmo_input(am, eta2, q, tau_b, None, joint_model='rigid')
    np.testing.assert_array_equal(hosmo_input(am, eta2, q, tau_b, None, joint_model='base_rows'),
                                  rigid)
    u = hosmo_input(am, eta2, q, tau_b, None, joint_model='base_rows', joint_accel=w_q)
    du = hosmo_input(am, eta2, q, M[:6, 6:] @ w_q, None, joint_model='rigid')
    np.testing.assert_allclose(u, rigid - du, atol=1e-12)
    assert np.all(u[6:] == 0.0) and np.abs(du[:6]).max() > 1e-3
    # the law's wrench for a target w_b: J_b = the base block of J(eta2) (Eq. 13)
    Jb = J_euler(eta2, spec.n_joints)[:6, :6]
    w_b = rng.normal(0, 0.1, 6)
    tau_law = M[:6, :6] @ np.linalg.solve(Jb, w_b) + M[:6, 6:] @ w_q
    u = hosmo_input(am, eta2, q, tau_law, None, joint_model='base_rows', joint_accel=w_q)
    np.testing.assert_allclose(u[:6], w_b, atol=1e-12)
