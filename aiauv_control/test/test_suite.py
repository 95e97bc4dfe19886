"""The suite's claim checks: a claim that holds says so, one that does not is a finding with a
cause, and the script runs end to end (one-process mode, short runs)."""
import json

from aiauv_control.tools import suite


def _row(name, shape, law, pos_cm, att_deg, peak=5.0, tx=0.0, lab=False):
    m = {'position_error_m': {d: {'rms': pos_cm / 100, 'max': pos_cm / 50} for d in 'xyz'},
         'attitude_error_deg': {d: {'rms': att_deg, 'max': 2 * att_deg}
                                for d in ('roll', 'pitch', 'yaw')},
         'thrust': {'peak_N': peak},
         'allocation_error': {k: {'rms': tx if k == 'tx' else 0.0, 'max': tx}
                              for k in ('fx', 'fy', 'fz', 'tx', 'ty', 'tz')}}
    return dict(name=name, shape=shape, law=law, estimator='x', lab=lab, metrics=m)


def test_claims_hold_and_fail_as_measured():
    rows = [_row('a', 'c_shape', 'gsta', 0.5, 0.2), _row('b', 'c_shape', 'gsta_hosmo', 0.2, 0.1),
            _row('c', 'c_shape_moving_head', 'gsta', 0.5, 0.3),
            _row('d', 'c_shape_moving_head', 'gsta_hosmo', 9.0, 0.1),   # B fails to track
            _row('e', 'i_shape', 'gsta', 1.0, 0.5, tx=0.3),
            _row('f', 'i_shape', 'gsta_hosmo', 1.0, 0.5, peak=50.5),
            _row('g', 'c_shape', 'gsta', 30.0, 9.0, lab=True)]          # lab rows: not judged
    c = {x['claim']: x for x in suite.check_claims(rows)}
    assert c['thrust <= 50 N in every case']['holds'] == 'False'
    ka = [k for k in c if k.startswith('C-shapes track closely with law gsta ')][0]
    kb = [k for k in c if k.startswith('C-shapes track closely with law gsta_hosmo')][0]
    assert c[ka]['holds'] == 'True'
    assert c[kb]['holds'] == 'False' and 'c_shape_moving_head' in c[kb]['measured']
    assert c[kb]['cause']
    assert c['I-shape, law gsta: roll unactuated, the rest tracked']['holds'] == 'True'
    assert c['c_shape: HOSMO (law B) better than GSTA (law A)']['holds'] == 'True'
    assert c['c_shape_moving_head: HOSMO (law B) better than GSTA (law A)']['holds'] == 'False'


def test_suite_runs_end_to_end_in_one_process(tmp_path, capsys):
    code = suite.main(['--one-process', '--duration', '0.5', '--out', str(tmp_path)])
    assert code == 0
    text = (tmp_path / 'summary.md').read_text()
    assert "The paper's claims" in text and 'lab_c_shape_gsta_hosmo' in text
    rows = json.loads((tmp_path / 'summary.json').read_text())
    assert len(rows) == len(suite.CASES) + len(suite.LAB)
    assert (tmp_path / 'i_shape_gsta' / 'run.mcap').exists()
