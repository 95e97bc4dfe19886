"""Scenario files: the six paper cases + lab + robustness, Table II, frames, submergence."""
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

from aiauv_description.model import build_model
from aiauv_description.vehicle import load_vehicle
from aiauv_control.scenario import (ScenarioError, load_scenario, scenario_for,
                                    shipped_scenarios)

TABLE_II = {  # (shape, law): (k1, k2, beta, L or None), reference README reading
    ('c_shape', 'gsta'): (1.0, 0.0006, 24.0, 0.1),
    ('c_shape', 'gsta_hosmo'): (1.0, 0.0006, 24.0, 0.1),
    ('c_shape_moving_head', 'gsta'): (1.0, 0.0006, 24.0, 0.1),
    ('c_shape_moving_head', 'gsta_hosmo'): (1.0, 0.0006, 24.0, 0.1),
    ('i_shape', 'gsta'): (2.0, 0.0006, 12.0, None),
    ('i_shape', 'gsta_hosmo'): (1.0, 0.0006, 3.0, 0.1),
}
# The one documented departure from Table II: the HOSMO runs Levant's homogeneous gains with
# L = 0.01 instead of the printed gains with L = 0.1 (gains/*.yaml give the reason; the
# thrust property it restores is test_law_b_thrust.py).
HOSMO_DEPARTURE = {'gains': 'homogeneous', 'L': [0.01]}


@pytest.mark.parametrize('case', sorted(TABLE_II))
def test_paper_cases_ship_with_table2_gains(case):
    shape, law = case
    s = load_scenario(scenario_for(shape, law))
    assert (s.shape, s.law) == case
    assert s.estimator == ('hosmo' if law == 'gsta_hosmo' else 'ground_truth')
    assert s.duration == 900.0 and s.control_period == 0.01
    k1, k2, beta, L = TABLE_II[case]
    cp = s.controller_params()
    assert (cp.k1, cp.k2, cp.beta) == ([k1], [k2], [beta])
    hos = s.gains()['hosmo']
    assert (hos == HOSMO_DEPARTURE) if L is not None else ('L' not in hos)
    assert s.node_parameters('gsta_controller')['law'] == law


def test_every_shipped_scenario_keeps_the_vehicle_under_water():
    """Pinocchio forward kinematics of the desired pose and joint references: every link centre
    stays below z = -r (its radius) through the whole reference of every shipped scenario."""
    files = shipped_scenarios()
    assert len(files) >= 8
    spec = load_vehicle()
    am = build_model(spec)
    data = am.model.createData()
    worst = {}
    for f in files:
        s = load_scenario(f)
        tr = s.trajectory()
        margin = np.inf
        for t in np.arange(0.0, s.duration + 1e-9, 1.0):
            r = tr.sample(t)
            q = am.neutral(r.q_d, r.position, r.quat_xyzw)
            pin.forwardKinematics(am.model, data, q)
            for jid, lk in zip(am.link_joint_ids, spec.links):
                z = (data.oMi[jid].act(lk.centre))[2]
                margin = min(margin, -lk.radius - z)
        worst[s.name] = margin
        assert margin > 0.0, (s.name, margin)
    assert min(worst.values()) > 0.2, worst      # the files promise ~0.3 m


def test_i_shape_head_rises_at_nose_up_pitch():
    """The paper's theta = +10 deg nose up is -10 deg in FLU: the head is ~0.5 m above the base."""
    s = load_scenario(scenario_for('i_shape', 'gsta'))
    spec = load_vehicle()
    am = build_model(spec)
    data = am.model.createData()
    r = s.trajectory().sample(440.0)
    pin.forwardKinematics(am.model, data, am.neutral(r.q_d, r.position, r.quat_xyzw))
    head = data.oMi[am.link_joint_ids[-1]].act(spec.links[-1].centre)
    assert 0.45 < head[2] - r.position[2] < 0.55


def test_hosmo_law_needs_hosmo_estimator():
    with pytest.raises(ScenarioError, match='estimator'):
        load_scenario(scenario_for('c_shape', 'gsta_hosmo'), {'estimator': 'ekf'})
    with pytest.raises(ScenarioError, match='estimator'):
        scenario_for('c_shape', 'gsta_hosmo', 'ground_truth')
    s = load_scenario(scenario_for('c_shape', 'gsta'), {'estimator': 'ekf', 'duration': 30.0})
    assert s.estimator == 'ekf' and s.duration == 30.0


def test_lab_and_robustness_variants():
    lab = load_scenario(Path(scenario_for('c_shape', 'gsta')).parent / 'lab_c_shape_gsta_ekf.yaml')
    assert lab.estimator == 'ekf' and lab.law == 'gsta'
    assert lab.node_parameters('plant')['thruster_delay'] > 0
    assert lab.node_parameters('hosmo')['L'] == [0.01]          # Sec. VI-D experiments' value
    rob = load_scenario(Path(scenario_for('c_shape', 'gsta')).parent / 'robust_c_shape_gsta.yaml')
    pp = rob.node_parameters('plant')
    assert pp['added_mass_scale'] == pytest.approx(1.2) and pp['drag_scale'] == pytest.approx(1.2)
    assert len(pp['initial_joint_angles']) == 8
    assert rob.node_parameters('gsta_controller')['vehicle_file'] == ''   # nominal model


@pytest.mark.parametrize('edit, key', [
    (lambda s: s['reference']['changes'][1].update(yaw_dg=3.0), 'changes[1].yaw_dg'),
    (lambda s: s['reference']['changes'][0].update(x='far'), 'changes[0].x'),
    (lambda s: s.update(shape='o_shape'), 'scenario.shape'),
    (lambda s: s['reference'].update(joint_angles_deg=[0.0] * 7), 'joint_angles_deg'),
    (lambda s: s.update(gains_file='gains/nope.yaml'), 'gains_file'),
    (lambda s: s.update(duration=-1), 'duration'),
    (lambda s: s.update(overrides={'plantt': {}}), 'overrides.plantt'),
    (lambda s: s['reference']['moving_head'].update(joints=[7, 12]), 'moving_head.joints'),
])
def test_malformed_scenario_names_the_key(tmp_path, edit, key):
    src = Path(scenario_for('c_shape_moving_head', 'gsta'))
    data = yaml.safe_load(src.read_text())
    edit(data['scenario'])
    f = tmp_path / 'bad.yaml'
    f.write_text(yaml.safe_dump(data))
    with pytest.raises(ScenarioError, match=key.replace('[', r'\[').replace(']', r'\]')):
        load_scenario(f)


def test_bad_gain_in_gains_file_names_the_key(tmp_path):
    g = tmp_path / 'g.yaml'
    g.write_text('gsta_controller:\n  ros__parameters:\n    k1: [1.0, 2.0, 3.0]\n    kk2: [1.0]\n')
    data = yaml.safe_load(Path(scenario_for('c_shape', 'gsta')).read_text())
    data['scenario']['gains_file'] = str(g)
    f = tmp_path / 's.yaml'
    f.write_text(yaml.safe_dump(data))
    with pytest.raises(ScenarioError, match='kk2'):
        load_scenario(f)
