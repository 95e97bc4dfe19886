"""The suite's claims (aiauv_control.tools.studies.claims) on synthetic rows: every Sec. V-D claim
is listed per set, a claim that fails says "no" with its figure and "not explained", a suite too
short for a manoeuvre says "not judged", a missing case "not run", a measured cause is given
where the data measure one; and the script runs end to end (one-process mode, short runs)."""
import copy
import json

import pytest

from aiauv_control.tools.studies import claims as C
from aiauv_control.tools.studies import suite

DOFS = ('x', 'y', 'z', 'roll', 'pitch', 'yaw')
IDS = {'tracking', 'theta', 'psi100', 'psi600', 'head', 'below50', 'alloc', 'better',
       'forces_up', 'forces_down', 'i_worse'}
CHANGES = (100.0, 300.0, 450.0, 600.0)


def _stats(pos_cm, att_deg, peak_factor=2.0):
    return {'position_error_m': {d: {'rms': pos_cm / 100, 'max': peak_factor * pos_cm / 100}
                                 for d in 'xyz'},
            'attitude_error_deg': {d: {'rms': att_deg[i], 'max': peak_factor * att_deg[i]}
                                   for i, d in enumerate(('roll', 'pitch', 'yaw'))}}


def _row(name, pos_cm=0.3, att=(0.1, 0.5, 0.1), end=900.0, thrust_rms=1.0, peak=5.0,
         unconstrained=5.0, sat=0.0, rank=6, alloc_tx=1e-3, demand_tx=0.5, yaw_peak=(0.3, 0.3),
         steady=None):
    """A row as the suite builds it; yaw_peak: max |yaw error| after the first / last change."""
    shape = name.replace('table2_', '').rsplit('_gsta', 1)[0]
    law = 'gsta_hosmo' if name.endswith('hosmo') else 'gsta'
    windows = []
    for i, tc in enumerate(CHANGES):
        w = dict(t_change=tc, t_stop=tc + 50.0, complete=end >= tc + 50.0,
                 samples=5000 if end >= tc else 0, **_stats(pos_cm, att))
        w['attitude_error_deg']['yaw']['max'] = yaw_peak[0] if i == 0 else yaw_peak[1]
        windows.append(w)
    m = dict(t_start=0.0, t_end=end, samples=1, **_stats(pos_cm, att), windows=windows,
             steady=dict(samples=1, **_stats(pos_cm, steady or att)),
             thrust={'peak_N': peak, 'rms_N': thrust_rms, 'saturated_tick_fraction': sat,
                     'saturated_fraction': sat / 7},
             unconstrained_thrust={'peak_N': unconstrained, 'limit_N': 50.0},
             thruster_rank={'min': rank, 'max': rank},
             desired_wrench={k: {'rms': demand_tx if k == 'tx' else 2.0, 'max': 4.0}
                             for k in ('fx', 'fy', 'fz', 'tx', 'ty', 'tz')},
             allocation_error={k: {'rms': alloc_tx if k == 'tx' else 0.0, 'max': alloc_tx}
                               for k in ('fx', 'fy', 'fz', 'tx', 'ty', 'tz')},
             unreachable_wrench={k: {'rms': demand_tx if k == 'tx' and rank < 6 else 0.0,
                                     'max': 1.0} for k in ('fx', 'fy', 'fz', 'tx', 'ty', 'tz')})
    return dict(name=name, shape=shape, law=law, estimator='x', duration=end, metrics=m)


def _rows(end=900.0, **by_name):
    """The six shipped cases (C-shapes: exact allocation; I-shape: rank 5, roll unallocated),
    with per-case keyword changes."""
    base = {
        'c_shape_gsta': dict(alloc_tx=1e-15), 'c_shape_gsta_hosmo': dict(alloc_tx=1e-15),
        'c_shape_moving_head_gsta': dict(alloc_tx=1e-15, steady=(0.1, 0.7, 0.2)),
        'c_shape_moving_head_gsta_hosmo': dict(alloc_tx=1e-15, steady=(0.1, 0.7, 0.2)),
        'i_shape_gsta': dict(rank=5, alloc_tx=0.5, yaw_peak=(8.0, 0.3)),
        'i_shape_gsta_hosmo': dict(rank=5, alloc_tx=0.5, yaw_peak=(8.0, 0.3)),
    }
    return [_row(n, end=end, **{**kw, **by_name.get(n, {})}) for n, kw in base.items()]


def _by(claims, set_name='defaults'):
    return {(c['id'], c['claim'].split(':')[0]): c for c in claims if c['set'] == set_name}


