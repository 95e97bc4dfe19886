"""Energy laws of the plant: conservation without dissipation (RK4 drift ~ h^4), decay with drag.

Energy = 1/2 zeta^T M zeta (rigid body + added mass) + the hydrostatic potential of gravity at
the CGs and buoyancy at the CBs (cg 1 cm below cb: a restoring potential). Deep water, so no
link reaches the surface. Free joints (servos off), zero thrust.
"""
import numpy as np
import pytest

from aiauv_description.vehicle import load_vehicle, package_config
from aiauv_sim.plant import Plant, load_plant_params

VEHICLES = ['eelume.yaml', 'small_5link.yaml']


def _energy_run(vehicle, dt, duration, drag, seed=1):
    spec = load_vehicle(package_config('aiauv_description', vehicle))
    pl = Plant(spec, load_plant_params(overrides={
        'dt': dt, 'batch_steps': 1, 'enable_drag': drag, 'enable_joint_servos': False,
        'joint_model': 'torque_pd'}))
    assert pl.compiled is not None
    rng = np.random.default_rng(seed)
    quat = rng.normal(size=4)
    # moderate speeds: a free chain can whip energy into its light distal links
    v0 = np.concatenate([rng.normal(size=3) * 0.3, rng.normal(size=3) * 0.3,
                         rng.normal(size=pl.nj) * 0.5])
    pl.reset([0.0, 0.0, -20.0], quat / np.linalg.norm(quat), rng.uniform(-0.8, 0.8, pl.nj), v=v0)
    E = [pl.energy()]
    zero_f, zero_q = np.zeros(pl.m), np.zeros(pl.nj)
    for _ in range(int(round(duration / dt))):
        pl.advance(zero_f, zero_q, None, dt)
        E.append(pl.energy())
    assert pl.submerged_fractions().min() == 1.0
    return np.array(E)


@pytest.mark.parametrize('vehicle', VEHICLES)
def test_energy_conserved_and_rk4_fourth_order(vehicle):
    """Drag, thrusters and servos off: E is constant; halving h divides the drift by ~16."""
    T = 2.0
    drift = []
    for dt in (0.02, 0.01, 0.005):
        E = _energy_run(vehicle, dt, T, drag=False)
        drift.append(np.abs(E - E[0]).max())
    assert drift[-1] < 1e-6 * (abs(E[0]) + 1.0), drift    # conserved at a small step
    ratios = np.array(drift[:-1]) / np.array(drift[1:])
    orders = np.log2(ratios)
    assert np.all((orders > 3.5) & (orders < 4.6)), (drift, orders)


@pytest.mark.parametrize('vehicle', VEHICLES)
def test_energy_decreases_monotonically_with_drag(vehicle):
    """With drag on (everything else as above), E(t_k+1) < E(t_k) at every 0.002 s step."""
    E = _energy_run(vehicle, 0.002, 2.0, drag=True)
    dE = np.diff(E)
    assert np.all(dE < 0), (dE.max(), np.argmax(dE))
    # it lost far more than the conservative run's numerical drift
    E_free = _energy_run(vehicle, 0.002, 2.0, drag=False)
    assert (E[0] - E[-1]) > 1e4 * np.abs(E_free - E_free[0]).max()
