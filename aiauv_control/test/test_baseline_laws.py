"""The baseline laws (``pd``, ``sta``, ``adaptive_sta``, ``ismc``): the property that defines
each, on a plant where it is exact, and a short C-shape run of each on the real plant."""
from __future__ import annotations

import math

import numpy as np
import pytest

from aiauv_control.base_model import BaseInverseDynamics
from aiauv_control.controller import load_controller_params
from aiauv_control.gsta import Gsta
from aiauv_control.law_io import (
    BaseReference,
    Estimate,
    JointMeasurement,
    JointReference,
    LawInputs,
)
from aiauv_control.law_ismc import IsmcLaw
from aiauv_control.law_pd import PdLaw
from aiauv_control.law_sta import AdaptiveSta, AdaptiveStaLaw, StaLaw
from aiauv_control.laws import accepts, law_class, law_names
from aiauv_control.scenario import case
from aiauv_control.tools.run.closed_loop import ClosedLoop
from aiauv_description.model import build_model
from aiauv_description.rotations import quat_mul, quat_to_rot
from aiauv_description.vehicle import load_vehicle

BASELINES = ('pd', 'sta', 'adaptive_sta', 'ismc')
C_SHAPE_Q = np.radians([-45.0, 0.0, -45.0, 0.0, -45.0, 0.0, -45.0, 0.0])


def _quat_about(axis, angle: float) -> np.ndarray:
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    return np.concatenate([a * math.sin(angle / 2.0), [math.cos(angle / 2.0)]])


def _model_plant(law, spec, T: float, dt: float, p0, quat0, disturbance=None):
    """The base on the controller's own model (plant = model), joints held at the C-shape:
    ``M_bb nu_dot = tau + d - [C zeta + D zeta + g]_b``, semi-implicit Euler at ``dt``, the
    law ticking at ``dt`` (zero-order hold). The reference: rest at the origin, level.

    Returns t, position errors (N, 3), attitude error angles (N,), the law's outputs."""
    dyn = BaseInverseDynamics(build_model(spec))
    nj = spec.n_joints
    M_inv = np.linalg.inv(dyn.mass_base(dyn.configuration(p0, quat0, C_SHAPE_Q)))
    p, quat = np.array(p0, float), np.array(quat0, float)
    v, w = np.zeros(3), np.zeros(3)
    ref = BaseReference(0.0, np.array([0.0, 0.0, -5.0]), np.array([0.0, 0.0, 0.0, 1.0]),
                        np.zeros(6), np.zeros(6))
    jref = JointReference(0.0, C_SHAPE_Q, np.zeros(nj), np.zeros(nj))
    ts, ep, ea, outs = [], [], [], []
    for k in range(int(round(T / dt)) + 1):
        t = k * dt
        est = Estimate(t, p.copy(), quat.copy(), v.copy(), w.copy())
        out = law.step(t, LawInputs(est, None, ref, jref, JointMeasurement(t, C_SHAPE_Q,
                                                                            np.zeros(nj))))
        ts.append(t)
        ep.append(p - ref.position)
        ea.append(2.0 * math.acos(min(1.0, abs(quat[3]))))
        outs.append(out)
        tau = out.tau_base + (disturbance(t) if disturbance is not None else 0.0)
        q_pin = dyn.configuration(p, quat, C_SHAPE_Q)
        h = dyn.bias(q_pin, np.concatenate([v, w, np.zeros(nj)]))
        nu_dot = M_inv @ (tau - h)
        v, w = v + dt * nu_dot[0:3], w + dt * nu_dot[3:6]
        p = p + dt * (quat_to_rot(quat) @ v)
        th = np.linalg.norm(w) * dt
        dq = (_quat_about(w, th) if th > 0.0 else np.array([0.0, 0.0, 0.0, 1.0]))
        quat = quat_mul(quat, dq)
        quat = quat / np.linalg.norm(quat)
    return np.array(ts), np.array(ep), np.array(ea), outs


def _law_params(law: str, **overrides):
    return load_controller_params(overrides={'law': law, **overrides}).law_params


# ---------------------------------------------------------------------------------------------
# registry
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize('name', BASELINES)
def test_registered_with_law_a_estimators(name):
    """Each baseline is a registry entry with its own parameter file and the estimators law A
    accepts; only the GSTA-structured ``sta`` publishes sliding_surface."""
    assert name in law_names()
    cls = law_class(name)
    for est in ('ground_truth', 'ekf', 'hosmo', 'hosmo_quaternion'):
        assert accepts(name, est) == accepts('gsta', est)
    assert cls.diagnostics_topic == ('sliding_surface' if name == 'sta' else 'law_state')
    p = load_controller_params(overrides={'law': name})
    p.validate(load_vehicle().nv)


