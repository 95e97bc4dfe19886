"""A run that records nothing converts nothing, and gives the numbers of the wire path.

The one-process loop passes values between its cores either through the contract's CDR bytes
(``WireLink``: what the nodes exchange and the recorder writes) or directly (``DirectLink``,
repeating the round trip's lossy steps). Over 20 s with every estimator, mocap dropouts (the
no-pose marker, the EKF's and HOSMO's first no-estimate ticks) and thruster faults (the
allocator's health input), the two give the same time series bit for bit.
"""
import math

import numpy as np
import pytest

from aiauv_control.scenario import load_scenario, shipped_scenarios
from aiauv_control.tools.run.closed_loop import ClosedLoop
from aiauv_control.tools.run.links import DirectLink, WireLink, stamp_time
from aiauv_description.messages.wire import InvalidMessage

SERIES = ('t', 'position', 'quat', 'position_d', 'quat_d', 'q', 'q_d', 'thrust', 'command',
          'alloc_error', 'tau', 'est_position')

#: no frame in [2, 3.5) s and [9, 9.3) s: the estimators run on repeated poses; two ticks of
#: latency: the no-pose marker, then no estimate, on the first ticks
DROPOUTS = {'overrides': {'mocap': {'dropout_windows': [2.0, 3.5, 9.0, 9.3], 'latency': 0.02}}}
FAULTS = {'thruster_faults': {'events': [
    {'thruster': 3, 't': 4.0, 'kind': 'stuck_zero'},
    {'thruster': 'thruster_6', 't': 6.005, 'kind': 'loss', 'value': 0.4},
    {'thruster': 1, 't': 8.0, 'kind': 'stuck_at', 'value': 2.5},
    {'thruster': 7, 't': 12.0, 'kind': 'reversed'}]}}


def _scenario(stem: str):
    return [p for p in shipped_scenarios() if p.stem == stem][0]


CASES = [
    ('c_shape_gsta', {}),                                   # law A, ground truth
    ('c_shape_gsta', {'estimator': 'ekf', **DROPOUTS}),     # law A, EKF
    ('c_shape_gsta_hosmo', DROPOUTS),                       # law B, HOSMO
    ('lab_c_shape_gsta_ekf', {**FAULTS, **DROPOUTS}),      # outliers, thruster lag, faults
]


@pytest.mark.parametrize('stem, overrides', CASES, ids=[
    'ground_truth', 'ekf_dropouts', 'hosmo_dropouts', 'lab_ekf_faults'])
def test_direct_link_equals_wire_path(stem, overrides):
    sc = load_scenario(_scenario(stem), {'duration': 20.0, 'seed': 5, **overrides})
    loop = ClosedLoop(sc)
    wire = loop.run(wire_path=True)
    direct = ClosedLoop(sc).run()
    for name in SERIES:
        a, b = getattr(wire, name), getattr(direct, name)
        assert np.array_equal(a, b, equal_nan=True), name
    assert wire.ekf_counters == direct.ekf_counters
    if sc.estimator != 'ground_truth':     # the case exercised what it is meant to
        assert np.isnan(wire.est_position[0]).all()         # no estimate yet
        assert loop.mocap.dropouts > 100                    # 100 Hz frames lost
    if sc.thruster_faults:
        assert (wire.thrust[-1] != wire.command[-1]).any()


def test_round_trip_steps_are_the_wire_parsers():
    """Stamps, quaternion normalisation, field lengths, NaN and no-data markers: each direct
    step returns what build + parse return, or raises where they raise."""
    rng = np.random.default_rng(1)
    w, d = WireLink(), DirectLink()
    names = ['a', 'b', 'c']
    for _ in range(200):
        t = float(rng.uniform(0, 1000)) if rng.random() < 0.5 else round(rng.uniform(0, 900), 2)
        assert w.clock(t)[1] == d.clock(t)[1] == stamp_time(t)
        q = rng.normal(size=4)
        q *= rng.uniform(0.95, 1.05) / np.linalg.norm(q)
        args = (t, rng.normal(size=3), q, rng.normal(size=3), rng.normal(size=3))
        for x, y in zip(w.odometry(*args)[1], d.odometry(*args)[1]):
            assert np.array_equal(x, y)
        js = (t, names, rng.normal(size=3), None, rng.normal(size=3).astype(np.float32))
        pw, pd = w.joint_state(*js)[1], d.joint_state(*js)[1]
        assert pw['velocity'] is None and pd['velocity'] is None
        assert all(np.array_equal(pw[f], pd[f]) for f in ('position', 'effort'))
        tau = rng.normal(size=8)
        assert np.array_equal(w.wrench(t, tau)[1], d.wrench(t, tau)[1])
    bad = [
        lambda link: link.odometry(1.0, [0, 0, math.nan], [0, 0, 0, 1], [0] * 3, [0] * 3),
        lambda link: link.odometry(1.0, [0, 0, 0], [0, 0, 0, 2.0], [0] * 3, [0] * 3),
        lambda link: link.joint_state(1.0, names, [1.0, 2.0]),
        lambda link: link.joint_state(1.0, names, None, required=('position',)),
        lambda link: link.joint_state(1.0, names, [1.0, math.inf, 0.0]),
        lambda link: link.base_reference(1.0, [0] * 3, [0, 0, 0, 1], [0] * 6, [math.nan] * 6),
        lambda link: link.joint_trajectory(1.0, names, [([0.0] * 3, [0.0] * 3, [0.0] * 2)], 1),
    ]
    for case in bad:
        for link in (w, d):
            with pytest.raises(InvalidMessage):
                case(link)
    pts = [([0.0] * 3, [0.0] * 3, [0.0] * 3), ([0.0] * 3, [math.nan] * 3, [0.0] * 3)]
    for link in (w, d):   # the HOSMO's state: an invalid or empty one is "no estimate"
        assert link.joint_trajectory(1.0, names, [], 2, optional=True)[1] is None
        assert link.joint_trajectory(1.0, names, pts, 2, optional=True)[1] is None
        assert link.no_estimate(1.0)[1] is None
