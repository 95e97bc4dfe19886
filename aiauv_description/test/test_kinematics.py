"""vehicle_frames against a chain composed by hand (no Pinocchio), for both vehicles."""
import numpy as np
import pytest

from aiauv_description.kinematics import vehicle_frames
from aiauv_description.model import build_model
from aiauv_description.rotations import quat_to_rot
from aiauv_description.vehicle import load_vehicle, package_config


def _axis_rotation(axis: str, a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return {'x': np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
            'y': np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
            'z': np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])}[axis]


def _by_hand(spec, p, quat, q):
    R = [quat_to_rot(quat)]
    o = [np.asarray(p, float)]
    for k, jt in enumerate(spec.joints):
        Rp, op = R[jt.parent], o[jt.parent]
        o.append(op + Rp @ jt.placement)
        R.append(Rp @ _axis_rotation(jt.axis, q[k]))
    centres = [o[i] + R[i] @ lk.centre for i, lk in enumerate(spec.links)]
    thr = [(o[t.link] + R[t.link] @ t.position, R[t.link] @ t.direction) for t in spec.thrusters]
    return R, centres, thr


@pytest.mark.parametrize('vehicle', ['eelume.yaml', 'small_5link.yaml'])
def test_frames_match_a_hand_composed_chain(vehicle):
    spec = load_vehicle(package_config('aiauv_description', vehicle))
    model = build_model(spec)
    rng = np.random.default_rng(3)
    for _ in range(5):
        p = rng.normal(size=3)
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        q = rng.uniform(-1.2, 1.2, spec.n_joints)
        f = vehicle_frames(model, p, 2.0 * quat, q)   # scale: normalised inside
        R, centres, thr = _by_hand(spec, p, quat, q)
        for i in range(spec.n_links):
            np.testing.assert_allclose(f.link_centres[i, :3, :3], R[i], atol=1e-12)
            np.testing.assert_allclose(f.link_centres[i, :3, 3], centres[i], atol=1e-12)
        for j, (pos, d) in enumerate(thr):
            np.testing.assert_allclose(f.thrusters[j, :3, 3], pos, atol=1e-12)
            np.testing.assert_allclose(f.thrusters[j, :3, 0], d / np.linalg.norm(d), atol=1e-12)
        # consecutive links touch: the distal end of the parent is the proximal end of the child
        for jt in spec.joints:
            Ta, Tb = f.link_centres[jt.parent], f.link_centres[jt.child]
            end_a = Ta[:3, 3] + 0.5 * spec.links[jt.parent].length * Ta[:3, 0]
            start_b = Tb[:3, 3] - 0.5 * spec.links[jt.child].length * Tb[:3, 0]
            np.testing.assert_allclose(end_a, start_b, atol=1e-12)


@pytest.mark.parametrize('bad', [dict(q=np.zeros(7)), dict(quat=np.zeros(4)),
                                 dict(p=np.array([np.nan, 0, 0]))])
def test_bad_input_is_refused(bad):
    model = build_model()
    args = dict(p=np.zeros(3), quat=np.array([0, 0, 0, 1.0]), q=np.zeros(8)) | bad
    with pytest.raises(ValueError):
        vehicle_frames(model, args['p'], args['quat'], args['q'])
