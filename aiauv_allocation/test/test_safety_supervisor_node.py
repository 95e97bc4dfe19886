"""Node test: the safety supervisor as a real subprocess, driven through real messages and its
real services.

Lockstep: one command, one joint command and one ``safety/armed`` per tick; disarmed at start
(the file's default), armed by ``safety/arm``, zero thrust from the tick after
``safety/estop`` returns and latched until re-armed; ``safety/stop`` from two publishers (no
foreign-publisher stop of the run) stops it too; a NaN demand and a malformed stop message
are rejected and counted, nothing non-finite goes out. Real time: the watchdog publishes zero
thrust while no demand arrives."""
from __future__ import annotations

import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Bool
from std_srvs.srv import SetBool, Trigger

from aiauv_description.ros import message_objects as m
from aiauv_description.ros.node import contract_qos
from aiauv_description.ros.testing import NodeProcess, PeerNode, diagnostics_counters, ready_env
from aiauv_description.vehicle import load_vehicle

pytestmark = pytest.mark.ros
SPEC, QOS = load_vehicle(), contract_qos('lockstep')
NODE = '/aiauv/safety_supervisor'
INPUTS = ('joint_states', 'mocap', 'joint_reference', 'thruster_demand')
OUTPUTS = ('thruster_command', 'joints_command', 'safety_armed', 'safety_state')
Q_D = np.radians([-45, 0, -45, 0, -45, 0, -45, 0])
DEMAND = np.linspace(-6.0, 6.0, SPEC.n_thrusters)       # [N] within one tick's rate step


def _peer(domain: int, qos) -> PeerNode:
    peer = PeerNode(domain, qos=qos)
    for key in INPUTS:
        peer.publisher(key, m.TOPICS[key][1], m.TOPICS[key][0])
    for key in OUTPUTS:
        peer.subscribe(key, m.TOPICS[key][1], m.TOPICS[key][0])
    peer.subscribe('diag', DiagnosticArray, '/diagnostics',
                   QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE))
    return peer


def _send(peer: PeerNode, t: float, demand=DEMAND) -> None:
    nj = SPEC.n_joints
    peer.publish('joint_states', m.joint_state(t, SPEC.joint_names, Q_D, np.zeros(nj)))
    peer.publish('mocap', m.pose_stamped(max(0.0, t - 0.01), [0.0, 0.0, -0.6], [0, 0, 0, 1.0]))
    peer.publish('joint_reference', m.joint_trajectory(t, SPEC.joint_names,
                                                       [(Q_D, np.zeros(nj), np.zeros(nj))]))
    peer.publish('thruster_demand', m.joint_state(t, SPEC.thruster_names, effort=demand))


def _call(peer: PeerNode, client, request):
    assert client.wait_for_service(timeout_sec=20.0)
    future = client.call_async(request)
    assert peer.spin_until(future.done, 20.0)
    return future.result()


def _stop_by_topic(peer: PeerNode, pub, bad_stop, step, arm) -> None:
    """safety/stop true from ``pub`` (after a malformed one): zero thrust from the tick it is
    delivered at, latched, until re-armed."""
    bad_stop.publish(b'\x00\x01\x00\x00\x07\x00\x00\x00')   # not a bool: rejected, counted
    pub.publish(Bool(data=True))
    for _ in range(20):                          # applied at a tick once delivered
        if np.all(step() == 0.0):
            break
    assert not peer.received['safety_armed'][-1].data
    assert np.all(step() == 0.0)                 # latched
    assert _call(peer, arm, SetBool.Request(data=True)).success
    np.testing.assert_array_equal(step(), DEMAND)


def _assert_finite(peer: PeerNode) -> None:
    """Nothing non-finite went out."""
    for key in ('thruster_command', 'joints_command'):
        for msg in peer.received[key]:
            values = msg.effort if key == 'thruster_command' else msg.points[0].positions
            assert all(map(math.isfinite, values))


