"""``scripts/suite.sh``: the paper's six cases, Table II's printed law-B cases and the Sec. VI
lab variants through the ROS pipeline (or, with ``--one-process``, the same cores in one
process), one summary table, and every claim of the paper's Sec. V-D judged.

The claims and how each is judged are in :mod:`aiauv_control.tools.studies.claims`: per set of cases
(the six shipped cases; Table II's law-B cases against the shipped law-A cases), each claim
holds ``yes`` or ``no`` with its measured figure, is ``not judged`` when the runs end before
the manoeuvre it is about, or ``not run`` when a case of its set has no row (a scenario file
absent, or its run failed). A cause is given only where the run's own data measure one.

The lab rows (EKF) also show the share of mocap poses the EKF rejected as outliers, checked
against the mocap's injected outlier rate + :data:`OUTLIER_MARGIN`.

Exit code 0 when every run completed (claims that do not hold included), 1 if a run failed.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any, Dict, List, Optional

from aiauv_control.scenario import PAPER_CASES, ScenarioError, case, load_scenario, shipped_dir
from aiauv_control.tools.common import fail, given, stamped_dir
from aiauv_control.tools.report.metrics import CHATTER_CORNER_HZ
from aiauv_control.tools.report.recording import make_report
from aiauv_control.tools.run.pipeline import Pipeline, prepare_output
from aiauv_control.tools.run.simulate import run_one
from aiauv_control.tools.studies.claims import (
    ATT,
    POS,
    SETS,
    check_claims,
    claims_markdown,
    headline,
    rms,
    run_span,
)
from aiauv_sim.mocap import load_mocap_params

CASES = PAPER_CASES
#: Sec. VI lab variants: (scenario file, overrides). The same file gives both laws (its
#: hosmo section holds the experiments' L = 0.01).
LAB = [('lab_c_shape_gsta_ekf', {}),
       ('lab_c_shape_gsta_ekf', {'law': 'gsta_hosmo', 'estimator': 'hosmo',
                                 'name': 'lab_c_shape_gsta_hosmo'}),
       # robustness: the plant's added mass and drag +20 % against the nominal model
       ('robust_c_shape_gsta', {}),
       ('robust_c_shape_gsta', {'law': 'gsta_hosmo', 'estimator': 'hosmo',
                                'name': 'robust_c_shape_gsta_hosmo'})]
#: Table II as printed (the paper's HOSMO gains, L = 0.1; law B, Sec. V conditions):
#: (scenario file, overrides), loaded after the cases and LAB, each a row of its own.
TABLE2 = [('table2_c_shape_gsta_hosmo', {}),
          ('table2_c_shape_moving_head_gsta_hosmo', {}),
          ('table2_i_shape_gsta_hosmo', {})]
#: The EKF may reject at most the injected outlier rate plus this share of the poses [-]
#: (good poses gated out: 1e-4 by the gate's design, ekf.yaml gate_probability).
OUTLIER_MARGIN = 0.01


def scenarios(duration: Optional[float], seed: Optional[int],
               absent: Optional[List[str]] = None):
    """The suite's scenarios; a LAB or TABLE2 file that is not there is skipped and its name
    appended to ``absent`` (its claims then say "not run")."""
    ov = given(duration=duration, seed=seed)
    out = [case(s, l, overrides=ov or None) for s, l in CASES]
    for name, extra in LAB + TABLE2:
        path = shipped_dir() / f'{name}.yaml'
        if path.is_file():
            out.append(load_scenario(path, {**ov, **extra}))
        elif absent is not None:
            absent.append(name)
    return out


def _run_pipeline(sc, out: Path) -> Dict[str, Any]:
    prepare_output(out)
    code = Pipeline(sc, 'lockstep', out, quiet=True).run()
    if code != 0:
        raise RuntimeError(f'pipeline exited with code {code} (logs in {out / "logs"})')
    rep = make_report(str(out / 'run.mcap'), str(out))
    return dict(rep.get('tracking') or {}, ekf_outliers=rep.get('ekf_outliers'))


def _outlier_probability(sc) -> float:
    """The mocap's injected outlier rate of a scenario (mocap.yaml + its overrides)."""
    return float(load_mocap_params(None, sc.node_parameters('mocap')).outlier_probability)


def _outlier_cell(r: Dict[str, Any]) -> str:
    eo = r['metrics'].get('ekf_outliers')
    if not eo or eo.get('share') is None:
        return '—'
    return f"{100 * eo['share']:.2g} % ({eo['rejected_outlier']}/{eo['poses']})"


def table(rows: List[Dict[str, Any]]) -> str:
    """Per case: RMS after the transient per DOF, peak thrust, unconstrained peak, allocation
    error, EKF outlier share."""
    lines = [('| case | x | y | z | roll | pitch | yaw | peak thrust | unconstrained peak | '
              f'thrust TV [N/s] | power above {CHATTER_CORNER_HZ:g} Hz | '
              'alloc. err. (RMS, max comp.) | '
              'EKF outliers rejected |'),
             '|---|---|---|---|---|---|---|---|---|---|---|---|---|']
    for r in rows:
        m = r['metrics']
        # three significant digits: law B's errors are micrometres, law A's millimetres
        cells = ['—' if v is None else f'{1000 * v:.3g} mm' for v in (rms(r, d) for d in POS)] + \
            ['—' if v is None else f'{v:.3g}°' for v in (rms(r, d) for d in ATT)]
        peak = (m.get('thrust') or {}).get('peak_N')
        un = (m.get('unconstrained_thrust') or {}).get('peak_N')
        ae = m.get('allocation_error') or {}
        al = max(((v or {}).get('rms') or 0.0) for v in ae.values()) if ae else float('nan')
        tv = (m.get('thrust') or {}).get('total_variation_N_per_s')
        hf = (m.get('thrust') or {}).get('hf_power_share')
        lines.append(f"| {r['name']} ({r['estimator']}) | " + ' | '.join(cells)
                     + f" | {'—' if peak is None else f'{peak:.1f} N'} | "
                     + f"{'—' if un is None else f'{un:.1f} N'} | "
                     + f"{'—' if tv is None else f'{tv:.3g}'} | "
                     + f"{'—' if hf is None else f'{100 * hf:.2g} %'} | {al:.3g} | "
                     + f'{_outlier_cell(r)} |')
    return '\n'.join(lines)


