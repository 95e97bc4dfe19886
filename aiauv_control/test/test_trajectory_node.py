"""trajectory node: a real subprocess driven by /clock (ROS_DOMAIN_ID 44-46).

The node runs with the pipeline's ready handshake (``ready_env``): the test publishes only after
its ready report (``wait_ready``), i.e. once the node's own side of every match holds. Messages
published one after the other then reach the node in that order, and it takes a side input
(the setpoint, subscribed first) before its trigger (/clock). Each tick also gets the inputs of
bumpless arming (estimate, joint states, safety/armed true: no restart here; the restart is
tested on the core, test_bumpless_arming.py, and through the pipeline, the equivalence
test's e-stop case)."""
from pathlib import Path

import numpy as np
import pytest
import yaml
from std_msgs.msg import Bool

from aiauv_control.scenario import case, load_scenario, shipped_dir
from aiauv_description.ros import message_objects as m
from aiauv_description.ros.node import contract_qos
from aiauv_description.ros.testing import (
    NodeProcess,
    PeerNode,
    diagnostics_counters,
    ready_env,
    wait_for,
)
from aiauv_description.rotations import euler_to_quat
from aiauv_description.vehicle import load_vehicle

pytestmark = pytest.mark.ros


#: The bumpless-arming inputs the node takes with every /clock.
ARMING = ('estimate', 'joint_states', 'safety_armed')
#: The node's ready handshake: its outputs, and the inputs the tests publish.
READY = ready_env(['reference', 'joint_reference'], [m.CLOCK_TOPIC, 'setpoint', *ARMING])


def _arming_inputs(h, t: float) -> None:
    """Tick ``t``'s estimate and joint states, and a safety/armed true (of the previous tick:
    the prefill serves tick 0, so these run one ahead)."""
    names = load_vehicle().joint_names
    if not h.pubs.get('estimate'):
        for key in ARMING:
            h.publisher(key)
    h.publish('estimate', m.odometry(t, [0.0, 0.0, -1.0], [0, 0, 0, 1.0], [0] * 3, [0] * 3))
    h.publish('joint_states', m.joint_state(t, names, [0.0] * len(names)))
    h.publish('safety_armed', Bool(data=True))


def _params(tmp_path, params):
    f = tmp_path / 'traj.yaml'
    f.write_text(yaml.safe_dump({'/**/trajectory': {'ros__parameters': params}}))
    return f


def test_one_reference_per_clock_matching_the_core_and_runtime_setpoint(tmp_path):
    domain = 45
    scen = shipped_dir() / 'c_shape_moving_head_gsta.yaml'
    proc = NodeProcess('aiauv_control.trajectory_node', domain,
                       params_file=_params(tmp_path, {'scenario_file': str(scen),
                                                      'lockstep_timeout': 10.0}), env=READY)
    h = PeerNode(domain)
    try:
        names = load_vehicle().joint_names
        clock = h.publisher(m.CLOCK_TOPIC)
        setpoint = h.publisher('setpoint')
        for key in ARMING:
            h.publisher(key)
        h.subscribe('reference')
        h.subscribe('joint_reference')
        diag = h.subscribe(m.DIAGNOSTICS_TOPIC)
        assert h.wait_ready(proc, '/aiauv/trajectory'), proc.output()
        local = load_scenario(scen).trajectory()
        times = [0.0, 0.01, 101.0, 125.5]
        for k, t in enumerate(times):
            _arming_inputs(h, t)
            clock.publish(m.clock(t))
            assert h.spin_until(lambda k=k: len(h.received['joint_reference']) == k + 1), \
                proc.output()
        _arming_inputs(h, times[-1])
        clock.publish(b'\x00\x01')      # unreadable: counted, the tick served at the last time
        times.append(times[-1])
        # served before the setpoint goes out (else the setpoint, taken first, would apply at
        # this tick's 125.5 s instead of 130 s)
        assert h.spin_until(lambda: len(h.received['joint_reference']) == 5), proc.output()
        # run-time setpoint: applied from the next tick; an invalid one changes nothing. In
        # lockstep /clock is not paired with the sporadic setpoint: ticks go on without it.
        sp_pos, sp_quat = [0.3, 0.4, -1.1], euler_to_quat([0.0, 0.0, 0.5])
        bad = m.pose_stamped(126.0, sp_pos, sp_quat)
        bad.pose.position.x = float('nan')
        setpoint.publish(m.pose_stamped(126.0, sp_pos, sp_quat))
        setpoint.publish(bad)
        # both taken before the next /clock: the node warns of the invalid one, which came
        # after the valid one on the same topic
        wait_for(lambda: '/aiauv/setpoint rejected (1 so far)' in proc.stderr(), 30.0,
                 f'the invalid setpoint rejected:\n{proc.output()}')
        local.set_setpoint(130.0, sp_pos, sp_quat)
        times += [130.0, 135.0, 250.0]
        for t in times[5:]:
            _arming_inputs(h, t)
            clock.publish(m.clock(t))
        assert h.spin_until(lambda: len(h.received['reference']) == len(times) and
                            len(h.received['joint_reference']) == len(times)), proc.output()
        for msg, jmsg, t in zip(h.received['reference'], h.received['joint_reference'], times):
            r = local.sample(t)
            ts, pos, quat, zeta, zeta_dot = m.base_reference_to_arrays(msg)
            assert abs(ts - t) < 1e-9
            assert np.allclose(pos, r.position, atol=1e-12)
            assert np.allclose(quat, r.quat_xyzw, atol=1e-12)
            assert np.allclose(zeta, r.zeta_d, atol=1e-12)
            assert np.allclose(zeta_dot, r.zeta_d_dot, atol=1e-12)
            _, pts = m.joint_trajectory_to_arrays(jmsg, names)
            assert np.allclose(pts[0][0], r.q_d, atol=1e-12)
            assert np.allclose(pts[0][1], r.q_d_dot, atol=1e-12)
        # the setpoint took effect and is filtered: on its way at 135 s, there at 250 s
        p135 = m.base_reference_to_arrays(h.received['reference'][6])[1]
        p250 = m.base_reference_to_arrays(h.received['reference'][7])[1]
        start = np.array([1.0, -0.5, -1.0])
        assert 0.0 < np.linalg.norm(p135 - sp_pos) < np.linalg.norm(start - sp_pos)
        assert np.allclose(p250, sp_pos, atol=1e-6)
        assert h.spin_until(lambda: (diagnostics_counters(diag, '/aiauv/trajectory') or {})
                            .get('published') == len(times), 5.0)
        c = diagnostics_counters(diag, '/aiauv/trajectory')
        assert c['setpoints'] == 1 and c['rejected_setpoint'] == 1 and c['rejected_clock'] == 1
    finally:
        h.close()
        proc.stop()
        out, err = proc.streams()
    assert proc.returncode == 0, err


