"""Scenario files: the six paper cases + lab + robustness, Table II, frames, submergence."""
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

from aiauv_control.scenario import (
    ScenarioError,
    case,
    load_scenario,
    shipped_dir,
    shipped_scenarios,
)
from aiauv_control.tools.run.pipeline import resolved_scenario_dict
from aiauv_control.tools.studies import suite
from aiauv_description.model import build_model
from aiauv_description.vehicle import load_vehicle
from aiauv_observers.hosmo import load_hosmo_params
from aiauv_sim.mocap import load_mocap_params
from aiauv_sim.plant import load_plant_params

#: Table II's GSTA rows per paper case, (k1, k2, beta) (as docs/departures.md reads it: the
#: C-shapes use the same gains with both laws). Its L row and the printed HOSMO gains are NOT
#: what the shipped law-B cases run: test_table2.py checks every entry of Table II, the L row
#: against the table2_* scenarios, which ship the paper's configuration.
TABLE_II_GSTA = {
    ('c_shape', 'gsta'): (1.0, 0.0006, 24.0),
    ('c_shape', 'gsta_hosmo'): (1.0, 0.0006, 24.0),
    ('c_shape_moving_head', 'gsta'): (1.0, 0.0006, 24.0),
    ('c_shape_moving_head', 'gsta_hosmo'): (1.0, 0.0006, 24.0),
    ('i_shape', 'gsta'): (2.0, 0.0006, 12.0),
    ('i_shape', 'gsta_hosmo'): (1.0, 0.0006, 3.0),
}
#: Table II's HOSMO, as printed: gains 6 L^(1/3), 11 L^(1/2), 6 L ('paper'), L = 0.1.
TABLE_II_HOSMO = {'gains': 'paper', 'L': [0.1]}
#: The documented departure from Table II of the shipped law-B cases: Levant's homogeneous
#: gains with L = 0.01 (gains/c_shape.yaml, gains/i_shape_gsta_hosmo.yaml give the reason; the
#: thrust property it restores is test_law_b_thrust.py).
HOSMO_DEPARTURE = {'gains': 'paper', 'L': [0.0003]}    # the printed set, L from the study


@pytest.mark.parametrize('pair', sorted(TABLE_II_GSTA))
def test_paper_cases_ship_with_table2_gsta_gains(pair):
    shape, law = pair
    s = case(shape, law)
    assert (s.shape, s.law) == pair
    assert s.estimator == ('hosmo' if law == 'gsta_hosmo' else 'ground_truth')
    assert s.duration == 900.0 and s.control_period == 0.01
    cp = s.controller_params()
    lp = cp.law_params
    assert (lp['k1'], lp['k2'], lp['beta']) == tuple([v] for v in TABLE_II_GSTA[pair])
    assert s.node_parameters('gsta_controller')['law'] == law


@pytest.mark.parametrize('shape', ['c_shape', 'c_shape_moving_head', 'i_shape'])
def test_law_b_cases_depart_from_table2_hosmo(shape):
    """A departure, stated as one: the shipped law-B cases do not run Table II's HOSMO (the
    observer's parameters as resolved: hosmo.yaml + gains file + overrides)."""
    sc = case(shape, 'gsta_hosmo')
    hp = load_hosmo_params(overrides=sc.node_parameters('hosmo'))
    runs = {'gains': hp.gains, 'L': list(hp.L)}
    assert runs == HOSMO_DEPARTURE
    assert runs != TABLE_II_HOSMO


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
    s = case('i_shape', 'gsta')
    spec = load_vehicle()
    am = build_model(spec)
    data = am.model.createData()
    r = s.trajectory().sample(440.0)
    pin.forwardKinematics(am.model, data, am.neutral(r.q_d, r.position, r.quat_xyzw))
    head = data.oMi[am.link_joint_ids[-1]].act(spec.links[-1].centre)
    assert 0.45 < head[2] - r.position[2] < 0.55


def test_hosmo_law_needs_hosmo_estimator():
    with pytest.raises(ScenarioError, match='estimator'):
        case('c_shape', 'gsta_hosmo', overrides={'estimator': 'ekf'})
    with pytest.raises(ScenarioError, match='estimator'):
        case('c_shape', 'gsta_hosmo', 'ground_truth')
    s = case('c_shape', 'gsta', overrides={'estimator': 'ekf', 'duration': 30.0})
    assert s.estimator == 'ekf' and s.duration == 30.0


