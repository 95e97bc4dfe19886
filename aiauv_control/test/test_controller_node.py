"""gsta_controller node: a real subprocess fed real messages in lockstep (ROS_DOMAIN_ID 41-43)."""
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
import yaml
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from aiauv_description import messages as m
from aiauv_description.rotations import euler_to_quat
from aiauv_description.ros_node import contract_qos
from aiauv_description.vehicle import load_vehicle
from aiauv_control.laws import (BaseReference, Controller, Estimate, JointMeasurement,
                                JointReference, load_controller_params)

ROOT = Path(__file__).resolve().parents[2]
PKGS = ('aiauv_description', 'aiauv_sim', 'aiauv_control', 'aiauv_observers', 'aiauv_allocation')
PY = os.environ.get('AIAUV_PYTHON_BIN', sys.executable)


def start_node(module, domain, params_file=None, extra=()):
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join([str(ROOT / p) for p in PKGS] +
                                        ([env['PYTHONPATH']] if env.get('PYTHONPATH') else []))
    env.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               PYTHONUNBUFFERED='1')
    env.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
    argv = [PY, '-m', module, '--ros-args', '-r', '__ns:=/aiauv']
    if params_file:
        argv += ['--params-file', str(params_file)]
    argv += list(extra)
    return subprocess.Popen(argv, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            cwd=str(ROOT))


def stop(proc):
    if proc.poll() is None:
        proc.send_signal(2)
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.stdout.read().decode(), proc.stderr.read().decode()


class Harness:
    """An in-test rclpy node on its own context/domain."""

    def __init__(self, domain):
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = Node('test_harness', namespace='/aiauv', context=self.ctx)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self.qos = contract_qos('lockstep')
        self.got = {}

    def pub(self, key):
        name, typ = m.TOPICS[key] if key in m.TOPICS else key
        return self.node.create_publisher(typ, name, self.qos)

    def sub(self, key, qos=None):
        name, typ = m.TOPICS[key] if key in m.TOPICS else key
        self.got[key] = []
        self.node.create_subscription(typ, name, lambda msg: self.got[key].append(msg),
                                      qos or self.qos)

    def spin_until(self, cond, timeout=15.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.ex.spin_once(timeout_sec=0.05)
            if cond():
                return True
        return False

    def close(self):
        self.node.destroy_node()
        rclpy.shutdown(context=self.ctx)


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
    params = {'law': 'gsta', 'input_timeout': 0.5, 'lockstep_timeout': 10.0}
    proc = start_node('aiauv_control.gsta_controller_node', domain, write_params(tmp_path, params))
    h = Harness(domain)
    try:
        spec = load_vehicle()
        nj, names = spec.n_joints, spec.joint_names
        pubs = {k: h.pub(k) for k in ('estimate', 'reference', 'joint_reference', 'joint_states',
                                       'allocation_error')}
        h.sub('wrench'); h.sub('sliding_surface')
        h.sub(m.DIAGNOSTICS_TOPIC)
        assert h.spin_until(lambda: all(p.get_subscription_count() > 0 for p in pubs.values())
                            and len(h.node.get_publishers_info_by_topic('/aiauv/control/wrench'))
                            > 0), stop(proc)
        time.sleep(0.5)
        h.spin_until(lambda: False, 0.5)
        core = Controller(load_controller_params(overrides=params), spec)
        times = [0.0, 0.01, 0.02, 0.03, 1.0]
        expected = []
        alloc = np.zeros(6)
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
                             JointMeasurement(t, q, np.zeros(nj), np.zeros(nj)), None, alloc)
            expected.append(step)
            assert h.spin_until(lambda: len(h.got['wrench']) == k + 1), (k, stop(proc))
            # the allocator's answer of tick k (used by the controller at tick k+1)
            alloc = np.array([0.3, 0.0, 0.0, 0.0, 0.0, 0.0]) if k == 0 else np.zeros(6)
            pubs['allocation_error'].publish(m.wrench_stamped(t, alloc))
        assert h.spin_until(lambda: len(h.got['sliding_surface']) == len(times))
        h.spin_until(lambda: any(
            any(kv.key == 'rejected_estimate' and kv.value == '1' for kv in s.values)
            for d in h.got[m.DIAGNOSTICS_TOPIC] for s in d.status), 5.0)
        assert len(h.got['wrench']) == len(times)            # exactly one per tick
        for k, (msg, exp) in enumerate(zip(h.got['wrench'], expected)):
            t, tau = m.wrench_to_array(msg)                  # also checks: no NaN
            assert abs(t - times[k]) < 1e-9
            assert np.allclose(tau, exp.output.tau_base, rtol=0, atol=1e-12), (k, tau)
        assert expected[2].status == 'held'
        assert np.array_equal(m.wrench_to_array(h.got['wrench'][2])[1],
                              m.wrench_to_array(h.got['wrench'][1])[1])
        ss = h.got['sliding_surface'][3]
        assert list(ss.name) == spec.state_names
        assert np.allclose(ss.position, expected[3].output.sigma, atol=1e-12)
        assert np.allclose(ss.velocity, expected[3].output.z, atol=1e-15)
        assert np.allclose(ss.effort, expected[3].output.u_gsta, atol=1e-12)
        diag = {kv.key: kv.value for d in h.got[m.DIAGNOSTICS_TOPIC] for s in d.status
                for kv in s.values}
        assert diag.get('rejected_estimate') == '1' and diag.get('held') == '1'
    finally:
        h.close()
        out, err = stop(proc)
    assert proc.returncode == 0, err


@pytest.mark.parametrize('params, key', [({'k1': [1.0, 2.0]}, 'k1'),
                                         ({'gains': [1.0]}, 'gains'),
                                         ({'law': 'pid'}, 'law')])
def test_bad_parameter_file_fails_naming_the_key(tmp_path, params, key):
    proc = start_node('aiauv_control.gsta_controller_node', 42, write_params(tmp_path, params))
    try:
        code = proc.wait(30)
    finally:
        out, err = stop(proc)
    assert code != 0 and key in err, err


def test_lockstep_timeout_names_the_missing_topic(tmp_path):
    domain = 43
    proc = start_node('aiauv_control.gsta_controller_node', domain,
                      write_params(tmp_path, {'lockstep_timeout': 1.0}))
    h = Harness(domain)
    try:
        pub = h.pub('estimate')
        assert h.spin_until(lambda: pub.get_subscription_count() > 0)
        time.sleep(0.3)
        pub.publish(m.odometry(0.0, [0, 0, -1.0], [0, 0, 0, 1.0], [0] * 3, [0] * 3))
        code = proc.wait(20)
    finally:
        h.close()
        out, err = stop(proc)
    assert code != 0 and 'joint_states' in err and 'reference' in err, err
