"""scripts/study_law_b.sh's logic without runs: the grid, the overrides that reach the cores,
the criteria, the choice and the table (a diverged run is a row)."""
import itertools
import json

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


# ---- the review (scripts/study_law_b.sh --review) --------------------------------------------
from aiauv_control.gsta import Gsta  # noqa: E402
from aiauv_control.tools.studies import law_b_review as R  # noqa: E402
from aiauv_observers.hosmo import Hosmo  # noqa: E402


def test_degrees_hypothesis_is_the_radian_loop_with_scaled_gains():
    """An observer and a GSTA run on degrees equal, in radians, the scaled-gain ones."""
    c, f = R.DEG, R.degrees_scaling()
    t = np.arange(0.0, 5.0, 0.01)
    x = 0.2 * np.sin(1.3 * t) + 0.05 * t                     # [rad]
    deg, rad = Hosmo(1, 0.1, 'paper', wrap=()), Hosmo(1, 0.1, 'paper', wrap=())
    for k, fk in zip(('k1', 'k2', 'k3'), f['hosmo']):
        getattr(rad, k)[:] *= fk
    g_deg, g_rad = Gsta(1.0, 0.0006, 24.0, 0.01), Gsta(
        f['gsta'][0], 0.0006 * f['gsta'][1], 24.0 * f['gsta'][2], 0.01)
    for xi in x:
        a, b = deg.step(np.array([c * xi]), np.zeros(1)), rad.step(np.array([xi]), np.zeros(1))
        ua, za = g_deg.evaluate(np.array([a.x2_hat[0] - 0.3 * c]))     # sigma' = c sigma
        ub, zb = g_rad.evaluate(np.array([b.x2_hat[0] - 0.3]))
        g_deg.advance(za)
        g_rad.advance(zb)
        assert ua[0] == pytest.approx(c * ub[0], rel=1e-9, abs=1e-12)
    assert deg.x3_hat[0] == pytest.approx(c * rad.x3_hat[0], rel=1e-9)
    # with the printed set the degrees observer is no L -> L/c of the radian one (k2 ~ L^1/2)
    assert f['hosmo'][1] != pytest.approx(c ** -0.5)


def test_actual_disturbance_and_its_estimate_error():
    dt = 0.01
    t = np.arange(0.0, 20.0, dt)
    acc = np.stack([np.sin(0.5 * t)] * 6, 1)                 # x1'' [unit/s^2]
    u = np.full((t.size, 6), 0.3)                            # input term, constant
    x1 = np.stack([-4.0 * np.sin(0.5 * t)] * 6, 1)           # its double integral
    x3 = R.actual_disturbance(x1, u, dt)
    assert np.nanmax(np.abs(x3 - (acc - 0.3))) < 1e-3
    keep = t > 1.0
    assert max(R.disturbance_error(x3, x3, keep, 100)) == pytest.approx(0.0, abs=1e-12)
    assert min(R.disturbance_error(np.zeros_like(x3), x3, keep, 100)) == pytest.approx(1.0)
    e, ref = R.disturbance_error(np.zeros_like(x3), x3, keep, 100, absolute=True)[0]
    assert e == pytest.approx(ref) and not R.x3_explained(e, ref)
    assert R.x3_explained(0.9e-3, 1e-6)           # below the floor: nothing to explain