# ---------------------------------------------------------------------------------------------
# pd: exponential stability of the nominal closed loop at the designed rate
# ---------------------------------------------------------------------------------------------
def test_pd_nominal_loop_decays_at_the_designed_rate():
    """Plant = the controller's model (Eelume, C-shape joints, gravity, buoyancy, drag, added
    mass): from a 0.2 m / 0.3 m / -0.1 m and 12 deg offset at rest, every error stays under the
    critically damped envelope ``|e0| (1 + omega_n t) exp(-omega_n t)`` of the designed
    ``omega_n = sqrt(kp)`` (zeta = kd / (2 sqrt(kp)) = 1), up to the time discretisation; the
    attitude (quaternion PD, linear only near zero) with 10 % of rate to spare."""
    spec = load_vehicle()
    dt = 0.002
    # the design under test (not the shipped, tuned gains): omega_n 1 and 2 rad/s, zeta = 1
    law = PdLaw(_law_params('pd', ki=[0.0], kp=[1.0, 1.0, 1.0, 4.0, 4.0, 4.0],
                            kd=[2.0, 2.0, 2.0, 4.0, 4.0, 4.0]), spec, dt)
    w_p, w_a = math.sqrt(law.kp[0]), math.sqrt(law.kp[3])
    assert law.kd[0] == pytest.approx(2.0 * w_p) and law.kd[3] == pytest.approx(2.0 * w_a)
    e0 = np.array([0.2, 0.3, -0.1])
    ang0 = math.radians(12.0)
    t, ep, ea, _ = _model_plant(law, spec, 6.0, dt, np.array([0.0, 0.0, -5.0]) + e0,
                                _quat_about([1.0, -2.0, 0.5], ang0))
    env_p = np.linalg.norm(e0) * (1.0 + w_p * t) * np.exp(-w_p * t)
    assert np.all(np.linalg.norm(ep, axis=1) <= 1.01 * env_p + 1e-4)
    wa = 0.9 * w_a
    env_a = ang0 * (1.0 + wa * t) * np.exp(-wa * t)
    assert np.all(ea <= env_a + 1e-4)
    # and it is the rate, not a looser bound: at 3 time constants the error is near the envelope
    k = np.searchsorted(t, 3.0 / w_p)
    assert np.linalg.norm(ep[k]) > 0.5 * env_p[k]


# ---------------------------------------------------------------------------------------------
# sta: finite-time convergence under Levant's condition
# ---------------------------------------------------------------------------------------------
def _sta_run(k1: float, alpha: float, T: float = 12.0, dt: float = 1e-4):
    """sigma_dot = u + rho(t), rho = 1 + 2 sin(2 t) (|rho_dot| <= C = 4), with StaLaw's GSTA
    (beta = 0): x1 = sigma, x2 = z + rho, the perturbed double integrator
    x1_dot = -k1 [x1]^(1/2) + x2, x2_dot = -alpha sgn(x1) + rho_dot."""
    g = Gsta(k1, 2.0 * alpha, 0.0, dt, n=1)          # k2 = 2 alpha: z_dot = -alpha sgn(sigma)
    sigma = np.array([1.0])
    ts, s, sd = [], [], []
    for k in range(int(round(T / dt))):
        t = k * dt
        u = g.step(sigma)
        rho = 1.0 + 2.0 * math.sin(2.0 * t)
        ts.append(t)
        s.append(sigma[0])
        sd.append(u[0] + rho)                       # sigma_dot
        sigma = sigma + dt * (u + rho)
    return np.array(ts), np.abs(s), np.abs(sd)


def test_sta_converges_in_finite_time_under_levants_condition():
    """Levant (1993): with |rho_dot| <= C, alpha > C and k1^2 >= 4 C (alpha + C) / (alpha - C)
    (unit control gain) sigma and sigma_dot reach 0 in finite time. C = 4, alpha = 6, k1 = 10
    (k1^2 = 100 >= 80): from sigma = 1 both are inside the discrete STA's accuracy
    (O(dt^2), O(dt)) by t = 2 s and stay there; alpha = 2 < C violates it and sigma leaves
    that neighbourhood again and again."""
    C, alpha, k1 = 4.0, 6.0, 10.0
    assert alpha > C and k1 ** 2 >= 4.0 * C * (alpha + C) / (alpha - C)
    t, s, sd = _sta_run(k1, alpha)
    late = t >= 2.0
    assert s[late].max() < 1e-4 and sd[late].max() < 5e-3
    t_reach = t[np.nonzero(s > 1e-4)[0].max() + 1]
    assert 0.1 < t_reach < 2.0                               # finite, and not instantaneous
    _, s_bad, _ = _sta_run(k1, 2.0)
    assert s_bad[late].max() > 1e-2


