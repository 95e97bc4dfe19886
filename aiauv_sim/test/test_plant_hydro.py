"""Hydrostatics and hydrodynamics of the plant, checked against statics and the drag law.

* a neutrally buoyant vehicle at rest stays at rest (Assumption 1, CG below CB, level links);
* a positively buoyant vehicle rises and floats with the emerged volume Archimedes predicts,
  at the heave the circular-segment geometry of its links predicts;
* surge terminal speed under constant thrust solves thrust = D_l u + D_q u^2 (summed links);
* in a uniform current an unpowered vehicle drifts with the water (drag on relative velocity).
"""
import dataclasses

import numpy as np
import pytest
from scipy.optimize import brentq

from aiauv_description.rotations import quat_to_euler, quat_to_rot
from aiauv_description.vehicle import load_vehicle, package_config
from aiauv_sim.hydrodynamics import submerged_area_fraction
from aiauv_sim.plant import Plant, load_plant_params

VEHICLES = ['eelume.yaml', 'small_5link.yaml']


def _spec(vehicle):
    return load_vehicle(package_config('aiauv_description', vehicle))


def _run(pl, f, seconds, q_d=None):
    q_d = pl.state().q if q_d is None else q_d
    for _ in range(int(round(seconds / 0.01))):
        pl.advance(f, q_d, None, 0.01)


@pytest.mark.parametrize('vehicle', VEHICLES)
def test_neutral_vehicle_at_rest_stays_at_rest(vehicle):
    spec = _spec(vehicle)
    pl = Plant(spec, load_plant_params())
    rng = np.random.default_rng(0)
    nj = pl.nj
    yaw_joints = np.array([j.axis == 'z' for j in spec.joints])
    shapes = [np.zeros(nj), np.where(yaw_joints, np.deg2rad(45.0), 0.0),
              np.where(yaw_joints, rng.uniform(-1.2, 1.2, nj), 0.0)]
    for shape in shapes:
        pl.reset([1.0, -2.0, -2.0], [0.0, 0.0, np.sin(0.3), np.cos(0.3)], shape)
        _run(pl, np.zeros(pl.m), 10.0, shape)
        s = pl.state()
        assert np.abs(s.position - [1.0, -2.0, -2.0]).max() < 1e-9
        assert np.abs(pl.v).max() < 1e-10
        assert np.abs(s.q - shape).max() < 1e-10


@pytest.mark.parametrize('vehicle', VEHICLES)
def test_positively_buoyant_vehicle_floats_as_statics_predicts(vehicle):
    """3 % lighter than its displacement: it rises and floats with 3 % of its volume emerged."""
    spec = _spec(vehicle)
    light = 0.97
    spec.links = [dataclasses.replace(lk, mass=light * lk.mass, inertia_cg=light * lk.inertia_cg)
                  for lk in spec.links]
    pl = Plant(spec, load_plant_params())
    z0 = -0.6
    pl.reset([0.0, 0.0, z0], [0.0, 0.0, 0.0, 1.0], np.zeros(pl.nj))
    V = np.array([lk.volume for lk in spec.links])
    r = np.array([lk.radius for lk in spec.links])
    z_hist, emerged = [], []
    for k in range(3000):                       # 30 s
        pl.advance(np.zeros(pl.m), np.zeros(pl.nj), None, 0.01)
        if k >= 2000:                           # last 10 s (lightly damped heave: average)
            z_hist.append(pl.state().position[2])
            emerged.append(1.0 - pl.submerged_fractions() @ V / V.sum())
    s = pl.state()
    assert max(z_hist) > z0 + 0.5                 # it rose
    # Archimedes: submerged volume = mass / rho
    assert abs(np.mean(emerged) - (1.0 - light)) < 2e-3, np.mean(emerged)
    # the level straight vehicle: every section at the same depth; sum V_i a(-z / r_i) = m / rho
    z_pred = brentq(lambda z: V @ submerged_area_fraction(-z / r) - light * V.sum(), -0.2, 0.2)
    assert abs(np.mean(z_hist) - z_pred) < 3e-3, (np.mean(z_hist), z_pred)
    assert z_pred > -min(r)                       # the axis is below the water line but near it
    # it floats level: roll and pitch stay small (CG below CB)
    rpy = quat_to_euler(s.quat_xyzw)
    assert abs(rpy[0]) < 0.02 and abs(rpy[1]) < 0.02


def _drag_x(spec, scale=1.0):
    lin = scale * sum(lk.drag_linear[0] for lk in spec.links)
    quad = scale * sum(lk.drag_quadratic[0] for lk in spec.links)
    return lin, quad


