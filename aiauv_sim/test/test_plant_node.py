"""The plant node, started as a real process: lockstep handshake, bad input, stale commands,
parameter errors, watchdog and SIGINT (docs/interfaces.md, "Lockstep")."""
import math
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import QoSProfile, ReliabilityPolicy

from aiauv_description.ros import message_objects as M
from aiauv_description.ros.node import contract_qos
from aiauv_description.ros.testing import NodeProcess, PeerNode, diagnostics_counters
from aiauv_description.rotations import euler_to_quat
from aiauv_description.vehicle import load_vehicle
from aiauv_sim.plant import Plant, load_plant_params

pytestmark = pytest.mark.ros   # real node processes and DDS traffic
MODULE = 'aiauv_sim.plant_node'
DT_CTRL = 0.01
SPEC = load_vehicle()
JOINTS, THRUSTERS = SPEC.joint_names, SPEC.thruster_names
FAST = ['-p', 'compiled:=false', '-p', 'ready_settle:=0.2']  # no JIT in the node tests
STARTUP = 30.0  # [s] wall: imports + ready barrier on a loaded 2-core machine


def peer_for_plant(domain, mode='lockstep'):
    peer = PeerNode(domain)
    qos = contract_qos(mode)
    peer.subscribe('clock', M.CLOCK_TOPIC[1], M.CLOCK_TOPIC[0], qos)
    for key in ('ground_truth', 'joint_states', 'thruster_state'):
        peer.subscribe(key, M.TOPICS[key][1], M.TOPICS[key][0], qos)
    peer.subscribe('diag', DiagnosticArray, '/diagnostics',
                   QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    peer.cmd = peer.node.create_publisher(M.TOPICS['thruster_command'][1],
                                          M.TOPICS['thruster_command'][0], qos)
    peer.ref = peer.node.create_publisher(M.TOPICS['joints_command'][1],
                                          M.TOPICS['joints_command'][0], qos)
    return peer


def command(t, f, names=THRUSTERS):
    return M.joint_state(t, names, effort=f)


def joint_reference(t, q_d, q_d_dot=None):
    z = np.zeros(len(JOINTS))
    return M.joint_trajectory(t, JOINTS, [(q_d, z if q_d_dot is None else q_d_dot, z)])


def gt(msg):
    """Raw fields of a ground-truth message (the parser would renormalise the quaternion)."""
    p, q = msg.pose.pose.position, msg.pose.pose.orientation
    v, w = msg.twist.twist.linear, msg.twist.twist.angular
    return np.array([p.x, p.y, p.z, q.x, q.y, q.z, q.w, v.x, v.y, v.z, w.x, w.y, w.z])


def test_lockstep_handshake_bad_input_and_same_numbers_as_the_core():
    """Tick k+1 only after the command AND joint reference of tick k; bad commands are
    rejected, counted and served with zero thrust; the published states equal the core's."""
    n_ticks = 7
    proc = NodeProcess(MODULE, 30, FAST + ['-p', f'duration:={n_ticks * DT_CTRL}'])
    peer = peer_for_plant(30)
    try:
        got = peer.received
        assert peer.spin_until(lambda: len(got['ground_truth']) >= 1, STARTUP), proc.output()
        assert peer.spin_until(lambda: len(got['thruster_state']) >= 1, 2.0)
        m = len(THRUSTERS)
        good = [np.array([20.0 * math.sin(k + i) for i in range(m)]) for k in range(n_ticks)]
        sent = [command(k * DT_CTRL, good[k]) for k in range(n_ticks)]
        used = [g.copy() for g in good]
        bad = {1: command(DT_CTRL, [math.nan] + [0.0] * (m - 1)),          # NaN
               2: command(2 * DT_CTRL, [1.0] * (m - 1), THRUSTERS[:-1]),  # missing name
               3: command(3 * DT_CTRL, [1.0] * m, ['nozzle'] + THRUSTERS[1:]),  # unknown name
               4: M.joint_state(4 * DT_CTRL, THRUSTERS, effort=[1.0] * (m + 1))}  # wrong length
        for k, msg in bad.items():
            sent[k], used[k] = msg, np.zeros(m)   # served with ZERO thrust
        q_d = [np.full(len(JOINTS), 0.05 * k) for k in range(n_ticks)]
        refs = [joint_reference(k * DT_CTRL, q_d[k]) for k in range(n_ticks)]
        q_used = list(q_d)
        refs[5] = joint_reference(5 * DT_CTRL, np.full(len(JOINTS), math.inf))
        q_used[5] = q_d[4]                       # bad joint reference: keep the last good q_d
        refs[6] = joint_reference(0.123, q_d[6])  # not tick 6's stamp: counted, still used
        for k in range(n_ticks):
            # the plant waits: nothing of tick k+1 before both inputs of tick k. Absence is
            # what is tested, so these are windows of wall time (0.15 s, 0.3 s), not waits for
            # an event; that tick k+1 then used both inputs the core comparison below shows
            peer.spin_for(0.15 if k < 2 else 0.0)
            assert len(got['ground_truth']) == k + 1
            peer.cmd.publish(sent[k])
            if k < 2:
                peer.spin_for(0.3)
                assert len(got['ground_truth']) == k + 1, 'advanced without the joint reference'
            peer.ref.publish(refs[k])
            assert peer.spin_until(lambda k=k: len(got['ground_truth']) >= k + 2, 10.0), \
                proc.output()
        # the last tick (t = duration) is published, but the plant ends the run only once
        # that tick's inputs are in too (every node has computed it); it does not integrate it
        peer.spin_for(0.3)                     # a window: it does not end within it
        assert proc.poll() is None, 'ended before the last tick was computed'
        peer.cmd.publish(command(n_ticks * DT_CTRL, good[0]))
        peer.ref.publish(joint_reference(n_ticks * DT_CTRL, q_d[-1]))
        assert proc.wait(10.0) == 0, proc.output()     # duration reached: exit 0
        final = lambda: (diagnostics_counters(got['diag'], '/aiauv/plant')  # noqa: E731
                         or {}).get('published') == n_ticks + 1
        peer.spin_until(lambda: final() and all(len(got[key]) == n_ticks + 1 for key in
                                                ('clock', 'joint_states', 'thruster_state')), 3.0)
        for key in ('clock', 'ground_truth', 'joint_states', 'thruster_state'):
            assert len(got[key]) == n_ticks + 1, key
        for k in range(n_ticks + 1):   # every tick message stamped t_k, /clock too
            stamp = M.to_stamp(k * DT_CTRL)
            assert got['clock'][k].clock == stamp
            for key in ('ground_truth', 'joint_states', 'thruster_state'):
                assert got[key][k].header.stamp == stamp, (key, k)
        # the same numbers as the core called with what the node should have used
        plant = Plant(SPEC, load_plant_params(overrides={'compiled': False}))
        plant.reset(np.array([0.0, 0.0, -1.0]), euler_to_quat(np.zeros(3)), np.zeros(len(JOINTS)))
        for k in range(n_ticks + 1):
            s = plant.state()
            assert np.array_equal(gt(got['ground_truth'][k]),
                                  np.concatenate([s.position, s.quat_xyzw, s.v_body, s.w_body]))
            js = M.joint_state_to_arrays(got['joint_states'][k], JOINTS)
            assert np.array_equal(js['position'], s.q) and np.array_equal(js['velocity'], s.q_dot)
            assert np.array_equal(js['effort'], s.tau_joint)
            ts = M.joint_state_to_arrays(got['thruster_state'][k], THRUSTERS, ('effort',))
            assert np.array_equal(ts['effort'], s.thrust)
            if k < n_ticks:
                plant.advance(used[k], q_used[k], np.zeros(len(JOINTS)), DT_CTRL)
        assert np.any(np.abs(plant.state().thrust) > 0.1)  # the commands did act (after lag, delay)
        c = diagnostics_counters(got['diag'], '/aiauv/plant')
        assert c is not None, 'no /diagnostics from the plant'
        assert c['rejected_command'] == 4 and c['rejected_joint_reference'] == 1, c
        assert c['rejected'] == 5 and c['published'] == n_ticks + 1, c
        assert c['stamp_mismatch'] == 1 and c['foreign_publishers'] == 0, c
    finally:
        peer.close()
        proc.stop()


def test_realtime_stale_command_falls_back_to_zero_thrust_and_sigint_exits_0():
    proc = NodeProcess(MODULE, 31, FAST + ['-p', 'mode:=realtime', '-p', 'command_timeout:=0.05'])
    peer = peer_for_plant(31, 'realtime')
    try:
        got = peer.received
        assert peer.spin_until(lambda: len(got['thruster_state']) >= 3, STARTUP), proc.output()
        thrust = lambda: M.joint_state_to_arrays(  # noqa: E731
            got['thruster_state'][-1], THRUSTERS, ('effort',))['effort']
        f = np.full(len(THRUSTERS), 20.0)
        peer.spin_until(lambda: peer.cmd.get_subscription_count() >= 1, 5.0)
        # 20 N on every thruster, fresh every 10 ms of wall time, until it is produced
        # (lag 0.1 s, delay 0.02 s; spin_until bounds the wait on a loaded machine)
        deadline = time.monotonic() + 20.0
        while time.monotonic() < deadline and not np.all(thrust() > 10.0):
            peer.cmd.publish(command(0.0, f))
            peer.spin_for(0.01)
        before = thrust()
        assert np.all(before > 10.0), before
        stale_before = (diagnostics_counters(got['diag'], '/aiauv/plant') or {}).get('stale', 0)
        # no more commands: stale after 0.05 s of wall time -> zero thrust, decaying with the lag
        assert peer.spin_until(lambda: np.all(np.abs(thrust()) < 0.05), 20.0), thrust()
        peer.spin_until(lambda: (diagnostics_counters(got['diag'], '/aiauv/plant') or {}).get(
            'stale', 0) > stale_before, 5.0)
        c = diagnostics_counters(got['diag'], '/aiauv/plant')
        assert c['stale'] > stale_before, c
        assert proc.alive()
        assert proc.sigint() == 0, proc.output()
    finally:
        peer.close()
        proc.stop()


BAD_FILES = [                              # (section, line, key named in the error)
    ('/**/plant', 'control_period: fast', 'control_period'),        # node key, wrong type
    ('/**/plant', 'contol_period: 0.01', 'contol_period'),          # unknown key (a typo)
    ('/aiauv/plant', 'joint_kp: stiff', 'joint_kp'),                # core key, wrong type
    ('/**', 'duration: 10', None),                                  # an integer for a double: ok
    ('/**/plant', 'duration: -1.0', 'duration'),                    # out of range
    ('/**/plant', 'initial_joint_angles: [0.1, 0.2]', 'initial_joint_angles'),  # wrong length
    ('/**/plant', 'mode: fast', 'mode'),
    ('/**/plant', "ready_topics: ['clock:x']", 'ready_topics'),     # not 'topic:N'
]


def test_malformed_parameter_files_fail_start_up_naming_the_key(tmp_path):
    """Started together (each exits before it talks to anyone): exit 2 naming the key."""
    procs = []
    for i, (section, line, key) in enumerate(BAD_FILES):
        f = tmp_path / f'bad{i}.yaml'
        f.write_text(f'{section}:\n  ros__parameters:\n    {line}\n')
        extra = ['-p', 'ready_timeout:=0.5'] if key is None else []   # the good one: exit 1
        procs.append((NodeProcess(MODULE, 32, ['--params-file', str(f)] + FAST + extra), key))
    try:
        for proc, key in procs:
            rc = proc.wait(STARTUP + 30.0)
            if key is None:
                assert rc == 1 and 'ready barrier not passed' in proc.output(), proc.output()
            else:
                assert rc == 2 and f"'{key}'" in proc.stderr(), proc.output()
    finally:
        for proc, _ in procs:
            proc.stop()


def test_a_params_file_without_a_section_for_the_node_is_refused(tmp_path):
    """rcl reads ``plant:`` as ``/plant``: rclpy would give /aiauv/plant nothing of it and the
    node would silently run on its defaults; the node refuses the file instead (exit 2)."""
    f = tmp_path / 'bare.yaml'
    f.write_text('plant:\n  ros__parameters:\n    control_period: 0.02\n')
    proc = NodeProcess(MODULE, 32, ['--params-file', str(f)] + FAST)
    try:
        assert proc.wait(30.0) == 2, proc.output()
        assert "no section matches node '/aiauv/plant'" in proc.stderr(), proc.output()
    finally:
        proc.stop()


def test_lockstep_timeout_names_the_missing_topic():
    proc = NodeProcess(MODULE, 33, FAST + ['-p', 'lockstep_timeout:=1.0'])
    peer = peer_for_plant(33)
    try:
        got = peer.received
        assert peer.spin_until(lambda: len(got['ground_truth']) >= 1, STARTUP), proc.output()
        peer.ref.publish(joint_reference(0.0, np.zeros(len(JOINTS))))  # the command never comes
        assert peer.spin_until(lambda: not proc.alive(), 10.0)
        rc, out = proc.wait(1.0), proc.output()
        assert rc == 1, out
        assert "lockstep timeout: no message on ['/aiauv/thrusters/command']" in out, out
        assert '(tick 0)' in out, out
        assert len(got['ground_truth']) == 1
    finally:
        peer.close()
        proc.stop()


def test_ready_barrier_waits_for_every_ready_topic_and_sigint_exits_0():
    ready = "['thrusters/command','joints/command','ground_truth/odom','mocap/pose']"
    proc = NodeProcess(MODULE, 34, FAST + ['-p', f'ready_topics:={ready}'])
    peer = peer_for_plant(34)
    try:
        got = peer.received
        # everything but mocap/pose matched (the barrier names what it waits for, every 1 s):
        # no tick 0
        assert peer.spin_until(lambda: "ready barrier: waiting for ['/aiauv/mocap/pose']"
                               in proc.stderr(), STARTUP, proc), proc.output()
        assert proc.alive() and len(got['ground_truth']) == 0, proc.output()
        qos = contract_qos('lockstep')
        peer.node.create_publisher(M.TOPICS['mocap'][1], M.TOPICS['mocap'][0], qos)
        peer.subscribe('mocap', M.TOPICS['mocap'][1], M.TOPICS['mocap'][0], qos)
        assert peer.spin_until(lambda: len(got['ground_truth']) == 1, STARTUP), proc.output()
        assert proc.sigint() == 0, proc.output()   # clean exit while waiting for tick 0's inputs
    finally:
        peer.close()
        proc.stop()
