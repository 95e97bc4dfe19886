"""Eq. (1) of the plant: Properties 1-3 of M and C, and the compiled ABA against Pinocchio.

No ROS. Both vehicle files (the paper's 9-link Eelume and a 5-link, 3-thruster one).
"""
import numpy as np
import pinocchio as pin
import pytest

from aiauv_description.rotations import skew
from aiauv_description.vehicle import load_vehicle, package_config
from aiauv_sim.hydrodynamics import submerged_fractions
from aiauv_sim.plant import Plant, load_plant_params

VEHICLES = ['eelume.yaml', 'small_5link.yaml']


def _plant(vehicle, **over):
    # the torque-level plant: Eq. (1) with the joint torques given, as Pinocchio's ABA and
    # CRBA take it (the position reading's hybrid ABA: test_plant_joint_model.py)
    over.setdefault('joint_model', 'torque_pd')
    spec = load_vehicle(package_config('aiauv_description', vehicle))
    return Plant(spec, load_plant_params(overrides=over))


@pytest.fixture(scope='module', params=VEHICLES)
def plant(request):
    return _plant(request.param)


def _random_state(pl, rng, depth=-3.0, spread=0.3):
    quat = rng.normal(size=4)
    q = pl.am.neutral(rng.uniform(-1.5, 1.5, pl.nj),
                      position=rng.normal(size=3) * spread + [0.0, 0.0, depth],
                      quat=quat / np.linalg.norm(quat))
    v = rng.normal(size=pl.nv)
    return q, v


def test_compiled_path_is_active(plant):
    assert plant.compiled is not None, 'the C compiler/CasADi path must work on this machine'


def test_mass_matrix_symmetric_positive_definite(plant):
    """Properties 1-2: M(q) = M(q)^T > 0 for random shapes, with added mass."""
    rng = np.random.default_rng(0)
    for _ in range(20):
        q, _ = _random_state(plant, rng)
        M = plant.reference.mass_matrix(q)
        assert np.allclose(M, M.T, atol=1e-12)
        eig = np.linalg.eigvalsh(M)
        assert eig.min() > 1e-3, eig.min()
        # added mass makes it strictly heavier than the rigid body alone (fully submerged)
        Mrb = pin.crba(plant.reference.model, plant.reference.data, q)
        Mrb = np.triu(Mrb) + np.triu(Mrb, 1).T
        assert np.linalg.eigvalsh(M - Mrb).min() > -1e-10


def _coriolis_matrix(pl, q, v):
    """C(zeta, q) with Mdot = C + C^T: sum_i J_i^T (I_i Jdot_i - H(I_i nu_i) J_i).

    H(h) = [[0, S(h_l)], [S(h_l), S(h_a)]] is skew and H(I nu) nu = -nu x* (I nu), so C zeta is
    the Coriolis-centripetal force of the bodies (rigid + added mass), built from Pinocchio's
    Jacobians and their time variation independently of the plant's dynamics code.
    """
    model, data = pl.reference.model, pl.reference.data
    pin.computeJointJacobiansTimeVariation(model, data, q, v)
    pin.forwardKinematics(model, data, q, v)
    C = np.zeros((pl.nv, pl.nv))
    for k, jid in enumerate(pl.am.link_joint_ids):
        J = pin.getJointJacobian(model, data, jid, pin.ReferenceFrame.LOCAL)
        Jd = pin.getJointJacobianTimeVariation(model, data, jid, pin.ReferenceFrame.LOCAL)
        I = model.inertias[jid].matrix() + pl.lh.added_mass[k]
        nu = J @ v
        h = I @ nu
        H = np.zeros((6, 6))
        H[0:3, 3:6] = skew(h[0:3])
        H[3:6, 0:3] = skew(h[0:3])
        H[3:6, 3:6] = skew(h[3:6])
        C += J.T @ (I @ Jd - H @ J)
    return C


