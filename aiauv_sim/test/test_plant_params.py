"""config/plant.yaml and load_plant_params: one source of truth, bad files fail naming the key."""
import math
import re
from dataclasses import fields

import pytest
import yaml

from aiauv_description.ros.params import ParameterError, node_specs
from aiauv_sim.plant import KINDS, PlantParams, default_plant_file, load_plant_params

# the node's own keys of config/plant.yaml, beside the core's PlantParams fields
NODE_KEYS = ('mode', 'control_period', 'vehicle_file', 'initial_position', 'initial_rpy',
             'initial_joint_angles', 'command_timeout', 'lockstep_timeout', 'ready_settle',
             'ready_timeout', 'ready_topics', 'duration')


def _write(tmp_path, params, section='/**/plant'):
    p = tmp_path / 'plant.yaml'
    p.write_text(yaml.safe_dump({section: {'ros__parameters': params}}))
    return p


def test_default_file_loads_with_documented_values():
    p = load_plant_params()
    assert p.dt == 0.002                       # paper Sec. V-C
    assert p.joint_kp == 500.0 and p.compiled is True
    specs = node_specs(default_plant_file(), '/aiauv/plant', KINDS)
    core = {f.name for f in fields(PlantParams)}
    assert core | set(NODE_KEYS) == set(specs), \
        set(specs) ^ (core | set(NODE_KEYS))
    assert specs['duration'].default == 0.0 and specs['initial_joint_angles'].default == []
    assert all(s.description for s in specs.values())


def test_every_key_in_plant_yaml_is_commented():
    lines = default_plant_file().read_text().splitlines()
    for i, line in enumerate(lines):
        m = re.match(r'^    (\w+):', line)
        if m:
            assert lines[i - 1].lstrip().startswith('#'), f'{m.group(1)} has no comment above it'


def test_overrides_and_types(tmp_path):
    p = load_plant_params(overrides={'thruster_rate_limit': '.inf', 'joint_kp': 800,
                                     'current_world': [0.1, 0.0, 0.0], 'mode': 'realtime',
                                     'initial_joint_angles': [0.1, 0.2], 'duration': 5})
    assert math.isinf(p.thruster_rate_limit) and p.joint_kp == 800.0
    assert list(p.current_world) == [0.1, 0.0, 0.0]
    # a parameter file is applied over config/plant.yaml, then the overrides
    p = load_plant_params(_write(tmp_path, {'joint_kp': 600.0, 'drag_scale': 2.0}),
                          {'drag_scale': 3.0})
    assert p.joint_kp == 600.0 and p.drag_scale == 3.0 and p.dt == 0.002


@pytest.mark.parametrize('key,value', [
    ('joint_kpp', 500.0),            # typo
    ('dt', 'fast'),                  # ill-typed
    ('compiled', 1),                 # bool expected
    ('current_world', [0.0, 0.0]),   # wrong length
    ('quadrature_points', 2.5),      # integer expected
    ('dt', -0.001),                  # out of range
    ('control_period', 'x'),         # node key, ill-typed
])
def test_bad_key_fails_naming_it(tmp_path, key, value):
    path = _write(tmp_path, {'dt': 0.002, key: value})
    with pytest.raises(ParameterError, match=re.escape(f"'{key}'")):
        load_plant_params(path)
    with pytest.raises(ParameterError, match=re.escape(f"'{key}'")):
        load_plant_params(overrides={key: value})


def test_missing_section_is_an_error(tmp_path):
    p = tmp_path / 'x.yaml'
    p.write_text('mocap: {ros__parameters: {rate: 100}}\n')
    with pytest.raises(ParameterError, match='plant'):
        load_plant_params(p)