def test_pitch_follow_and_head_locked_windows():
    # the reference ramps 0 -> -10 deg over 300-330 s (done, within 10 %, at 327 s); the error
    # is 1 deg while it moves and 5 s after, 0.01 deg from then on
    t = np.arange(0.0, 450.0, 0.01)
    ref = -10.0 * np.clip((t - 300.0) / 30.0, 0.0, 1.0)
    e = np.where((t >= 300) & (t < 332), 1.0, 0.01)
    w = R.pitch_follow(t, e, ref, [300.0], 450.0)
    assert w[0]['t_done'] == pytest.approx(327.0, abs=0.02)
    assert w[0]['early_deg'] == pytest.approx(1.0) and w[0]['late_deg'] == pytest.approx(0.01)
    # a slow follower: still 1 deg late -> the ratio is 1 (judged 'no' in claims)
    w = R.pitch_follow(t, np.where(t >= 300, 1.0, 0.0), ref, [300.0], 450.0)
    assert w[0]['late_deg'] == pytest.approx(w[0]['early_deg'])
    # a change that does not move pitch, and an interval too short for the late window
    assert R.pitch_follow(t, e, 0 * ref, [300.0], 450.0) == []
    assert R.pitch_follow(t, e, ref, [300.0], 340.0) == []
    bump = np.zeros(t.size)
    for s in (50, 100, 150, 200):
        bump[(t >= s) & (t < s + 10)] = 1.0
    h = R.head_locked(t, np.stack([bump, 0 * bump + 0.1], 1), [50, 100, 150, 200, 250], [100],
                      250)
    assert h['n_windows'] == 3 and h['locked'][0] == pytest.approx(1.0)
    assert h['between'][0] == 0.0 and h['locked'][1] == pytest.approx(h['between'][1])


def test_review_grid_has_every_servo_law_and_a_comparator_for_each_law_b_run():
    for quick in (True, False):
        runs = R.grid(quick, False)
        servo = {(r.shape, r.servo, r.gains) for r in runs if r.block == 'servo'}
        assert len(servo) == 27 and {r.duration for r in runs} <= {R.DURATION_S, 100.0, 900.0}
        ids = {r.id for r in runs}
        for r in runs:
            if r.law == 'gsta_hosmo':
                a = R.Run(**{**R.asdict(r), 'gains': None, 'hosmo': None, 'degrees': False,
                             'observer_step': ''})
                assert a.id in ids, r.id
    full_L = {r.hosmo[1] for r in R.grid(False, False) if r.block == 'L' and r.hosmo}
    assert full_L == set(R.L_GRID)


def test_review_overrides_reach_the_cores():
    run = R.Run('L', 'c_shape', 'default', ('paper', 1e-3), True, 'position', 'lab',
                duration=30.0)
    sc = R.scenario(run)
    p, h = sc.node_parameters('plant'), sc.node_parameters('hosmo')
    assert (p['joint_model'], p['thruster_delay'], h['gains'], h['L']) == \
        ('position', 0.1, 'paper', [1e-3])
    assert sc.node_parameters('mocap')['position_noise_std'] == 0.001
    lp = sc.controller_params().law_params
    assert lp['k1'][3] == pytest.approx(R.DEG ** -0.5) and lp['k1'][0] == 1.0
    assert lp['beta'][5] == pytest.approx(24.0 * R.DEG ** 0.5)
    assert R.scenario(R.Run('L', 'c_shape', None, env='lab', duration=30.0)).estimator == 'ekf'
    t2 = R.scenario(R.Run('servo', 'i_shape', 'table2', servo='P', duration=30.0))
    assert t2.node_parameters('plant')['joint_kd'] == 0.0
    assert t2.node_parameters('hosmo')['gains'] == 'paper'


def test_review_tiny_run_measures_the_disturbance_estimate():
    r = R.run_one(R.Run('L', 'c_shape', 'default', ('homogeneous', 0.01), duration=25.0))
    assert not r['diverged'], r.get('error')
    assert len(r['x3_rel_err']) == 6 and all(np.isfinite(r['x3_rel_err']))
    assert r['saturated_ticks'] == 0.0 and r['thrust_rms_N'] < 10.0