@pytest.mark.parametrize('vehicle', VEHICLES)
def test_property3_mdot_equals_c_plus_ct(vehicle):
    """Property 3: Mdot = C + C^T and zeta^T (Mdot - 2C) zeta = 0, Mdot by finite differences.

    The plant's own bias (its compiled dynamics with every force switched off, b = -M a) must
    equal C zeta, and zeta^T Mdot zeta = 2 zeta^T b (the energy balance of free motion).
    """
    pl = _plant(vehicle, enable_drag=False, enable_hydrostatics=False, enable_joint_servos=False)
    rng = np.random.default_rng(1)
    eps = 1e-6
    for _ in range(5):
        q, v = _random_state(pl, rng)
        Mp = pl.reference.mass_matrix(pin.integrate(pl.reference.model, q, eps * v))
        Mm = pl.reference.mass_matrix(pin.integrate(pl.reference.model, q, -eps * v))
        Mdot = (Mp - Mm) / (2 * eps)
        C = _coriolis_matrix(pl, q, v)
        scale = np.abs(Mdot).max()
        assert np.abs(Mdot - (C + C.T)).max() < 1e-6 * scale
        M = pl.reference.mass_matrix(q)
        nj, m = pl.nj, pl.m
        b = -M @ pl.compiled.acceleration(q, v, np.zeros(m), np.zeros(nj), np.zeros(nj))
        assert np.abs(b - C @ v).max() < 1e-9 * max(1.0, np.abs(b).max())
        assert abs(v @ (Mdot - 2 * C) @ v) < 1e-6 * scale * (v @ v)
        assert abs(v @ Mdot @ v - 2 * v @ b) < 1e-6 * scale * (v @ v)


@pytest.mark.parametrize('vehicle', VEHICLES)
def test_compiled_matches_pinocchio_aba_without_added_mass(vehicle):
    """Added mass off: the compiled ABA equals pinocchio.aba with the same link wrenches."""
    pl = _plant(vehicle, enable_added_mass=False)
    ref = pl.reference
    rng = np.random.default_rng(2)
    for trial in range(10):
        # some states straddle the surface, so emergence is exercised
        q, v = _random_state(pl, rng, depth=-3.0 if trial < 5 else -0.1)
        f = rng.uniform(-60, 60, pl.m)
        qd, qdd = rng.uniform(-1, 1, pl.nj), rng.normal(size=pl.nj)
        tau_j = ref.joint_torque(q, v, qd, qdd)
        fe, _, _, _ = ref.external_wrenches(q, v, f)
        fext = pin.StdVec_Force()
        fext.extend([pin.Force.Zero() for _ in range(ref.model.njoints)])
        for jid, fi in zip(ref.ids, fe):
            fext[jid] = pin.Force(fi)
        tau = np.concatenate([np.zeros(6), tau_j])
        a_pin = pin.aba(ref.model, ref.data, q, v, tau, fext)
        a_c = pl.compiled.acceleration(q, v, f, qd, qdd)
        assert np.abs(a_c - a_pin).max() <= 1e-10 * max(1.0, np.abs(a_pin).max())


def test_compiled_matches_crba_with_added_mass(plant):
    """Added mass on: compiled ABA = (crba + sum J^T s M_A J)^-1 (tau - bias) to 1e-10."""
    ref = plant.reference
    rng = np.random.default_rng(3)
    emerged = 0
    for trial in range(12):
        q, v = _random_state(plant, rng, depth=-3.0 if trial < 6 else 0.0, spread=0.2)
        f = rng.uniform(-60, 60, plant.m)
        qd, qdd = rng.uniform(-1, 1, plant.nj), rng.normal(size=plant.nj)
        a_ref = ref.acceleration(q, v, f, ref.joint_torque(q, v, qd, qdd))
        a_c = plant.compiled.acceleration(q, v, f, qd, qdd)
        assert np.abs(a_c - a_ref).max() <= 1e-10 * max(1.0, np.abs(a_ref).max())
        R, p, _, _ = ref.link_states(q, v)
        s = submerged_fractions(plant.lh, R, p)[1]
        emerged += int(np.any((s > 0.01) & (s < 0.99)))
    assert emerged >= 3, 'the surface cases must include partly emerged links'


