"""config/plant.yaml and load_plant_params: one source of truth, bad files fail naming the key."""
import math
import re

import pytest
import yaml

from aiauv_sim.plant import NODE_KEYS, PlantParams, default_plant_file, load_plant_params


def _write(tmp_path, params):
    p = tmp_path / 'plant.yaml'
    p.write_text(yaml.safe_dump({'plant': {'ros__parameters': params}}))
    return p


def test_default_file_loads_with_documented_values():
    p = load_plant_params()
    assert p.dt == 0.002                       # paper Sec. V-C
    assert p.joint_kp == 500.0 and p.compiled is True
    raw = yaml.safe_load(default_plant_file().read_text())['plant']['ros__parameters']
    for key in NODE_KEYS:
        if key != 'use_sim_time':
            assert key in raw, f'node key {key} missing from plant.yaml'
    fields = set(PlantParams.__dataclass_fields__)
    assert fields <= set(raw), f'keys missing from plant.yaml: {fields - set(raw)}'


def test_every_key_in_plant_yaml_is_commented():
    lines = default_plant_file().read_text().splitlines()
    for i, line in enumerate(lines):
        m = re.match(r'^    (\w+):', line)
        if m:
            assert lines[i - 1].lstrip().startswith('#'), f'{m.group(1)} has no comment above it'


def test_overrides_and_types(tmp_path):
    p = load_plant_params(overrides={'thruster_rate_limit': '.inf', 'joint_kp': 800,
                                     'current_world': [0.1, 0.0, 0.0], 'mode': 'realtime',
                                     'initial_joint_angles': [0.1, 0.2]})
    assert math.isinf(p.thruster_rate_limit) and p.joint_kp == 800.0
    assert p.current_world.tolist() == [0.1, 0.0, 0.0]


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
    with pytest.raises(ValueError, match=re.escape(f"'{key}'")):
        load_plant_params(path)
    with pytest.raises(ValueError, match=re.escape(f"'{key}'")):
        load_plant_params(overrides={key: value})


def test_missing_section_is_an_error(tmp_path):
    p = tmp_path / 'x.yaml'
    p.write_text('mocap: {ros__parameters: {rate: 100}}\n')
    with pytest.raises(ValueError, match='plant'):
        load_plant_params(p)
