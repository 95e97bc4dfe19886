"""Law A (Sec. III-A) and law B (Sec. III-B): the properties their derivations must give."""
import numpy as np
import pytest

from aiauv_control.controller import Controller, load_controller_params
from aiauv_control.law_a import GstaLaw, error_quaternion, law_a_errors
from aiauv_control.law_b import JOINT_MODELS, GstaHosmoLaw, desired_x
from aiauv_control.law_io import (
    BaseReference,
    Estimate,
    HosmoState,
    JointMeasurement,
    JointReference,
)
from aiauv_description.model import build_model
from aiauv_description.ros.params import ParameterError
from aiauv_description.rotations import (
    J_k_o,
    euler_to_quat,
    euler_to_rot,
    quat_conj,
    quat_mul,
    quat_to_rot,
    skew,
)
from aiauv_description.vehicle import load_vehicle, package_config
from aiauv_observers.hosmo import JOINT_MODELS as HOSMO_JOINT_MODELS
from aiauv_observers.hosmo import HosmoEstimator, load_hosmo_params

NJ = 8


# ---- a smooth moving vehicle and a smooth moving reference (analytic) -----------------------
def vehicle(t):
    """Base pose, body twist and joints of a vehicle moving on an arbitrary smooth path."""
    p = np.array([0.3 * np.sin(0.4 * t), 0.2 * t, -1.0 + 0.1 * np.cos(0.7 * t)])
    p_dot = np.array([0.12 * np.cos(0.4 * t), 0.2, -0.07 * np.sin(0.7 * t)])
    e = np.array([0.3 * np.sin(0.5 * t), 0.2 * np.cos(0.3 * t), 0.8 * t])
    e_dot = np.array([0.15 * np.cos(0.5 * t), -0.06 * np.sin(0.3 * t), 0.8])
    R = euler_to_rot(e)
    q = 0.3 * np.sin(0.2 * t + np.arange(NJ))
    q_dot = 0.06 * np.cos(0.2 * t + np.arange(NJ))
    return p, euler_to_quat(e), R.T @ p_dot, J_k_o(e) @ e_dot, q, q_dot


def desired(t):
    p = np.array([0.5 * t, -0.1 * t ** 2, -0.8])
    p_dot = np.array([0.5, -0.2 * t, 0.0])
    e = np.array([0.1, -0.2 * np.sin(t), 0.5 * np.cos(0.6 * t)])
    e_dot = np.array([0.0, -0.2 * np.cos(t), -0.3 * np.sin(0.6 * t)])
    R = euler_to_rot(e)
    zeta = np.concatenate([R.T @ p_dot, J_k_o(e) @ e_dot])
    q = 0.1 * np.cos(0.5 * t + np.arange(NJ))
    q_dot = -0.05 * np.sin(0.5 * t + np.arange(NJ))
    return p, euler_to_quat(e), zeta, q, q_dot


def x_tilde(t):
    p, quat, v, w, q, qd = vehicle(t)
    pd, quatd, zeta_d, q_d, q_d_dot = desired(t)
    return law_a_errors(p, quat, v, w, q, qd, pd, quatd, zeta_d, q_d, q_d_dot)


def test_law_a_x2_tilde_is_the_derivative_of_x1_tilde():
    """d x1_tilde / dt = x2_tilde (the reason for Eq. 15), by central differences."""
    h = 1e-5
    for t in (0.3, 1.7, 4.2, 9.0):
        x1p, _, _, _ = x_tilde(t + h)
        x1m, _, _, _ = x_tilde(t - h)
        _, x2, _, _ = x_tilde(t)
        fd = (x1p - x1m) / (2 * h)
        assert np.allclose(fd, x2, atol=1e-7), (t, fd - x2)


def test_printed_eq15_position_part_is_not_the_derivative():
    """The printed R(p_tilde)(v - v_d) differs from d/dt(eta1 - eta1_d) on a moving vehicle."""
    t, h = 1.7, 1e-5
    fd = (x_tilde(t + h)[0][0:3] - x_tilde(t - h)[0][0:3]) / (2 * h)
    p, quat, v, w, q, qd = vehicle(t)
    pd, quatd, zeta_d, _, _ = desired(t)
    pt, _ = error_quaternion(quat, quatd)
    printed = quat_to_rot(pt) @ (v - zeta_d[0:3])
    assert np.linalg.norm(printed - fd) > 0.1


