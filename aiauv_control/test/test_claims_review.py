"""The time-series claims of Sec. V-D (claims.judge_*) on synthetic measures: each can fail."""
import numpy as np

from aiauv_control.tools.studies import claims as C


def test_theta_follow_holds_only_when_the_late_error_is_small():
    good = [{'shape': 'c_shape', 'pitch_follow': [{'t': 300.0, 'early_deg': 1.0,
                                                   'late_deg': 0.05}]}]
    bad = [{'shape': 'i_shape', 'pitch_follow': [{'t': 300.0, 'early_deg': 1.0,
                                                  'late_deg': 0.5}]}]
    assert C.judge_theta_follow(good, 'B')['holds'] == 'yes'
    assert C.judge_theta_follow(good + bad, 'B')['holds'] == 'no'
    assert C.judge_theta_follow([{'shape': 'c_shape', 'pitch_follow': []}], 'B')['holds'] == \
        'not judged'
    # never lost: a late error at the floor holds whatever the ratio; above it, it does not
    tiny = [{'shape': 'i_shape', 'pitch_follow': [{'t': 300.0, 'early_deg': 0.001,
                                                   'late_deg': 0.001}]}]
    assert C.judge_theta_follow(tiny, 'B')['holds'] == 'yes'
    tiny[0]['pitch_follow'][0].update(early_deg=0.05, late_deg=0.05)
    assert C.judge_theta_follow(tiny, 'B')['holds'] == 'no'


def test_head_step_needs_the_locked_windows_larger():
    row = {'head_locked': {'locked': [0.01, 0.3], 'between': [0.01, 0.1], 'n_windows': 9}}
    assert C.judge_head_step(row, 'A')['holds'] == 'yes'
    row['head_locked']['locked'] = [0.015, 0.15]
    c = C.judge_head_step(row, 'A')
    assert c['holds'] == 'no' and c['cause'] == C.NOT_EXPLAINED
    assert C.judge_head_step(None, 'A')['holds'] == 'not judged'


def test_sigma_floor_nonzero_and_falling_with_h():
    h = np.array([0.01, 0.005, 0.0025])
    assert C.judge_sigma_floor(list(zip(h, 3 * h ** 2)), [], 'A')['holds'] == 'yes'
    assert C.judge_sigma_floor(list(zip(h, 0 * h + 1e-5)), [], 'A')['holds'] == 'no'   # flat
    assert C.judge_sigma_floor(list(zip(h, [1e-5, 1e-6, 0.0])), [], 'A')['holds'] == 'no'
    assert C.judge_sigma_floor([(0.01, 1e-5)], [], 'A')['holds'] == 'not judged'


def test_one_saturated_fraction_definition_in_the_tables():
    assert 'ticks' in C.SATURATED_DEFINITION
    assert any(C.SATURATED_DEFINITION in line for line in C.claims_markdown([]))
