"""The fair tuning (``scripts/tune.sh``) and the comparison (``scripts/compare.sh``): the
procedure gives every law the same budget inside its box, the cost ranks what it says it
ranks, the tuning never sees a held-out case, the comparison's cases are the ones it names
(the lab's law B is the shipped one, the sweep's plants are common to every law), and both
commands run end to end on Dask with short runs."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml

from aiauv_control.scenario import load_scenario, shipped_dir
from aiauv_control.tools.studies import compare, tune
from aiauv_control.tools.sweep.spec import load_spec, tasks
from aiauv_description.vehicle import package_config

SPEC = package_config('aiauv_control', tune.DEFAULT_SPEC)


@pytest.fixture(scope='module')
def spec():
    return tune.load_tuning(SPEC)


# --------------------------------------------------------------------------------------------
# the procedure
# --------------------------------------------------------------------------------------------
def test_every_law_gets_the_same_budget_and_the_centre_first(spec):
    """Same number of factors and runs per law; run 0 is the centre; every point of round 1
    lies in the box and its Latin hypercube has one point per stratum of each factor."""
    assert {len(s.factors) for s in spec.laws.values()} == {4}
    ls = math.log(spec.spread)
    n = spec.rounds[0] - 1
    for i, (law, space) in enumerate(spec.laws.items()):
        pts = tune.round_points(space, spec, 0, i)
        assert len(pts) == spec.rounds[0]
        assert all(v == 1.0 for v in pts[0].values())
        logs = np.array([[math.log(p[k]) for k in space.factors] for p in pts[1:]])
        assert np.all(np.abs(logs) <= ls + 1e-12)
        strata = np.floor((logs / ls + 1.0) / 2.0 * n).astype(int)
        for col in strata.T:                       # one point per stratum
            assert sorted(col) == list(range(n)), (law, col)
        assert tune.round_points(space, spec, 0, i) == pts          # reproducible
    a, b = (tune.round_points(s, spec, 0, i) for i, s in enumerate(list(spec.laws.values())[:2]))
    assert list(a[1].values()) != list(b[1].values())              # each law its own design


def test_round_two_searches_around_round_ones_best_inside_the_box(spec):
    space = spec.laws['pd']
    best = {k: spec.spread ** 0.9 for k in space.factors}   # near the box's corner
    pts = tune.round_points(space, spec, 1, 0, best)
    assert len(pts) == spec.rounds[1]
    for p in pts:
        for k, v in p.items():
            lv, lb = math.log(v), math.log(best[k])
            assert lv <= math.log(spec.spread) + 1e-12                # clipped to the box
            assert abs(lv - lb) <= spec.shrink * math.log(spec.spread) + 1e-12


def test_factors_scale_only_the_gains_they_name(spec):
    space = spec.laws['pd']
    g = space.gains({'position_kp': 2.0, 'attitude_kp': 1.0, 'position_kd': 1.0,
                     'attitude_kd': 0.5})
    assert g['kp'] == [2 * x for x in space.centre['kp'][:3]] + space.centre['kp'][3:]
    assert g['kd'] == space.centre['kd'][:3] + [0.5 * x for x in space.centre['kd'][3:]]
    assert g['ki'] == space.centre['ki']
    assert space.centre == tune.load_tuning(SPEC).laws['pd'].centre     # not mutated


def _metrics(pos=0.003, att=0.1, rms=0.4, tv=0.2, dur=300.0, m=7):
    return {'base_error_rms_m': pos, 'attitude_error_angle_deg': {'rms': att, 'max': att},
            'attitude_error_deg': {k: {'rms': att, 'max': att} for k in ('roll', 'pitch',
                                                                         'yaw')},
            'thrust': {'energy_N2s': rms ** 2 * dur * m, 'total_variation_N_per_s': tv}}


def test_cost_ranks_tracking_effort_and_chattering_and_refuses_a_lost_run(spec):
    """Worse tracking, more thrust or more chatter each raise J; 1 cm, 1 deg, 1 N RMS and
    1 N/s cost the same; a run lost (10 cm RMS) or failed is infinitely bad."""
    base = tune.cost(_metrics(), spec.cost, 300.0, 7)
    for worse in (dict(pos=0.006), dict(att=0.2), dict(rms=0.8), dict(tv=0.4)):
        assert tune.cost(_metrics(**worse), spec.cost, 300.0, 7)['J'] > base['J']
    one = [tune.cost(_metrics(**{k: v, **{o: 0.0 for o in ('pos', 'att', 'rms', 'tv')
                                         if o != k}}), spec.cost, 300.0, 7)['J']
           for k, v in (('pos', 0.01), ('att', 1.0), ('rms', 1.0), ('tv', 1.0))]
    assert np.allclose(one, 1.0)
    assert tune.cost(_metrics(pos=0.11), spec.cost, 300.0, 7)['J'] == math.inf
    assert tune.cost(None, spec.cost, 300.0, 7)['J'] == math.inf


def test_the_tuning_case_is_the_nominal_c_shape_and_nothing_held_out(spec):
    """Sec. V C-shape: exact pose, no thruster lag, measured velocities, no perturbation; not
    a lab, other shape or robustness case."""
    sc = load_scenario(spec.scenario_path)
    nominal = load_scenario(shipped_dir() / 'c_shape_gsta.yaml')
    assert sc.shape == 'c_shape' and sc.estimator == 'ground_truth'
    assert sc.overrides == nominal.overrides                 # Sec. V: no lab imperfection
    assert sc.reference.changes == nominal.reference.changes
    assert np.array_equal(sc.reference.initial_pose, nominal.reference.initial_pose)
    assert not sc.raw.get('plant_perturbation')              # no model error
    assert sc.overrides['mocap']['position_noise_std'] == 0.0
    assert sc.overrides['plant']['thruster_time_constant'] == 0.0
    # only the start differs: 0.35 m and 11 deg off
    off = np.linalg.norm(sc.initial_state.position - nominal.reference.initial_pose[:3])
    assert 0.3 < off < 0.4 and sc.transient_s == 0.0


@pytest.mark.parametrize('edit, key', [
    (lambda s: s['laws']['pd']['factors']['position_kp'].update(kq=[0]), 'factors.position_kp.kq'),
    (lambda s: s['laws']['pd']['factors']['position_kp'].update(kp=[9]), 'factors.position_kp.kp'),
    (lambda s: s.update(rounds=[3]), 'tuning.rounds'),
    (lambda s: s.update(spread=0.5), 'tuning.spread'),
    (lambda s: s['cost'].pop('energy_N2'), 'tuning.cost'),
    (lambda s: s['laws'].update(nolaw=s['laws']['pd']), 'tuning.laws.nolaw'),
])
def test_a_malformed_tuning_spec_names_the_key(tmp_path, edit, key):
    s = yaml.safe_load(SPEC.read_text())
    edit(s['tuning'])
    f = tmp_path / 't.yaml'
    f.write_text(yaml.safe_dump(s))
    with pytest.raises(tune.TuningError, match=key.replace('.', r'\.').replace('[', r'\[')):
        tune.load_tuning(f)


def test_shipped_baseline_gains_are_a_point_of_the_box(spec):
    """The gains each baseline ships are the centre scaled by factors inside the box (what a
    tuning run can give), not hand-edited values outside the procedure."""
    from aiauv_control.laws import law_class, law_params_file
    for law, space in spec.laws.items():
        doc = yaml.safe_load(law_params_file(law_class(law)).read_text())
        shipped = doc['/**/gsta_controller']['ros__parameters']
        ratios = {}
        for key, centre in space.centre.items():
            vals = shipped[key] if len(shipped[key]) == len(centre) else shipped[key] * len(centre)
            for i, (v, c) in enumerate(zip(vals, centre)):
                named = [f for f, keys in space.factors.items() if i in keys.get(key, [])]
                if not named:                    # a gain no factor scales stays the centre's
                    assert math.isclose(v, c, rel_tol=1e-3), (law, key, i)
                    continue
                ratios.setdefault(named[0], []).append(v / c)
        assert set(ratios) == set(space.factors), law
        for f, rs in ratios.items():             # one factor: one ratio, inside the box
            assert np.allclose(rs, rs[0], rtol=1e-3), (law, f, rs)
            assert 1 / spec.spread - 1e-3 <= rs[0] <= spec.spread + 1e-3, (law, f, rs[0])


# --------------------------------------------------------------------------------------------
# the comparison's cases
# --------------------------------------------------------------------------------------------
def test_comparison_cases_are_the_named_ones(tmp_path):
    """Nominal = Sec. V files, lab = the lab files with the shipped HOSMO (not the paper's lab
    L), robust = paper_robustness's parameters, the same draws for every row."""
    rows = list(compare.ROWS)
    for kind in compare.KINDS:
        (tmp_path / kind).mkdir()
        f = tmp_path / kind / 'spec.yaml'
        f.write_text(yaml.safe_dump(compare.spec_mapping(kind, rows, compare.SHAPES, 3, 30.0,
                                                         tmp_path)))
        sp = load_spec(f)
        assert len(sp.cases) == len(rows) * len(compare.SHAPES)
        for c in sp.cases:
            shape, row = c.name.split('+', 1)
            assert c.shape == shape and c.law == compare.ROWS[row][0]
            if compare.ROWS[row][1]:
                assert c.estimator == compare.ROWS[row][1]
            lab = kind == 'lab'
            mocap = c.mapping['overrides'].get('mocap', {})
            assert (mocap.get('position_noise_std', 0.0) > 0) == lab, (kind, c.name)
            if lab and row in ('pd', 'gsta'):
                assert c.estimator == 'ekf'
            if lab and row == 'gsta_hosmo':      # the lab file's L = 0.01 is removed
                assert not c.mapping['overrides'].get('hosmo'), c.mapping['overrides']
        if kind == 'robust':
            ts = tasks(sp)
            by_index = {}
            for t in ts:
                by_index.setdefault(t['index'], set()).add(
                    tuple(sorted((k, v) for k, v in t['params'].items())))
            assert len(by_index) == 3 and all(len(v) == 1 for v in by_index.values())
            assert set(sp.parameters) == {'added_mass_scale', 'drag_scale', 'current_speed',
                                          'current_direction_deg'}


