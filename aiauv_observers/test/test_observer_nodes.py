"""Node tests: ekf, hosmo and ground_truth_relay as real subprocesses exchanging real messages
(lockstep: one output per tick, equal to the core's; invalid input rejected and counted on
/diagnostics, no NaN published; bad parameter file fails naming the key; lockstep timeout;
real time: a rejected pose publishes nothing). ROS_DOMAIN_ID 50-55 and 58.

Every node runs with the pipeline's ready handshake (``ready_env``) and the test publishes only
after its ready report (``wait_ready``): the graph lists the node's output publisher before that
publisher has matched the test's subscription, and the outputs it sends meanwhile are lost."""
import math

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import QoSProfile, ReliabilityPolicy

from aiauv_description.model import build_model
from aiauv_description.ros import message_objects as m
from aiauv_description.ros.node import contract_qos
from aiauv_description.ros.testing import (
    NodeProcess,
    PeerNode,
    diagnostics_counters,
    ready_env,
)
from aiauv_description.rotations import euler_to_quat
from aiauv_description.vehicle import load_vehicle
from aiauv_observers.ekf import Ekf, load_ekf_params
from aiauv_observers.hosmo import HosmoEstimator, load_hosmo_params

pytestmark = pytest.mark.ros

QOS = contract_qos('lockstep')
DIAG_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
SPEC = load_vehicle()


def odom_values(msg):
    p, o = msg.pose.pose.position, msg.pose.pose.orientation
    tl, ta = msg.twist.twist.linear, msg.twist.twist.angular
    return np.array([p.x, p.y, p.z, o.x, o.y, o.z, o.w, tl.x, tl.y, tl.z, ta.x, ta.y, ta.z]
                    + list(msg.pose.covariance) + list(msg.twist.covariance))


def start(module, domain, params_file=None, outputs=(), inputs=(), ros_args=()):
    """The node, reporting ready once its ``outputs`` and ``inputs`` (topic keys) matched."""
    args = ['--params-file', str(params_file)] if params_file else []
    return NodeProcess(module, domain, [*args, *ros_args], env=ready_env(outputs, inputs))


def pose_at(k, h):
    return (np.array([0.05 * k * h, 0.01 * k * h, -1.0]),
            euler_to_quat([0.0, -0.17, 0.1 + 0.02 * k * h]))


@pytest.fixture
def peer_factory():
    peers, procs = [], []

    def make(domain, module, outputs, inputs, params_file=None):
        proc = start(module, domain, params_file, outputs, inputs)
        peer = PeerNode(domain)
        peers.append(peer)
        procs.append(proc)
        return proc, peer
    yield make
    for p in procs:
        p.stop()
    for p in peers:
        p.close()


def test_ground_truth_relay(peer_factory):
    proc, peer = peer_factory(50, 'aiauv_observers.ground_truth_relay_node', ['estimate'],
                              ['ground_truth'])
    peer.publisher('gt', m.TOPICS['ground_truth'][1], m.TOPICS['ground_truth'][0], QOS)
    peer.subscribe('est', m.TOPICS['estimate'][1], m.TOPICS['estimate'][0], QOS)
    peer.subscribe('diag', DiagnosticArray, '/diagnostics', DIAG_QOS)
    assert peer.wait_ready(proc, '/aiauv/ground_truth_relay'), proc.output()
    sent = []
    for k in range(8):
        pos, quat = pose_at(k, 0.5)
        v = [0.1, 0.0, 0.01 * k]
        if k == 4:
            pos = [math.nan, 0.0, -1.0]
        msg = m.odometry(0.5 * k, pos, quat, v, [0.0, 0.0, 0.02])
        sent.append(msg)
        peer.publish('gt', msg)
    assert peer.spin_until(lambda: len(peer.received['est']) == 8, 15.0), proc.output()
    peer.spin_until(lambda: (diagnostics_counters(peer.received['diag'],
                                                  '/aiauv/ground_truth_relay') or {})
                    .get('rejected_invalid') == 1, 5.0)
    out = peer.received['est']
    for k, msg in enumerate(out):
        assert m.from_stamp(msg.header.stamp) == pytest.approx(0.5 * k)
        assert np.all(np.isfinite(odom_values(msg)))
        ref = sent[3] if k == 4 else sent[k]           # the NaN tick repeats the last good one
        np.testing.assert_allclose(odom_values(msg)[:13], odom_values(ref)[:13], atol=1e-12)
        assert msg.header.frame_id == 'world'
    assert diagnostics_counters(peer.received['diag'],
                                '/aiauv/ground_truth_relay')['rejected_invalid'] == 1