def test_bad_scenario_fails_naming_the_key(tmp_path):
    data = {'scenario': case('c_shape', 'gsta').raw}   # resolved
    data['scenario']['reference']['changes'][0]['yaw_dgr'] = 1.0
    bad = tmp_path / 'bad_scenario.yaml'
    bad.write_text(yaml.safe_dump(data))
    proc = NodeProcess('aiauv_control.trajectory_node', 46,
                       params_file=_params(tmp_path, {'scenario_file': str(bad)}))
    try:
        code = proc.wait(30)
    finally:
        proc.stop()
        out, err = proc.streams()
    assert code == 2 and 'yaw_dgr' in err, err


def test_realtime_setpoint_applies_at_the_next_clock_and_a_bad_clock_starts_nothing(tmp_path):
    domain = 44
    proc = NodeProcess('aiauv_control.trajectory_node', domain,
                       params_file=_params(tmp_path, {'mode': 'realtime'}),
                       env=ready_env(['reference'], [m.CLOCK_TOPIC, 'setpoint', *ARMING]))
    h = PeerNode(domain, qos=contract_qos('realtime'))
    try:
        clock, setpoint = h.publisher(m.CLOCK_TOPIC), h.publisher('setpoint')
        for key in ARMING:
            h.publisher(key)
        refs = h.subscribe('reference')
        assert h.wait_ready(proc, '/aiauv/trajectory'), proc.output()
        local = case('c_shape', 'gsta').trajectory()
        _arming_inputs(h, 0.99)                # real time: side inputs, the newest is used
        clock.publish(m.clock(1.0))            # no setpoint yet: the tick runs without one
        assert h.spin_until(lambda: len(refs) == 1), proc.output()
        sp_pos, sp_quat = [0.3, 0.4, -1.1], euler_to_quat([0.0, 0.0, 0.5])
        setpoint.publish(m.pose_stamped(1.5, sp_pos, sp_quat))    # taken before the next clock
        clock.publish(b'\x00\x01')             # real time: a rejected trigger starts nothing
        clock.publish(m.clock(2.0))
        assert h.spin_until(lambda: len(refs) >= 2), proc.output()
        clock.publish(m.clock(2.3))            # on its way to the setpoint applied at 2.0 s
        # a reference from the rejected /clock would come before 2.0 s's: the stamps below
        assert h.spin_until(lambda: len(refs) >= 3), proc.output()
        local.set_setpoint(2.0, sp_pos, sp_quat)
        assert len(refs) == 3
        for msg, t in zip(refs, (1.0, 2.0, 2.3)):
            ts, pos, quat, zeta, _ = m.base_reference_to_arrays(msg)
            r = local.sample(t)
            assert ts == t and np.allclose(pos, r.position, atol=1e-12)
            assert np.allclose(zeta, r.zeta_d, atol=1e-12)
    finally:
        h.close()
        proc.stop()
        out, err = proc.streams()
    assert proc.returncode == 0, err