def test_surge_terminal_speed_matches_drag_law():
    """Eelume, straight: the two surge thrusters (symmetric about the axis) push 1.5 N.

    Steady state: F = sum_i (D_l,x,i u + D_q,x,i u^2). The speed is kept low (0.26 m/s): above
    ~0.3 m/s the Munk moment of the finless slender body beats the 1 cm CG-CB righting
    moment in pitch and the straight run is unstable (as it physically is).
    """
    spec = _spec('eelume.yaml')
    surge = [j for j, t in enumerate(spec.thrusters) if t.direction[0] == 1.0]
    assert len(surge) == 2
    pl = Plant(spec, load_plant_params(overrides={'drag_scale': 2.0}))
    pl.reset([0.0, 0.0, -5.0], [0.0, 0.0, 0.0, 1.0], np.zeros(pl.nj))
    f = np.zeros(pl.m)
    f[surge] = 0.75
    _run(pl, f, 100.0)
    s = pl.state()
    lin, quad = _drag_x(spec, 2.0)
    F = f.sum()
    u_pred = (-lin + np.sqrt(lin * lin + 4 * quad * F)) / (2 * quad)
    assert abs(s.v_body[0] - u_pred) < 1e-4 * u_pred, (s.v_body[0], u_pred)
    assert np.linalg.norm(s.v_body[1:]) < 1e-3 * u_pred and np.linalg.norm(s.w_body) < 1e-4


@pytest.mark.parametrize('vehicle', VEHICLES)
def test_steady_thrust_power_equals_drag_dissipation(vehicle):
    """Any vehicle (the 5-link one has one off-axis surge thruster, so it turns in a circle):
    at the terminal state, the thrust power equals the drag dissipation (work-energy law)."""
    spec = _spec(vehicle)
    pl = Plant(spec, load_plant_params(overrides={'drag_scale': 2.0}))
    pl.reset([0.0, 0.0, -5.0], [0.0, 0.0, 0.0, 1.0], np.zeros(pl.nj))
    f = np.zeros(pl.m)
    f[[j for j, t in enumerate(spec.thrusters) if t.direction[0] == 1.0]] = 0.5
    _run(pl, f, 120.0)
    ref = pl.reference
    q, v = pl.q_pin, pl.v
    R, p, nu, _ = ref.link_states(q, v)
    # thrust power: f_j times the velocity of thruster j's point along its direction
    P_thr = 0.0
    for j, t in enumerate(spec.thrusters):
        nu_l = nu[t.link]
        v_pt = nu_l[0:3] + np.cross(nu_l[3:6], t.position)
        P_thr += pl.state().thrust[j] * (t.direction @ v_pt)
    wr = ref.external_wrenches(q, v, np.zeros(pl.m))[0]
    hs = pl.reference.__class__(pl.am, pl.lh, dataclasses.replace(pl.options, drag=False))
    wr_static = hs.external_wrenches(q, v, np.zeros(pl.m))[0]
    P_drag = np.einsum('ij,ij->', wr - wr_static, nu)     # power of the drag wrenches (< 0)
    assert P_thr > 1e-3
    assert abs(P_thr + P_drag) < 1e-4 * P_thr, (P_thr, P_drag)
    assert np.linalg.norm(pl.v[0:3]) > 0.05               # it does move


@pytest.mark.parametrize('vehicle', VEHICLES)
def test_vehicle_moving_with_the_current_feels_no_force(vehicle):
    """Uniform current: a vehicle co-moving with the water stays so (no drag, no Munk moment)."""
    spec = _spec(vehicle)
    cur = np.array([0.2, -0.1, 0.05])
    pl = Plant(spec, load_plant_params(overrides={'current_world': cur.tolist()}))
    quat = np.array([0.0, 0.0, np.sin(0.4), np.cos(0.4)])
    v0 = np.zeros(pl.nv)
    v0[0:3] = quat_to_rot(quat).T @ cur
    pl.reset([0.0, 0.0, -5.0], quat, np.zeros(pl.nj), v=v0)
    _run(pl, np.zeros(pl.m), 20.0)
    s = pl.state()
    assert np.abs(quat_to_rot(s.quat_xyzw) @ s.v_body - cur).max() < 1e-10
    assert np.abs(s.w_body).max() < 1e-10
    assert np.abs(s.position - ([0.0, 0.0, -5.0] + 20.0 * cur)).max() < 1e-8


@pytest.mark.parametrize('vehicle', VEHICLES)
def test_unpowered_vehicle_is_carried_by_a_cross_current(vehicle):
    """From rest in a current across its axis, the vehicle's speed relative to the water decays
    (drag on the relative velocity) towards zero: below 2 % of the current after 60 s."""
    spec = _spec(vehicle)
    cur = np.array([0.0, 0.15, 0.0])
    pl = Plant(spec, load_plant_params(overrides={'current_world': cur.tolist()}))
    pl.reset([0.0, 0.0, -5.0], [0.0, 0.0, 0.0, 1.0], np.zeros(pl.nj))
    rel = []
    for _ in range(60):
        _run(pl, np.zeros(pl.m), 1.0)
        s = pl.state()
        rel.append(np.linalg.norm(quat_to_rot(s.quat_xyzw) @ s.v_body - cur))
    assert max(rel) < np.linalg.norm(cur)          # never faster relative to the water than at rest
    assert np.all(np.diff(rel[:10]) < 0), rel       # first drag-dominated decay (then ~1e-3 wobble)
    assert rel[-1] < 0.02 * np.linalg.norm(cur), rel[-1]
