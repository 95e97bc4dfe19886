"""GSTA core, Eqs. (20)-(21): structure, finite-time convergence, anti-windup."""
import numpy as np
import pytest

from aiauv_control.gsta import Gsta, phi_1, phi_2, windup_mask


def test_phi2_is_phi1_prime_times_phi1():
    """Moreno's GSTA design property: phi_2 = phi_1'(sigma) phi_1(sigma) (Eq. 21)."""
    beta = 2.7
    s = np.concatenate([-np.logspace(-4, 1, 40), np.logspace(-4, 1, 40)])
    h = 1e-7 * np.abs(s)
    dphi1 = (phi_1(s + h, beta) - phi_1(s - h, beta)) / (2 * h)
    assert np.allclose(phi_2(s, beta), dphi1 * phi_1(s, beta), rtol=1e-5)
    assert phi_1(0.0, beta) == 0.0 and phi_2(0.0, beta) == 0.0


def _closed_loop(gsta, T, d, sat=np.inf, rule=True, sigma0=1.0):
    """sigma_dot = sat(u) + d(t), integrated with the controller's own period (ZOH)."""
    dt = gsta.dt
    sigma = np.array([sigma0])
    out = []
    for k in range(int(round(T / dt))):
        t = k * dt
        u_unsat = gsta.output(sigma)
        u_applied = np.clip(u_unsat, -sat, sat)
        shortfall = u_unsat - u_applied
        mask = windup_mask(shortfall, gsta.z_dot(sigma), 1e-9) if rule else None
        u = gsta.step(sigma, mask)
        u_applied = np.clip(u, -sat, sat)
        # exact integration of sigma over the tick with a held input and a smooth disturbance
        sigma = (sigma + dt * u_applied + (d(t + dt) - d(t)) if callable(d)
                 else sigma + dt * (u_applied + d))
        out.append((t, sigma[0], gsta.z[0]))
    return np.array(out)


def test_finite_time_convergence_rejects_lipschitz_disturbance():
    """GSTA drives sigma to a tiny neighbourhood despite a disturbance it has to integrate out;
    a proportional-only law (k2 = 0) keeps an error of order d / (k1 beta)."""
    # disturbance enters as its integral D(t): sigma_dot = u + d(t), d = 0.5 + 0.3 sin(t)
    D = lambda t: 0.5 * t - 0.3 * np.cos(t)
    log = _closed_loop(Gsta(2.0, 3.0, 1.0, 0.001), 20.0, D)
    late = np.abs(log[log[:, 0] > 10.0, 1])
    assert late.max() < 2e-4
    # the integrator has learnt the disturbance: z ~ -d(t)
    t_end = log[-1, 0]
    assert abs(log[-1, 2] + 0.5 + 0.3 * np.sin(t_end)) < 0.02
    log_p = _closed_loop(Gsta(2.0, 0.0, 1.0, 0.001), 20.0, D)
    assert np.abs(log_p[log_p[:, 0] > 10.0, 1]).max() > 50 * late.max()


def test_table2_gains_converge_without_disturbance():
    """With Table II's C-shape gains sigma decays to the discretisation level."""
    log = _closed_loop(Gsta(1.0, 0.0006, 24.0, 0.01), 5.0, 0.0, sigma0=0.5)
    assert abs(log[-1, 1]) < 1e-4


def test_antiwindup_keeps_integrator_bounded_under_saturation():
    """A demand the saturated actuator cannot meet for 30 s: without the rule z winds up
    linearly and sigma overshoots when the saturation ends; with it z stays bounded."""
    def run(rule):
        g = Gsta(1.0, 0.5, 1.0, 0.01)
        d = lambda t: np.where(t < 30.0, -1.5 * t, -45.0)  # integral of d = -1.5 for t < 30 s
        return _closed_loop(g, 80.0, d, sat=1.0, rule=rule, sigma0=0.0)
    free, held = run(False), run(True)
    sat_phase = free[:, 0] < 30.0
    assert free[sat_phase, 2].max() > 20.0            # wound up
    assert np.abs(held[sat_phase, 2]).max() < 0.5     # bounded by the rule
    after = free[:, 0] > 30.0
    overshoot_free = free[after, 1].max()
    overshoot_held = held[after, 1].max()
    assert overshoot_free > 5.0
    assert overshoot_held < 0.1 * overshoot_free
    assert abs(held[-1, 1]) < 1e-2                    # and it still converges afterwards


def test_gain_broadcast_and_validation():
    g = Gsta([1.0], 0.0006, [24.0] * 14, 0.01)
    assert g.n == 14 and np.all(g.k1 == 1.0) and g.k2.shape == (14,)
    with pytest.raises(ValueError, match="k1"):
        Gsta([1.0, 2.0], 0.1, 1.0, 0.01, n=14)
    with pytest.raises(ValueError, match="beta"):
        Gsta(1.0, 0.1, -1.0, 0.01, n=3)
    with pytest.raises(ValueError, match="not finite"):
        Gsta(1.0, 0.1, 1.0, 0.01, n=2).step(np.array([np.nan, 0.0]))


def test_discrete_update_is_explicit_euler():
    g = Gsta(1.5, 0.7, 2.0, 0.01, n=2)
    s = np.array([0.3, -0.2])
    u = g.step(s)
    assert np.allclose(u, -1.5 * phi_1(s, 2.0))                 # z_0 = 0
    assert np.allclose(g.z, -0.01 * 0.7 * phi_2(s, 2.0))
    z1 = g.z.copy()
    g.step(s, freeze_mask=np.array([True, False]))
    assert g.z[0] == z1[0] and g.z[1] != z1[1]