def test_lab_and_robustness_variants():
    lab = load_scenario(shipped_dir() / 'lab_c_shape_gsta_ekf.yaml')
    assert lab.estimator == 'ekf' and lab.law == 'gsta'
    assert lab.node_parameters('plant')['thruster_delay'] > 0
    assert lab.node_parameters('hosmo')['L'] == [0.01]          # Sec. VI-D experiments' value
    rob = load_scenario(shipped_dir() / 'robust_c_shape_gsta.yaml')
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
    data = {'scenario': case('c_shape_moving_head', 'gsta').raw}
    edit(data['scenario'])
    f = tmp_path / 'bad.yaml'
    f.write_text(yaml.safe_dump(data))
    with pytest.raises(ScenarioError, match=key.replace('[', r'\[').replace(']', r'\]')):
        load_scenario(f)


def test_bad_gain_in_gains_file_names_the_key(tmp_path):
    g = tmp_path / 'g.yaml'
    g.write_text('/**/gsta_controller:\n  ros__parameters:\n'
                 '    k1: [1.0, 2.0, 3.0]\n    kk2: [1.0]\n')
    data = yaml.safe_load((shipped_dir() / 'c_shape_gsta.yaml').read_text())
    data['scenario']['gains_file'] = str(g)
    f = tmp_path / 's.yaml'
    f.write_text(yaml.safe_dump(data))
    with pytest.raises(ScenarioError, match='kk2'):
        load_scenario(f)


@pytest.mark.parametrize('section', ['/**/gsta_controler', 'hosmo_observer', '/aiauv/*/hosmo',
                                     'hosmo'])
def test_gains_file_section_matching_no_node_is_an_error_naming_it(tmp_path, section):
    """A misspelt section would leave its node on the defaults: refused, named (rcl matching:
    '/**/gsta_controller' and '/aiauv/hosmo' are fine, '/aiauv/*/hosmo' is two levels deep, a
    bare 'hosmo' is '/hosmo', outside the contract's namespace)."""
    g = tmp_path / 'g.yaml'
    g.write_text(yaml.safe_dump({'/**/gsta_controller': {'ros__parameters': {'k1': 1.0}},
                                 '/aiauv/hosmo': {'ros__parameters': {'L': 0.01}},
                                 section: {'ros__parameters': {'beta': [3.0]}}}))
    data = yaml.safe_load((shipped_dir() / 'c_shape_gsta.yaml').read_text())
    data['scenario']['gains_file'] = str(g)
    f = tmp_path / 's.yaml'
    f.write_text(yaml.safe_dump(data))
    with pytest.raises(ScenarioError, match=r"gains_file: .*section '" + section.replace(
            '*', r'\*') + "' matches none of the nodes"):
        load_scenario(f)
    # the same file without the bad section loads; a scalar k1 is [1.0]
    g.write_text(yaml.safe_dump({'/**/gsta_controller': {'ros__parameters': {'k1': 1.0}},
                                 '/aiauv/hosmo': {'ros__parameters': {'L': 0.01}}}))
    s = load_scenario(_write(tmp_path / 'ok.yaml', {
        'extends': str(shipped_dir() / 'c_shape_gsta.yaml'), 'gains_file': str(g)}))
    assert s.controller_params().law_params['k1'] == [1.0] and s.gains()['hosmo'] == {'L': 0.01}


def test_gain_length_must_fit_the_vehicle(tmp_path):
    g = tmp_path / 'g.yaml'
    g.write_text('/**/gsta_controller:\n  ros__parameters:\n    beta: [1.0, 2.0, 3.0]\n')
    f = _write(tmp_path / 's.yaml', {'extends': str(shipped_dir() / 'c_shape_gsta.yaml'),
                                     'gains_file': str(g)})
    with pytest.raises(ScenarioError, match=r"parameter 'beta': .* must be 1 or 14 "):
        load_scenario(f)


# --------------------------------------------------------------------------------------------
# extends: bases and the cases that state only what differs
# --------------------------------------------------------------------------------------------
def _write(path: Path, scenario: dict) -> Path:
    path.write_text(yaml.safe_dump({'scenario': scenario}, sort_keys=False))
    return path


