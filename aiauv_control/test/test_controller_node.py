"""gsta_controller node: a real subprocess fed real messages in lockstep (ROS_DOMAIN_ID 41-43).

The node runs with the pipeline's ready handshake (``ready_env``): the test publishes only after
its ready report (``wait_ready``), i.e. once the node's own side of every match holds."""
import numpy as np
import pytest
import yaml
from std_msgs.msg import Bool

from aiauv_control.controller import Controller, load_controller_params
from aiauv_control.law_io import BaseReference, Estimate, JointMeasurement, JointReference
from aiauv_description.ros import message_objects as m
from aiauv_description.ros.testing import NodeProcess, PeerNode, ready_env
from aiauv_description.rotations import euler_to_quat
from aiauv_description.vehicle import load_vehicle

pytestmark = pytest.mark.ros


def write_params(tmp_path, params, name='p.yaml'):
    f = tmp_path / name
    # a bare 'gsta_controller:' key would not match the node /aiauv/gsta_controller
    f.write_text(yaml.safe_dump({'/**/gsta_controller': {'ros__parameters': params}}))
    return f


def tick_inputs(k, t, nj):
    pos = np.array([0.2 + 0.01 * k, -0.1, -1.0])
    quat = euler_to_quat([0.05, -0.02, 0.1 + 0.01 * k])
    v, w = np.array([0.01, 0.0, -0.01]), np.array([0.0, 0.01, 0.02])
    ref = (np.array([0.0, 0.0, -1.0]), euler_to_quat([0.0, 0.0, 0.0]),
           np.array([0.02, 0, 0, 0, 0, 0.01]), np.zeros(6))
    q = np.full(nj, 0.01 * k)
    return pos, quat, v, w, ref, q


def test_lockstep_one_wrench_per_tick_matches_core_and_holds_on_nan(tmp_path):
    domain = 41
    # k1 as one number: a gain is 'double_or_array' (node and core read it as [2.0])
    params = {'law': 'gsta', 'k1': 2.0, 'input_timeout': 0.5, 'lockstep_timeout': 10.0}
    inputs = ('estimate', 'reference', 'joint_reference', 'joint_states', 'allocation_error',
              'safety_armed')
    proc = NodeProcess('aiauv_control.gsta_controller_node', domain,
                       params_file=write_params(tmp_path, params),
                       env=ready_env(['wrench', 'sliding_surface'], inputs))
    h = PeerNode(domain)
    try:
        spec = load_vehicle()
        nj, names = spec.n_joints, spec.joint_names
        pubs = {k: h.publisher(k) for k in inputs}
        h.subscribe('wrench')
        h.subscribe('sliding_surface')
        h.subscribe(m.DIAGNOSTICS_TOPIC)
        assert h.wait_ready(proc, '/aiauv/gsta_controller'), proc.output()
        core = Controller(load_controller_params(overrides=params), spec)
        times = [0.0, 0.01, 0.02, 0.03, 1.0]
        expected = []
        alloc, armed = np.zeros(6), True
        for k, t in enumerate(times):
            pos, quat, v, w, ref, q = tick_inputs(k, t, nj)
            est_msg = m.odometry(t, pos, quat, v, w)
            est = Estimate(t, pos, quat, v, w)
            if k == 2:   # a NaN estimate: rejected, counted, last output held
                est_msg = m.odometry(t, [np.nan, 0.0, 0.0], quat, v, w)
                est = None
            pubs['estimate'].publish(est_msg)
            pubs['reference'].publish(m.base_reference(t, *ref))
            pubs['joint_reference'].publish(m.joint_trajectory(t, names, [(np.zeros(nj),) * 3]))
            pubs['joint_states'].publish(m.joint_state(t, names, q, np.zeros(nj), np.zeros(nj)))
            step = core.step(t, est, BaseReference(t, *ref),
                             JointReference(t, np.zeros(nj), np.zeros(nj), np.zeros(nj)),
                             JointMeasurement(t, q, np.zeros(nj), np.zeros(nj)), None, alloc,
                             armed=armed)
            expected.append(step)
            assert h.spin_until(lambda k=k: len(h.received['wrench']) == k + 1), \
                (k, proc.output())
            # the allocator's answer of tick k (used by the controller at tick k+1)
            alloc = np.array([0.3, 0.0, 0.0, 0.0, 0.0, 0.0]) if k == 0 else np.zeros(6)
            pubs['allocation_error'].publish(m.wrench_stamped(t, alloc))
            # the supervisor's safety/armed of tick k: the thrusters off at tick 2 (tick 3:
            # zero wrench, the law reset), on again after
            armed = k != 2
            pubs['safety_armed'].publish(Bool(data=armed))
        assert h.spin_until(lambda: len(h.received['sliding_surface']) == len(times))
        h.spin_until(lambda: any(
            any(kv.key == 'rejected_estimate' and kv.value == '1' for kv in s.values)
            for d in h.received[m.DIAGNOSTICS_TOPIC] for s in d.status), 5.0)
        assert len(h.received['wrench']) == len(times)       # exactly one per tick
        for k, (msg, exp) in enumerate(zip(h.received['wrench'], expected)):
            t, tau = m.wrench_to_array(msg)                  # also checks: no NaN
            assert abs(t - times[k]) < 1e-9
            assert np.allclose(tau, exp.output.tau_base, rtol=0, atol=1e-12), (k, tau)
        assert expected[2].status == 'held'
        assert np.array_equal(m.wrench_to_array(h.received['wrench'][2])[1],
                              m.wrench_to_array(h.received['wrench'][1])[1])
        ss = h.received['sliding_surface'][3]
        assert list(ss.name) == spec.state_names
        assert np.allclose(ss.position, expected[3].output.sigma, atol=1e-12)
        assert np.allclose(ss.velocity, expected[3].output.z, atol=1e-15)
        assert np.allclose(ss.effort, expected[3].output.u_gsta, atol=1e-12)
        diag = {kv.key: kv.value for d in h.received[m.DIAGNOSTICS_TOPIC] for s in d.status
                for kv in s.values}
        assert diag.get('rejected_estimate') == '1' and diag.get('held') == '1'
        assert expected[3].status == 'disarmed' and diag.get('disarmed') == '1'
        assert np.all(m.wrench_to_array(h.received['wrench'][3])[1] == 0.0)
        assert np.any(m.wrench_to_array(h.received['wrench'][4])[1] != 0.0)
    finally:
        h.close()
        proc.stop()
        out, err = proc.streams()
    assert proc.returncode == 0, err


