"""The visualizer's core and the URDF it publishes: thruster arrows scale with thrust and turn
red at the limit, bad input draws nothing, the trail fades and is bounded, the URDF parses
(pinocchio and xml.etree) with the vehicle's links and joints."""
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

from aiauv_description.model import build_model
from aiauv_description.ros.params import ParameterError
from aiauv_description.urdf import vehicle_to_urdf
from aiauv_description.vehicle import load_vehicle, package_config
from aiauv_description.visualization.scene import (
    ARROW,
    CYLINDER,
    LINE_STRIP,
    VehicleVisualizer,
    load_visualizer_params,
)

Q0 = np.array([0.0, 0.0, 0.0, 1.0])


@pytest.fixture(scope='module')
def viz():
    return VehicleVisualizer(build_model(), load_visualizer_params(overrides={'trail_length': 5}))


def _draw(v, f, q=None, **kw):
    return v.draw([0.0, 0.0, -1.0], Q0, np.zeros(8) if q is None else q, f, **kw)


@pytest.mark.parametrize('vehicle, links, joints', [('eelume.yaml', 9, 8),
                                                     ('small_5link.yaml', 5, 4)])
def test_urdf_parses_with_the_vehicles_links_and_joints(vehicle, links, joints):
    spec = load_vehicle(package_config('aiauv_description', vehicle))
    text = vehicle_to_urdf(spec)
    model = pin.buildModelFromXML(text)
    assert model.njoints - 1 == joints                 # revolute joints (universe excluded)
    bodies = [f for f in model.frames if f.type == pin.FrameType.BODY]
    assert len(bodies) == links + spec.n_thrusters     # links + the thrusters' frames
    root = ET.fromstring(text)
    hull = [lk for lk in root.iter('link') if lk.find('visual') is not None]
    assert len(hull) == links
    assert sum(j.get('type') == 'revolute' for j in root.iter('joint')) == joints


def test_thruster_arrows_scale_with_thrust_and_saturate_red(viz):
    fmax = viz.max_thrust
    for scale in (0.1, 0.4, 0.8):
        f = scale * fmax * np.array([1, -1, 1, -1, 1, -1, 1])
        arrows = [m for m in _draw(viz, f) if m.ns == 'thrusters']
        assert [m.type for m in arrows] == [ARROW] * 7
        np.testing.assert_allclose([m.scale[0] for m in arrows],
                                   viz.p.arrow_scale * np.abs(f), rtol=1e-12)
        assert all(m.color[0] < 1.0 or m.color[1] > 0 for m in arrows)   # not red below
        # a pose-defined arrow is its unit arrow scaled by (length, width, height): round only
        # with width = height
        assert all(m.scale[1] == m.scale[2] > 0 for m in arrows)
    f = np.zeros(7)
    f[2], f[4] = fmax[2], -fmax[4]
    arrows = [m for m in _draw(viz, f) if m.ns == 'thrusters']
    red = [j for j, m in enumerate(arrows) if tuple(m.color) == (1.0, 0.0, 0.0, 1.0)]
    assert red == [2, 4]
    # the produced thrust nears the clipped limit only through the lag: within
    # saturated_fraction of it is saturated too, below it is not
    frac = viz.p.saturated_fraction
    assert frac < 1.0
    f = np.zeros(7)
    f[1], f[3] = 0.5 * (1.0 + frac) * fmax[1], -0.95 * frac * fmax[3]
    arrows = [m for m in _draw(viz, f) if m.ns == 'thrusters']
    assert [j for j, m in enumerate(arrows) if tuple(m.color) == (1.0, 0.0, 0.0, 1.0)] == [1]
    # a negative thrust points the arrow the other way: same origin, x axis reversed
    pos = [m for m in _draw(viz, np.full(7, 5.0)) if m.ns == 'thrusters']
    neg = [m for m in _draw(viz, np.full(7, -5.0)) if m.ns == 'thrusters']
    for a, b in zip(pos, neg):
        np.testing.assert_allclose(a.pose[:3], b.pose[:3], atol=1e-12)
        xa, xb = (pin.Quaternion(*m.pose[[6, 3, 4, 5]]).matrix()[:, 0] for m in (a, b))
        np.testing.assert_allclose(xa, -xb, atol=1e-12)


def test_stable_ids_ghost_and_fading_bounded_trail():
    v = VehicleVisualizer(build_model(), load_visualizer_params(overrides={'trail_length': 5}))
    keys = None
    for k in range(8):
        ms = v.draw([0.1 * k, 0.0, -1.0], Q0, np.zeros(8), np.zeros(7), [0.0, 0.0, -1.0], Q0,
                    np.zeros(8))
        ids = [(m.ns, m.id) for m in ms]
        assert len(set(ids)) == len(ids)
        assert keys is None or ids == keys                 # the same markers every tick
        keys = ids
    assert sum(m.ns == 'links' and m.type == CYLINDER for m in ms) == 9
    ghost = [m for m in ms if m.ns == 'reference']
    assert len(ghost) == 9 and all(0 < m.color[3] < 1 for m in ghost)     # translucent
    trail = ms[-1]
    assert trail.type == LINE_STRIP and len(trail.points) == 5             # bounded
    np.testing.assert_allclose(trail.points[:, 0], 0.1 * np.arange(3, 8), atol=1e-12)
    assert np.all(np.diff(trail.colors[:, 3]) > 0) and trail.colors[-1, 3] == 1.0  # fades
    # without q_d the ghost is the base link alone
    ms = v.draw([0.0, 0.0, -1.0], Q0, np.zeros(8), np.zeros(7), [1.0, 0.0, -1.0], Q0)
    assert [m.id for m in ms if m.ns == 'reference'] == [0]


@pytest.mark.parametrize('bad', [dict(p=[np.nan, 0, 0]), dict(q=np.zeros(7)),
                                 dict(f=np.zeros(6)), dict(f=np.full(7, np.inf)),
                                 dict(quat=np.zeros(4))])
def test_bad_input_draws_nothing_and_keeps_the_trail(bad):
    v = VehicleVisualizer(build_model(), load_visualizer_params())
    v.draw([0.0, 0.0, -1.0], Q0, np.zeros(8), np.zeros(7))
    a = dict(p=[0.0, 0.0, -2.0], quat=Q0, q=np.zeros(8), f=np.zeros(7)) | bad
    with pytest.raises(ValueError):
        v.draw(a['p'], a['quat'], a['q'], a['f'])
    ms = v.draw([0.0, 0.0, -3.0], Q0, np.zeros(8), np.zeros(7))
    assert [p[2] for p in ms[-1].points] == [-1.0, -3.0]


def test_the_plants_saturation_limit_is_the_one_drawn():
    # a scenario that lowers the plant's max_thrust: 20 N is then saturated, 19 N is not
    v = VehicleVisualizer(build_model(), load_visualizer_params(overrides={'max_thrust': 20.0}))
    f = np.array([20.0, -19.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    arrows = [m for m in _draw(v, f) if m.ns == 'thrusters']
    assert [j for j, m in enumerate(arrows) if tuple(m.color) == (1.0, 0.0, 0.0, 1.0)] == [0]


def test_parameters_are_checked():
    for bad in ({'every_n_ticks': 0}, {'ghost_alpha': 0.0}, {'arrow_scale': -1.0},
                {'saturated_fraction': 0.0}, {'saturated_fraction': 1.5}, {'max_thrust': -1.0},
                {'no_such_key': 1}):
        with pytest.raises(ParameterError):
            load_visualizer_params(overrides=bad)
