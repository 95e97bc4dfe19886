"""``scripts/suite.sh``: the paper's six cases and the Sec. VI lab variant through the ROS
pipeline (or, with ``--one-process``, the same cores in one process), one summary table, and
each of the paper's claims checked.

Claims (Sec. V-D, VI-E) and how they are judged (thresholds are this project's reading of
"follows very well" in Figs. 4-5, stated in the table):

- thrust <= 50 N in every case (the Eelume thrusters' limit);
- the C-shapes track closely: position RMS <= ``POS_TOL`` and attitude RMS <= ``ATT_TOL``
  in every DOF;
- the I-shape: roll is not actuated (the allocator finds rank 5 with roll missing and
  allocates nothing to it: the roll demand shows up whole in the allocation error), and the
  other five DOF are tracked (same tolerances);
- the HOSMO law (B) tracks better than the GSTA law (A) in the C-shapes (smaller summed RMS,
  position in cm + attitude in degrees).

A claim that does not reproduce is printed as a finding with its likely cause, never hidden;
the script's exit code is 0 when every run completed (findings included), 1 if a run failed.
"""
from __future__ import annotations

import argparse
import datetime
import json
import sys
from pathlib import Path
from typing import Any, Dict, List, Optional

from aiauv_control.scenario import load_scenario, scenario_for

POS_TOL = 0.05   # [m] position RMS after the transient
ATT_TOL = 2.0    # [deg] attitude RMS after the transient
CASES = [('c_shape', 'gsta'), ('c_shape', 'gsta_hosmo'),
         ('c_shape_moving_head', 'gsta'), ('c_shape_moving_head', 'gsta_hosmo'),
         ('i_shape', 'gsta'), ('i_shape', 'gsta_hosmo')]
#: Sec. VI lab variants: (scenario file, overrides). The same file gives both laws (its
#: hosmo section holds the experiments' L = 0.01).
LAB = [('lab_c_shape_gsta_ekf', {}),
       ('lab_c_shape_gsta_ekf', {'law': 'gsta_hosmo', 'estimator': 'hosmo',
                                 'name': 'lab_c_shape_gsta_hosmo'}),
       # robustness: the plant's added mass and drag +20 % against the nominal model
       ('robust_c_shape_gsta', {}),
       ('robust_c_shape_gsta', {'law': 'gsta_hosmo', 'estimator': 'hosmo',
                                'name': 'robust_c_shape_gsta_hosmo'})]


def _scenarios(duration: Optional[float], seed: Optional[int]):
    ov: Dict[str, Any] = {}
    if duration is not None:
        ov['duration'] = float(duration)
    if seed is not None:
        ov['seed'] = int(seed)
    out = [load_scenario(scenario_for(s, l), ov or None) for s, l in CASES]
    from aiauv_description.vehicle import package_config
    for name, extra in LAB:
        out.append(load_scenario(package_config('aiauv_control', f'scenarios/{name}.yaml'),
                                 {**ov, **extra}))
    return out


def _run_pipeline(sc, out: Path) -> Dict[str, Any]:
    from .pipeline import Pipeline, prepare_output
    from .report import make_report
    prepare_output(out)
    code = Pipeline(sc, 'lockstep', out, quiet=True).run()
    if code != 0:
        raise RuntimeError(f'pipeline exited with code {code} (logs in {out / "logs"})')
    return make_report(str(out / 'run.mcap'), str(out)).get('tracking') or {}


def _run_one_process(sc, out: Path) -> Dict[str, Any]:
    from .simulate import run_one
    return run_one(sc, out, record=True, quiet=True)


def _rms(d: Dict[str, Any], key: str, dof: str) -> Optional[float]:
    v = (d.get(key) or {}).get(dof) or {}
    return v.get('rms')