def _row(case, status='ok', pos=0.003, tv=1.0):
    return {'case': case, 'status': status,
            'metrics': None if status != 'ok' else dict(
                _metrics(pos=pos, tv=tv), base_error_max_m=2 * pos,
                thrust={'energy_N2s': 10.0, 'total_variation_N_per_s': tv, 'peak_N': 3.0,
                        'rms_N': 0.5, 'saturated_tick_fraction': 0.0, 'hf_power_share': 0.5})}


def test_table_counts_failed_and_lost_and_gives_percentiles():
    rows = ([_row('c_shape+pd', pos=p) for p in (0.001, 0.002, 0.003, 0.2)]
            + [_row('c_shape+pd', status='failed')])
    s = compare.group_stats(rows)
    assert (s['n'], s['failed'], s['lost']) == (5, 1, 1)
    assert s['position RMS'][0] == pytest.approx(2.5)          # P50 of 1, 2, 3, 200 mm
    t = compare.table(rows, 'robust', 'c_shape', ['pd', 'sta'])
    assert '| pd | 5 | 1 | 1 |' in t and '| sta |' not in t and 'P50 / P95' in t


# --------------------------------------------------------------------------------------------
# end to end, short
# --------------------------------------------------------------------------------------------
@pytest.mark.slow
def test_tune_and_compare_run_end_to_end(tmp_path):
    """A two-round tuning of ``sta`` (2 + 1 runs of 100 s) and a comparison of two laws on one
    shape (nominal and a 1-draw robust case, 25 s): the files they promise, the best run no
    worse than the centre, the tuned file the gains of that run."""
    s = yaml.safe_load(SPEC.read_text())
    s['tuning'].update(duration=100.0, rounds=[2, 1])   # long enough to reach: not lost
    s['tuning']['laws'] = {'sta': s['tuning']['laws']['sta']}
    f = tmp_path / 'spec.yaml'
    f.write_text(yaml.safe_dump(s))
    out = tmp_path / 'tune'
    assert tune.main(['--spec', str(f), '--workers', '1', '--out', str(out),
                      '--no-progress']) == 0
    text = (out / 'tuning.md').read_text()
    assert '## sta: every run' in text and (out / 'tuning.png').stat().st_size > 0
    tuned = yaml.safe_load((out / 'tuned' / 'sta.yaml').read_text())
    gains = tuned['/**/gsta_controller']['ros__parameters']
    rows = [r for d in ('round1', 'round2') for r in
            map(json.loads, (out / 'sta' / d / 'results.jsonl').read_text().splitlines())]
    assert len(rows) == 3 and all(r['status'] == 'ok' for r in rows)
    tuned_text = (out / 'tuned' / 'sta.yaml').read_text()
    run_id = next(r for r in rows if f"run {r['id']} " in tuned_text)    # the file names it
    fac = run_id['params']                        # the gains: centre x factor, by hand
    want_k1 = [10.0 * fac['position_k1']] * 3 + [10.0 * fac['attitude_k1']] * 3 + [10.0] * 8
    want_k2 = [2.0 * fac['position_k2']] * 3 + [2.0 * fac['attitude_k2']] * 3 + [2.0] * 8
    assert np.allclose(gains['k1'], want_k1, rtol=1e-3)
    assert np.allclose(gains['k2'], want_k2, rtol=1e-3)
    # the tuning refuses another spec in the same directory, unless --restart
    s['tuning']['seed'] = 24
    f2 = tmp_path / 'spec2.yaml'
    f2.write_text(yaml.safe_dump(s))
    assert tune.main(['--spec', str(f2), '--workers', '1', '--out', str(out),
                      '--no-progress']) == 2
    # the same command again resumes: nothing runs twice
    assert tune.main(['--spec', str(f), '--workers', '1', '--out', str(out),
                      '--no-progress']) == 0
    assert [len((out / 'sta' / d / 'results.jsonl').read_text().splitlines())
            for d in ('round1', 'round2')] == [2, 1]
    out = tmp_path / 'compare'
    assert compare.main(['--laws', 'pd,gsta', '--shapes', 'c_shape', '--cases',
                         'nominal,robust', '--samples', '1', '--duration', '25', '--workers',
                         '1', '--out', str(out), '--no-progress']) == 0
    md = (out / 'comparison.md').read_text()
    for part in ('## nominal: c_shape', '## robust: c_shape', '| pd | 1 | 0 | 0 |',
                 '| gsta | 1 | 0 | 0 |', 'plots/tracking_vs_energy.png'):
        assert part in md, part
    assert (out / 'plots' / 'robust_distributions.png').stat().st_size > 0