def outlier_checks(rows: List[Dict[str, Any]]) -> List[Dict[str, Any]]:
    """Per EKF row: the rejected share against the injected outlier rate + the margin."""
    out = []
    for r in rows:
        eo = r['metrics'].get('ekf_outliers')
        if not eo or eo.get('share') is None or r.get('outlier_probability') is None:
            continue
        bound = r['outlier_probability'] + OUTLIER_MARGIN
        out.append(dict(name=r['name'], share=eo['share'], injected=r['outlier_probability'],
                        bound=bound, holds=eo['share'] <= bound))
    return out


def _short_note(rows: List[Dict[str, Any]]) -> List[str]:
    """A line saying the suite ends before its schedule's last change, if it does."""
    ends = [(run_span(r), (r['metrics'].get('windows') or [{}])[-1]) for r in rows]
    short = [(e, w) for e, w in ends if w and not w.get('complete', True)]
    if not short:
        return []
    e, w = min(short, key=lambda x: x[0])
    return [f"**The runs end at {e:g} s, before the end of the window after the schedule's "
            f"last change ({w['t_change']:g}–{w['t_stop']:g} s): the claims about the whole "
            'schedule are not judged.**', '']


def summary_markdown(rows: List[Dict[str, Any]], claims: List[Dict[str, str]],
                     failed: List[str], absent: List[str]) -> str:
    text = ['## Cases (RMS after the transient; attitude error = roll, pitch, yaw of R_d^T R)',
            '', table(rows), '',
            'Unconstrained peak: the largest |f| of the allocator\'s pseudo-inverse of T(q) '
            'applied to the desired wrench, before the 50 N limit (the produced thrust is '
            'clipped at 50 N, so it cannot show a demand above it).', '']
    checks = outlier_checks(rows)
    if checks:
        text += ['## EKF outlier gate', '',
                 f'| case | rejected | injected outlier rate | bound (+{100 * OUTLIER_MARGIN:g} %)'
                 ' | within |', '|---|---|---|---|---|'] + [
            f"| {c['name']} | {100 * c['share']:.3g} % | {100 * c['injected']:.3g} % | "
            f"{100 * c['bound']:.3g} % | {'yes' if c['holds'] else '**no**'} |"
            for c in checks] + ['']
    text += (["## The paper's claims (Sec. V-D)", '',
              ' '.join(headline(claims, cs.name) + '.' for cs in SETS), '']
             + _short_note(rows) + claims_markdown(claims))
    if absent:
        text += [f'Scenario files absent (not run): {", ".join(absent)}', '']
    if failed:
        text += [f'Runs that failed: {", ".join(failed)}', '']
    return '\n'.join(text)


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog='suite.sh', description=__doc__.split('\n\n')[0])
    ap.add_argument('--duration', type=float, help='simulated time per case [s] (default 900)')
    ap.add_argument('--seed', type=int)
    ap.add_argument('--out', help='output directory (default runs/suite-<time>)')
    ap.add_argument('--one-process', action='store_true',
                    help='run the cores in one process (simulate.sh) instead of the pipeline')
    ap.add_argument('--render', metavar='DIR',
                    help="no runs: write DIR/summary.md again from DIR/summary.json (the "
                         "tables and the claims of a finished suite, with today's code)")
    ns = ap.parse_args(argv)
    if ns.render:
        d = Path(ns.render)
        try:
            rows = json.loads((d / 'summary.json').read_text())
        except (OSError, ValueError) as exc:
            return fail('suite', f'cannot read {d / "summary.json"}: {exc}')
        claims = check_claims(rows)
        md = summary_markdown(rows, claims, [], [])
        (d / 'summary.md').write_text(md)
        (d / 'claims.json').write_text(json.dumps(claims, indent=2))
        print(md)
        return 0
    out = Path(ns.out) if ns.out else stamped_dir('suite')
    rows, failed, absent = [], [], []
    try:                                     # every case resolves before any run
        cases = scenarios(ns.duration, ns.seed, absent)
    except ScenarioError as exc:
        return fail('suite', f'malformed scenario: {exc}')
    out.mkdir(parents=True, exist_ok=True)
    for sc in cases:
        print(f'suite: {sc.name} ({sc.duration:g} s) ...', flush=True)
        try:
            metrics = (run_one(sc, out / sc.name, record=True, quiet=True) if ns.one_process
                       else _run_pipeline(sc, out / sc.name))
        except Exception as exc:
            print(f'suite: {sc.name} FAILED: {exc}', flush=True)
            failed.append(sc.name)
            continue
        rows.append(dict(name=sc.name, shape=sc.shape, law=sc.law, estimator=sc.estimator,
                         lab=sc.name.startswith(('lab_', 'robust_')), duration=sc.duration,
                         outlier_probability=(_outlier_probability(sc)
                                              if sc.estimator == 'ekf' else None),
                         metrics=metrics))
    claims = check_claims(rows)
    md = summary_markdown(rows, claims, failed, absent)
    (out / 'summary.md').write_text(md)
    (out / 'summary.json').write_text(json.dumps(rows, indent=2, default=str))
    (out / 'claims.json').write_text(json.dumps(claims, indent=2))
    print(md)
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