def test_review_rule_and_bound():
    def row(run, rms_n, x3):
        return {'id': run.id, 'run': R.asdict(run), 'law': run.law, 'diverged': False,
                'thrust_rms_N': rms_n, 'swings_per_s': 0.0, 'saturated_ticks': 0.0,
                'peak_hz': 1.0, 'rms': dict.fromkeys(R.DOFS, 0.001),
                'x3_rel_err': [x3] * 6, 'x3_err_ref': [[x3 * 0.1, 0.1]] * 6}
    res = {}
    for env in R.ENVS:
        a = R.Run('L', 'c_shape', None, servo='PD', env=env)
        res[a.id] = row(a, 0.1, 0.0)
        for L, n, x3 in ((0.1, 30.0, 0.1), (0.01, 1.0, 0.3), (1e-3, 0.5, 0.9)):
            r = R.Run('L', 'c_shape', 'default', ('homogeneous', L), servo='PD', env=env)
            res[r.id] = row(r, n, x3)
    for r in res.values():
        if r['law'] == 'gsta_hosmo':
            R.judge(r, R._law_a(res, r))
    ch = R.choose(res)
    assert ch['all_envs']['setting'][:2] == ('homogeneous', 1e-3)     # 2 changes each: thrust
    assert [c[1] for c in ch['all_envs']['ranked']] == [1e-3, 0.01]   # the rule's order
    assert ch['L_lower_bound']['homogeneous, servo PD'] == 0.01
    assert R._lowest_contiguous({'0.1': False, '0.01': True, '0.001': True, '1e-4': False,
                                 '1e-5': True}) == 0.001
    assert 'L lower bound' in R.rule_text(ch)
    d = R.Run('L', 'c_shape', 'default', ('paper', 1e-3), True, 'PD')   # Sec. V only: never chosen
    res[d.id] = row(d, 0.1, 0.0)
    R.judge(res[d.id], R._law_a(res, res[d.id]))
    assert R.choose(res)['all_envs']['setting'][:2] == ('homogeneous', 1e-3)
    glance = R.l_summary(res)
    assert '| 30 tAX | 1 TAX | 0.5 TAx |' in glance and '| lab |' in glance
    # the tank's variant forgives the lab's tracking, never its thrust
    lab = R.Run('L', 'c_shape', 'default', ('homogeneous', 1e-3), servo='PD', env='lab')
    res[lab.id]['rms'] = dict.fromkeys(R.DOFS, 1.0)               # worse than law A there
    R.judge(res[lab.id], R._law_a(res, res[lab.id]))
    ch = R.choose(res)
    assert ch['all_envs']['setting'][:2] == ('homogeneous', 0.01)
    assert ch['lab_thrust']['setting'][:2] == ('homogeneous', 1e-3)
    res[lab.id]['thrust_ok'] = False
    assert R.choose(res)['lab_thrust']['setting'][:2] == ('homogeneous', 0.01)
    assert 'the lab the thrust property alone' in R.rule_text(ch)


def test_robustness_report_percentiles_and_failure_rate(tmp_path):
    from aiauv_control.tools.studies import robust_partial as P
    rows = []
    for i in range(100):
        m = {'base_error_max_m': 1e-3 * (i + 1), 'base_error_rms_m': 1e-4 * (i + 1),
             'attitude_error_deg': {'roll': {'rms': 0.01}, 'yaw': {'rms': 0.02 * i}},
             'thrust': {'rms_N': 1.0, 'saturated_tick_fraction': 0.0}}
        rows.append({'id': f'a-{i}', 'case': 'c_shape_gsta', 'law': 'gsta', 'wall_time_s': 6.0,
                     'status': 'ok' if i < 95 else 'diverged', 'metrics': m})
    (tmp_path / 'results.jsonl').write_text('\n'.join(json.dumps(r) for r in rows))
    text = P.report(tmp_path, planned=300)
    s = P.summary(rows)
    assert s['failure_rate'] == pytest.approx(0.05) and s['n'] == 100
    assert s['base error max'][0] == pytest.approx(48.0)          # over the 95 that finished
    assert '100 of 300 samples finished (partial)' in text and '10.00 samples per minute' in text
    assert s['lost'] == 0 and '| 100 | 5 (5.0 %) | 0 |' in text
    # lost: finished, but above 10 cm RMS or 5 deg RMS in an angle; a diverged one is failed
    rows[3]['metrics']['attitude_error_deg']['yaw']['rms'] = 5.5
    rows[4]['metrics']['base_error_rms_m'] = 0.2
    rows[96]['metrics']['base_error_rms_m'] = 0.2                   # diverged: not counted
    s = P.summary(rows)
    assert s['lost'] == 2 and s['lost_by'] == {'yaw': 1, 'position': 1}
    assert '| 2 (position 1, yaw 1) |' in P.table({'x': s})