def test_ekf_node_lockstep_matches_core(peer_factory):
    h, n = 0.1, 25              # long ticks so that /diagnostics (once per sim second) appears
    proc, peer = peer_factory(51, 'aiauv_observers.ekf_node', ['estimate'],
                              ['mocap', 'joint_states'])
    peer.publisher('mocap', m.TOPICS['mocap'][1], m.TOPICS['mocap'][0], QOS)
    peer.publisher('js', m.TOPICS['joint_states'][1], m.TOPICS['joint_states'][0], QOS)
    peer.subscribe('est', m.TOPICS['estimate'][1], m.TOPICS['estimate'][0], QOS)
    peer.subscribe('diag', DiagnosticArray, '/diagnostics', DIAG_QOS)
    assert peer.wait_ready(proc, '/aiauv/ekf'), proc.output()
    core = Ekf(load_ekf_params())
    expected = []
    for k in range(n):
        t = k * h
        if k == 0:
            mocap, meas = m.pose_stamped(0.0, [0, 0, 0], [0, 0, 0, 1], frame_id=''), None
        else:
            pos, quat = pose_at(k - 1, h)
            if k == 8:
                pos = pos + np.array([0.2, 0.0, 0.0])          # outlier
            mocap = m.pose_stamped(t - h, pos, quat)
            meas = (t - h, pos, quat)
            if k == 5:
                mocap.pose.position.x = math.nan               # invalid: rejected, counted
                meas = None
        peer.publish('mocap', mocap)
        peer.publish('js', m.joint_state(t, SPEC.joint_names, np.zeros(8), np.zeros(8)))
        expected.append(core.step(t, meas))
    assert peer.spin_until(lambda: len(peer.received['est']) == n, 15.0), proc.output()
    peer.spin_until(lambda: (diagnostics_counters(peer.received['diag'], '/aiauv/ekf') or {})
                    .get('rejected_outlier') == 1, 5.0)
    out = peer.received['est']
    assert out[0].header.frame_id == ''                     # no estimate yet: the marker
    for k in range(1, n):
        assert out[k].header.frame_id == 'world'
        assert m.from_stamp(out[k].header.stamp) == pytest.approx(k * h)
        vals = odom_values(out[k])
        assert np.all(np.isfinite(vals))
        e = expected[k]
        ref = m.odometry(k * h, e.position, e.quat_xyzw, e.v_body, e.w_body, e.P_pose, e.P_twist)
        np.testing.assert_allclose(vals, odom_values(ref), rtol=0, atol=1e-12)
    c = diagnostics_counters(peer.received['diag'], '/aiauv/ekf')
    assert c['rejected_invalid'] == 1 and c['rejected_outlier'] == 1 and c['no_data'] == 1