def test_compiled_exponential_map_matches_pin_integrate(plant):
    """The compiled group integration is Pinocchio's integrate (SE(3) exp), small/large steps."""
    rng = np.random.default_rng(4)
    for scale in (1e-9, 1e-4, 2e-3, 0.3, 2.0):
        q, _ = _random_state(plant, rng)
        th = rng.normal(size=plant.nv) * scale
        qc = plant.compiled.group_integrate(q, th)
        qp = pin.integrate(plant.reference.model, q, th)
        assert np.abs(qc - qp).max() < 1e-14 * max(1.0, np.abs(qp).max()) + 1e-15


def test_compiled_plant_matches_reference_plant():
    """Whole plant over 1 s (thrusters, servos, hydro, near-surface): both paths agree to 1e-9."""
    rng = np.random.default_rng(5)
    for vehicle in VEHICLES:
        a, b = _plant(vehicle), _plant(vehicle, compiled=False)
        assert a.compiled is not None and b.compiled is None
        q0 = np.tile([0.6, 0.2], a.nj // 2)
        for pl in (a, b):
            pl.reset([0.0, 0.0, -0.15], [0.0, 0.0, 0.0, 1.0], q0, v=np.full(a.nv, 0.2))
        cmds = rng.uniform(-80, 80, (100, a.m))
        refs = q0 + rng.uniform(-0.2, 0.2, (100, a.nj))
        for k in range(100):
            for pl in (a, b):
                pl.advance(cmds[k], refs[k], None, 0.01)
        sa, sb = a.state(), b.state()
        assert abs(sa.t - 1.0) < 1e-12 and sa.t == sb.t
        assert np.abs(a.q_pin - b.q_pin).max() < 1e-9
        assert np.abs(a.v - b.v).max() < 1e-9
        assert np.abs(sa.thrust - sb.thrust).max() < 1e-12
        assert np.any(a.submerged_fractions() < 0.999)   # the surface was reached


def test_deterministic_and_quaternion_unit():
    """Same inputs, same bits; the quaternion stays on the unit sphere over 100 s of motion."""
    runs = []
    for _ in range(2):
        pl = _plant('eelume.yaml')
        pl.reset([0.0, 0.0, -2.0], [0.0, 0.0, 0.0, 1.0], np.tile([0.785, 0.0], 4))
        for k in range(10000):
            t = 0.01 * k
            f = 40 * np.sin(0.7 * t + np.arange(7))
            pl.advance(f, np.tile([0.785, 0.1 * np.sin(t)], 4), None, 0.01)
        runs.append((pl.q_pin, pl.v))
        assert abs(np.linalg.norm(pl.q_pin[3:7]) - 1.0) < 1e-13
        assert np.linalg.norm(pl.v[3:6]) > 0.01        # it did rotate
    assert np.array_equal(runs[0][0], runs[1][0]) and np.array_equal(runs[0][1], runs[1][1])


@pytest.mark.parametrize('vehicle', VEHICLES)
def test_compiled_matches_reference_with_current_and_perturbed_plant(vehicle):
    """A current and a "true" plant with scaled added mass and drag: both paths still agree."""
    pl = _plant(vehicle, current_world=[0.3, -0.2, 0.1], added_mass_scale=1.3, drag_scale=0.6)
    ref = pl.reference
    assert np.allclose(pl.lh.added_mass, 1.3 * np.array(pl.am.added_mass_local))
    rng = np.random.default_rng(6)
    for trial in range(6):
        q, v = _random_state(pl, rng, depth=-3.0 if trial < 3 else 0.0, spread=0.2)
        f = rng.uniform(-60, 60, pl.m)
        qd, qdd = rng.uniform(-1, 1, pl.nj), rng.normal(size=pl.nj)
        a_ref = ref.acceleration(q, v, f, ref.joint_torque(q, v, qd, qdd))
        a_c = pl.compiled.acceleration(q, v, f, qd, qdd)
        assert np.abs(a_c - a_ref).max() <= 1e-10 * max(1.0, np.abs(a_ref).max())
