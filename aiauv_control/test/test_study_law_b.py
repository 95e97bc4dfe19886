"""scripts/study_law_b.sh's logic without runs: the grid, the overrides that reach the cores,
the criteria, the choice and the table (a diverged run is a row)."""
import itertools

import numpy as np
import pytest

from aiauv_control.scenario import case
from aiauv_control.tools.report.metrics import band_crossings
from aiauv_control.tools.studies import law_b as S


def test_band_crossings_counts_full_swings_only():
    t = np.arange(0.0, 1.0, 0.01)
    square = np.where(np.sin(2 * np.pi * 5 * t) >= 0, 50.0, -50.0)      # 5 Hz: 9 swings
    dither = 4.0 * (-1.0) ** np.arange(t.size)                           # inside the band
    assert band_crossings(np.stack([square, dither, 0.5 + dither], 1), 5.0).tolist() == [9, 0, 0]


def test_grid_is_one_factor_at_a_time_around_both_centres():
    rows = S.ofat(full=False)
    for centre, factor, cfg in rows:
        c = S.CENTRES[centre]
        differ = [f for f in S.FACTORS if getattr(cfg, f) != getattr(c, f)]
        assert differ == ([] if factor == 'centre' else [factor])
    assert len(S.grid(False)) == len({c.key() for c in S.grid(False)}) == 17
    # every configuration with <= 2 printed settings changed (period excluded) with --pairs
    small = {c.key() for c in S.grid(False, True) if c.period == S.CONTRACT_PERIOD_S}
    every = {S.Config(*v).key() for v in itertools.product(
        S.FACTORS['gains'], S.FACTORS['L'], (0.01,), S.FACTORS['servo'], S.FACTORS['joint_model'])
        if len(S.Config(*v).changes()) <= 2}
    assert every <= small
    assert len(S.grid(True)) == 180


@pytest.mark.parametrize('cfg', [S.Config(gains='homogeneous', L=0.03, period=0.002,
                                          servo='P', joint_model='base_rows')])
def test_overrides_reach_the_cores(cfg):
    sc = case('c_shape', 'gsta_hosmo', overrides=cfg.overrides(150.0))
    h = sc.node_parameters('hosmo')
    assert (h['gains'], h['L'], h['joint_model'], h['control_period']) == \
        ('homogeneous', [0.03], 'base_rows', 0.002)
    p = sc.node_parameters('plant')
    assert (p['joint_kp'], p['joint_kd'], p['control_period'], p['batch_steps']) == \
        (500.0, 0.0, 0.002, 1)
    assert sc.node_parameters('mocap')['rate'] == pytest.approx(500.0)
    cp = sc.controller_params()
    assert (cp.law_params['joint_model'], cp.control_period, sc.duration) == \
        ('base_rows', 0.002, 150.0)


def _result(shape, cfg, rms_n, swings, dof_rms, diverged=False):
    r = {'id': S.Job(shape, cfg).id, 'shape': shape,
         'law': 'gsta' if cfg is None else 'gsta_hosmo',
         'config': None if cfg is None else S.asdict(cfg), 'wall_s': 1.0, 'diverged': diverged}
    if diverged:
        r['error'] = 'FloatingPointError: plant state non-finite'
    else:
        r.update(thrust_rms_N=rms_n, saturated_fraction=0.0, swings_per_s=swings, peak_hz=3.0,
                 rms=dict(zip(S.DOFS, dof_rms)))
    return r


def test_choice_fewest_changes_then_thrust_and_floors():
    a = [1.0, 1.0, 1e-4, 1e-4, 1e-4, 0.2]                 # law A: z, roll, pitch at micrometres
    good = [0.5, 0.5, 0.05, 0.01, 0.01, 0.1]               # below the floors there: no worse
    res = {}
    for shape in S.SHAPES:
        for cfg, rms_n, sw, dof in (
                (None, 0.1, 0.0, a),
                (S.PRINT, 36.0, 6.0, good),                          # chatters
                (S.Config(L=0.01), 6.0, 4.0, good),                  # 1 change, swings
                (S.Config(servo='PD kp x10'), 2.0, 0.0, [2.0] + good[1:]),   # x worse than A
                (S.DEFAULT, 1.1, 0.0, good),                         # 2 changes
                (S.Config(gains='homogeneous', servo='P'), 0.9, 0.0, good),  # 2, less thrust
                (S.Config(period=0.002), 0.5, 0.0, good)):           # 0 changes, not adoptable
            r = _result(shape, cfg, rms_n, sw, dof)
            res[r['id']] = r
    res[S.Job('c_shape', S.Config(joint_model='torque')).id] = _result(
        'c_shape', S.Config(joint_model='torque'), 0, 0, a, diverged=True)
    for r in res.values():
        if r['law'] == 'gsta_hosmo':
            S.judge(r, res[S.Job(r['shape'], None).id])
    ch = S.choose(res)
    want = S.Job('c_shape', S.Config(gains='homogeneous', servo='P')).id
    assert ch['c_shape'] == want and ch['both'] == S.Config(gains='homogeneous', servo='P').key()
    assert res[S.Job('c_shape', S.Config(servo='PD kp x10')).id]['tracking_ok'] is False
    text = S.table(res, False) + S.choice_text(ch, res)
    assert 'diverged: FloatingPointError' in text and 'reported, not adoptable' in text


def test_refuses_a_duration_without_the_100_s_change(capsys):
    assert S.main(['--duration', '100', '--out', '/tmp/unused']) == 2
    assert '--duration' in capsys.readouterr().err
