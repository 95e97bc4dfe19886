"""Node test: the allocator as a real subprocess (lockstep: one command and one allocation
error per tick, equal to the core's; NaN wrench rejected, counted, last good held; |f| <= 50 N;
bad parameter file fails naming the key).

The node runs with the pipeline's ready handshake (``ready_env``): the test publishes only after
its ready report (``wait_ready``), once the node's own side of every match holds; what it
published before its publishers matched the test's subscriptions would be lost."""
import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import QoSProfile, ReliabilityPolicy

from aiauv_allocation.allocation import Allocator, load_allocator_params
from aiauv_description.model import build_model
from aiauv_description.ros import message_objects as m
from aiauv_description.ros.node import contract_qos
from aiauv_description.ros.testing import (
    NodeProcess,
    PeerNode,
    diagnostics_counters,
    ready_env,
)
from aiauv_description.vehicle import load_vehicle

pytestmark = pytest.mark.ros

QOS = contract_qos('lockstep')
SPEC = load_vehicle()


def test_allocator_lockstep_matches_core():
    h, n = 0.25, 12                  # 0.25 s ticks: /diagnostics (once per sim second) appears
    # without the plant's health (an undetected fault's allocator): wrench + joint states only
    proc = NodeProcess('aiauv_allocation.allocator_node', 56, ['-p', 'use_thruster_health:=false'],
                       env=ready_env(['thruster_demand', 'allocation_error'],
                                     ['wrench', 'joint_states']))
    peer = PeerNode(56)
    try:
        peer.publisher('wrench', m.TOPICS['wrench'][1], m.TOPICS['wrench'][0], QOS)
        peer.publisher('js', m.TOPICS['joint_states'][1], m.TOPICS['joint_states'][0], QOS)
        peer.subscribe('cmd', m.TOPICS['thruster_demand'][1], m.TOPICS['thruster_demand'][0],
                       QOS)
        peer.subscribe('err', m.TOPICS['allocation_error'][1], m.TOPICS['allocation_error'][0],
                       QOS)
        peer.subscribe('diag', DiagnosticArray, '/diagnostics',
                       QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
        assert peer.wait_ready(proc, '/aiauv/allocator'), proc.output()
        core = Allocator.from_params(build_model(SPEC), load_allocator_params())
        rng = np.random.default_rng(0)
        expected, taus, qs = [], [], []
        for k in range(n):
            t = k * h
            q = np.radians([45, 0, 45, 0, 45, 0, 45, 0]) + rng.normal(0, 0.01, 8)
            tau = rng.normal(0.0, 40.0 if k % 3 else 150.0, 6)       # every third saturates
            msg = m.wrench_stamped(t, tau)
            if k == 5:
                msg.wrench.torque.y = math.nan
                tau = None
            peer.publish('wrench', msg)
            peer.publish('js', m.joint_state(t, SPEC.joint_names, q, np.zeros(8)))
            expected.append(core.step(tau, q))
            taus.append(tau)
            qs.append(q)
        assert peer.spin_until(lambda: len(peer.received['cmd']) == n and
                               len(peer.received['err']) == n, 15.0), proc.output()
        peer.spin_until(lambda: (diagnostics_counters(peer.received['diag'], '/aiauv/allocator')
                                 or {}).get('rejected_wrench') == 1, 5.0)
        for k in range(n):
            cmd, err = peer.received['cmd'][k], peer.received['err'][k]
            assert m.from_stamp(cmd.header.stamp) == pytest.approx(k * h)
            assert list(cmd.name) == SPEC.thruster_names
            f = np.array(cmd.effort)
            assert np.all(np.isfinite(f)) and np.abs(f).max() <= 50.0
            np.testing.assert_allclose(f, expected[k].f, atol=1e-12)
            np.testing.assert_allclose(m.wrench_to_array(err)[1], expected[k].error, atol=1e-12)
        # The NaN tick re-allocates the last good wrench (tick 4's) at tick 5's joint angles.
        fresh = Allocator.from_params(build_model(SPEC), load_allocator_params())
        np.testing.assert_allclose(peer.received['cmd'][5].effort,
                                   fresh.allocate(taus[4], qs[5]).f, atol=1e-12)
        assert expected[5].held
        c = diagnostics_counters(peer.received['diag'], '/aiauv/allocator')
        assert c['rejected_wrench'] == 1 and c['held'] == 1 and c['saturated'] >= 3
    finally:
        proc.stop()
        peer.close()


def test_bad_parameter_files_fail_naming_the_key(tmp_path):
    cases = [('method: lsq', 'method'), ('max_trust: 40.0', 'max_trust'),
             ('thruster_weights: [1.0, 2.0]', 'thruster_weights'),
             ('rank_rel_tol: 2', 'rank_rel_tol')]
    procs = []
    for i, (line, key) in enumerate(cases):
        f = tmp_path / f'bad{i}.yaml'
        f.write_text(f'/**:\n  ros__parameters:\n    {line}\n')
        procs.append((NodeProcess('aiauv_allocation.allocator_node', 57,
                                  ['--params-file', str(f)]), key))
    for proc, key in procs:
        rc = proc.wait(30.0)
        assert rc != 0 and key in proc.output(), proc.output()


def test_allocator_node_reallocates_on_the_plant_health():
    """The effectiveness in thrusters/state (position) of a tick changes that tick's command:
    healthy, then thruster_2 failed (all still actuated: WARN), then thruster_1 failed too (a
    direction lost: ERROR); the degraded status on /diagnostics says which."""
    h = 0.25
    proc = NodeProcess('aiauv_allocation.allocator_node', 15,
                       env=ready_env(['thruster_demand'],
                                     ['wrench', 'joint_states', 'thruster_state']))
    peer = PeerNode(15)
    try:
        for key, topic in (('wrench', 'wrench'), ('js', 'joint_states'),
                           ('ts', 'thruster_state')):
            peer.publisher(key, m.TOPICS[topic][1], m.TOPICS[topic][0], QOS)
        peer.subscribe('cmd', m.TOPICS['thruster_demand'][1], m.TOPICS['thruster_demand'][0],
                       QOS)
        peer.subscribe('diag', DiagnosticArray, '/diagnostics',
                       QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
        assert peer.wait_ready(proc, '/aiauv/allocator'), proc.output()
        core = Allocator.from_params(build_model(SPEC), load_allocator_params())
        q = np.radians([-45, 0, -45, 0, -45, 0, -45, 0])
        tau = np.array([3.0, -2.0, 1.5, 0.4, -0.8, 1.2])
        healths = [np.ones(7), np.array([1, 0, 1, 1, 1, 1, 1.0]),
                   np.array([0, 0, 1, 1, 1, 1, 1.0])]
        expected = []
        for k, e in enumerate(healths):
            peer.publish('wrench', m.wrench_stamped(k * h, tau))
            peer.publish('js', m.joint_state(k * h, SPEC.joint_names, q, np.zeros(8)))
            peer.publish('ts', m.joint_state(k * h, SPEC.thruster_names, e, effort=np.zeros(7)))
            expected.append(core.step(tau, q, (e, np.zeros(7))))
        assert peer.spin_until(lambda: len(peer.received['cmd']) == 3, 15.0), proc.output()

        def statuses():
            return [s for a in peer.received['diag'] for s in a.status
                    if s.name == '/aiauv/allocator/allocation']
        assert peer.spin_until(lambda: len(statuses()) >= 2, 5.0), proc.output()
        f = [np.array(c.effort) for c in peer.received['cmd']]
        for k in range(3):
            np.testing.assert_allclose(f[k], expected[k].f, atol=1e-12)
        assert abs(f[0][1]) > 0.1 and f[1][1] == 0.0 and f[2][0] == f[2][1] == 0.0
        assert not np.allclose(f[0], f[1])
        levels = [s.level[0] if isinstance(s.level, bytes) else s.level for s in statuses()]
        assert levels[:2] == [1, 2], [s.message for s in statuses()]
        assert 'unactuated' in statuses()[1].message
    finally:
        proc.stop()
        peer.close()