def test_extends_merges_mappings_and_replaces_lists(tmp_path):
    """A chain of three files (one of them shipped): nested keys override one by one, a list is
    replaced whole, and the resolved scenario has no `extends`."""
    _write(tmp_path / '_mine.yaml', {
        'extends': '_sec_v.yaml',                       # not here: the shipped base
        'reference': {'initial': {'z': -0.8}, 'changes': [{'t': 50.0, 'x': 0.3}]},
        'overrides': {'mocap': {'latency': 0.02}}})
    f = _write(tmp_path / 'case.yaml', {'extends': '_mine.yaml', 'name': 'case', 'seed': 7})
    s = load_scenario(f)
    base = case('c_shape', 'gsta')
    assert 'extends' not in s.raw and s.name == 'case' and s.seed == 7
    assert s.reference.initial_pose[2] == -0.8
    assert np.array_equal(s.reference.initial_pose[[0, 1, 3, 4, 5]],
                          base.reference.initial_pose[[0, 1, 3, 4, 5]])
    assert s.reference.changes == [(50.0, {0: 0.3})]
    assert s.overrides['mocap'] == {**base.overrides['mocap'], 'latency': 0.02}
    assert s.overrides['plant'] == base.overrides['plant']
    assert s.gains_file == base.gains_file          # relative in the shipped base, still found


def test_extends_cycle_is_an_error_naming_the_files(tmp_path):
    _write(tmp_path / 'a.yaml', {'extends': 'b.yaml', 'name': 'a'})
    _write(tmp_path / 'b.yaml', {'extends': 'a.yaml'})
    with pytest.raises(ScenarioError, match=r'cycle a\.yaml -> b\.yaml -> a\.yaml'):
        load_scenario(tmp_path / 'a.yaml')
    _write(tmp_path / 'c.yaml', {'extends': 'c.yaml'})
    with pytest.raises(ScenarioError, match=r'cycle c\.yaml -> c\.yaml'):
        load_scenario(tmp_path / 'c.yaml')
    _write(tmp_path / 'd.yaml', {'extends': 'nope.yaml'})
    with pytest.raises(ScenarioError, match=r'd\.yaml: scenario\.extends: .*nope\.yaml'):
        load_scenario(tmp_path / 'd.yaml')


def test_a_list_of_bases_merges_in_order_and_a_null_gives_the_default_back(tmp_path):
    """`extends: [a, b]`: b's keys win over a's; a null inside a mapping removes the key, so
    the node runs its own default (here the plant's thruster lag, which _sec_v.yaml sets to 0)."""
    _write(tmp_path / '_mix.yaml', {'overrides': {'plant': {'thruster_time_constant': None,
                                                            'thruster_delay': 0.05}}})
    f = _write(tmp_path / 'case.yaml', {'extends': ['_i_shape.yaml', '_mix.yaml'],
                                        'name': 'case'})
    s = load_scenario(f)
    sec_v = case('i_shape', 'gsta')
    assert s.shape == 'i_shape' and s.reference.changes == sec_v.reference.changes
    assert 'thruster_time_constant' not in s.overrides['plant']
    assert s.overrides['plant']['thruster_delay'] == 0.05
    assert sec_v.overrides['plant']['thruster_time_constant'] == 0.0
    assert load_plant_params().thruster_time_constant > 0.0       # the default it gets back
    _write(tmp_path / 'bad.yaml', {'extends': ['_i_shape.yaml', 7], 'name': 'bad'})
    with pytest.raises(ScenarioError, match=r'bad\.yaml: scenario\.extends: expected a file'):
        load_scenario(tmp_path / 'bad.yaml')


LAB_CASES = ('lab_c_shape_gsta_ekf.yaml', 'lab_c_shape_moving_head_gsta_ekf.yaml',
             'lab_i_shape_gsta_ekf.yaml')


@pytest.mark.parametrize('name', LAB_CASES)
def test_every_shapes_lab_case_is_its_sec_v_case_with_the_same_lab_imperfections(name):
    """The lab case of a shape has that shape's reference and the C-shape lab case's plant,
    mocap and EKF parameters (thruster lag, rate limit and delay, noise, latency, outliers,
    working volume), none of the Sec. V idealisations."""
    lab = load_scenario(shipped_dir() / name)
    sec_v = case(lab.shape, 'gsta')
    mixin = yaml.safe_load((shipped_dir() / '_lab.yaml').read_text())['scenario']['overrides']
    assert lab.estimator == 'ekf'
    assert lab.reference.changes == sec_v.reference.changes
    assert np.array_equal(lab.reference.initial_pose, sec_v.reference.initial_pose)
    for node in ('plant', 'mocap'):     # the mixin's values, its nulls gone (node defaults)
        want = {k: v for k, v in mixin[node].items() if v is not None}
        assert lab.overrides[node] == want, node
    assert lab.overrides['ekf'] == {k: mixin['mocap'][k] for k in ('position_noise_std',
                                                                   'orientation_noise_std')}
    plant = load_plant_params(overrides=lab.overrides['plant'])
    ideal = load_plant_params(overrides=sec_v.overrides['plant'])
    assert plant.thruster_time_constant > 0 == ideal.thruster_time_constant
    assert plant.thruster_rate_limit < 1e6 < ideal.thruster_rate_limit
    assert plant.thruster_delay == 0.1
    mocap = load_mocap_params(overrides=lab.overrides['mocap'])
    assert mocap.volume_enabled and mocap.position_noise_std == 0.001
    assert not load_mocap_params(overrides=sec_v.overrides['mocap']).volume_enabled


