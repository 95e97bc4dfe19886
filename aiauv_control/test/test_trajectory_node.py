"""trajectory node: a real subprocess driven by /clock (ROS_DOMAIN_ID 45-46)."""

import numpy as np
import yaml

from aiauv_description.ros import messages as m
from aiauv_description.ros.testing import NodeProcess, PeerNode
from aiauv_description.rotations import euler_to_quat
from aiauv_description.vehicle import load_vehicle
from aiauv_control.scenario import load_scenario, scenario_for


def _params(tmp_path, params):
    f = tmp_path / 'traj.yaml'
    f.write_text(yaml.safe_dump({'/**/trajectory': {'ros__parameters': params}}))
    return f


def test_one_reference_per_clock_matching_the_core_and_runtime_setpoint(tmp_path):
    domain = 45
    scen = scenario_for('c_shape_moving_head', 'gsta')
    proc = NodeProcess('aiauv_control.trajectory_node', domain,
                       params_file=_params(tmp_path, {'scenario_file': str(scen),
                                                      'lockstep_timeout': 10.0}))
    h = PeerNode(domain)
    try:
        names = load_vehicle().joint_names
        clock = h.publisher(m.CLOCK_TOPIC)
        setpoint = h.publisher('setpoint')
        h.subscribe('reference'); h.subscribe('joint_reference')
        assert h.spin_until(lambda: clock.get_subscription_count() > 0 and
                            setpoint.get_subscription_count() > 0), proc.output()
        h.spin_until(lambda: False, 0.5)
        local = load_scenario(scen).trajectory()
        times = [0.0, 0.01, 101.0, 125.5]
        for k, t in enumerate(times):
            clock.publish(m.clock(t))
            assert h.spin_until(lambda: len(h.received['joint_reference']) == k + 1), proc.output()
        # run-time setpoint: applied from the next tick
        sp_pos, sp_quat = [0.3, 0.4, -1.1], euler_to_quat([0.0, 0.0, 0.5])
        setpoint.publish(m.pose_stamped(126.0, sp_pos, sp_quat))
        h.spin_until(lambda: False, 0.5)
        local.set_setpoint(130.0, sp_pos, sp_quat)
        times += [130.0, 135.0, 250.0]
        for t in times[4:]:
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
        p135 = m.base_reference_to_arrays(h.received['reference'][5])[1]
        p250 = m.base_reference_to_arrays(h.received['reference'][6])[1]
        assert 0.0 < np.linalg.norm(p135 - sp_pos) < np.linalg.norm(np.array([1.0, -0.5, -1.0]) - sp_pos)
        assert np.allclose(p250, sp_pos, atol=1e-6)
    finally:
        h.close()
        proc.stop()
        out, err = proc.streams()
    assert proc.returncode == 0, err


def test_bad_scenario_fails_naming_the_key(tmp_path):
    data = {'scenario': load_scenario(scenario_for('c_shape', 'gsta')).raw}   # resolved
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