def test_hosmo_node_lockstep_layout_and_core(peer_factory):
    h, n = 0.01, 12
    proc, peer = peer_factory(52, 'aiauv_observers.hosmo_node', ['estimate', 'hosmo'],
                              ['mocap', 'joint_states', 'wrench'])
    for key, topic in (('mocap', 'mocap'), ('js', 'joint_states'), ('wrench', 'wrench')):
        peer.publisher(key, m.TOPICS[topic][1], m.TOPICS[topic][0], QOS)
    peer.subscribe('est', m.TOPICS['estimate'][1], m.TOPICS['estimate'][0], QOS)
    peer.subscribe('hosmo', m.TOPICS['hosmo'][1], m.TOPICS['hosmo'][0], QOS)
    assert peer.wait_ready(proc, '/aiauv/hosmo'), proc.output()
    core = HosmoEstimator(build_model(SPEC), load_hosmo_params())
    q = np.radians([45, 0, 45, 0, 45, 0, 45, 0])
    rng = np.random.default_rng(0)
    expected, tau_prev = [], np.zeros(6)
    for k in range(n):
        t = k * h
        pos, quat = pose_at(k, h)
        tq = rng.normal(0.0, 1.0, 8)
        js = m.joint_state(t, SPEC.joint_names, q, np.zeros(8), tq)
        q_in = q
        if k == 6:
            js.position[2] = math.nan                          # rejected, joints predicted
            q_in = tq_in = None
        else:
            tq_in = tq
        peer.publish('mocap', m.pose_stamped(t, pos, quat))
        peer.publish('js', js)
        expected.append(core.step(t, (t, pos, quat), q_in, tq_in, tau_prev))
        tau_prev = rng.normal(0.0, 5.0, 6)
        if k < n - 1:
            peer.publish('wrench', m.wrench_stamped(t, tau_prev))  # wrench of tick k -> tick k+1
    assert peer.spin_until(lambda: len(peer.received['hosmo']) == n and
                           len(peer.received['est']) == n, 15.0), proc.output()
    for k in range(n):
        traj = peer.received['hosmo'][k]
        assert list(traj.joint_names) == SPEC.state_names and len(traj.points) == 2
        assert all(p.time_from_start.sec == 0 and p.time_from_start.nanosec == 0
                   for p in traj.points)
        _, pts = m.joint_trajectory_to_arrays(traj, SPEC.state_names, n_points=2)
        hx = expected[k].hosmo
        for got, want in zip(pts[0] + pts[1], (hx.x1_hat, hx.x2_hat, hx.x3_hat, hx.z1, hx.z2,
                                                hx.z3)):
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
        odom = peer.received['est'][k]
        vals = odom_values(odom)
        assert np.all(np.isfinite(vals)) and odom.header.frame_id == 'world'
        np.testing.assert_allclose(vals[0:3], expected[k].position, atol=1e-12)
        np.testing.assert_allclose(vals[7:10], expected[k].v_body, atol=1e-12)


def test_bad_parameter_files_fail_naming_the_key(tmp_path):
    # A typo'd key or a wrongly typed value: exit 2 at start-up, the key named.
    ekf, hosmo = 'aiauv_observers.ekf_node', 'aiauv_observers.hosmo_node'
    cases = [(ekf, 'gate_probabilty: 0.99', 'gate_probabilty'),             # typo
             (ekf, 'position_noise_std: fine', 'position_noise_std'),       # type
             (hosmo, 'substep: 2', 'substep'),                              # typo
             (hosmo, 'L: fast', "'L'"),                                     # type
             (hosmo, 'L: [0.1, 0.2]', "'L'"),                               # not 1 or 14
             ('aiauv_observers.ground_truth_relay_node', 'lockstep_timeout: soon',
              'lockstep_timeout')]
    procs = []
    for i, (module, line, key) in enumerate(cases):
        f = tmp_path / f'bad{i}.yaml'
        # rcl matches '/**' (or '/aiauv/<node>'), not a bare '<node>:', to /aiauv/<node>.
        f.write_text(f'/**:\n  ros__parameters:\n    {line}\n')
        procs.append((NodeProcess(module, 53, ['--params-file', str(f)]), key))
    for proc, key in procs:
        rc = proc.wait(30.0)
        assert rc == 2 and key in proc.stderr(), proc.output()


def test_lockstep_timeout_names_missing_topic(tmp_path):
    f = tmp_path / 'hosmo.yaml'
    f.write_text('/aiauv/hosmo:\n  ros__parameters:\n    lockstep_timeout: 1.0\n')
    proc = NodeProcess('aiauv_observers.hosmo_node', 54, ['--params-file', str(f)])
    peer = PeerNode(54)
    try:
        peer.publisher('mocap', m.TOPICS['mocap'][1], m.TOPICS['mocap'][0], QOS)
        assert peer.wait_matched(proc), proc.output()
        peer.publish('mocap', m.pose_stamped(0.0, [0, 0, -1], [0, 0, 0, 1]))
        peer.spin_until(lambda: proc.proc.poll() is not None, 15.0)
        rc = proc.wait(5.0)
        assert rc != 0
        assert 'joint_states' in proc.output() and 'timeout' in proc.output(), proc.output()
    finally:
        proc.stop()
        peer.close()


