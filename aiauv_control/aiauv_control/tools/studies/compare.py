"""``scripts/compare.sh``: every law on one vehicle under one protocol, on the sweep engine.

Rows (:data:`ROWS`): the baseline laws with their tuned gains (``scripts/tune.sh``), the GSTA
with measured velocities (law A), the GSTA with the HOSMO's estimates (``gsta+hosmo``: law A's
law, law B's observer) and law B, the GSTA laws with the study's defaults (Table II's gains per
shape). Cases, for each shape (``c_shape``, ``c_shape_moving_head``, ``i_shape``):

* ``nominal``: the Sec. V case (``<shape>_gsta.yaml``: no lag, exact pose, measured velocities);
* ``lab``: the lab variant (``lab_<shape>_gsta_ekf.yaml``: thruster lag, rate limit and delay,
  mocap noise, latency and outliers, the EKF's velocities; law B and ``gsta+hosmo`` the HOSMO
  on the same poses). The C-shape lab file's HOSMO override (the paper's experimental L) is
  removed, so that every law-B row is the shipped law B;
* ``robust``: the Sec. V case under ``paper_robustness.yaml``'s uncertainty (added mass and drag
  x0.7-1.3, a current up to 0.1 m/s), ``--samples`` draws, the same plants for every row.

None of these is the tuning case alone: the lab, the other shapes and the sweep are held out.
Each kind of case is one sweep (``DIR/<kind>/``, a spec written there and run by
:func:`aiauv_control.tools.sweep.engine.run_sweep`: resumable, ``sweep.md`` per kind), all on one
Dask client. Then ``DIR/comparison.md`` (:func:`table`) and ``DIR/plots/`` (tracking against
thrust energy per law; distributions over the sweep).
"""
from __future__ import annotations

import argparse
import datetime
import json
import math
import sys
import time
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np
import yaml

from aiauv_control.scenario import read_document, shipped_dir
from aiauv_control.tools.common import fail, pyplot, save_figure
from aiauv_control.tools.studies.robust_partial import LOST_ATT_DEG, LOST_POS_M, lost_by
from aiauv_control.tools.sweep.engine import (
    add_cluster_options,
    cluster,
    prepare_dir,
    read_results,
    run_sweep,
)
from aiauv_control.tools.sweep.report import write_with_plots
from aiauv_control.tools.sweep.spec import SpecError, load_spec
from aiauv_description.vehicle import package_config

#: row name -> (law, estimator or None: the case's own / the law's default).
ROWS: Dict[str, Tuple[str, Optional[str]]] = {
    'pd': ('pd', None),
    'sta': ('sta', None),
    'adaptive_sta': ('adaptive_sta', None),
    'ismc': ('ismc', None),
    'gsta': ('gsta', None),
    'gsta+hosmo': ('gsta', 'hosmo'),
    'gsta_hosmo': ('gsta_hosmo', 'hosmo'),
}
SHAPES = ('c_shape', 'c_shape_moving_head', 'i_shape')
KINDS = ('nominal', 'lab', 'robust')
#: the robustness sweep whose uncertainty the ``robust`` cases take
ROBUST_SPEC = 'sweeps/paper_robustness.yaml'
#: --quick: simulated time of every run [s] (the 100 s move and 50 s after it) and draws
QUICK_DURATION_S = 150.0
QUICK_SAMPLES = 2
#: the full study's draws, and the simulated time of a robust sample [s] (the nominal and lab
#: runs are the cases' own 900 s): 300 s holds the 100 s and 300 s moves at a third of the cost
DEFAULT_SAMPLES = 5
ROBUST_DURATION_S = 300.0


def _scenario_file(kind: str, shape: str) -> str:
    return f'lab_{shape}_gsta_ekf.yaml' if kind == 'lab' else f'{shape}_gsta.yaml'


def case_name(shape: str, row: str) -> str:
    return f'{shape}+{row}'


