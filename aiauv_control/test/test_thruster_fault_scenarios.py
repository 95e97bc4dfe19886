"""Scenario key ``thruster_faults``: validated naming the key, passed to the plant and the
allocator, and in the closed loop a detected fault reaches the controller as allocation error
while an undetected one does not."""
import subprocess
import sys

import numpy as np
import pytest

from aiauv_control.scenario import ScenarioError, load_scenario, shipped_dir
from aiauv_control.tools.run.closed_loop import ClosedLoop

C_SHAPE = shipped_dir() / 'c_shape_gsta.yaml'


def _faults(events, **extra):
    return {'thruster_faults': dict(extra, events=events)}


def test_faults_reach_the_plant_and_the_allocator():
    sc = load_scenario(C_SHAPE, _faults([{'thruster': 3, 't': 150, 'kind': 'stuck_zero'},
                                         {'thruster': 'thruster_5', 't': 10.5, 'kind': 'loss',
                                          'value': 0.25}]))
    assert sc.node_parameters('plant')['thruster_faults'] == [
        'thruster_3 150.0 stuck_zero', 'thruster_5 10.5 loss 0.25']
    assert sc.node_parameters('allocator')['use_thruster_health'] is True
    blind = load_scenario(C_SHAPE, _faults([], detected=False))
    assert blind.node_parameters('allocator')['use_thruster_health'] is False
    assert 'use_thruster_health' not in load_scenario(C_SHAPE).node_parameters('allocator')


@pytest.mark.parametrize('value, key', [
    ({'events': [{'thruster': 9, 't': 1, 'kind': 'stuck_zero'}]}, 'events[0].thruster'),
    ({'events': [{'thruster': 1, 't': 1, 'kind': 'jammed'}]}, 'events[0].kind'),
    ({'events': [{'thruster': 1, 't': 1, 'kind': 'loss'}]}, 'events[0].value'),
    ({'events': [{'thruster': 1, 't': 1, 'kind': 'reversed', 'value': 1}]}, 'events[0].value'),
    ({'events': [{'thruster': 1, 't': -1, 'kind': 'stuck_zero'}]}, 'events[0].t'),
    ({'events': [{'thruster': 1, 'kind': 'stuck_zero'}]}, 'events[0].t'),
    ({'events': [{'thruster': 1, 't': 1, 'kind': 'stuck_at', 'value': 90}]}, 'events[0]'),
    ({'events': [{'thruster': 1, 't': 1, 'kind': 'stuck_zero'},
                 {'thruster': 1, 't': 2, 'kind': 'reversed'}]}, 'events[1]'),
    ({'events': [{'thruster': 1, 't': 1, 'kind': 'stuck_zero', 'when': 3}]}, 'events[0].when'),
    ({'detected': 'yes'}, 'thruster_faults.detected'),
    ({'events': {'thruster': 1}}, 'thruster_faults.events'),
])
def test_malformed_fault_keys_are_named(value, key):
    with pytest.raises(ScenarioError, match=key.replace('[', r'\[').replace(']', r'\]')):
        load_scenario(C_SHAPE, {'thruster_faults': value})


def test_simulate_refuses_a_malformed_fault_with_exit_2(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('scenario:\n  extends: c_shape_gsta.yaml\n  thruster_faults:\n'
                   '    events: [{thruster: 1, t: 1.0, kind: loss, value: 2.0}]\n')
    r = subprocess.run([sys.executable, '-m', 'aiauv_control.tools.run.simulate', '--scenario',
                        str(bad), '--out', str(tmp_path / 'out')], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 2 and 'thruster_faults.events[0]' in r.stderr, r.stderr


def test_a_detected_fault_reaches_the_anti_windup_an_undetected_one_does_not():
    """thruster_1 stuck at zero takes a vertical-plane direction away. Detected, the allocator
    reports the part of the demand it cannot give (the controller's anti-windup input) and
    commands nothing to thruster_1; undetected, it commands thruster_1 and reports no error."""
    runs = {}
    for detected in (True, False):
        sc = load_scenario(C_SHAPE, dict(_faults([{'thruster': 1, 't': 0.5,
                                                    'kind': 'stuck_zero'}], detected=detected),
                                         duration=3.0))
        runs[detected] = ClosedLoop(sc).run()
    after = runs[True].t >= 0.5 - 1e-9
    for res in runs.values():
        assert np.all(res.thrust[after, 0] == 0.0)             # the plant: no thrust either way
    assert np.all(runs[True].command[after, 0] == 0.0)
    assert np.abs(runs[False].command[after, 0]).max() > 1e-3
    err_detected = np.abs(runs[True].alloc_error[after]).max()
    assert err_detected > 1e-3 and np.abs(runs[False].alloc_error[after]).max() < 1e-9
    np.testing.assert_array_equal(runs[True].command[~after], runs[False].command[~after])