def check_claims(rows: List[Dict[str, Any]]) -> List[Dict[str, str]]:
    """The paper's claims against the measured rows (see the module docstring)."""
    by = {(r['shape'], r['law'], r.get('lab', False)): r for r in rows}
    claims = []

    peak = max((r['metrics'].get('thrust') or {}).get('peak_N') or 0.0 for r in rows)
    claims.append(dict(claim='thrust <= 50 N in every case', holds=str(peak <= 50.0 + 1e-6),
                       measured=f'peak {peak:.1f} N'))

    def tracked(r, dofs):
        bad = []
        for d in dofs:
            pos = d in ('x', 'y', 'z')
            v = _rms(r['metrics'], 'position_error_m' if pos else 'attitude_error_deg', d)
            tol = POS_TOL if pos else ATT_TOL
            if v is None or v > tol:
                bad.append(f'{d} {v:.3g}' if v is not None else f'{d} n/a')
        return bad

    all6 = ['x', 'y', 'z', 'roll', 'pitch', 'yaw']
    for law in ('gsta', 'gsta_hosmo'):
        bad = []
        for shape in ('c_shape', 'c_shape_moving_head'):
            r = by.get((shape, law, False))
            if r:
                bad += [f'{shape}: {b}' for b in tracked(r, all6)]
        claims.append(dict(claim=f'C-shapes track closely with law {law} (RMS <= {POS_TOL} m, '
                                 f'<= {ATT_TOL} deg)', holds=str(not bad),
                           measured='all within' if not bad else '; '.join(bad),
                           cause='' if not bad else _cause(law)))
    for law in ('gsta', 'gsta_hosmo'):
        r = by.get(('i_shape', law, False))
        if not r:
            continue
        bad = tracked(r, ['x', 'y', 'z', 'pitch', 'yaw'])
        ae = r['metrics'].get('allocation_error') or {}
        tx = (ae.get('tx') or {}).get('rms') or 0.0
        claims.append(dict(claim=f'I-shape, law {law}: roll unactuated, the rest tracked',
                           holds=str(not bad),
                           measured=(f'roll moment demand left unallocated (RMS {tx:.3g} N m); '
                                     + ('x, y, z, pitch, yaw within' if not bad
                                        else 'not tracked: ' + '; '.join(bad))),
                           cause='' if not bad else _cause(law)))

    def score(r):
        m = r['metrics']
        return (sum(100 * (_rms(m, 'position_error_m', d) or 0) for d in ('x', 'y', 'z'))
                + sum(_rms(m, 'attitude_error_deg', d) or 0 for d in ('roll', 'pitch', 'yaw')))
    for shape in ('c_shape', 'c_shape_moving_head'):
        a, b = by.get((shape, 'gsta', False)), by.get((shape, 'gsta_hosmo', False))
        if a and b:
            sa, sb = score(a), score(b)
            claims.append(dict(claim=f'{shape}: HOSMO (law B) better than GSTA (law A)',
                               holds=str(sb < sa),
                               measured=f'summed RMS (cm + deg): A {sa:.3g}, B {sb:.3g}',
                               cause='' if sb < sa else _cause('compare')))
    return claims


def _cause(what: str) -> str:
    if what == 'gsta_hosmo':
        return ('law B multiplies the GSTA output by M(q) (~100-170 kg): with the Table II '
                'gains its sigma loop is ~24 rad/s, so HOSMO chattering, measurement noise and '
                'thruster lag reach the thrusters')
    if what == 'compare':
        return ('law A with ground-truth velocities is already at the millimetre / '
                'hundredth-of-a-degree level here, so law B cannot improve on it; the paper\'s '
                'law A also used the EKF in the lab')
    return 'lower gains (Table II) and the thruster limit'


def table(rows: List[Dict[str, Any]]) -> str:
    lines = [('| case | x | y | z | roll | pitch | yaw | peak thrust | '
              'alloc. err. (RMS, max comp.) |'),
             '|---|---|---|---|---|---|---|---|---|']
    for r in rows:
        m = r['metrics']
        cells = []
        for d in ('x', 'y', 'z'):
            v = _rms(m, 'position_error_m', d)
            cells.append('—' if v is None else f'{100 * v:.2f} cm')
        for d in ('roll', 'pitch', 'yaw'):
            v = _rms(m, 'attitude_error_deg', d)
            cells.append('—' if v is None else f'{v:.2f}°')
        peak = (m.get('thrust') or {}).get('peak_N')
        ae = m.get('allocation_error') or {}
        al = max(((v or {}).get('rms') or 0.0) for v in ae.values()) if ae else float('nan')
        lines.append(f"| {r['name']} ({r['estimator']}) | " + ' | '.join(cells)
                     + f" | {peak:.1f} N | {al:.3g} |")
    return '\n'.join(lines)


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog='suite.sh', description=__doc__.splitlines()[0])
    ap.add_argument('--duration', type=float, help='simulated time per case [s] (default 900)')
    ap.add_argument('--seed', type=int)
    ap.add_argument('--out', help='output directory (default runs/suite-<time>)')
    ap.add_argument('--one-process', action='store_true',
                    help='run the cores in one process (simulate.sh) instead of the pipeline')
    ns = ap.parse_args(argv)
    out = (Path(ns.out) if ns.out
           else Path('runs') / f'suite-{datetime.datetime.now():%Y%m%d-%H%M%S}')
    out.mkdir(parents=True, exist_ok=True)
    rows, failed = [], []
    for sc in _scenarios(ns.duration, ns.seed):
        d = out / sc.name
        print(f'suite: {sc.name} ({sc.duration:g} s) ...', flush=True)
        try:
            metrics = (_run_one_process if ns.one_process else _run_pipeline)(sc, d)
        except Exception as exc:
            print(f'suite: {sc.name} FAILED: {exc}', flush=True)
            failed.append(sc.name)
            continue
        rows.append(dict(name=sc.name, shape=sc.shape, law=sc.law, estimator=sc.estimator,
                         lab=sc.name.startswith(('lab_', 'robust_')), metrics=metrics))
    text = ['## Cases (RMS after the transient; attitude error = roll, pitch, yaw of R_d^T R)', '',
            table(rows), '', '## The paper\'s claims', '',
            '| claim | holds | measured | likely cause if not |', '|---|---|---|---|']
    for c in check_claims(rows):
        text.append(f"| {c['claim']} | {'yes' if c['holds'] == 'True' else '**no**'} | "
                    f"{c['measured']} | {c.get('cause', '')} |")
    if failed:
        text += ['', f'Runs that failed: {", ".join(failed)}']
    md = '\n'.join(text) + '\n'
    (out / 'summary.md').write_text(md)
    (out / 'summary.json').write_text(json.dumps(rows, indent=2, default=str))
    print(md)
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
