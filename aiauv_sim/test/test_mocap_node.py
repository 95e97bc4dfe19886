"""The mocap node as a real process: one mocap/pose per ground-truth tick, the same frames as
the core, the no-data marker, rejected input (lockstep: served; real time: nothing), counters
on /diagnostics, no watchdog on its single input, parameter errors, SIGINT.

The node runs with the pipeline's ready handshake (``READY``): the test publishes only after its
ready report, once the node's own side of every match holds (the graph shows its publisher
earlier, and what it published before its match was lost)."""
import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import QoSProfile, ReliabilityPolicy

from aiauv_description.ros import message_objects as M
from aiauv_description.ros.node import contract_qos
from aiauv_description.ros.testing import (
    NodeProcess,
    PeerNode,
    diagnostics_counters,
    ready_env,
)
from aiauv_sim.mocap import Mocap, load_mocap_params

pytestmark = pytest.mark.ros   # real node processes and DDS traffic
MODULE = 'aiauv_sim.mocap_node'
DT = 0.01
STARTUP = 30.0
Q0 = np.array([0.0, 0.0, 0.0, 1.0])
READY = ready_env(['mocap'], ['ground_truth'])


def peer_for_mocap(domain):
    peer = PeerNode(domain)
    qos = contract_qos('lockstep')
    peer.subscribe('mocap', M.TOPICS['mocap'][1], M.TOPICS['mocap'][0], qos)
    peer.subscribe('diag', DiagnosticArray, '/diagnostics',
                   QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    peer.gt = peer.node.create_publisher(M.TOPICS['ground_truth'][1],
                                         M.TOPICS['ground_truth'][0], qos)
    return peer


def matched(peer, proc):
    """Both sides of both matches (the node's ready report)."""
    return peer.wait_ready(proc, '/aiauv/mocap', STARTUP)


def path(k):
    """Inside the volume, out through the x = +5 m wall for ticks 40-59, back inside."""
    x = 5.5 if 40 <= k < 60 else 4.0 + 0.01 * (k % 40)
    return np.array([x, 0.2, -0.7])


def test_one_pose_per_tick_equal_to_the_core():
    n = 110  # crosses t = 1 s, so /diagnostics is published after the excursion
    args = ['-p', 'seed:=4', '-p', 'outlier_probability:=0.05', '-p', 'latency:=0.02']
    proc = NodeProcess(MODULE, 35, args, env=READY)
    peer = peer_for_mocap(35)
    try:
        assert matched(peer, proc), proc.output()
        got = peer.received['mocap']
        bad_tick = 80
        # n ticks and one more: the (n+1)-th pose is the answer to tick n, so each of the n
        # ticks had exactly one (the node publishes in tick order, on one publisher)
        for k in range(n + 1):
            msg = M.odometry(k * DT, path(k), Q0, np.zeros(3), np.zeros(3))
            if k == bad_tick:
                msg.pose.pose.position.x = math.nan   # rejected, the tick still served
            peer.gt.publish(msg)
            peer.spin_for(0.0)
        assert peer.spin_until(lambda: len(got) >= n + 1, 10.0), (len(got), proc.output())
        assert len(got) == n + 1                      # exactly one message per tick
        # the counters of t = 1 s (tick 100, its 101st pose), published with that tick
        counters = lambda: diagnostics_counters(peer.received['diag'], '/aiauv/mocap') or {}
        assert peer.spin_until(lambda: counters().get('published', 0) >= 101, 10.0), counters()
        # the same frames as the core with the same parameters and seed
        core = Mocap(load_mocap_params(overrides={'outlier_probability': 0.05,
                                                  'latency': 0.02}), 4)
        last = None
        for k, msg in enumerate(got):
            if k == bad_tick:  # "no new data": the previous message again
                assert msg.header == last.header and msg.pose == last.pose
                continue
            out = core.step(k * DT, path(k), Q0)
            if not out.has_data:
                assert msg.header.frame_id == '' and M.stamp_ns(msg.header.stamp) == 0
                assert msg.pose.orientation.w == 1.0
            else:
                assert msg.header.frame_id == 'world'
                assert msg.header.stamp == M.to_stamp(out.stamp)
                p, q = msg.pose.position, msg.pose.orientation
                assert np.array_equal([p.x, p.y, p.z], out.position)
                assert np.array_equal([q.x, q.y, q.z, q.w], out.quat)
            last = msg
            if k == 100:
                at_1s = core.dropouts, core.outliers
        assert [M.stamp_ns(m.header.stamp) for m in got[:2]] == [0, 0]   # latency 2 ticks
        # during the excursion the stamp stays at the last frame seen inside
        assert all(M.from_stamp(got[k].header.stamp) == M.from_stamp(got[41].header.stamp)
                   for k in range(42, 62))
        c = counters()
        assert c['rejected'] == 1 and c['dropouts'] == at_1s[0] == 20, c
        assert c['outliers'] == at_1s[1] and c['published'] == 101, c
        assert at_1s[1] > 0
        assert proc.sigint() == 0, proc.output()
    finally:
        peer.close()
        proc.stop()


def test_single_input_has_no_watchdog_and_bad_parameters_exit_2(tmp_path):
    """One input: a tick is never half complete, so no timeout (the plant names a stall)."""
    proc = NodeProcess(MODULE, 36, ['-p', 'lockstep_timeout:=0.5'], env=READY)
    typo = tmp_path / 'typo.yaml'
    typo.write_text('/**/mocap:\n  ros__parameters:\n    ratee: 100.0\n')
    bad = [(NodeProcess(MODULE, 36, ['-p', 'rate:=30.0']), 'rate'),   # does not divide 100 Hz
           (NodeProcess(MODULE, 36, ['-p', 'seed:=-1']), 'seed'),
           (NodeProcess(MODULE, 36, ['--params-file', str(typo)]), 'ratee')]
    peer = peer_for_mocap(36)
    try:
        assert matched(peer, proc), proc.output()
        peer.gt.publish(M.odometry(0.0, path(0), Q0, np.zeros(3), np.zeros(3)))
        assert peer.spin_until(lambda: len(peer.received['mocap']) == 1, 10.0), proc.output()
        # time is the property here: still running 3 timeouts (0.5 s) after its input
        peer.spin_for(1.5)
        assert proc.alive() and len(peer.received['mocap']) == 1, proc.output()
        for b, key in bad:
            assert b.wait(STARTUP) == 2 and f"'{key}'" in b.stderr(), b.output()
        assert proc.sigint() == 0, proc.output()
    finally:
        peer.close()
        proc.stop()
        for b, _ in bad:
            b.stop()


def test_realtime_rejected_ground_truth_publishes_nothing():
    proc = NodeProcess(MODULE, 35, ['-p', 'mode:=realtime'], env=READY)
    peer = peer_for_mocap(35)
    try:
        assert matched(peer, proc), proc.output()
        got = peer.received['mocap']
        for k in range(6):                   # 0.4 s ticks: /diagnostics at 0, 1.2 and 2.0 s
            msg = M.odometry(0.4 * k, path(k), Q0, np.zeros(3), np.zeros(3))
            if k == 2:
                msg.pose.pose.orientation.w = 3.0   # not a unit quaternion: rejected
            peer.gt.publish(msg)
            n = k + (k < 2)                  # poses expected so far
            assert peer.spin_until(lambda n=n: len(got) >= n, 5.0), proc.output()
        # the node's counters of its last tick (2.0 s): 5 poses for the 5 valid inputs, so
        # nothing for the rejected one; and 5 arrived
        counters = lambda: diagnostics_counters(peer.received['diag'], '/aiauv/mocap') or {}
        assert peer.spin_until(lambda: counters().get('published', 0) >= 5, 10.0), counters()
        c = counters()
        assert c['rejected'] == 1 and c['published'] == 5, c
        assert len(got) == 5
        assert proc.sigint() == 0, proc.output()
    finally:
        peer.close()
        proc.stop()