def spec_mapping(kind: str, rows: Sequence[str], shapes: Sequence[str], samples: int,
                 duration: Optional[float], out: Path) -> Dict[str, Any]:
    """The sweep spec of one kind of case (written to ``out/<kind>/spec.yaml``)."""
    cases = []
    for shape in shapes:
        scen = _scenario_file(kind, shape)
        if kind == 'lab':        # the shipped law B in the lab (not the paper's lab L)
            local = out / kind / f'{shape}.yaml'
            local.write_text(yaml.safe_dump({'scenario': {
                'extends': str(shipped_dir() / scen), 'name': f'compare_lab_{shape}',
                'overrides': {'hosmo': {'gains': None, 'L': None}}}}, sort_keys=False))
            scen = local.name
        for row in rows:
            law, est = ROWS[row]
            cases.append({'scenario': scen, 'law': law, 'name': case_name(shape, row),
                          **({'estimator': est} if est else {})})
    s: Dict[str, Any] = {'name': f'compare_{kind}', 'cases': cases, 'samples': 1,
                         'sampling': 'random', 'seed': 1, 'record_worst': 0}
    if kind == 'robust':
        r = read_document(package_config('aiauv_control', ROBUST_SPEC), 'sweep', SpecError,
                          'spec', 'a sweep spec')
        s.update(samples=samples, sampling=r.get('sampling', 'lhs'), seed=r['seed'],
                 parameters=r['parameters'],
                 divergence_threshold_m=r.get('divergence_threshold_m', 2.0),
                 description=f'compare: Sec. V cases under {Path(ROBUST_SPEC).name}\'s '
                             'uncertainty')
    else:
        s['description'] = f'compare: the {kind} case of each shape'
    if duration is not None:
        s['duration'] = float(duration)
    return {'sweep': s}


# --------------------------------------------------------------------------------------------
# the table (pure: rows in, text out)
# --------------------------------------------------------------------------------------------
#: (column, unit, function of a row's metrics)
COLUMNS = (
    ('position RMS', 'mm', lambda m: 1e3 * m['base_error_rms_m']),
    ('position max', 'mm', lambda m: 1e3 * m['base_error_max_m']),
    ('attitude RMS', 'deg', lambda m: m['attitude_error_angle_deg']['rms']),
    ('attitude max', 'deg', lambda m: m['attitude_error_angle_deg']['max']),
    ('thrust peak', 'N', lambda m: m['thrust']['peak_N']),
    ('thrust RMS', 'N', lambda m: m['thrust']['rms_N']),
    ('saturated', '%', lambda m: 100.0 * m['thrust']['saturated_tick_fraction']),
    ('variation', 'N/s', lambda m: m['thrust']['total_variation_N_per_s']),
    ('power > 1 Hz', '%', lambda m: None if m['thrust']['hf_power_share'] is None
     else 100.0 * m['thrust']['hf_power_share']),
    ('energy', 'kN² s', lambda m: 1e-3 * m['thrust']['energy_N2s']),
)


def _value(m: Dict[str, Any], f) -> Optional[float]:
    try:
        v = f(m)
    except (KeyError, TypeError):
        return None
    return float(v) if v is not None and math.isfinite(v) else None


def _fmt(v: Optional[float]) -> str:
    if v is None:
        return '—'
    return f'{v:.3g}' if abs(v) < 1e4 else f'{v:.2e}'


def group_stats(rows: Sequence[Dict[str, Any]]) -> Dict[str, Any]:
    """Samples, failed (diverged or crashed), lost (finished above the lost limits) and per
    column the P50 and P95 over the finished samples (one sample: its value twice)."""
    ok = [r for r in rows if r['status'] == 'ok']
    out: Dict[str, Any] = {'n': len(rows), 'failed': len(rows) - len(ok),
                           'lost': sum(1 for r in ok if lost_by(r['metrics']))}
    for col, _u, f in COLUMNS:
        v = [x for x in (_value(r['metrics'], f) for r in ok) if x is not None]
        out[col] = None if not v else tuple(float(p) for p in np.percentile(v, (50, 95)))
    return out


