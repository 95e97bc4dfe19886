"""The joint modules' readings (plant parameter ``joint_model``): the position model's physics.

``position``: the joints follow ``qddot = omega^2 (q_d - q) + 2 zeta omega (qdot_d - qdot)``
and the base reacts through Eq. (1). Checked here: the compiled hybrid ABA against the
reference's block solve of ``M``; the step response is the reference model's whatever the
load; the free-floating vehicle keeps its momentum while the joints move; the reported joint
torque drives the torque-level plant along the same motion; the torque P reading
(``joint_kd: 0``) still runs. No ROS.
"""
import math

import numpy as np
import pytest

from aiauv_description.ros.params import ParameterError
from aiauv_description.vehicle import load_vehicle, package_config
from aiauv_sim.plant import Plant, load_plant_params

VEHICLES = ['eelume.yaml', 'small_5link.yaml']
POS = {'joint_model': 'position'}
# hydrodynamics, hydrostatics and emergence off: a free-floating multibody in a vacuum (or, with
# added mass on, in an ideal fluid)
NO_HYDRO = {'enable_drag': False, 'enable_hydrostatics': False, 'enable_emergence': False}


def _plant(vehicle='eelume.yaml', **over):
    spec = load_vehicle(package_config('aiauv_description', vehicle))
    return Plant(spec, load_plant_params(overrides=over))


def _random_state(pl, rng, depth=-3.0, spread=0.3):
    quat = rng.normal(size=4)
    q = pl.am.neutral(rng.uniform(-1.5, 1.5, pl.nj),
                      position=rng.normal(size=3) * spread + [0.0, 0.0, depth],
                      quat=quat / np.linalg.norm(quat))
    return q, rng.normal(size=pl.nv)


@pytest.mark.parametrize('vehicle', VEHICLES)
@pytest.mark.parametrize('over', [{}, {'current_world': [0.3, -0.2, 0.1], 'added_mass_scale': 1.3,
                                       'drag_scale': 0.6}])
def test_compiled_hybrid_aba_matches_reference_block_solve(vehicle, over):
    """The compiled hybrid ABA = the reference's block solve of M, 1e-10.

    ``zeta_dot`` against ``[M_bb^-1 (-h_b - M_bq qddot); qddot]`` and the compiled joint
    torque (the hybrid ABA's last loop) against ``M_qb nu_b_dot + M_qq qddot + h_q``.

    Random shapes, attitudes, velocities, thrusts and references, deep and at the surface
    (emergence), with and without a current and a perturbed "true" plant.
    """
    pl = _plant(vehicle, **POS, **over)
    ref = pl.reference
    assert pl.compiled is not None
    rng = np.random.default_rng(11)
    for trial in range(10):
        q, v = _random_state(pl, rng, depth=-3.0 if trial < 5 else 0.0, spread=0.2)
        f = rng.uniform(-50, 50, pl.m)
        qd, qdd = rng.uniform(-1, 1, pl.nj), rng.normal(size=pl.nj)
        a_ref, tau_ref = ref.prescribed_motion(q, v, f, ref.joint_acceleration(q, v, qd, qdd))
        a_c = pl.compiled.acceleration(q, v, f, qd, qdd)
        assert np.abs(a_c - a_ref).max() <= 1e-10 * max(1.0, np.abs(a_ref).max())
        tau_c = pl.compiled.joint_effort(q, v, f, qd, qdd)
        assert np.abs(tau_c - tau_ref).max() <= 1e-10 * max(1.0, np.abs(tau_ref).max())
        # the joints' part is the reference model itself, the base's is not zero
        w, z = pl.params.joint_bandwidth, pl.params.joint_damping
        assert np.allclose(a_c[6:], w * w * (qd - q[7:]) + 2 * z * w * (qdd - v[6:]),
                           rtol=0, atol=1e-12)
        assert np.abs(a_c[0:6]).max() > 1e-3


