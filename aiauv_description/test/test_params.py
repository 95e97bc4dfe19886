"""The one parameter layer: rcl's section matching (checked against rclpy itself), typed
specs from the files' values and comments, and errors that name the key."""
import math
import textwrap

import pytest
import rclpy
from rclpy.node import Node

from aiauv_description.ros import params as P
from aiauv_description.vehicle import package_config

# Every config file of the project, with the node it belongs to.
NODE_FILES = [('aiauv_sim', 'plant'), ('aiauv_sim', 'mocap'), ('aiauv_observers', 'ekf'),
              ('aiauv_observers', 'hosmo'), ('aiauv_observers', 'ground_truth_relay'),
              ('aiauv_control', 'gsta_controller'), ('aiauv_control', 'trajectory'),
              ('aiauv_allocation', 'allocator'), ('aiauv_description', 'recorder')]

SECTIONS = textwrap.dedent("""\
    /**:
      ros__parameters: {a: 1, b: 1, c: 1, d: 1, e: 1, f: 1, g: 1}
    /aiauv/plant:
      ros__parameters: {b: 2}
    plant:
      ros__parameters: {c: 3}
    /**/plant:
      ros__parameters: {d: 4}
    /aiauv/*:
      ros__parameters: {e: 5}
    /*/plant:
      ros__parameters: {f: 6}
    /aiauv/**:
      ros__parameters: {g: 7}
    /aiauv/**/plant:
      ros__parameters: {a: 8}
    """)


def _rclpy_overrides(path, name, namespace):
    """What rclpy (rcl's parser) gives the node from ``--params-file path``."""
    ctx = rclpy.Context()
    rclpy.init(args=['--ros-args', '--params-file', str(path)], context=ctx, domain_id=49)
    try:
        node = Node(name, namespace=namespace, context=ctx)
        out = {k: v.value for k, v in node._parameter_overrides.items()}
        node.destroy_node()
        return out
    finally:
        rclpy.try_shutdown(context=ctx)


@pytest.mark.ros
@pytest.mark.parametrize('name,namespace', [('plant', '/aiauv'), ('plant', '/'),
                                            ('plant', '/a/b'), ('mocap', '/aiauv')])
def test_matching_equals_rclpy(tmp_path, name, namespace):
    path = tmp_path / 'p.yaml'
    path.write_text(SECTIONS)
    fqn = namespace.rstrip('/') + '/' + name
    assert P.node_values(path, fqn) == _rclpy_overrides(path, name, namespace)


@pytest.mark.ros
def test_a_malformed_section_name_is_refused_as_rcl_does(tmp_path):
    path = tmp_path / 'p.yaml'
    path.write_text('/aiauv/pla*t:\n  ros__parameters: {a: 1}\n')
    with pytest.raises(Exception, match='node name must not contain'):   # rcl's RCLError
        _rclpy_overrides(path, 'plant', '/aiauv')
    with pytest.raises(P.ParameterError, match="'pla\\*t' is neither"):
        P.node_values(path, '/aiauv/plant')


@pytest.mark.ros
def test_later_section_wins_as_in_rcl(tmp_path):
    path = tmp_path / 'p.yaml'
    path.write_text('/aiauv/plant:\n  ros__parameters: {a: 2}\n/**:\n  ros__parameters: {a: 1}\n')
    assert P.node_values(path, '/aiauv/plant') == {'a': 1} == \
        _rclpy_overrides(path, 'plant', '/aiauv')


def test_no_matching_section_is_an_error(tmp_path):
    path = tmp_path / 'p.yaml'
    path.write_text('plant:\n  ros__parameters: {a: 1}\n')   # = /plant, not /aiauv/plant
    with pytest.raises(P.ParameterError, match="no section matches node '/aiauv/plant'"):
        P.node_values(path, '/aiauv/plant')
    with pytest.raises(P.ParameterError, match="section 'plant' matches none"):
        P.check_sections(path, ['/aiauv/plant', '/aiauv/mocap'])


