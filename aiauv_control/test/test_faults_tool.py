"""The fault matrix's error measure and table (scripts/faults.sh)."""
import math

import numpy as np
import pytest

from aiauv_control.tools.studies.faults import table, tracking_after
from aiauv_description.rotations import euler_to_quat


def test_errors_after_the_fault_are_position_distance_and_rotation_angle():
    t = np.arange(0.0, 10.0, 0.5)
    p_d = np.zeros((t.size, 3))
    q_d = np.tile([0.0, 0.0, 0.0, 1.0], (t.size, 1))
    p = p_d.copy()
    p[t >= 4.0] = [0.03, -0.04, 0.0]                       # 5 cm after the fault
    q = q_d.copy()
    q[t >= 6.0] = euler_to_quat(np.radians([3.0, 0.0, 4.0]))
    q[-1] *= -1.0                                           # the same attitude, other sign
    e = tracking_after(t, p, q, p_d, q_d, t_fault=4.0, t_from=6.0)
    angle = 2.0 * math.acos(abs(euler_to_quat(np.radians([3.0, 0.0, 4.0]))[3]))
    assert e['rms'][0] == pytest.approx(0.05) and e['max'][0] == pytest.approx(0.05)
    assert e['rms'][1] == pytest.approx(angle) and e['max'][1] == pytest.approx(angle)
    assert 4.9 < math.degrees(angle) < 5.1


def test_one_table_for_every_group_of_rows():
    rows = [{'fault': 'thruster_3 stuck at 0', 'law': 'gsta', 'survived': True, 'lost': '—',
             'error_after': (0.5, 0.02), 'max_after': (1.2, 0.1), 'note': ''},
            {'fault': 'node killed', 'survived': False, 'lost': 12, 'error_after': None}]
    lines = table(rows).splitlines()
    assert len(lines) == 4 and lines[2].startswith('| thruster_3 stuck at 0 | gsta | yes | — |')
    assert '| node killed | — | no | 12 | — |' in lines[3]
