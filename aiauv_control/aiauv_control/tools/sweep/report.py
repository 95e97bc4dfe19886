"""``DIR/sweep.md`` and ``DIR/plots/*.png`` of a sweep (:mod:`.engine`), from its rows alone.

Per case (shape, law, estimator): the 50th/90th/99th percentiles over the samples that ran to
the end of each tracking error (per-DOF RMS and max after the transient), the base error's max
norm, thrust (peak, RMS, energy, saturated fraction, chattering) and the estimator's position
error; the failure rate; the worst samples with the command that reruns each alone; plots of
the error distributions per law, the error against each swept parameter and the saturated
fraction.
No Dask here.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional, Sequence

import numpy as np

from aiauv_control.tools.common import pyplot, save_figure

PERCENTILES = (50, 90, 99)
#: (label, unit, scale, path into a row's metrics)
METRICS: List[tuple] = (
    [(f'{k} {s}', 'mm', 1e3, ('position_error_m', k, s.lower()))
     for s in ('RMS', 'max') for k in ('x', 'y', 'z')]
    + [(f'{k} {s}', 'deg', 1.0, ('attitude_error_deg', k, s.lower()))
       for s in ('RMS', 'max') for k in ('roll', 'pitch', 'yaw')]
    + [('base error max', 'mm', 1e3, ('base_error_max_m',)),
       ('thrust peak', 'N', 1.0, ('thrust', 'peak_N')),
       ('thrust RMS', 'N', 1.0, ('thrust', 'rms_N')),
       ('thrust energy', 'N² s', 1.0, ('thrust', 'energy_N2s')),
       ('saturated fraction', '-', 1.0, ('thrust', 'saturated_fraction')),
       ('thrust total variation', 'N/s', 1.0, ('thrust', 'total_variation_N_per_s')),
       ('thrust power above 1 Hz', '-', 1.0, ('thrust', 'hf_power_share')),
       ('estimator position error RMS', 'mm', 1e3, ('estimator_position_error_m', 'rms'))])


def _value(m: Dict[str, Any], path: Sequence[str], scale: float = 1.0) -> Optional[float]:
    """``m[path[0]][path[1]]...`` times ``scale``; None where missing or not finite."""
    v: Any = m
    for k in path:
        if not isinstance(v, dict) or v.get(k) is None:
            return None
        v = v[k]
    return scale * float(v) if math.isfinite(v) else None


def _score(r: Dict[str, Any]) -> float:
    """Worse is larger: a failed sample first, then the base error's max."""
    if r['status'] != 'ok':
        return math.inf
    return (r.get('metrics') or {}).get('base_error_max_m') or 0.0


def worst(rows: Sequence[Dict[str, Any]], k: int) -> List[Dict[str, Any]]:
    """The ``k`` worst rows (failed ones first, by id; then by base error, largest first)."""
    return sorted(rows, key=lambda r: (-_score(r), r['id']))[:k]


def _fmt(v: Optional[float]) -> str:
    return '—' if v is None else f'{v:.3g}'


def case_table(rows: Sequence[Dict[str, Any]]) -> str:
    ok = [r['metrics'] for r in rows if r['status'] == 'ok']
    lines = ['| metric | unit | ' + ' | '.join(f'p{p}' for p in PERCENTILES) + ' |',
             '|---|---|' + '---|' * len(PERCENTILES)]
    for label, unit, scale, path in METRICS:
        vals = [v for v in (_value(m, path, scale) for m in ok) if v is not None]
        if not vals:
            continue
        ps = np.percentile(vals, PERCENTILES)
        lines.append(f'| {label} | {unit} | ' + ' | '.join(_fmt(p) for p in ps) + ' |')
    return '\n'.join(lines)


def _swept(spec) -> List[str]:
    return [k for k, d in spec.parameters.items() if 'constant' not in d]


def _plots(spec, out: Path, rows: Sequence[Dict[str, Any]]) -> List[str]:
    import matplotlib.ticker  # lazy: matplotlib only when a figure is drawn
    plt = pyplot()
    pdir = out / 'plots'
    pdir.mkdir(exist_ok=True)
    ok = [r for r in rows if r['status'] == 'ok']
    cases = [c.name for c in spec.cases]
    laws = sorted({r['law'] for r in rows})
    files = []
    err = lambda r: 1e3 * r['metrics']['base_error_rms_m']          # noqa: E731
    fig, axes = plt.subplots(1, 2, figsize=(11, 0.5 * len(cases) + 2.5), squeeze=False)
    for ax, (title, get) in zip(axes[0], (
            ('base position error RMS [mm]', err),
            ('yaw error RMS [deg]', lambda r: r['metrics']['attitude_error_deg']['yaw']['rms']))):
        data = [[get(r) for r in ok if r['case'] == c] or [np.nan] for c in cases]
        ax.boxplot(data, orientation='horizontal', tick_labels=cases, whis=(1, 99))
        ax.set(xscale='log', xlabel=title)
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.grid(alpha=0.3)
    fig.suptitle(f'{spec.name}: error distributions per case (whiskers p1-p99)')
    save_figure(fig, pdir / 'errors.png', dpi=90)
    files.append('plots/errors.png')
    swept = [k for k in _swept(spec) if k != 'seed']
    if swept and ok:
        ncol = min(3, len(swept))
        nrow = math.ceil(len(swept) / ncol)
        fig, axes = plt.subplots(nrow, ncol, figsize=(4 * ncol, 3.2 * nrow), squeeze=False)
        for ax, k in zip(axes.flat, swept):
            for law in laws:
                pts = [(r['params'][k], err(r)) for r in ok if r['law'] == law]
                if pts:
                    x, y = zip(*pts)
                    ax.scatter(x, y, s=10, alpha=0.6, label=law)
            ax.set(yscale='log', xlabel=k, ylabel='base error RMS [mm]')
            ax.grid(alpha=0.3)
        for ax in list(axes.flat)[len(swept):]:
            ax.set_visible(False)
        axes.flat[0].legend(fontsize=8)
        fig.suptitle(f'{spec.name}: error against each swept parameter, per law')
        save_figure(fig, pdir / 'params.png', dpi=90)
        files.append('plots/params.png')
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for c in cases:
        v = [r['metrics']['thrust']['saturated_fraction'] or 0.0 for r in ok if r['case'] == c]
        if v:
            ax.hist(v, bins=20, range=(0, max(1e-3, max(x for r in ok for x in [
                r['metrics']['thrust']['saturated_fraction'] or 0.0]))), alpha=0.5, label=c)
    ax.set(xlabel='saturated fraction (thruster samples at the limit)', ylabel='samples')
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7)
    save_figure(fig, pdir / 'saturation.png', dpi=90)
    files.append('plots/saturation.png')
    return files