def test_error_quaternion_is_qd_conj_q_and_eq10_is_its_negative():
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        qd = rng.normal(size=4)
        qd /= np.linalg.norm(qd)
        pt, _ = error_quaternion(q, qd)
        assert np.allclose(quat_to_rot(pt), quat_to_rot(qd).T @ quat_to_rot(q), atol=1e-12)
        eps, eta, eps_d, eta_d = q[:3], q[3], qd[:3], qd[3]
        eq10 = eta * eps_d - eta_d * eps + skew(eps_d) @ eps
        ref = quat_mul(quat_conj(qd), q)
        assert np.allclose(eq10, -ref[:3], atol=1e-12)
        # p and -p: same attitude, same error
        assert np.allclose(error_quaternion(-q, qd)[0], pt)


def _est(p, quat, v=np.zeros(3), w=np.zeros(3), t=0.0):
    return Estimate(t, np.asarray(p, float), np.asarray(quat, float), np.asarray(v, float),
                    np.asarray(w, float))


def _ref(p, quat, zeta=np.zeros(6), zeta_dot=np.zeros(6), t=0.0):
    return BaseReference(t, np.asarray(p, float), np.asarray(quat, float), np.asarray(zeta, float),
                         np.asarray(zeta_dot, float))


def _jref(q=np.zeros(NJ), t=0.0):
    return JointReference(t, q, np.zeros(NJ), np.zeros(NJ))


def test_law_a_restores_attitude_and_position_negative_feedback():
    """Yawed and pitched away from the reference, and displaced in world: the wrench pushes back,
    for either sign of the measured quaternion."""
    law = GstaLaw(NJ, 1.0, 0.0006, 24.0, 0.01)
    joints = JointMeasurement(0.0, np.zeros(NJ), np.zeros(NJ))
    yaw0 = 0.7
    for sign in (1.0, -1.0):
        quat = sign * euler_to_quat([0.0, 0.1, yaw0 + 0.2])
        out = law.compute(0.0, _est([0.3, 0.0, -1.0], quat),
                          _ref([0.0, 0.0, -1.0], euler_to_quat([0.0, 0.0, yaw0])), _jref(), joints)
        R = quat_to_rot(quat)
        assert (R @ out.tau_base[0:3])[0] < 0.0         # world force back towards x = 0
        assert out.tau_base[5] < 0.0 and out.tau_base[4] < 0.0
        law.gsta.reset()


def test_law_a_closed_loop_rigid_body_attitude_and_position_converge():
    """Law A with Table II gains stabilises a neutrally buoyant rigid body (M from the model,
    joints locked) from a 17 deg / 0.5 m error: every error shrinks by > 20x in 60 s."""
    am = build_model()
    M = am.mass_matrix_q(np.radians([-45, 0, -45, 0, -45, 0, -45, 0]))[:6, :6]
    law = GstaLaw(NJ, 1.0, 0.0006, 24.0, 0.01)
    p, quat, nu = np.array([0.5, -0.3, -1.0]), euler_to_quat([0.2, -0.2, 0.3]), np.zeros(6)
    pd, quatd = np.array([0.0, 0.0, -1.0]), euler_to_quat([0.0, 0.0, 0.0])
    joints = JointMeasurement(0.0, np.zeros(NJ), np.zeros(NJ))
    dt, sub = 0.01, 2
    D = np.diag([20.0, 40.0, 40.0, 2.0, 20.0, 20.0])     # linear damping [N s/m, N m s]
    e0 = None
    for k in range(6000):
        out = law.compute(k * dt, _est(p, quat, nu[:3], nu[3:]), _ref(pd, quatd), _jref(), joints)
        for _ in range(sub):                              # semi-implicit Euler, rigid body
            h = dt / sub
            Mv = M @ nu
            cor = np.concatenate([np.cross(Mv[:3], nu[3:]), np.cross(Mv[:3], nu[:3]) +
                                  np.cross(Mv[3:], nu[3:])])
            nu = nu + h * np.linalg.solve(M, out.tau_base + cor - D @ nu)
            p = p + h * quat_to_rot(quat) @ nu[:3]
            w = nu[3:]
            quat = quat_mul(quat, np.concatenate([0.5 * h * w, [1.0]]))
            quat /= np.linalg.norm(quat)
        err = np.concatenate([p - pd, error_quaternion(quat, quatd)[0][:3]])
        if e0 is None:
            e0 = err
    n = np.linalg.norm
    assert n(err[:3]) < n(e0[:3]) / 20 and n(err[3:]) < n(e0[3:]) / 20, (err, e0)