def test_every_claim_is_listed_per_set_with_its_figure():
    claims = C.check_claims(_rows())
    for s in ('defaults', 'table2'):
        assert {c['id'] for c in claims if c['set'] == s} == IDS
    d = [c for c in claims if c['set'] == 'defaults']
    assert len(d) == 2 * 7 + 2 + 2 + 1 + 1                 # per law x 2, pairwise per shape
    assert all(c['holds'] in ('yes', 'no') and c['measured'] for c in d)
    # nothing is run for table2: every claim needing a table2 case says so
    t2 = [c for c in claims if c['set'] == 'table2']
    assert all(c['holds'] == 'not run' and 'table2_' in c['measured']
               for c in t2 if 'law B' in c['claim'] or c['id'] in ('better', 'forces_up',
                                                                     'forces_down', 'i_worse'))
    assert all(c['holds'] != 'not run' for c in t2 if c['claim'].startswith('law A'))


def test_a_claim_that_fails_says_no_with_its_figure_and_not_explained():
    rows = _rows(**{'c_shape_gsta_hosmo': dict(pos_cm=9.0),              # B does not track
                    'i_shape_gsta_hosmo': dict(pos_cm=0.05, att=(0.01, 0.02, 0.01),
                                               yaw_peak=(0.03, 0.03))})   # B better in I
    c = _by(C.check_claims(rows))
    tb = c[('tracking', 'law B')]
    assert tb['holds'] == 'no' and 'c_shape x 9 cm' in tb['measured']
    assert tb['cause'] == 'c_shape x: not explained; c_shape y: not explained; ' \
        'c_shape z: not explained'
    assert c[('tracking', 'law A')]['holds'] == 'yes' and c[('tracking', 'law A')]['cause'] == ''
    better = [x for x in C.check_claims(rows) if x['id'] == 'better' and x['set'] == 'defaults']
    assert [x['holds'] for x in better] == ['no', 'no']   # c_shape: B 27+; moving head: equal
    assert better[0]['measured'].startswith('A ') and better[0]['cause'] == C.NOT_EXPLAINED
    worse = c[('i_worse', 'i_shape')]
    assert worse['holds'] == 'no' and worse['cause'] == C.NOT_EXPLAINED
    assert c[('psi100', 'law A')]['holds'] == 'yes' and '(80x)' in c[('psi100', 'law A')][
        'measured']
    assert c[('psi100', 'law B')]['holds'] == 'no'


def test_no_fixed_explanation_text_anywhere():
    """Every cause is either empty (holds), "not explained", or built from measured figures."""
    rows = _rows(**{n: dict(pos_cm=20.0, att=(5.0, 5.0, 5.0), thrust_rms=0.1, peak=0.1)
                    for n in ('c_shape_gsta_hosmo', 'i_shape_gsta_hosmo')})
    for c in C.check_claims(rows):
        assert c['cause'] in ('', C.NOT_EXPLAINED) or '(measured)' in c['cause'] \
            or 'rank' in c['cause'] or 'not explained' in c['cause'], c
    assert not hasattr(suite, '_cause')


def test_forces_below_50_n_fails_on_the_unconstrained_thrust_alone():
    """The produced thrust never exceeds 50 N (clipped); a demand above it must still fail."""
    rows = _rows(**{'c_shape_gsta_hosmo': dict(peak=50.0, unconstrained=77.0)})
    c = _by(C.check_claims(rows))
    assert c[('below50', 'law B')]['holds'] == 'no'
    assert 'unconstrained peak 77 N' in c[('below50', 'law B')]['measured']
    assert c[('below50', 'law A')]['holds'] == 'yes'
    rows = _rows(**{'i_shape_gsta': dict(sat=0.01)})         # a tick at the limit: no
    assert _by(C.check_claims(rows))[('below50', 'law A')]['holds'] == 'no'


def test_allocation_error_and_its_measured_causes():
    c = _by(C.check_claims(_rows()))
    al = c[('alloc', 'law A')]
    # C-shapes exact (rank 6, no saturation): the claim does not hold, with the measured cause
    assert al['holds'] == 'no' and 'i_shape: RMS 0.5' in al['measured']
    assert 'mostly tx = 1.00 of its demand, T(q) rank 5' in al['measured']
    assert 'c_shape: T(q) has rank 6 in every tick and no thruster reached the limit' \
        in al['cause']
    # the I-shape's roll outside the tolerance: explained by the rank-5 measurement
    rows = _rows(**{'i_shape_gsta': dict(att=(3.0, 0.5, 0.1))})
    tr = _by(C.check_claims(rows))[('tracking', 'law A')]
    assert tr['holds'] == 'no' and 'i_shape roll 3°' in tr['measured']
    assert 'rank 5 in every tick' in tr['cause'] and '1.00 of the roll demand' in tr['cause']