def _dist(d: Dict[str, Any]) -> str:
    kind, a = next(iter(d.items()))
    return f'{a:g}' if kind == 'constant' else f'{kind} {", ".join(f"{x:g}" for x in a)}'


def write_report(spec, out: Path, rows: Sequence[Dict[str, Any]], recorded: Sequence[str],
                 spec_path: str, k: int = 10) -> Path:
    """Write ``out/sweep.md`` (+ plots); returns its path."""
    rows = sorted(rows, key=lambda r: r['id'])
    n_fail = sum(r['status'] != 'ok' for r in rows)
    walls = [r['wall_time_s'] for r in rows if r.get('wall_time_s')]
    cpus = [r['cpu_time_s'] for r in rows if r.get('cpu_time_s')]
    lines = [f'# Sweep {spec.name}', '', spec.description, '',
             f'{len(rows)} samples: {len(spec.cases)} case(s) x {spec.per_case} '
             f'({spec.sampling}, seed {spec.seed}); duration '
             + (f'{spec.duration:g} s' if spec.duration else "the cases' own")
             + f'; divergence threshold {spec.divergence_threshold_m:g} m. Failed: {n_fail} '
             f'({100 * n_fail / max(len(rows), 1):.1f} %). Sample wall time: '
             + (f'median {np.median(walls):.1f} s, total {sum(walls) / 60:.1f} min'
                if walls else '—')
             + (f' (CPU: median {np.median(cpus):.1f} s)' if cpus else '')
             + f'. Spec: `{spec_path}`.', '',
             '| parameter | distribution |', '|---|---|'] + [
                 f'| {k_} | {_dist(d)} |' for k_, d in spec.parameters.items()]
    lines += ['', 'Percentiles over the samples that ran to the end (errors after each '
              "case's transient; a 99th percentile of fewer than 100 samples is interpolated).",
              '']
    for c in spec.cases:
        cr = [r for r in rows if r['case'] == c.name]
        nf = sum(r['status'] != 'ok' for r in cr)
        lines += [f'## {c.shape} / {c.law} ({c.estimator}): `{c.name}`', '',
                  f'{len(cr)} samples, failed {nf} ({100 * nf / max(len(cr), 1):.1f} %).', '',
                  case_table(cr), '']
    lines += ['## Worst samples', '', 'Each reruns alone (the same resolved scenario, the same '
              'seed) with the command given.', '',
              '| id | status | base error max [m] | error | rerun |', '|---|---|---|---|---|']
    for r in worst(rows, k):
        be = (r.get('metrics') or {}).get('base_error_max_m')
        cmd = (f"scripts/simulate.sh --scenario {out}/samples/{r['id']}.yaml "
               f"--out {out}/rerun/{r['id']}")
        err = (r.get('error') or '').replace('|', '/')[:120]
        lines.append(f"| {r['id']} | {r['status']} | {_fmt(be)} | {err} | `{cmd}` |")
    if recorded:
        lines += ['', 'Recorded (rerun after the sweep): ' + ', '.join(
            f"`recordings/{i}/run.mcap`" for i in recorded) + '.']
    return write_with_plots(lines, out / 'sweep.md', lambda: _plots(spec, out, rows))


def write_with_plots(lines: List[str], md: Path, draw: Callable[[], List[str]]) -> Path:
    """Write ``lines`` and a ``## Plots`` section of the figures ``draw()`` makes (their paths
    relative to ``md``) to ``md``; a plot that fails is said there, the tables are kept."""
    try:
        files = draw()
    except Exception as exc:      # the tables are the result; a plot failing must not lose them
        files = []
        lines = lines + ['', f'Plots failed: {type(exc).__name__}: {exc}']
    lines = lines + ['', '## Plots', ''] + [f'![{f}]({f})' for f in files]
    md.write_text('\n'.join(lines) + '\n')
    return md