@pytest.mark.parametrize('params, text', [
    ({'k1': [1.0, 2.0]}, "parameter 'k1'"),                   # neither 1 nor 6+(n-1) values
    ({'gains': [1.0]}, "unknown parameter(s) ['gains']"),
    ({'input_timout': 0.5}, "unknown parameter(s) ['input_timout']"),       # typo'd key
    ({'input_timeout': 'soon'}, "parameter 'input_timeout': expected a number"),  # wrong type
    ({'antiwindup': 1}, "parameter 'antiwindup': expected true/false"),
    ({'law': 'pid'}, "parameter 'law'"),
    ({'law': 'gsta_hosmo', 'euler_cos_min': 0.0}, "parameter 'euler_cos_min'"),
    # a parameter of another law than the one the node runs (law B's, law gsta here)
    ({'euler_cos_min': 0.1}, "unknown parameter(s) ['euler_cos_min']"),
])
def test_bad_parameter_file_fails_naming_the_key(tmp_path, params, text):
    proc = NodeProcess('aiauv_control.gsta_controller_node', 42,
                       params_file=write_params(tmp_path, params))
    try:
        code = proc.wait(30)
    finally:
        proc.stop()
        out, err = proc.streams()
    assert code == 2 and text in err, err


def test_lockstep_timeout_names_the_missing_topic(tmp_path):
    domain = 43
    proc = NodeProcess('aiauv_control.gsta_controller_node', domain,
                       params_file=write_params(tmp_path, {'lockstep_timeout': 1.0}),
                       env=ready_env(node_subscribes=['estimate']))
    h = PeerNode(domain)
    try:
        pub = h.publisher('estimate')
        assert h.wait_ready(proc, '/aiauv/gsta_controller'), proc.output()
        pub.publish(m.odometry(0.0, [0, 0, -1.0], [0, 0, 0, 1.0], [0] * 3, [0] * 3))
        code = proc.wait(20)
    finally:
        h.close()
        proc.stop()
        out, err = proc.streams()
    assert code != 0 and 'joint_states' in err and 'reference' in err, err