def test_sta_law_is_law_a_with_linear_terms_off():
    """``sta`` is the GSTA of law A with beta = 0 and its own k1, k2."""
    law = StaLaw.from_params(_law_params('sta'), load_vehicle(), 0.01)
    assert np.all(law.gsta.beta == 0.0) and np.all(law.gsta.k1 > 0.0)


# ---------------------------------------------------------------------------------------------
# adaptive_sta: bounded gains that stop growing once sliding, grow with the perturbation
# ---------------------------------------------------------------------------------------------
def test_adaptive_sta_gains_bounded_stop_once_sliding_grow_with_perturbation():
    """Scalar plant sigma_dot = u + rho(t), rho = A sin(t) (+1), A = 1 then A = 4 from t = 30 s,
    the gains of Shtessel, Taleb & Plestan (2012) from alpha0 = 1: alpha rises until the real
    sliding mode |sigma| <= mu is reached, then stops growing (at most eta-floor moves) while
    it holds; it grows again after the perturbation grows, and stays bounded; beta = 2 eps
    alpha + lambda + 4 eps^2 throughout. (Inside the sliding mode alpha falls to alpha_m and
    dithers there by eta steps: the gains are not overestimated.)"""
    dt = 1e-3
    mu = 0.01
    a = AdaptiveSta(alpha0=1.0, alpha_min=0.5, omega1=4.0, gamma1=2.0, mu=mu, epsilon=0.5,
                    lam=0.5, eta=0.1, dt=dt, n=1)
    sigma = np.array([0.5])
    ts, s, al, be = [], [], [], []
    for k in range(int(round(60.0 / dt))):
        t = k * dt
        al.append(a.alpha[0])
        be.append(a.beta_sta(a.alpha)[0])
        u = a.step(sigma)
        amp = 1.0 if t < 30.0 else 4.0
        rho = 1.0 + amp * math.sin(t)
        ts.append(t)
        s.append(abs(sigma[0]))
        sigma = sigma + dt * (u + rho)
    t, s, al, be = map(np.array, (ts, s, al, be))
    assert np.allclose(be, 2 * 0.5 * al + 0.5 + 4 * 0.25)
    assert np.all(np.isfinite(al)) and al.max() < 20.0                     # bounded
    first = t < 30.0
    t_slide = t[first][np.nonzero(s[first] > mu)[0].max() + 1]             # last exit before 30 s
    assert t_slide < 20.0
    hold = first & (t >= t_slide + 1.0)
    assert s[hold].max() <= mu                                             # sliding holds ...
    floor = 0.5 + 0.1 * dt                     # alpha_m and one eta step above it
    assert al[hold].max() <= max(al[hold][0], floor) + 1e-9                # ... alpha not grown
    after = (t >= 30.0) & (t < 45.0)
    assert al[after].max() > al[t < 30.0][-1] + 0.5                        # grows with rho
    assert s[t >= 50.0].max() < 10 * mu                                    # and slides again


def test_adaptive_sta_law_publishes_its_gains():
    """The law's diagnostics (control/law_state) carry alpha and beta per state; save/restore
    covers alpha."""
    spec = load_vehicle()
    law = AdaptiveStaLaw.from_params(_law_params('adaptive_sta'), spec, 0.01)
    nj = spec.n_joints
    est = Estimate(0.0, np.array([0.1, 0.0, -0.6]), np.array([0.0, 0.0, 0.0, 1.0]), np.zeros(3),
                   np.zeros(3))
    ref = BaseReference(0.0, np.array([0.0, 0.0, -0.6]), np.array([0.0, 0.0, 0.0, 1.0]),
                        np.zeros(6), np.zeros(6))
    jr = JointReference(0.0, C_SHAPE_Q, np.zeros(nj), np.zeros(nj))
    inputs = LawInputs(est, None, ref, jr, JointMeasurement(0.0, C_SHAPE_Q, np.zeros(nj)))
    saved = law.save()
    out = law.step(0.0, inputs)
    names, values, _, _ = law.diagnostics_message(out, [])
    assert f'alpha_{spec.nv - 1}' in names and 'beta_0' in names
    a0 = float(np.asarray(_law_params('adaptive_sta')['alpha0'], float).ravel()[0])
    assert values[names.index('alpha_0')] == a0
    assert law.gsta.alpha[0] > a0                           # |sigma| = 0.1 > mu: alpha grew
    law.restore(saved)
    assert np.all(law.gsta.alpha == a0)


