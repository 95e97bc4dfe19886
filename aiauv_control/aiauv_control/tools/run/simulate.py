"""``scripts/simulate.sh``: one scenario in one process without ROS (the same cores as the
pipeline), writing ``DIR/run.mcap`` (same topics, types and stamps as a lockstep pipeline run)
and ``DIR/summary.json``; ``--cases`` sweeps the paper's six cases and prints one table.

Exit codes: 0 success; 1 the run failed; 2 bad arguments or a malformed scenario (named key).
"""
from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any, Dict, List, Optional

import yaml

from aiauv_control.scenario import PAPER_CASES, Scenario, ScenarioError, case
from aiauv_control.tools.common import fail, given, stamped_dir
from aiauv_control.tools.run.closed_loop import ClosedLoop, summarize
from aiauv_control.tools.run.pipeline import (
    build_parser,
    prepare_output,
    resolve_scenario,
    resolved_scenario_dict,
)
from aiauv_description.recording import McapRecorder, collect_provenance


def run_one(sc, out: Path, record: bool = True, quiet: bool = False,
            visualize: bool = False) -> Dict[str, Any]:
    """Run a scenario, write run.mcap and summary.json into ``out``; return the summary.
    ``visualize``: run.mcap also gets the visualizer's markers and the URDF."""
    prepare_output(out)
    scen = resolved_scenario_dict(sc)
    (out / 'scenario.yaml').write_text(yaml.safe_dump(scen, sort_keys=False))
    loop = ClosedLoop(sc, visualize=visualize and record)
    recorder = None
    if record:
        recorder = McapRecorder(str(out / 'run.mcap'), metadata={
            'scenario': {k: v if isinstance(v, str) else json.dumps(v, default=str)
                         for k, v in scen['scenario'].items()},
            'run': {'mode': 'one_process', 'seed': str(sc.seed)},
            'provenance': collect_provenance()})

    def progress(t: float, wall: float) -> None:
        if not quiet and int(round(t)) % 100 == 0:
            print(f'simulate: t = {t:.0f} s, real-time factor {t / max(wall, 1e-9):.0f}x',
                  flush=True)
    try:
        res = loop.run(recorder=recorder, progress=progress)
    finally:
        if recorder is not None:
            recorder.close()
    summary = summarize(res, sc.transient_s, sc)
    summary.update(scenario=sc.name, shape=sc.shape, law=sc.law, estimator=sc.estimator,
                   duration_s=sc.duration, seed=sc.seed, wall_time_s=round(res.wall_time, 2),
                   real_time_factor=round(sc.duration / max(res.wall_time, 1e-9), 1))
    (out / 'summary.json').write_text(json.dumps(summary, indent=2))
    return summary


def table(rows: List[Dict[str, Any]]) -> str:
    """Markdown table: per-DOF RMS (max) after the transient, peak and RMS thrust, its total
    variation (metrics.chattering), allocation error."""
    lines = ['| case | x | y | z | roll | pitch | yaw | peak thrust [N] | thrust RMS [N] | '
             'thrust TV [N/s] | alloc. err. RMS |\n'
             '|---|---|---|---|---|---|---|---|---|---|---|']
    for s in rows:
        pe, ae = s['position_error_m'], s['attitude_error_deg']

        def cell(d, k, unit):
            v = d.get(k) or {}
            if v.get('rms') is None:
                return '—'
            return f"{v['rms']:.3g} ({v['max']:.2g}) {unit}"
        th = s.get('thrust') or {}
        thr = th.get('peak_N')

        def num(v):
            return '—' if v is None else f'{v:.3g}'
        al = s.get('allocation_error') or {}
        al_rms = max((v.get('rms') or 0.0) for v in al.values()) if al else float('nan')
        lines.append(f"| {s['shape']} / {s['law']} ({s['estimator']}) | "
                     + ' | '.join(cell(pe, k, 'm') for k in ('x', 'y', 'z')) + ' | '
                     + ' | '.join(cell(ae, k, '°') for k in ('roll', 'pitch', 'yaw'))
                     + f" | {thr:.1f} | {num(th.get('rms_N'))} | "
                     + f"{num(th.get('total_variation_N_per_s'))} | {al_rms:.3g} |")
    return '\n'.join(lines)


def _paper_cases(ns) -> List[Scenario]:
    """The paper's six cases with the command line's duration and seed."""
    ov = given(duration=ns.duration, seed=ns.seed)
    return [case(shape, law, overrides=ov or None) for shape, law in PAPER_CASES]


def main(argv: Optional[List[str]] = None) -> int:
    ap = build_parser('simulate.sh', with_mode=False,
                      description='One scenario in one process without ROS: the same cores as '
                      'the pipeline, recorded to the same topics (DIR/run.mcap, summary.json).')
    ap.add_argument('--cases', action='store_true',
                    help="the paper's six cases (3 shapes x 2 laws), one table")
    ap.add_argument('--no-record', action='store_true', help='skip run.mcap (faster sweeps)')
    ap.add_argument('--visualize', action='store_true',
                    help="also record the visualizer's markers and the URDF (Foxglove's 3D view)")
    ns = ap.parse_args(argv)
    if ns.visualize and ns.no_record:
        ap.error('--visualize writes into run.mcap: not with --no-record')
    try:
        scenarios = _paper_cases(ns) if ns.cases else [resolve_scenario(ns)]
    except ScenarioError as exc:
        return fail('simulate', f'malformed scenario: {exc}')
    base = Path(ns.out) if ns.out else stamped_dir('simulate')
    rows = []
    for sc in scenarios:
        out = base / sc.name if ns.cases else base
        try:
            s = run_one(sc, out, record=not ns.no_record, quiet=ns.cases,
                        visualize=ns.visualize)
        except OSError as exc:
            return fail('simulate', str(exc))
        except Exception as exc:
            return fail('simulate', f'{sc.name} failed: {type(exc).__name__}: {exc}', 1)
        rows.append(s)
        print(f"simulate: {sc.name}: {sc.duration:g} s in {s['wall_time_s']:.1f} s "
              f"({s['real_time_factor']:.0f}x) -> {out}", flush=True)
    text = table(rows)
    print(text)
    if ns.cases:
        (base / 'cases.md').write_text(text + '\n')
        (base / 'cases.json').write_text(json.dumps(rows, indent=2))
    return 0


if __name__ == '__main__':
    sys.exit(main())