def test_hosmo_node_realtime_computes_on_mocap(tmp_path):
    # Real time: every mocap/pose triggers a step with the newest joint_states and wrench.
    f = tmp_path / 'rt.yaml'
    # L as one number, as a gain file may write it (declared as the double array [0.01])
    f.write_text("/**:\n  ros__parameters:\n    mode: realtime\n    L: 0.01\n")
    proc = start('aiauv_observers.hosmo_node', 55, f, ['hosmo'], ['mocap', 'joint_states'])
    peer = PeerNode(55)
    qos = contract_qos('realtime')
    try:
        for key, topic in (('mocap', 'mocap'), ('js', 'joint_states')):
            peer.publisher(key, m.TOPICS[topic][1], m.TOPICS[topic][0], qos)
        peer.subscribe('hosmo', m.TOPICS['hosmo'][1], m.TOPICS['hosmo'][0], qos)
        assert peer.wait_ready(proc, '/aiauv/hosmo'), proc.output()
        # published before the poses (a trigger without joint states yet starts nothing):
        # matched both ways, one transport, so it is in the node's reader first, and a node
        # takes a side input before its trigger (subscribed last)
        peer.publish('js', m.joint_state(0.0, SPEC.joint_names, np.zeros(8), np.zeros(8)))
        for k in range(5):
            pos, quat = pose_at(k, 0.01)
            peer.publish('mocap', m.pose_stamped(0.01 * k, pos, quat))
        assert peer.spin_until(lambda: len(peer.received['hosmo']) == 5, 10.0), proc.output()
        assert all(len(t.points) == 2 for t in peer.received['hosmo'])
    finally:
        proc.stop()
        peer.close()


def test_ekf_node_realtime_rejected_pose_publishes_nothing():
    # Real time: a rejected (NaN) pose starts nothing; the "no data" marker and a valid pose
    # each give one estimate (no estimate yet / the first fused pose).
    proc = start('aiauv_observers.ekf_node', 58, None, ['estimate'], ['mocap', 'joint_states'],
                 ['-p', 'mode:=realtime'])
    peer = PeerNode(58)
    qos = contract_qos('realtime')
    try:
        for key, topic in (('mocap', 'mocap'), ('js', 'joint_states')):
            peer.publisher(key, m.TOPICS[topic][1], m.TOPICS[topic][0], qos)
        peer.subscribe('est', m.TOPICS['estimate'][1], m.TOPICS['estimate'][0], qos)
        peer.subscribe('diag', DiagnosticArray, '/diagnostics', DIAG_QOS)
        assert peer.wait_ready(proc, '/aiauv/ekf'), proc.output()
        # joint states (the clock) published before each pose are taken before it: matched
        # both ways, one transport, and a node takes a side input before its trigger
        peer.publish('js', m.joint_state(1.0, SPEC.joint_names, np.zeros(8), np.zeros(8)))
        pos, quat = pose_at(0, 0.01)
        bad = m.pose_stamped(1.0, pos, quat)
        bad.pose.orientation.w = math.nan
        peer.publish('mocap', bad)
        # the marker after it on the same topic: the first estimate is the marker's, so the
        # rejected pose published nothing (one estimate from it would come first)
        peer.publish('mocap', m.pose_stamped(0.0, [0, 0, 0], [0, 0, 0, 1], frame_id=''))
        assert peer.spin_until(lambda: len(peer.received['est']) >= 1, 10.0), proc.output()
        assert peer.received['est'][0].header.frame_id == '', proc.output()
        # the counters go out once per (stamp) second: the next tick at 2 s publishes them
        peer.publish('js', m.joint_state(2.0, SPEC.joint_names, np.zeros(8), np.zeros(8)))
        peer.publish('mocap', m.pose_stamped(1.5, pos, quat))
        assert peer.spin_until(lambda: len(peer.received['est']) >= 2, 10.0), proc.output()
        counters = lambda: diagnostics_counters(peer.received['diag'], '/aiauv/ekf') or {}
        assert peer.spin_until(lambda: counters().get('published') == 2, 5.0), proc.output()
        assert len(peer.received['est']) == 2, proc.output()   # nothing else came meanwhile
        marker, est = peer.received['est']
        assert marker.header.frame_id == '' and est.header.frame_id == 'world'
        assert m.from_stamp(est.header.stamp) == pytest.approx(2.0)   # the tick time
        c = counters()
        assert c['rejected_invalid'] == 1 and c['no_data'] == 1, c
    finally:
        proc.stop()
        peer.close()