def test_a_short_suite_is_not_judged_never_no():
    rows = _rows(end=40.0, **{'c_shape_gsta_hosmo': dict(pos_cm=9.0)})
    claims = C.check_claims(rows)
    d = [c for c in claims if c['set'] == 'defaults']
    assert all(c['holds'] == 'not judged' for c in d)
    psi = [c for c in d if c['id'] == 'psi100'][0]
    assert psi['measured'] == 'not judged: run ends at 40 s, before the first change at 100 s'
    better = [c for c in d if c['id'] == 'better'][0]
    assert better['measured'].startswith('not judged: run ends at 40 s, before the last change '
                                         'at 600 s')
    assert better['cause'] == ''
    # 150 s: the first change's window is complete, the last change is not reached
    d = [c for c in C.check_claims(_rows(end=150.0)) if c['set'] == 'defaults']
    assert [c['holds'] for c in d if c['id'] == 'psi100'] == ['yes', 'yes']
    assert all(c['holds'] == 'not judged' for c in d if c['id'] != 'psi100')
    # 620 s: inside the last change's window
    d = [c for c in C.check_claims(_rows(end=620.0)) if c['set'] == 'defaults']
    assert 'inside the 600–650 s window' in [c for c in d if c['id'] == 'theta'][0]['measured']
    text = suite.summary_markdown(rows, claims, [], [])
    assert 'The runs end at 40 s' in text and 'defaults: 0 of 20 claims hold' in text


def test_table2_set_pairs_its_law_b_cases_with_the_shipped_law_a_cases():
    rows = _rows()
    for shape in C.SHAPES:
        r = copy.deepcopy([x for x in rows if x['name'] == f'{shape}_gsta_hosmo'][0])
        r['name'] = f'table2_{shape}_gsta_hosmo'
        r['metrics']['thrust'].update(rms_N=30.0, peak_N=50.0, saturated_tick_fraction=0.6)
        r['metrics']['unconstrained_thrust']['peak_N'] = 120.0
        rows.append(r)
    c = _by(C.check_claims(rows), 'table2')
    assert c[('below50', 'law B')]['holds'] == 'no'
    assert c[('below50', 'law A')]['holds'] == 'yes'
    assert c[('forces_up', 'c_shape')]['holds'] == 'yes'
    assert 'table2: ' in C.headline(C.check_claims(rows), 'table2')


def test_outlier_check_of_the_lab_rows():
    r = _row('lab_c_shape_gsta_ekf')
    r['metrics']['ekf_outliers'] = {'poses': 1000, 'rejected_outlier': 25, 'share': 0.025}
    r['outlier_probability'] = 0.002
    (chk,) = suite.outlier_checks([r, _row('c_shape_gsta')])
    assert chk['bound'] == pytest.approx(0.012) and not chk['holds']
    assert '2.5 % (25/1000)' in suite.table([r])


def test_suite_runs_end_to_end_in_one_process(tmp_path, capsys):
    code = suite.main(['--one-process', '--duration', '0.5', '--out', str(tmp_path)])
    assert code == 0
    text = (tmp_path / 'summary.md').read_text()
    assert "The paper's claims" in text and 'lab_c_shape_gsta_hosmo' in text
    assert 'run ends at 0.5 s, before the first change at 100 s' in text
    assert '**no**' not in text.split("## The paper's claims")[1]     # nothing judged
    rows = json.loads((tmp_path / 'summary.json').read_text())
    assert len(rows) == len(suite.CASES) + len(suite.LAB) + len(suite.TABLE2)
    assert (tmp_path / 'i_shape_gsta' / 'run.mcap').exists()
    lab = [r for r in rows if r['name'] == 'lab_c_shape_gsta_ekf'][0]
    assert lab['metrics']['ekf_outliers']['poses'] > 0 and lab['outlier_probability'] == 0.002
    assert '## EKF outlier gate' in text
    claims = json.loads((tmp_path / 'claims.json').read_text())
    assert {c['set'] for c in claims} == {'defaults', 'table2'}
    # --render writes the same summary from the saved rows, without a run
    (tmp_path / 'summary.md').write_text('stale')
    assert suite.main(['--render', str(tmp_path)]) == 0
    assert (tmp_path / 'summary.md').read_text() == text
    assert suite.main(['--render', str(tmp_path / 'absent')]) != 0
