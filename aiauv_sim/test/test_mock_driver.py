"""The mock driver: the driver contract's vehicle side without a vehicle (ROS_DOMAIN_ID 48).

Core: the joints behave as the position-controlled modules they stand for (a critically damped
step response: no overshoot, settled within the time its bandwidth predicts), the thrusters as
the plant's (63 % of a step after one time constant), and a stale command gives zero thrust.
Node: real messages in, joint states and thruster state out, on this computer's clock.
"""
import math
import time

import numpy as np
import pytest

from aiauv_description.ros import message_objects as m
from aiauv_description.ros.node import contract_qos
from aiauv_description.ros.testing import NodeProcess, PeerNode, diagnostics_counters
from aiauv_description.vehicle import load_vehicle
from aiauv_sim.mock_driver import MockDriver, load_mock_driver_params


def _driver(**over):
    p = load_mock_driver_params(overrides=over or None)
    return MockDriver(8, 7, p, (0.1, 1000.0, 50.0)), p


def test_joints_follow_a_step_critically_damped_within_their_bandwidth():
    d, p = _driver(joint_rate_limit=100.0)        # the rate limit out of the way
    step = 0.2
    d.joint_command(np.full(8, step), np.zeros(8))
    q = []
    for k in range(1, 401):
        d.step(k * p.period)
        q.append(d.q[0])
    q = np.array(q)
    w = p.joint_bandwidth
    assert q.max() <= step * (1 + 1e-3)                 # critically damped: no overshoot
    # a critically damped second-order system is within 1 % after (about) 6.6 / w
    t99 = (np.argmax(np.abs(q - step) < 0.01 * step) + 1) * p.period
    assert 0.8 * 6.64 / w < t99 < 1.2 * 6.64 / w


def test_rate_limit_sets_the_slew_of_a_large_step():
    d, p = _driver()
    d.joint_command(np.full(8, 1.0), np.zeros(8))
    for k in range(1, 101):                              # 1 s
        d.step(k * p.period)
    # slewing at its limit for most of the second, so it moved about limit * 1 s, not 1 rad
    assert 0.6 * p.joint_rate_limit < d.q[0] < p.joint_rate_limit


def test_thrust_lag_and_stale_command():
    d, p = _driver()
    d.command(0.0, np.full(7, 20.0))
    f = [d.step(k * p.period)[0] for k in range(1, 11)]  # to 0.1 s = one time constant
    assert abs(f[-1] / 20.0 - (1 - math.exp(-1))) < 0.05
    for k in range(11, 61):          # no new command: stale after 0.2 s, then 0.4 s = 4 T of decay
        f.append(d.step(k * p.period)[0])
    assert d.stale and abs(f[-1]) < 20.0 * math.exp(-3.5)   # to zero, not held at 20 N


@pytest.mark.ros
def test_node_reports_joints_and_thrust_and_zeroes_a_stale_command():
    domain = 48
    spec = load_vehicle()
    proc = NodeProcess('aiauv_sim.mock_driver_node', domain)
    h = PeerNode(domain, qos=contract_qos('realtime'))
    try:
        js, ts = h.subscribe('joint_states'), h.subscribe('thruster_state')
        diag = h.subscribe(m.DIAGNOSTICS_TOPIC)
        cmd, jcmd = h.publisher('thruster_command'), h.publisher('joints_command')
        assert h.spin_until(lambda: len(js) >= 5, 30.0), proc.output()
        assert abs(m.from_stamp(js[-1].header.stamp) - time.time()) < 1.0   # this computer's clock
        target = np.linspace(-0.2, 0.2, spec.n_joints)
        t_end = time.monotonic() + 1.5
        while time.monotonic() < t_end:                  # a 100 Hz command stream for 1.5 s
            now = time.time()
            cmd.publish(m.joint_state(now, spec.thruster_names, effort=np.full(7, 10.0)))
            jcmd.publish(m.joint_trajectory(now, spec.joint_names,
                                            [(target, np.zeros(spec.n_joints),
                                              np.zeros(spec.n_joints))]))
            h.spin_for(0.01)
        f = m.joint_state_to_arrays(ts[-1], spec.thruster_names)['effort']
        q = m.joint_state_to_arrays(js[-1], spec.joint_names)['position']
        assert np.allclose(f, 10.0, atol=0.1)            # settled on the command
        assert np.allclose(q, target, atol=0.02), proc.output()   # the joints went where sent
        n = len(ts)                                      # the stream stops: zero within 0.5 s
        assert h.spin_until(lambda: abs(m.joint_state_to_arrays(
            ts[-1], spec.thruster_names)['effort']).max() < 0.1, 5.0), proc.output()
        assert len(ts) > n
        assert h.spin_until(lambda: (diagnostics_counters(diag, '/aiauv/mock_driver') or {})
                            .get('stale', 0) > 0, 5.0)
    finally:
        h.close()
        proc.stop()
    assert proc.returncode == 0, proc.output()