@pytest.mark.parametrize('package,node', NODE_FILES)
def test_every_config_key_has_a_type_and_a_description(package, node):
    path = package_config(package, node + '.yaml')
    kinds = {'plant': {'initial_joint_angles': 'double_array',
                       'thruster_faults': 'string_array'},
             'mocap': {'dropout_windows': 'double_array'}}.get(node)
    specs = P.node_specs(path, f'/aiauv/{node}', kinds)
    assert specs, path
    for s in specs.values():
        assert s.kind in P.KINDS
        # a description says something: more than the key's own name, and no placeholder
        assert len(s.description) > 10 and not s.description.startswith('see '), (node, s)
    # the core's view (no namespace) is the same parameter set
    assert P.node_specs(path, f'/{node}', kinds).keys() == specs.keys()


def test_descriptions_come_from_comments(tmp_path):
    path = tmp_path / 'n.yaml'
    path.write_text(textwrap.dedent("""\
        /**/n:
          ros__parameters:
            # [s] the tick: 100 Hz as the paper's controller.
            period: 0.01
            gain: 2.0   # [-] trailing comment wins
            # ---- a ruler describes nothing ----
            # [m] shared by the next key
            x: [1.0, 2.0]
            y: [3.0, 4.0]
        """))
    s = P.node_specs(path, '/n')
    assert s['period'].description == '[s] the tick: 100 Hz as the paper\'s controller.'
    assert s['gain'].description == '[-] trailing comment wins'
    assert s['x'].description == s['y'].description == '[m] shared by the next key'
    assert (s['period'].kind, s['x'].kind) == ('double', 'double_array')


def test_resolve_types_and_names_the_key(tmp_path):
    path = tmp_path / 'n.yaml'
    path.write_text('/**/n:\n  ros__parameters:\n    t: 1.0  # [s] t\n    n: 3  # [-] n\n'
                    '    mode: a  # which\n    v: [1.0, 2.0]  # [m] v\n    flag: true  # flag\n'
                    '    names: []  # topics\n')
    specs = P.node_specs(path, '/n', kinds={'names': 'string_array'})
    ok = P.resolve(specs, {'t': 30, 'v': [1, 2.5], 'names': ['a'], 'use_sim_time': True})
    assert ok['t'] == 30.0 and isinstance(ok['t'], float) and ok['v'] == [1.0, 2.5]
    assert P.resolve(specs, {'t': '.inf'})['t'] == math.inf
    for bad, key in [({'tt': 1.0}, "unknown parameter 'tt'"),
                     ({'t': 'x'}, "'t': expected a number"),
                     ({'n': 2.5}, "'n': expected an integer"),
                     ({'flag': 1}, "'flag': expected true"),
                     ({'v': 1.0}, "'v': expected a list"),
                     ({'names': [1]}, "'names': expected a str"),
                     ({'t': float('nan')}, "'t': expected a number")]:
        with pytest.raises(P.ParameterError, match=key):
            P.resolve(specs, bad)
    with pytest.raises(P.ParameterError, match="'names' is an empty list"):
        P.node_specs(path, '/n')


def test_load_applies_files_in_order_then_overrides(tmp_path):
    base = tmp_path / 'n.yaml'
    base.write_text('/**/n:\n  ros__parameters:\n    a: 1.0  # [s] a\n    b: 1.0  # [s] b\n')
    gains = tmp_path / 'g.yaml'
    # a section for another node of the project is not this node's
    gains.write_text('/**/n:\n  ros__parameters: {a: 2.0}\n/**/hosmo:\n  ros__parameters: {z: 1}\n')
    assert P.load(base, '/n', files=[gains], overrides={'b': 3}) == {'a': 2.0, 'b': 3.0}
    gains.write_text('/**/n:\n  ros__parameters: {c: 2.0}\n')
    with pytest.raises(P.ParameterError, match=f"unknown parameter 'c' in {gains}"):
        P.load(base, '/n', files=[gains])


def test_require_names_the_key():
    with pytest.raises(P.ParameterError, match=r"parameter 'dt': -1 must be > 0"):
        P.require({'dt': -1}, {'dt': (lambda v: v > 0, 'must be > 0')})