def table(rows: Sequence[Dict[str, Any]], kind: str, shape: str, order: Sequence[str]) -> str:
    """The markdown table of one kind and shape: a line per comparison row."""
    robust = kind == 'robust'
    head = '| law | runs | failed | lost | ' + ' | '.join(
        f'{c} [{u}]' + (' P50 / P95' if robust else '') for c, u, _ in COLUMNS) + ' |'
    lines = [head, '|' + '---|' * (4 + len(COLUMNS))]
    for row in order:
        rr = [r for r in rows if r['case'] == case_name(shape, row)]
        if not rr:
            continue
        s = group_stats(rr)
        cells = []
        for c, _u, _f in COLUMNS:
            v = s[c]
            cells.append('—' if v is None else (f'{_fmt(v[0])} / {_fmt(v[1])}' if robust
                                                 else _fmt(v[0])))
        lines.append(f"| {row} | {s['n']} | {s['failed']} | {s['lost']} | "
                     + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def summary_table(rows_by_kind: Dict[str, List[Dict[str, Any]]], order: Sequence[str]) -> str:
    """Per law over every shape and kind: failure rate, lost rate, median position / attitude
    RMS of the finished runs, median thrust RMS and variation."""
    lines = ['| law | runs | failure rate | lost rate | position RMS P50 [mm] | attitude RMS '
             'P50 [deg] | thrust RMS P50 [N] | variation P50 [N/s] |', '|---|---|---|---|---|'
             '---|---|---|']
    for row in order:
        rr = [r for rows in rows_by_kind.values() for r in rows
              if r['case'].split('+', 1)[1] == row]
        if not rr:
            continue
        s = group_stats(rr)
        n = s['n']
        p50 = {c: _fmt(s[c][0]) if s[c] else '—' for c, _u, _f in COLUMNS}
        lines.append(f"| {row} | {n} | {100 * s['failed'] / n:.1f} % | "
                     f"{100 * s['lost'] / n:.1f} % | {p50['position RMS']} | "
                     f"{p50['attitude RMS']} | {p50['thrust RMS']} | {p50['variation']} |")
    return '\n'.join(lines)


# --------------------------------------------------------------------------------------------
# plots
# --------------------------------------------------------------------------------------------
def plots(rows_by_kind: Dict[str, List[Dict[str, Any]]], order: Sequence[str], out: Path
          ) -> List[str]:
    """``plots/tracking_vs_energy.png`` (per kind: position RMS against thrust energy, a marker
    per run, a colour per law) and ``plots/robust_distributions.png`` (per law, box plots of
    position RMS, attitude RMS and thrust variation over the robust samples)."""
    plt = pyplot()
    (out / 'plots').mkdir(exist_ok=True)
    files = []
    colours = {row: f'C{i}' for i, row in enumerate(order)}
    markers = {s: m for s, m in zip(SHAPES, 'o^s')}
    kinds = [k for k in KINDS if rows_by_kind.get(k)]
    fig, axes = plt.subplots(1, len(kinds), figsize=(5 * len(kinds), 4.2), squeeze=False)
    for ax, kind in zip(axes[0], kinds):
        for r in rows_by_kind[kind]:
            if r['status'] != 'ok':
                continue
            shape, row = r['case'].split('+', 1)
            m = r['metrics']
            ax.scatter(m['thrust']['energy_N2s'], 1e3 * m['base_error_rms_m'], s=14,
                       c=colours.get(row, 'k'), marker=markers.get(shape, 'o'), alpha=0.7)
        ax.set_xscale('log')
        ax.set_yscale('log')
        ax.set_xlabel('thrust energy ∫Σf² dt [N² s]')
        ax.set_ylabel('position RMS [mm]')
        ax.set_title(kind)
        ax.grid(True, which='both', alpha=0.3)
    handles = [plt.Line2D([], [], ls='', marker='o', color=colours[r], label=r) for r in order]
    handles += [plt.Line2D([], [], ls='', marker=markers[s], color='grey', label=s)
                for s in SHAPES]
    axes[0][-1].legend(handles=handles, fontsize=7, loc='best')
    save_figure(fig, out / 'plots' / 'tracking_vs_energy.png')
    files.append('plots/tracking_vs_energy.png')
    rob = [r for r in rows_by_kind.get('robust', []) if r['status'] == 'ok']
    if rob:
        cols = (('position RMS', 'mm'), ('attitude RMS', 'deg'), ('variation', 'N/s'))
        fig, axes = plt.subplots(1, len(cols), figsize=(15, 4.2))
        for ax, (col, unit) in zip(axes, cols):
            f = next(ff for c, _u, ff in COLUMNS if c == col)
            data, labels = [], []
            for row in order:
                v = [x for x in (_value(r['metrics'], f) for r in rob
                                 if r['case'].split('+', 1)[1] == row) if x is not None]
                if v:
                    data.append(v)
                    labels.append(row)
            if data:
                ax.boxplot(data, tick_labels=labels, whis=(5, 95))
            ax.set_yscale('log')
            ax.set_ylabel(f'{col} [{unit}]')
            ax.tick_params(axis='x', rotation=30)
            ax.grid(True, axis='y', which='both', alpha=0.3)
        fig.suptitle('robust: every shape, whiskers P5-P95')
        save_figure(fig, out / 'plots' / 'robust_distributions.png')
        files.append('plots/robust_distributions.png')
    return files


def write(out: Path, rows_by_kind: Dict[str, List[Dict[str, Any]]], order: Sequence[str],
          shapes: Sequence[str], meta: Dict[str, Any]) -> Path:
    """``comparison.md`` and its plots; returns its path."""
    lines = ['# Comparison of the control laws', '',
             f"{meta['date']}; git {meta['git']}; {meta['runs']} runs; {meta['wall_s']:.0f} s "
             f"of wall time in the invocation that wrote this ({meta['workers']}). Durations: "
             f"{meta['durations']}." + (f" Robust draws: {meta['samples']} per law and shape "
                                        f"({Path(ROBUST_SPEC).name})." if meta['samples']
                                        else ''), '',
             f'Failed: diverged (base error above the sweep\'s {meta["threshold"]:g} m) or '
             f'crashed. Lost: ran to the end above {100 * LOST_POS_M:g} cm RMS in position or '
             f'{LOST_ATT_DEG:g}° RMS in an attitude angle. Errors after each case\'s transient: '
             'position = the base position error\'s norm, attitude = the error rotation\'s '
             'angle. Thrust: peak over the run, RMS after the transient; saturated = share of '
             'ticks with a thruster at the limit; variation = mean total variation of a '
             'thruster per second; power > 1 Hz = the share of thrust power above 1 Hz; '
             'energy = ∫Σf² dt.', '', '## Per law, every case', '',
             summary_table(rows_by_kind, order)]
    for kind in KINDS:
        if not rows_by_kind.get(kind):
            continue
        for shape in shapes:
            lines += ['', f'## {kind}: {shape}', '', table(rows_by_kind[kind], kind, shape,
                                                            order)]
    return write_with_plots(lines, out / 'comparison.md', lambda: plots(rows_by_kind, order, out))


# --------------------------------------------------------------------------------------------
# the command
# --------------------------------------------------------------------------------------------
def _list(value: Optional[str], known: Sequence[str], flag: str) -> List[str]:
    if value is None:
        return list(known)
    items = [v for v in value.split(',') if v]
    bad = [v for v in items if v not in known]
    if bad or not items:
        raise ValueError(f'{flag}: {bad[0] if bad else value!r} is not one of '
                         f'{", ".join(known)}')
    return items


def _durations(spec) -> str:
    """A kind's simulated time per run, as its spec resolved it."""
    ds = sorted({c.mapping['duration'] for c in spec.cases})
    return ' / '.join(f'{d:g}' for d in ds) + ' s'


def _git() -> str:
    import subprocess
    try:
        return subprocess.run(['git', 'describe', '--always', '--dirty'], capture_output=True,
                              text=True, cwd=Path(__file__).parent, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return 'unknown'


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog='compare.sh', description=__doc__.splitlines()[0])
    ap.add_argument('--laws', help=f'comma-separated rows (default all: {",".join(ROWS)})')
    ap.add_argument('--shapes', help=f'comma-separated shapes (default all: {",".join(SHAPES)})')
    ap.add_argument('--cases', help=f'comma-separated kinds (default all: {",".join(KINDS)})')
    ap.add_argument('--samples', type=int, help=f'robust draws per law and shape (default '
                    f'{DEFAULT_SAMPLES}; --quick {QUICK_SAMPLES})')
    ap.add_argument('--duration', type=float, help='simulated time of every run [s] (default: '
                    f'the cases\' own, robust {ROBUST_DURATION_S:g} s; --quick '
                    f'{QUICK_DURATION_S:g} s)')
    ap.add_argument('--quick', action='store_true', help='short runs, few draws (<= 15 min)')
    add_cluster_options(ap, 'output directory (default runs/compare; resumed if there)',
                        'start DIR over')
    ns = ap.parse_args(argv)
    try:
        rows = _list(ns.laws, tuple(ROWS), '--laws')
        shapes = _list(ns.shapes, SHAPES, '--shapes')
        kinds = _list(ns.cases, KINDS, '--cases')
    except ValueError as exc:
        return fail('compare', str(exc))
    samples = ns.samples if ns.samples is not None else (
        QUICK_SAMPLES if ns.quick else DEFAULT_SAMPLES)
    if samples < 1 or (ns.duration is not None and ns.duration <= 0):
        return fail('compare', '--samples and --duration must be positive')
    dur = {k: ns.duration or (QUICK_DURATION_S if ns.quick else
                              (ROBUST_DURATION_S if k == 'robust' else None)) for k in kinds}
    out = Path(ns.out or 'runs/compare')
    specs = {}
    try:
        for kind in kinds:
            (out / kind).mkdir(parents=True, exist_ok=True)
            f = out / kind / 'spec.yaml'
            f.write_text(yaml.safe_dump(spec_mapping(kind, rows, shapes, samples, dur[kind],
                                                     out), sort_keys=False))
            specs[kind] = load_spec(f)
            prepare_dir(out / kind, specs[kind], ns.restart)
    except SpecError as exc:
        return fail('compare', str(exc))
    ns.record_worst = 0
    git = _git()                 # the code that ran (HEAD may move during a long study)
    t0 = time.monotonic()
    with cluster(ns) as client:
        for kind in kinds:
            ns.spec = str(out / kind / 'spec.yaml')
            code = run_sweep(specs[kind], out / kind, ns, client)
            if code:
                return code
    wall = time.monotonic() - t0
    rows_by_kind = {k: read_results(out / k / 'results.jsonl')[0] for k in kinds}
    n = sum(len(v) for v in rows_by_kind.values())
    meta = {'date': datetime.date.today().isoformat(), 'git': git, 'runs': n, 'wall_s': wall,
            'workers': ns.scheduler or f'{ns.workers or "all"} local workers',
            'samples': samples if 'robust' in kinds else None,
            'threshold': max(sp.divergence_threshold_m for sp in specs.values()),
            'durations': ', '.join(f'{k} ' + _durations(specs[k]) for k in kinds)}
    (out / 'meta.json').write_text(json.dumps(meta, indent=1))
    md = write(out, rows_by_kind, rows, shapes, meta)
    print(f'compare: {n} runs in {wall:.0f} s -> {md}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
