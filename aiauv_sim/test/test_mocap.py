"""Qualisys model (aiauv_sim.mocap): noise statistics, latency, rate, dropouts, outliers, seeds."""
import math
from dataclasses import fields, replace

import numpy as np
import pytest

from aiauv_description.ros.params import node_specs
from aiauv_description.rotations import euler_to_quat, quat_conj, quat_mul, quat_to_rot
from aiauv_sim.mocap import KINDS, Mocap, MocapParams, default_mocap_file, load_mocap_params

# the node's own keys of config/mocap.yaml, beside the core's MocapParams fields
NODE_KEYS = ('mode', 'vehicle_file', 'seed', 'lockstep_timeout')
DT = 0.01
INSIDE = np.array([0.3, -0.2, -0.8])


def quiet(**kw) -> MocapParams:
    """Default parameters without noise or outliers (exact checks), updated with ``kw``."""
    p = replace(load_mocap_params(), position_noise_std=0.0, orientation_noise_std=0.0,
                outlier_probability=0.0)
    return replace(p, **kw)


def rotvec(q):
    """Rotation vector of a unit quaternion (x, y, z, w), w >= 0 branch."""
    q = q if q[3] >= 0 else -q
    s = np.linalg.norm(q[:3])
    if s < 1e-15:
        return 2.0 * q[:3]
    return 2.0 * math.atan2(s, q[3]) * q[:3] / s


def run(m, n, pos_fn=lambda k: INSIDE, quat=np.array([0.0, 0.0, 0.0, 1.0])):
    return [m.step(k * DT, pos_fn(k), quat) for k in range(n)]


def chi2_bounds(dof):
    """A 6-sigma band of a chi-square variable with ``dof`` degrees of freedom."""
    return dof - 6.0 * math.sqrt(2.0 * dof), dof + 6.0 * math.sqrt(2.0 * dof)


def test_config_is_the_single_source_of_truth():
    keys = set(node_specs(default_mocap_file(), '/aiauv/mocap', KINDS))
    core = {f.name for f in fields(MocapParams)}
    assert keys == core | set(NODE_KEYS), keys ^ (core | set(NODE_KEYS))
    p = load_mocap_params()
    assert p.rate == 100.0 and p.latency_ticks == 1 and p.decimation == 1
    # working volume of the paper's lab: 10 m x 5.45 m x 1.35 m
    assert np.allclose(p.volume_max - p.volume_min, [10.0, 5.45, 1.35])


@pytest.mark.parametrize('key,value', [('rate', 30.0), ('rate', 200.0), ('latency', 0.015),
                                       ('latency', -0.01), ('outlier_probability', 1.5),
                                       ('volume_max', [1.0, 2.0]), ('position_noise_std', -1.0)])
def test_inconsistent_values_name_the_key(key, value):
    with pytest.raises(ValueError, match=f"'{key}'"):
        load_mocap_params(overrides={key: value})


@pytest.mark.parametrize('key,value', [('rate', 'fast'), ('volume_enabled', 1), ('ratee', 1.0)])
def test_bad_types_and_unknown_keys_name_the_key(key, value):
    with pytest.raises(ValueError, match=f"'{key}'"):
        load_mocap_params(overrides={key: value})


def test_no_data_marker_before_the_first_frame():
    out = run(Mocap(quiet(latency=0.03), 0), 4)
    for o in out[:3]:
        assert not o.has_data and not o.fresh and o.stamp == 0.0
        assert np.array_equal(o.quat, [0, 0, 0, 1]) and np.array_equal(o.position, [0, 0, 0])
    assert out[3].fresh and out[3].has_data and out[3].stamp == 0.0