@pytest.mark.parametrize('vehicle', VEHICLES)
def test_compiled_position_plant_matches_reference_plant(vehicle):
    """300 steps (0.6 s) near the surface with thrusters and a moving reference: 1e-10 apart."""
    a, b = _plant(vehicle, **POS), _plant(vehicle, compiled=False, **POS)
    assert a.compiled is not None and b.compiled is None
    rng = np.random.default_rng(12)
    q0 = np.tile([0.6, 0.2], a.nj // 2)
    for pl in (a, b):
        pl.reset([0.0, 0.0, -0.2], [0.0, 0.0, 0.0, 1.0], q0, v=np.full(a.nv, 0.2))
    cmds = rng.uniform(-60, 60, (60, a.m))
    refs = q0 + rng.uniform(-0.3, 0.3, (60, a.nj))
    rates = rng.uniform(-0.5, 0.5, (60, a.nj))
    for k in range(60):
        for pl in (a, b):
            pl.advance(cmds[k], refs[k], rates[k], 0.01)
    assert a.state().t == b.state().t and abs(a.state().t - 0.6) < 1e-12
    assert np.abs(a.q_pin - b.q_pin).max() < 1e-10
    assert np.abs(a.v - b.v).max() < 1e-10
    ta, tb = a.state().tau_joint, b.state().tau_joint     # compiled / reference effort
    assert np.abs(ta - tb).max() < 1e-10 * max(1.0, np.abs(tb).max())
    assert np.any(a.submerged_fractions() < 0.999)     # the surface was in play


def _critically_damped(dq0: float, omega: float, t: np.ndarray) -> np.ndarray:
    """Remaining error of ``x'' + 2 omega x' + omega^2 x = 0``, ``x(0) = dq0``, ``x'(0) = 0``."""
    return dq0 * (1.0 + omega * t) * np.exp(-omega * t)


def test_step_response_is_the_reference_model_whatever_the_load():
    """zeta = 1: no overshoot, settled to 2 % at omega t = 5.83, identical under two loads.

    Case 1: the straight vehicle at rest, thrusters off. Case 2: the C-shape moving at
    0.5 m/s, turning, thrusters at +-40 N, a current; the modules then need very different
    torques, but the joint follows the same curve (RK4 on a linear ODE: 1e-9 rad).
    """
    omega = 5.0
    over = dict(POS, joint_bandwidth=omega, joint_damping=1.0)
    step = 0.4
    t = np.arange(1, 301) * 0.01
    runs, taus = [], []
    for case in (1, 2):
        pl = _plant(**over, current_world=[0.2, 0.0, 0.0] if case == 2 else [0.0, 0.0, 0.0])
        q0 = np.zeros(pl.nj) if case == 1 else np.tile([0.0, 0.5], pl.nj // 2)
        v0 = np.zeros(pl.nv)
        if case == 2:
            v0[0], v0[5] = 0.5, 0.2
        pl.reset([0.0, 0.0, -3.0], [0.0, 0.0, 0.0, 1.0], q0, v=v0)
        f = np.zeros(pl.m) if case == 1 else 40.0 * np.cos(np.arange(pl.m))
        qd = q0 + step
        y, tau = [], []
        for _ in t:
            pl.advance(f, qd, None, 0.01)
            s = pl.state()
            y.append(s.q - qd)
            tau.append(s.tau_joint)
        runs.append(np.array(y))
        taus.append(np.array(tau))
    expect = _critically_damped(-step, omega, t)
    for e in runs:
        assert np.abs(e - expect[:, None]).max() < 1e-9
        assert e.max() <= 0.0                          # never past q_d: no overshoot
    assert np.abs(runs[0] - runs[1]).max() < 1e-9
    # settling: the 2 % band is entered at omega t = 5.834 (1.167 s), not before
    t_s = 5.834 / omega
    inside = np.abs(runs[0]).max(axis=1) <= 0.02 * step
    assert not inside[t < t_s - 0.02].any() and inside[t > t_s + 0.02].all()
    # the load differed: the torques the modules delivered are far apart
    assert np.abs(taus[0] - taus[1]).max() > 5.0


def test_rate_limit_caps_the_joint_rate_and_agrees_compiled_and_reference():
    """``joint_rate_limit``: a 1 rad step at 0.3 rad/s ramps at the limit, never above it.

    Unsaturated the cascade is the reference model itself (the first test); saturated the
    joint moves at the limit (within 1e-6 rad/s for most of the ramp), reaches q_d later than
    the unlimited model, and the compiled and reference plants agree to 1e-10.
    """
    lim, step = 0.3, 1.0
    over = dict(POS, joint_bandwidth=5.0, joint_damping=1.0, joint_rate_limit=lim)
    a, b = _plant(**over), _plant(compiled=False, **over)
    for pl in (a, b):
        pl.reset([0.0, 0.0, -3.0], [0.0, 0.0, 0.0, 1.0], np.zeros(a.nj))
    qd = np.full(a.nj, step)
    rates = []
    for k in range(500):
        a.advance(np.zeros(a.m), qd, None, 0.01)
        if k < 50:
            b.advance(np.zeros(b.m), qd, None, 0.01)
            if k == 49:
                assert np.abs(a.q_pin - b.q_pin).max() < 1e-10
                assert np.abs(a.v - b.v).max() < 1e-10
        rates.append(a.state().q_dot)
    rates = np.array(rates)
    assert rates.max() <= lim * (1 + 1e-12)
    t = np.arange(1, 501) * 0.01
    ramp = (t > 1.5) & (t < 2.8)       # the rate loop has converged, the limit still acts
    assert np.abs(rates[ramp] - lim).max() < 1e-6
    assert np.abs(a.state().q - step).max() < 1e-3  # arrived, no overshoot past q_d
    assert a.state().q.max() <= step


def _momentum(pl, q, v) -> np.ndarray:
    """Total [linear; angular] momentum in world [kg m/s, kg m^2/s], about the world origin.

    Sum over links of ``X_i^* (I_RB,i + s_i M_A,i) nu_i`` (the added mass is the fluid's share
    of the momentum in an ideal fluid; zero when switched off), from the Pinocchio kinematics.
    """
    ref = pl.reference
    R, p, nu, _ = ref.link_states(q, v)
    MA = ref.added_mass(np.ones(len(R)))
    h = np.zeros(6)
    for k, jid in enumerate(pl.am.link_joint_ids):
        hk = (ref.model.inertias[jid].matrix() + MA[k]) @ nu[k]
        F = R[k] @ hk[0:3]
        h[0:3] += F
        h[3:6] += R[k] @ hk[3:6] + np.cross(p[k], F)
    return h


def _momentum_drift(added_mass: bool, dt: float):
    """Largest momentum change over 2 s of joint motion (relative), base twist range, plant."""
    pl = _plant(**POS, **NO_HYDRO, enable_added_mass=added_mass, joint_bandwidth=8.0,
                joint_damping=0.7, dt=dt)
    v0 = np.zeros(pl.nv)
    v0[0:6] = [0.3, -0.1, 0.05, 0.1, -0.2, 0.3]
    pl.reset([0.0, 0.0, -3.0], [0.0, 0.0, 0.0, 1.0], np.zeros(pl.nj), v=v0)
    h0 = _momentum(pl, pl.q_pin, pl.v)
    drift, base = 0.0, []
    for k in range(200):
        tk = 0.01 * k
        qd = 0.8 * np.sin(2.0 * tk + np.arange(pl.nj))
        qdd = 1.6 * np.cos(2.0 * tk + np.arange(pl.nj))
        pl.advance(np.zeros(pl.m), qd, qdd, 0.01)
        drift = max(drift, np.abs(_momentum(pl, pl.q_pin, pl.v) - h0).max())
        base.append(pl.v[0:6])
    return drift / np.abs(h0).max(), np.ptp(np.array(base), axis=0).max(), pl


@pytest.mark.parametrize('added_mass', [False, True])
def test_moving_joints_conserve_the_free_floating_momentum(added_mass):
    """Thrusters and hydrodynamics off: joints driven by the position model, the base reacts.

    The total linear and angular momentum stays at its initial value while the base's twist
    changes by order one: the joint torques are internal. What drift there is, is RK4's
    truncation (5e-8 relative over 2 s at the plant's dt = 2 ms, falling 16-fold when dt is
    halved: fourth order), not the model. With added mass on (an ideal fluid, no drag) the
    conserved quantity includes the fluid's momentum ``M_A nu`` (Kirchhoff's equations per
    link).
    """
    drift, base_range, pl = _momentum_drift(added_mass, 0.002)
    assert drift < 5e-8, drift
    assert base_range > 0.2                           # the base reacted to the joints
    assert np.abs(pl.q_pin[7:]).max() > 0.3           # and the joints did move
    drift_half = _momentum_drift(added_mass, 0.001)[0]
    assert 12.0 < drift / drift_half < 20.0, drift / drift_half


@pytest.mark.parametrize('vehicle', VEHICLES)
def test_reported_torque_drives_the_torque_plant_along_the_same_motion(vehicle):
    """tau_q of the position model, fed to the free-joint (torque-level) plant, gives its zeta_dot.

    Reference: ``M^-1 ([0; tau_q] - h)`` = ``[nu_b_dot; qddot]`` (1e-10). Compiled: the
    torque-level library with a unit P servo (``K_p = 1``, ``K_d = 0``, no limit) commanded
    ``q_d = q + tau_q`` applies exactly ``tau_q``; its ABA reproduces the hybrid ABA's
    ``zeta_dot``.
    """
    pos = _plant(vehicle, **POS)
    trq = _plant(vehicle, joint_model='torque_pd', joint_kp=1.0, joint_kd=0.0,
                 joint_torque_limit=1e12)
    rng = np.random.default_rng(13)
    for trial in range(8):
        q, v = _random_state(pos, rng, depth=-3.0 if trial < 4 else 0.0, spread=0.2)
        f = rng.uniform(-50, 50, pos.m)
        qd, qdd = rng.uniform(-1, 1, pos.nj), rng.normal(size=pos.nj)
        ref = pos.reference
        a_pos, tau_q = ref.prescribed_motion(q, v, f, ref.joint_acceleration(q, v, qd, qdd))
        assert np.array_equal(tau_q, ref.joint_torque(q, v, qd, qdd, f))
        a_trq = ref.acceleration(q, v, f, tau_q)
        tol = 1e-10 * max(1.0, np.abs(a_pos).max())
        assert np.abs(a_trq - a_pos).max() <= tol
        a_c = trq.compiled.acceleration(q, v, f, q[7:] + tau_q, np.zeros(pos.nj))
        assert np.abs(a_c - pos.compiled.acceleration(q, v, f, qd, qdd)).max() <= tol


def test_torque_p_reading_joint_kd_zero_runs_and_reports_p_torque():
    """``joint_kd: 0`` (torque P, damped by the water alone): it runs, the joint overshoots more
    than with the PD, its ringing decays (slowly: the drag is small at small amplitude), and
    the reported torque is ``K_p (q_d - q)``."""
    ys = {}
    for kd in (0.0, 50.0):
        pl = _plant(joint_model='torque_pd', joint_kd=kd)
        pl.reset([0.0, 0.0, -3.0], [0.0, 0.0, 0.0, 1.0], np.zeros(pl.nj))
        j = max(k for k, jt in enumerate(pl.spec.joints) if jt.axis == 'z')
        qd = np.zeros(pl.nj)
        qd[j] = 0.05
        y = []
        for _ in range(1000):
            pl.advance(np.zeros(pl.m), qd, None, 0.01)
            y.append(pl.state().q[j])
        ys[kd] = np.array(y)
        s = pl.state()
        assert np.all(np.isfinite(pl.v))
        if kd == 0.0:
            assert np.array_equal(s.tau_joint, pl.params.joint_kp * (qd - s.q))
    assert ys[0.0].max() > ys[50.0].max() + 0.005     # less damping: a larger overshoot
    # the water's drag alone damps it, slowly: the ringing's envelope shrinks (10 s: by half)
    env = np.abs(ys[0.0] - 0.05).reshape(5, 200).max(axis=1)
    assert np.all(np.diff(env) < 0) and env[-1] < 0.6 * env[0], env
    assert abs(ys[50.0][-1] - 0.05) < 2e-3 * 0.05       # the PD has long settled


def test_joint_model_parameters_are_checked_and_key_the_library():
    """A bad model or bandwidth names its key; free joints need torque_pd; one library a model."""
    for bad in ({'joint_model': 'velocity'}, {'joint_bandwidth': 0.0},
                {'joint_damping': -1.0}, {'joint_rate_limit': 0.0},
                {**POS, 'enable_joint_servos': False}):
        with pytest.raises(ParameterError, match=next(iter(k for k in bad if k != 'joint_model'),
                                                      'joint_model')):
            load_plant_params(overrides=bad)
    assert _plant().params.joint_model == 'position'   # the default: the study's choice
    a, b = _plant(joint_model='torque_pd'), _plant(**POS)
    assert a.compiled.lib_path != b.compiled.lib_path
    with pytest.raises(AttributeError):                # a torque library has no effort function
        a.compiled.joint_effort(a.q_pin, a.v, np.zeros(a.m), np.zeros(a.nj), np.zeros(a.nj))
    assert not math.isclose(a.compiled.acceleration(a.q_pin, a.v + 0.1, np.zeros(a.m),
                                                    np.full(a.nj, 0.3), np.zeros(a.nj))[6],
                            b.compiled.acceleration(a.q_pin, a.v + 0.1, np.zeros(a.m),
                                                    np.full(a.nj, 0.3), np.zeros(a.nj))[6])