def _gains_with_misspelt_section(tmp_path) -> Path:
    """A scenario whose gains file names a node that does not exist (`gsta_controler`)."""
    gains = tmp_path / 'gains.yaml'
    gains.write_text('/**/gsta_controler:\n  ros__parameters:\n    k1: [1.0]\n')
    data = {'scenario': case('c_shape', 'gsta').raw}
    data['scenario']['gains_file'] = str(gains)
    f = tmp_path / 'scenario.yaml'
    f.write_text(yaml.safe_dump(data))
    return f


@pytest.mark.parametrize('params, text', [
    ({'time_constant_postion': 5.0}, "unknown parameter(s) ['time_constant_postion']"),  # typo
    ({'time_constant_joints': 'fast'}, "parameter 'time_constant_joints': expected a number"),
    ({'scenario_file': 3}, "parameter 'scenario_file': expected a string"),
    ({'time_constant_attitude': 0.0}, "parameter 'time_constant_attitude'"),
    ('misspelt_gains_section', "section '/**/gsta_controler' matches none of the nodes"),
])
def test_bad_parameter_fails_naming_the_key(tmp_path, params, text):
    if params == 'misspelt_gains_section':
        params = {'scenario_file': str(_gains_with_misspelt_section(tmp_path))}
    proc = NodeProcess('aiauv_control.trajectory_node', 46, params_file=_params(tmp_path, params))
    try:
        code = proc.wait(30)
    finally:
        proc.stop()
        out, err = proc.streams()
    assert code == 2 and text in err, err


def test_wall_ticks_without_any_clock_on_this_computers_time(tmp_path):
    """Vehicle mode: no plant, no /clock; a steady timer ticks, stamped with the ROS time of
    this computer, and the schedule starts at the first tick."""
    import time
    domain = 47
    proc = NodeProcess('aiauv_control.trajectory_node', domain, params_file=_params(
        tmp_path, {'mode': 'realtime', 'tick_source': 'wall', 'tick_period': 0.01}))
    h = PeerNode(domain, qos=contract_qos('realtime'))
    try:
        refs = h.subscribe('reference')
        assert h.spin_until(lambda: len(refs) >= 30, 30.0), proc.output()
        now = time.time()
        stamps = np.array([m.base_reference_to_arrays(r)[0] for r in refs])
        assert abs(stamps[-1] - now) < 1.0             # this computer's clock, not 0-based
        steps = np.diff(stamps)
        assert 0.005 < np.median(steps) < 0.02         # one tick a period (10 ms), jitter aside
    finally:
        h.close()
        proc.stop()
    # the schedule runs from the first tick: with the ROS clock under the test's control
    # (use_sim_time), a first tick at 5000 s and a later one at 5150 s give the schedule at 150 s
    # (the Sec. V C-shape is then on its way to its second setpoint), not at 5150 s (its end)
    proc = NodeProcess('aiauv_control.trajectory_node', domain, params_file=_params(
        tmp_path, {'mode': 'realtime', 'tick_source': 'wall', 'tick_period': 0.01}),
        ros_args=['-p', 'use_sim_time:=true'])
    h = PeerNode(domain, qos=contract_qos('realtime'))
    try:
        clock, refs = h.publisher(m.CLOCK_TOPIC), h.subscribe('reference')
        stamp = lambda r: m.base_reference_to_arrays(r)[0]      # noqa: E731
        for t in (5000.0, 5150.0):
            assert h.spin_until(lambda t=t: (clock.publish(m.clock(t)) or True) and refs
                                and stamp(refs[-1]) == t, 30.0), proc.output()
        local = case('c_shape', 'gsta').trajectory()
        got = m.base_reference_to_arrays(refs[-1])[1]
        assert np.allclose(got, local.sample(150.0).position, atol=1e-9)
        assert not np.allclose(got, local.sample(5150.0).position, atol=1e-3)
    finally:
        h.close()
        proc.stop()
    bad = NodeProcess('aiauv_control.trajectory_node', 46, params_file=_params(
        tmp_path, {'tick_source': 'wall'}))          # lockstep cannot tick on a wall timer
    try:
        code = bad.wait(30)
    finally:
        bad.stop()
    assert code == 2 and 'tick_source' in bad.stderr(), bad.output()