def test_supervisor_lockstep_arm_estop_stop_topic_and_bad_input():
    h = 0.25                       # [s] between ticks: /diagnostics (once a simulated second)
    proc = NodeProcess('aiauv_allocation.safety.supervisor_node', 23, [],
                       env=ready_env(OUTPUTS, INPUTS))
    peer = _peer(23, QOS)
    try:
        stop_a = peer.node.create_publisher(Bool, 'safety/stop', QOS)
        stop_b = peer.node.create_publisher(Bool, 'safety/stop', QOS)
        bad_stop = peer.node.create_publisher(Bool, 'safety/stop', QOS)
        arm = peer.node.create_client(SetBool, 'safety/arm')
        estop = peer.node.create_client(Trigger, 'safety/estop')
        assert peer.wait_ready(proc, NODE), proc.output()
        k = 0

        def step(demand=DEMAND) -> np.ndarray:
            nonlocal k
            _send(peer, k * h, demand)
            k += 1
            assert peer.spin_until(lambda: len(peer.received['safety_armed']) == k, 15.0,
                                   proc), proc.output()
            assert peer.spin_until(lambda: len(peer.received['thruster_command']) == k and
                                   len(peer.received['joints_command']) == k, 15.0, proc)
            return np.array(peer.received['thruster_command'][-1].effort)

        for _ in range(2):                               # disarmed: the file's default
            assert np.all(step() == 0.0) and not peer.received['safety_armed'][-1].data
        assert _call(peer, arm, SetBool.Request(data=True)).success
        for _ in range(2):
            np.testing.assert_array_equal(step(), DEMAND)
            assert peer.received['safety_armed'][-1].data
        assert _call(peer, estop, Trigger.Request()).success
        for _ in range(2):                               # from the next tick, latched
            assert np.all(step() == 0.0) and not peer.received['safety_armed'][-1].data
        assert _call(peer, arm, SetBool.Request(data=True)).success
        np.testing.assert_array_equal(step(), DEMAND)
        nan = DEMAND.copy()
        nan[3] = math.nan
        assert np.all(step(nan) == 0.0)                 # rejected: a stale command, this tick
        np.testing.assert_array_equal(step(), DEMAND)   # and back by itself
        for pub in (stop_a, stop_b):                     # the e-stop topic, two publishers
            _stop_by_topic(peer, pub, bad_stop, step, arm)
        t_report = math.floor((k - 1) * h) + 1.0        # the counters' next whole second
        while (k - 1) * h < t_report:
            step()
        _assert_finite(peer)
        expected = ['disarmed: disarmed', 'armed', 'stopped: e-stop', 'armed',
                    'stopped: stale command', 'armed', 'stopped: e-stop', 'armed',
                    'stopped: e-stop', 'armed']

        def changes() -> list:     # the state at each transition (a second's report repeats)
            states = [s.message for a in peer.received['safety_state'] for s in a.status]
            return [s for i, s in enumerate(states) if i == 0 or s != states[i - 1]]
        assert peer.spin_until(lambda: changes() == expected, 10.0), changes()
        assert peer.spin_until(lambda: (diagnostics_counters(peer.received['diag'], NODE) or {})
                               .get('published') == k, 10.0), peer.received['diag']
        c = diagnostics_counters(peer.received['diag'], NODE)
        assert c['rejected_demand'] == 1 and c['rejected_stop'] == 2 and c['estops'] == 3, c
        assert c['stop_requests'] == 2, c
        assert c['arms'] == 4 and c['transitions'] == len(expected) - 1, c
        assert c['foreign_publishers'] == 0 and proc.alive(), proc.output()
    finally:
        proc.stop()
        peer.close()


def test_supervisor_realtime_watchdog_zeroes_a_silent_demand():
    qos = contract_qos('realtime')
    proc = NodeProcess('aiauv_allocation.safety.supervisor_node', 24,
                       ['-p', 'mode:=realtime', '-p', 'armed_at_start:=true'],
                       env=ready_env(OUTPUTS[:2], INPUTS))
    peer = _peer(24, qos)
    try:
        assert peer.wait_ready(proc, NODE), proc.output()
        cmds = peer.received['thruster_command']
        _send(peer, 0.0)                     # one demand: its command
        assert peer.spin_until(lambda: len(cmds) >= 1, 10.0, proc), proc.output()
        np.testing.assert_array_equal(cmds[0].effort, DEMAND)
        # then silence: the watchdog's zero commands, once a control period
        assert peer.spin_until(lambda: len(cmds) > 5, 10.0, proc), proc.output()
        assert all(np.all(np.array(c.effort) == 0.0) for c in cmds[1:])
    finally:
        proc.stop()
        peer.close()