@pytest.mark.parametrize('lat_ticks', [0, 1, 3])
def test_latency_is_exact(lat_ticks):
    m = Mocap(quiet(latency=lat_ticks * DT), 0)
    path = lambda k: np.array([0.01 * k, 0.0, -0.8])  # noqa: E731
    out = run(m, 20, path)
    for k, o in enumerate(out):
        if k < lat_ticks:
            assert not o.has_data
            continue
        assert o.fresh
        assert o.stamp == pytest.approx((k - lat_ticks) * DT, abs=1e-12)
        assert np.array_equal(o.position, path(k - lat_ticks))  # no noise: the truth of then


@pytest.mark.parametrize('rate,dec', [(100.0, 1), (50.0, 2), (20.0, 5)])
def test_rate_is_exact(rate, dec):
    out = run(Mocap(quiet(rate=rate, latency=DT), 0), 41, lambda k: np.array([0.001 * k, 0, -1]))
    fresh = [k for k, o in enumerate(out) if o.fresh]
    assert fresh == list(range(1, 41, dec))  # frames at ticks 0, dec, 2 dec ... delivered 1 late
    for k, o in enumerate(out[1:], start=1):
        # off-rate ticks repeat the last frame with its OLD stamp
        assert o.stamp == pytest.approx(((k - 1) // dec) * dec * DT, abs=1e-12)


def test_position_and_orientation_noise_match_sigma():
    sp, so = 0.0005, math.radians(0.1)
    p = replace(load_mocap_params(), position_noise_std=sp, orientation_noise_std=so,
                outlier_probability=0.0)
    q_true = euler_to_quat(np.array([0.3, -0.2, 1.1]))
    n = 6000
    out = run(Mocap(p, 7), n + 1, quat=q_true)[1:]
    e_pos = np.array([o.position - INSIDE for o in out])
    # rotation error in base_link: R_true^T R_meas = exp(S(dtheta))
    e_rot = np.array([rotvec(quat_mul(quat_conj(q_true), o.quat)) for o in out])
    for e, s in ((e_pos, sp), (e_rot, so)):
        lo, hi = chi2_bounds(3 * n)
        assert lo < np.sum((e / s) ** 2) < hi
        for axis in range(3):  # each axis alone, and zero mean
            lo1, hi1 = chi2_bounds(n)
            assert lo1 < np.sum((e[:, axis] / s) ** 2) < hi1
            assert abs(e[:, axis].mean()) < 6.0 * s / math.sqrt(n)
    # the orientation noise is a rotation: unit quaternions, and the angle spread is ~ sigma
    assert np.allclose([np.linalg.norm(o.quat) for o in out], 1.0, atol=1e-12)
    assert np.all(np.abs(e_rot) < 8 * so)


def test_orientation_noise_is_in_the_body_frame():
    """R_meas = R exp(S(dtheta)): the same draws give the same body-frame error whatever R is."""
    p = replace(load_mocap_params(), orientation_noise_std=math.radians(1.0),
                outlier_probability=0.0)
    qa = np.array([0.0, 0.0, 0.0, 1.0])
    qb = euler_to_quat(np.array([0.0, 0.0, math.pi / 2]))
    oa = run(Mocap(p, 3), 30, quat=qa)
    ob = run(Mocap(p, 3), 30, quat=qb)
    for a, b in zip(oa[1:], ob[1:]):
        ea = rotvec(quat_mul(quat_conj(qa), a.quat))
        eb = rotvec(quat_mul(quat_conj(qb), b.quat))
        assert np.allclose(ea, eb, atol=1e-12)
        # in world the error is rotated with the body
        Ra, Rb = quat_to_rot(a.quat) @ quat_to_rot(qa).T, quat_to_rot(b.quat) @ quat_to_rot(qb).T
        assert np.allclose(Rb, quat_to_rot(qb) @ quat_to_rot(qa).T @ Ra @ quat_to_rot(qa)
                           @ quat_to_rot(qb).T, atol=1e-12)


def test_dropouts_outside_the_volume_and_above_water():
    p = quiet(latency=DT)
    # walk along x through the x = +5 m wall and back
    xs = np.concatenate([np.linspace(4.0, 6.0, 21), np.linspace(6.0, 4.0, 21)])
    out = run(Mocap(p, 0), len(xs) + 1, lambda k: np.array([xs[min(k, len(xs) - 1)], 0, -0.8]))
    for k in range(1, len(xs)):
        seen = xs[k - 1] <= 5.0
        assert out[k].fresh == seen and out[k].dropout == (not seen)
        if not seen:  # repeat of the last frame seen inside, with its old stamp
            assert out[k].position[0] <= 5.0 and out[k].stamp < (k - 1) * DT
    # every wall of the box
    m = Mocap(p, 0)
    for pos in ([0, 3.0, -0.8], [0, -3.0, -0.8], [-5.5, 0, -0.8], [0, 0, -1.45], [0, 0, -0.02]):
        assert not m.in_view(np.array(pos, dtype=float)), pos
    assert m.in_view(INSIDE)
    # out of the water: a dropout even without the volume
    m = Mocap(replace(p, volume_enabled=False), 0)
    assert m.in_view(np.array([50.0, 20.0, -0.001]))
    assert not m.in_view(np.array([50.0, 20.0, 0.05]))
    out = run(m, 6, lambda k: np.array([0, 0, -0.01 if k < 2 else 0.1]))
    assert [o.fresh for o in out] == [False, True, True, False, False, False]
    assert [o.dropout for o in out] == [False, False, False, True, True, True]
    assert m.dropouts == 3 and out[-1].stamp == pytest.approx(DT)


def test_outlier_rate_and_magnitude():
    prob, n = 0.05, 20000
    p = quiet(outlier_probability=prob, outlier_min=0.1, outlier_max=0.3, latency=0.0)
    m = Mocap(p, 11)
    out = run(m, n)
    flags = np.array([o.outlier for o in out])
    k = flags.sum()
    assert abs(k - prob * n) < 5.0 * math.sqrt(n * prob * (1 - prob))
    assert m.outliers == k
    jumps = np.array([np.linalg.norm(o.position - INSIDE) for o in out])
    assert np.all(jumps[~flags] == 0.0)
    assert np.all((jumps[flags] >= 0.1 - 1e-12) & (jumps[flags] <= 0.3 + 1e-12))
    # magnitude uniform on [0.1, 0.3]: mean 0.2, spread 0.2/sqrt(12)
    assert abs(jumps[flags].mean() - 0.2) < 5 * (0.2 / math.sqrt(12)) / math.sqrt(k)


def test_deterministic_by_seed_and_independent_of_dropouts():
    p = load_mocap_params(overrides={'outlier_probability': 0.01})
    a = run(Mocap(p, 5), 300)
    b = run(Mocap(p, 5), 300)
    c = run(Mocap(p, 6), 300)
    assert all(np.array_equal(x.position, y.position) and np.array_equal(x.quat, y.quat)
               and x.stamp == y.stamp for x, y in zip(a, b))
    assert not all(np.array_equal(x.position, y.position) for x, y in zip(a[1:], c[1:]))
    # an excursion out of the volume does not shift the noise sequence of later frames
    d = run(Mocap(p, 5), 300, lambda k: np.array([9.0, 0, -0.8]) if 100 <= k < 150 else INSIDE)
    for k in list(range(1, 101)) + list(range(151, 300)):
        assert np.array_equal(a[k].position, d[k].position)
    assert all(not d[k].fresh for k in range(101, 151))


def test_bad_input_is_rejected():
    m = Mocap(quiet(), 0)
    with pytest.raises(ValueError, match='NaN'):
        m.step(0.0, np.array([np.nan, 0, 0]), np.array([0, 0, 0, 1.0]))
    with pytest.raises(ValueError, match='expected'):
        m.step(0.0, np.zeros(2), np.array([0, 0, 0, 1.0]))
    m.step(0.0, INSIDE, np.array([0, 0, 0, 1.0]))
    with pytest.raises(ValueError, match='does not follow'):
        m.step(0.0, INSIDE, np.array([0, 0, 0, 1.0]))