# ---- law B ------------------------------------------------------------------------------------
def _ref_at(t, moving, nj):
    """A reference linear in xi (so x1d(t + h) - x1d(t) = h x1d_dot exactly): fixed, or moving."""
    e = np.array([0.05, -0.1, 0.3]) + (np.array([0.02, 0.05, 0.1]) * t if moving else 0.0)
    e_dot = np.array([0.02, 0.05, 0.1]) if moving else np.zeros(3)
    pos = np.array([0.0, 0.0, -1.0]) + (np.array([0.1, 0.05, 0.0]) * t if moving else 0.0)
    p_dot = np.array([0.1, 0.05, 0.0]) if moving else np.zeros(3)
    R = euler_to_rot(e)
    w = J_k_o(e) @ e_dot
    # zeta_d_dot by central differences of the analytic zeta_d
    def zeta(tt):
        ee = np.array([0.05, -0.1, 0.3]) + (np.array([0.02, 0.05, 0.1]) * tt if moving else 0.0)
        return np.concatenate([euler_to_rot(ee).T @ p_dot, J_k_o(ee) @ e_dot])
    zd = (zeta(t + 1e-6) - zeta(t - 1e-6)) / 2e-6
    ref = BaseReference(t, pos, euler_to_quat(e), np.concatenate([R.T @ p_dot, w]), zd)
    qd = 0.1 * np.ones(nj) + (0.05 * t if moving else 0.0)
    jref = JointReference(t, qd, (0.05 if moving else 0.0) * np.ones(nj), np.zeros(nj))
    return ref, jref


def _eq35_error(am, law_model, observer_model, h, moving, seed=11):
    """max |sigma_hat_{k+1} - sigma_hat_k - h u_gsta| on the base rows, the step k -> k+1 taken
    by the HOSMO core of the pipeline (HosmoEstimator.step: Hosmo.observe / Hosmo.advance with
    its own input term), the wrench from law B at tick k."""
    nj = am.spec.n_joints
    nv = 6 + nj
    rng = np.random.default_rng(seed)
    est = HosmoEstimator(am, load_hosmo_params(overrides={
        'L': [0.1], 'control_period': h, 'joint_model': observer_model}))
    x1 = np.concatenate([[0.2, -0.1, -1.0], [0.1, -0.2, 0.4], rng.uniform(-0.6, 0.6, nj)])
    est.obs.reset(x1, rng.normal(0, 0.05, nv), rng.normal(0, 0.02, nv))
    # tick k: a measurement off the estimate, so that z1, z2 of Eq. (28) are not zero
    meas = x1 + rng.normal(0, 0.01, nv)
    tau_q = rng.normal(0, 2.0, nj)
    o = est.step(0.0, (0.0, meas[0:3], euler_to_quat(meas[3:6])), meas[6:], tau_q, None).hosmo
    assert np.abs(o.z1).min() > 0.0 and np.abs(o.z2).min() > 0.0
    law = GstaHosmoLaw(am, 1.0, 0.0006, 24.0, h, joint_model=law_model)
    ref0, jref0 = _ref_at(0.0, moving, nj)
    out = law.compute(0.0, HosmoState(0.0, o.x1_hat, o.x2_hat, o.x3_hat, o.z1, o.z2), ref0,
                      jref0, JointMeasurement(0.0, meas[6:], None, tau_q))
    # tick k+1: the estimator completes k -> k+1 with the wrench (and w_q) of tick k
    meas1 = meas + 0.001
    o1 = est.step(h, (h, meas1[0:3], euler_to_quat(meas1[3:6])), meas1[6:], tau_q,
                  out.tau_base, out.w[6:]).hosmo
    ref1, jref1 = _ref_at(h, moving, nj)
    x1d, x2d, _, _ = desired_x(ref1, jref1)
    d_sigma = law.sigma_hat(HosmoState(h, o1.x1_hat, o1.x2_hat, o1.x3_hat, o1.z1, o1.z2),
                            x1d, x2d) - out.sigma
    return float(np.abs(d_sigma[:6] - h * out.u_gsta[:6]).max())