# ---------------------------------------------------------------------------------------------
# ismc: no reaching phase, a bounded matched disturbance rejected
# ---------------------------------------------------------------------------------------------
def test_ismc_has_no_reaching_phase_and_rejects_a_matched_disturbance():
    """Plant = the controller's model plus a matched disturbance wrench d(t) with |d_i| < rho_i.
    The integral term makes s(t0) = 0 exactly (after a reset too), and s never leaves the
    boundary layer |s| < lambda (its equilibrium is lambda atanh(d/rho), 0.7 lambda here):
    there is no reaching phase; the pose
    converges with the disturbance on (to the millimetre its variation leaves). Without the
    sliding term (rho = 0) the same disturbance leaves an error over ten times larger."""
    spec = load_vehicle()
    dt = 0.01                                                  # the controller period
    d0 = np.array([6.0, -4.0, 5.0, 2.0, -2.0, 1.5])            # [N, N m], under rho (10, 5)

    def dist(t):
        return d0 * (0.8 + 0.2 * math.sin(0.5 * t))

    p0 = np.array([0.2, -0.1, -4.9])
    q0 = _quat_about([0.0, 0.3, 1.0], math.radians(8.0))
    # the design under test (not the shipped, tuned gains): rho above the disturbance
    design = dict(kinematic_gain=[0.5, 0.5, 0.5, 1.0, 1.0, 1.0], kp=[2.0, 2.0, 2.0, 4.0, 4.0, 4.0],
                  rho=[10.0, 10.0, 10.0, 5.0, 5.0, 5.0], boundary_thickness=0.05)
    law = IsmcLaw(_law_params('ismc', **design), spec, dt)
    t, ep, ea, outs = _model_plant(law, spec, 20.0, dt, p0, q0, dist)
    s = np.array([o.diagnostics['s'] for o in outs])
    assert np.all(s[0] == 0.0)
    assert np.abs(s).max() < law.phi                 # never outside the boundary layer
    late = t >= 15.0
    err_ismc = np.linalg.norm(ep[late], axis=1).max()
    assert err_ismc < 5e-3 and ea[late].max() < 2e-3           # ~3 mm, ~0.04 deg
    law.reset()
    est = Estimate(0.0, p0, q0, np.array([0.1, 0.0, 0.0]), np.zeros(3))
    ref = BaseReference(0.0, np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0]), np.zeros(6),
                        np.zeros(6))
    nj = spec.n_joints
    out = law.step(0.0, LawInputs(est, None, ref, JointReference(0.0, C_SHAPE_Q, np.zeros(nj),
                                                                  np.zeros(nj)),
                                  JointMeasurement(0.0, C_SHAPE_Q, np.zeros(nj))))
    assert np.all(out.diagnostics['s'] == 0.0)
    plain = IsmcLaw(_law_params('ismc', **{**design, 'rho': [0.0]}), spec, dt)
    _, ep0, _, _ = _model_plant(plain, spec, 20.0, dt, p0, q0, dist)
    assert np.linalg.norm(ep0[late], axis=1).max() > 10.0 * err_ismc   # ~0.1 m


# ---------------------------------------------------------------------------------------------
# each law on the real plant: the nominal C-shape (its first move, compressed) tracks
# ---------------------------------------------------------------------------------------------
#: The C-shape case's first reference change at t = 5 s instead of 100 s (a run <= 60 s).
REFERENCE = {'initial': {'x': 0.0, 'y': 0.0, 'z': -0.6, 'roll_deg': 0.0, 'pitch_deg': 0.0,
                         'yaw_deg': 0.0},
             'changes': [{'t': 5.0, 'x': 1.0, 'y': -0.5, 'yaw_deg': -30.0}],
             'joint_angles_deg': [-45.0, 0.0, -45.0, 0.0, -45.0, 0.0, -45.0, 0.0]}


@pytest.mark.parametrize('name', BASELINES)
def test_c_shape_tracks(name):
    """40 s of the C-shape case (ground truth, Sec. V conditions) with the move of its first
    reference change: base error under 1 cm and 0.6 deg after the first 10 s, every thruster
    under the 50 N limit."""
    sc = case('c_shape', name, 'ground_truth', {'duration': 40.0, 'reference': REFERENCE})
    res = ClosedLoop(sc).run()
    ok = ~np.isnan(res.position_d[:, 0]) & (res.t >= 10.0)
    err = np.linalg.norm(res.position[ok] - res.position_d[ok], axis=1)
    ang = 2.0 * np.arccos(np.clip(np.abs(np.sum(res.quat[ok] * res.quat_d[ok], axis=1)), 0, 1))
    assert res.position_d[-1, 0] > 0.9                       # the reference did move (1 m)
    assert err.max() < 0.01 and ang.max() < 0.01
    assert np.abs(res.thrust).max() < 50.0 and np.abs(res.command).max() < 50.0