@pytest.mark.parametrize('child, key', [
    ({'durration': 60.0}, 'scenario.durration'),
    ({'reference': {'initial': {'yaw_dg': 3.0}}}, 'reference.initial.yaw_dg'),
    ({'reference': {'changes': [{'t': 1.0, 'yaw_dg': 3.0}]}}, r'changes\[0\].yaw_dg'),
    ({'overrides': {'mocapp': {'latency': 0.0}}}, 'overrides.mocapp'),
    ({'metrics': {'transient_s': 'long'}}, 'metrics.transient_s'),
])
def test_key_unknown_to_the_base_is_still_rejected(tmp_path, child, key):
    f = _write(tmp_path / 'bad.yaml',
               {'extends': str(shipped_dir() / 'c_shape_gsta.yaml'), **child})
    with pytest.raises(ScenarioError, match=key):
        load_scenario(f)


def test_bases_are_neither_listed_nor_loadable():
    shipped = shipped_dir()
    bases = sorted(shipped.glob('_*.yaml'))
    assert bases and not set(bases) & set(shipped_scenarios())
    assert set(shipped_scenarios()) == set(shipped.glob('*.yaml')) - set(bases)
    assert not any(n.startswith('_') for n, _ in suite.LAB)
    for b in bases:
        with pytest.raises(ScenarioError, match='base scenario'):
            load_scenario(b)


@pytest.mark.parametrize('path', shipped_scenarios(), ids=lambda p: p.stem)
def test_resolved_scenario_is_complete_and_reproduces_the_case(tmp_path, path):
    """DIR/scenario.yaml (no `extends`) loaded back gives every node the same parameters."""
    sc = load_scenario(path, {'duration': 60.0})
    f = tmp_path / 'scenario.yaml'
    f.write_text(yaml.safe_dump(resolved_scenario_dict(sc), sort_keys=False))
    assert 'extends' not in f.read_text()
    again = load_scenario(f)
    assert resolved_scenario_dict(again) == resolved_scenario_dict(sc)
    for node in ('plant', 'mocap', 'ekf', 'hosmo', 'allocator', 'gsta_controller'):
        assert again.node_parameters(node) == sc.node_parameters(node), node
    t = np.arange(0.0, 60.0, 7.3)
    a, b = sc.trajectory(), again.trajectory()
    for ti in t:
        ra, rb = a.sample(ti), b.sample(ti)
        assert np.array_equal(ra.position, rb.position) and np.array_equal(ra.q_d, rb.q_d)


def test_a_law_without_a_scenario_file_runs_every_shape(tmp_path, monkeypatch):
    """A case is a shape and a law: a law of the registry with no ``<shape>_<law>.yaml`` gets
    the shape's base, its default estimator and its own gains (here none: its file's)."""
    from aiauv_control import laws
    from aiauv_control.law_io import Law
    f = tmp_path / 'hold.yaml'
    f.write_text('/**/gsta_controller:\n  ros__parameters:\n    # [N/m] a test gain\n'
                 '    kp: 3.0\n')

    class Hold(Law):
        name, description, reads, params_file = 'hold', 'test law', ('estimate',), str(f)
        default_estimator = 'ekf'
    monkeypatch.setitem(laws.registry(), 'hold', Hold)
    for shape in ('c_shape', 'c_shape_moving_head', 'i_shape'):
        s = case(shape, 'hold')
        assert (s.name, s.shape, s.law, s.estimator, s.gains_file) == \
            (f'{shape}_hold', shape, 'hold', 'ekf', None)
        assert s.controller_params().law_params == {'kp': 3.0}
        # the shape's reference, as the law-A case of the shape has it
        ref = case(shape, 'gsta').reference
        assert np.array_equal(s.reference.initial_pose, ref.initial_pose)
    with pytest.raises(ScenarioError, match="law 'gsta_hosmo' reads hosmo.*'ekf'"):
        case('i_shape', 'gsta_hosmo', 'ekf')