def test_compare_refuses_an_unknown_law_or_case(capsys):
    assert compare.main(['--laws', 'pd,nolaw']) == 2
    assert 'nolaw' in capsys.readouterr().err
    assert compare.main(['--cases', 'nominal,tank']) == 2
    assert 'tank' in capsys.readouterr().err


def test_attitude_error_angle_is_the_rotation_angle_whatever_the_axis_and_sign():
    """A 7 deg error about a tilted axis on a turning reference (half of the samples with the
    quaternion's sign flipped) gives 7 deg RMS and max; the position error's norm is exact."""
    from types import SimpleNamespace

    from aiauv_control.tools.sweep.spec import sample_metrics
    n = 500
    t = np.arange(n) * 0.01
    yaw = 0.3 * t
    q_d = np.column_stack([np.zeros(n), np.zeros(n), np.sin(yaw / 2), np.cos(yaw / 2)])
    ax = np.array([1.0, -2.0, 0.5]) / np.linalg.norm([1.0, -2.0, 0.5])
    a = math.radians(7.0)
    e = np.array([*(math.sin(a / 2) * ax), math.cos(a / 2)])
    x2, y2, z2, w2 = e
    x1, y1, z1, w1 = q_d.T
    q = np.column_stack([w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2, w1 * y2 - x1 * z2 + y1 * w2
                         + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
                         w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2])
    q[::2] *= -1.0
    p_d = np.column_stack([t, np.zeros(n), np.zeros(n)])
    res = SimpleNamespace(t=t, quat=q, quat_d=q_d, position_d=p_d,
                          position=p_d + [0.03, 0.04, 0.0], est_position=np.full((n, 3), np.nan))
    m = sample_metrics(res, {'position_error_m': {}, 'attitude_error_deg': {}}, 0.0)
    assert m['attitude_error_angle_deg']['rms'] == pytest.approx(7.0, rel=1e-9)
    assert m['attitude_error_angle_deg']['max'] == pytest.approx(7.0, rel=1e-9)
    assert m['base_error_rms_m'] == pytest.approx(0.05)