JOINT_MODELS_B = ('rigid', 'torque', 'base_rows')


@pytest.mark.parametrize('joint_model', JOINT_MODELS_B)
@pytest.mark.parametrize('vehicle_file', ['eelume.yaml', 'small_5link.yaml'])
def test_law_b_eq35_base_rows_through_observer_step(vehicle_file, joint_model):
    """Eq. (35) on the base rows: law B's wrench of tick k, applied by the HOSMO's own step
    k -> k+1 (its own input term, the same joint model), gives sigma_hat_{k+1} - sigma_hat_k =
    h u_gsta to 1e-10, for a constant reference and one moving linearly in xi. With the
    observer on another joint model it does not (the models differ by M_bq-coupling terms)."""
    assert tuple(JOINT_MODELS) == tuple(HOSMO_JOINT_MODELS) == JOINT_MODELS_B
    am = build_model(load_vehicle(package_config('aiauv_description', vehicle_file)))
    errs = [_eq35_error(am, joint_model, joint_model, h, moving)
            for moving in (False, True) for h in (0.01, 0.005)]
    assert max(errs) < 1e-10, errs
    other = JOINT_MODELS_B[(JOINT_MODELS_B.index(joint_model) + 1) % 3]
    assert _eq35_error(am, joint_model, other, 0.01, False) > 1e-6


def test_law_b_near_pitch_90_deg_is_finite_and_flagged():
    am = build_model()
    law = GstaHosmoLaw(am, 1.0, 0.0006, 24.0, 0.01)
    nv = 14
    x1 = np.zeros(nv)
    x1[4], x1[2] = np.pi / 2, -1.0
    hs = HosmoState(0.0, x1, np.ones(nv) * 0.1, np.zeros(nv), np.zeros(nv), np.zeros(nv))
    ref = BaseReference(0.0, np.array([0, 0, -1.0]), euler_to_quat([0.0, np.pi / 2 - 1e-6, 0.0]),
                        np.array([0.1, 0, 0, 0.05, 0.1, 0.02]), np.ones(6) * 0.01)
    out = law.compute(0.0, hs, ref, _jref(), JointMeasurement(0.0, np.zeros(NJ), None, None))
    assert 'euler_singular' in out.flags
    for a in (out.tau_base, out.sigma, out.u_gsta, out.z):
        assert np.all(np.isfinite(a))
    assert np.abs(out.tau_base).max() < 1e6


# ---- the controller core: hold, stale, timeout, anti-windup, never NaN -------------------------
def _inputs(t, law='gsta'):
    est = _est([0.1, 0.0, -1.0], euler_to_quat([0, 0, 0.1]), t=t)
    ref = _ref([0.0, 0.0, -1.0], euler_to_quat([0, 0, 0]), t=t)
    return est, ref, _jref(t=t), JointMeasurement(t, np.zeros(NJ), np.zeros(NJ), np.zeros(NJ))


def test_controller_holds_then_times_out_then_recovers():
    c = Controller(load_controller_params(overrides={'input_timeout': 0.05}))
    est, ref, jref, js = _inputs(0.0)
    first = c.step(0.0, est, ref, jref, js)
    assert first.status == 'ok' and np.any(first.output.tau_base != 0)
    z_before = c.law.gsta.z.copy()
    est_nan = Estimate(0.01, np.array([np.nan, 0, 0]), est.quat_xyzw, est.v_body, est.w_body)
    held = c.step(0.01, est_nan, *_inputs(0.01)[1:])
    assert held.status == 'held' and np.array_equal(held.output.tau_base, first.output.tau_base)
    assert np.array_equal(c.law.gsta.z, z_before)            # integrator not advanced
    recent = c.step(0.02, _inputs(0.0)[0], *_inputs(0.02)[1:])  # 20 ms old < max_input_age
    assert recent.status == 'ok'
    very_old = c.step(0.2, _inputs(0.0)[0], *_inputs(0.2)[1:])
    assert very_old.status == 'timeout' and very_old.timeout_started
    assert np.all(very_old.output.tau_base == 0.0) and 'stale' in very_old.problems[0]
    again = c.step(0.21, None, *_inputs(0.21)[1:])
    assert again.status == 'timeout' and not again.timeout_started
    back = c.step(0.22, *_inputs(0.22))
    assert back.status == 'ok'


def test_controller_wrong_length_and_missing_velocity_rejected():
    c = Controller(load_controller_params())
    est, ref, jref, js = _inputs(0.0)
    bad_j = JointMeasurement(0.0, np.zeros(NJ - 1), np.zeros(NJ - 1))
    r = c.step(0.0, est, ref, jref, bad_j)
    assert r.status == 'no_data' and np.all(r.output.tau_base == 0)
    assert any('joint_states' in p for p in r.problems)


def test_controller_antiwindup_freezes_saturated_rows():
    c = Controller(load_controller_params())
    args = _inputs(0.0)
    c.step(0.0, *args)
    z1 = c.law.gsta.z.copy()
    # the allocation could not deliver the (positive-x world) restoring force: shortfall in x
    out = c.step(0.01, *_inputs(0.01), alloc_error=np.array([-5.0, 0, 0, 0, 0, 0]))
    assert 'antiwindup' in out.output.flags
    assert c.law.gsta.z[0] == z1[0] and c.law.gsta.z[5] != z1[5]


def test_controller_law_b_runs_on_small_vehicle():
    spec = load_vehicle(package_config('aiauv_description', 'small_5link.yaml'))
    p = load_controller_params(overrides={'law': 'gsta_hosmo'})
    c = Controller(p, spec)
    nv, nj = spec.nv, spec.n_joints
    x1 = np.zeros(nv)
    x1[2] = -1.0
    hs = HosmoState(0.0, x1, np.zeros(nv), np.zeros(nv), np.zeros(nv), np.zeros(nv))
    ref = _ref([0.1, 0.0, -1.0], euler_to_quat([0, 0, 0]))
    r = c.step(0.0, None, ref, JointReference(0.0, np.zeros(nj), np.zeros(nj), np.zeros(nj)),
               JointMeasurement(0.0, np.zeros(nj), None, None), hs)
    assert r.status == 'ok' and r.output.sigma.shape == (nv,)
    assert r.output.tau_base[0] > 0.0       # pushes towards the reference at +x


def test_bad_parameter_names_the_key():
    with pytest.raises(ParameterError, match="parameter 'k1'"):
        load_controller_params(overrides={'k1': ['a']})
    with pytest.raises(ParameterError, match="unknown parameter 'gainz'"):
        load_controller_params(overrides={'gainz': 1.0})
    with pytest.raises(ParameterError, match="parameter 'law'"):
        load_controller_params(overrides={'law': 'pid'})
    with pytest.raises(ParameterError, match="parameter 'k2'.* >= 0"):
        load_controller_params(overrides={'k2': [-1.0]})
    with pytest.raises(ParameterError, match="parameter 'input_timeout'"):
        load_controller_params(overrides={'input_timeout': '.inf'})
    with pytest.raises(ParameterError, match="parameter 'joint_model'"):
        load_controller_params(overrides={'joint_model': 'stiff'})


def test_gains_are_one_value_or_one_per_state():
    """k1, k2, beta: one number (or a one-element list) for all states, or 6+(n-1)."""
    assert load_controller_params(overrides={'k1': 2.0}).law_params['k1'] == [2.0]
    spec = load_vehicle()
    per_state = load_controller_params(overrides={'beta': [3.0] * spec.nv})
    assert np.array_equal(Controller(per_state, spec).law.gsta.beta, np.full(spec.nv, 3.0))
    with pytest.raises(ParameterError, match=f"parameter 'beta'.*must be 1 or {spec.nv}"):
        Controller(load_controller_params(overrides={'beta': [3.0] * 6}), spec)
