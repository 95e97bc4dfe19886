"""``scripts/study_law_b.sh``: which departure from the print law B needs, chosen by evidence.

Law B (Sec. III-B, GSTA + HOSMO) with the paper's Table II HOSMO (printed gains
``6 L^(1/3), 11 L^(1/2), 6 L``, L = 0.1) swings its thrust between the limits; the shipped
scenarios depart from it. This study varies one factor at a time around two centres, for the
C- and the I-shape, in one-process runs of the scenarios' own cores
(:class:`~aiauv_control.tools.run.closed_loop.ClosedLoop`):

* the print: gains ``paper``, L = 0.1, joint servo PD kp 500 N m/rad, kd 50 N m s/rad (the
  torque-level servo, ``joint_model: torque_pd``, the plant's default until 2026-12-24), joint
  model ``rigid``, control and observer period 0.01 s;
* the default of 2026-12-15 to 2026-12-24: gains ``homogeneous``, L = 0.01, the rest as the
  print.

Every servo of this study is a torque-level one (the plant's ``joint_model: torque_pd`` is
set by every run, whatever the plant's default). Its successor, ``--review``
(:mod:`~aiauv_control.tools.studies.law_b_review`), adds the position-controlled joints
and chose today's default (the printed gain set with L = 3e-4, position-controlled joints).

Factors: HOSMO gain set {paper, homogeneous}; L {0.1, 0.03, 0.01}; control + observer period
{0.01, 0.002} s (the plant's integration step stays 0.002 s); joint servo {P (kd = 0), PD
500/50, PD 5000/50, PD 500/158 (kd x sqrt(10)); --full adds 5000/158}; joint model {rigid,
torque, base_rows} in law B and the HOSMO together. ``--pairs`` adds every two-factor change
from the print at 0.01 s (so that the choice sees every configuration with one or two printed
settings changed); ``--full`` runs the whole factorial grid.
Law A (``gsta``) once per shape, the same duration, for the tracking criterion. The default
grid leaves out the 0.002 s run at the 2026-12-15 default (already quiet; 0.002 s runs cost ~7x).

Metrics after the scenario's transient (20 s), commanded thrust: RMS over every thruster and
tick [N]; saturated fraction (ticks with any thruster at the limit); swings through +-5 N per
thruster and second (the largest thruster;
:func:`~aiauv_control.tools.report.metrics.band_crossings`); the frequency of the largest thrust
oscillation [Hz] (spectral peak of the thruster with the largest AC part); tracking RMS per DOF (x,
y, z [mm], roll, pitch, yaw [deg] of ``R_d^T R``); in the JSON also the thrust RMS per 20 s window.
Criteria: thrust property, as ``test_law_b_thrust.py``, = RMS < 10 N and < 0.5 swings/s; tracking no
worse than law A's = every actuated DOF's RMS <= law A's or below 0.1 mm / 0.02 deg (a tenth of the
lab mocap's noise: over 200 s law A holds the DOF the reference leaves alone to micrometres, where a
comparison means nothing); the I-shape's roll, unactuated, is excluded. The 0.002 s runs get a
pose every tick (mocap rate 500 Hz).
Choice: among law-B runs meeting both at the contract's 0.01 s period, the fewest printed
settings changed (gain set, L, servo, joint model; the period never counts: 0.002 s is
reported, not adoptable), ties broken by thrust RMS; per shape and for both shapes at once.

Writes ``DIR/study.md`` (table and choice), ``DIR/study.json``, ``DIR/study.png`` and one
``DIR/runs/<id>.json`` per run as it finishes. Exit: 0 done (diverged runs are rows), 2 bad
arguments.
"""
from __future__ import annotations

import argparse
import itertools
import json
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from aiauv_control.scenario import PAPER_LAWS, ScenarioError, case
from aiauv_control.tools.common import fail, pyplot, save_figure, stamped_dir
from aiauv_control.tools.report.metrics import band_crossings
from aiauv_control.tools.run.closed_loop import ClosedLoop, summarize

SHAPES = ('c_shape', 'i_shape')
DOFS = ('x', 'y', 'z', 'roll', 'pitch', 'yaw')
#: Actuated DOF per shape: the I-shape's roll has no thruster (T(q) of rank 5).
ACTUATED = {'c_shape': DOFS, 'c_shape_moving_head': DOFS,
            'i_shape': ('x', 'y', 'z', 'pitch', 'yaw')}
THRUST_RMS_MAX_N = 10.0          # [N] thrust property (test_law_b_thrust.py)
SWINGS_MAX_PER_S = 0.5           # [1/s] per thruster, through +-BAND_N
BAND_N = 5.0                     # [N] 10 % of the 50 N limit
CONTRACT_PERIOD_S = 0.01         # [s] control tick, docs/interfaces.md
#: Tracking differences below these count as equal (a tenth of the Sec. VI lab mocap noise,
#: 1 mm / 0.2 deg): over 200 s law A holds the DOF the reference does not move to micrometres.
POS_FLOOR_MM = 0.1
ATT_FLOOR_DEG = 0.02
WINDOW_S = 20.0                  # [s] thrust RMS per window (onset and growth of a cycle)
MIN_DURATION_S = 120.0           # [s] must include the reference change at 100 s
#: Torque-level joint servos (kp [N m/rad], kd [N m s/rad]); 'PD' = plant.yaml's gains.
SERVOS = {'P': (500.0, 0.0), 'PD': (500.0, 50.0), 'PD kp x10': (5000.0, 50.0),
          'PD kd x3.16': (500.0, 158.0), 'PD kp x10 kd x3.16': (5000.0, 158.0)}


@dataclass(frozen=True)
class Config:
    """One law-B configuration (the factors of the study)."""

    gains: str = 'paper'          # HOSMO gain set, aiauv_observers.hosmo.GAIN_SETS
    L: float = 0.1                # [x1 unit / s^3] Eq. (28)
    period: float = 0.01          # [s] control and observer period
    servo: str = 'PD'             # key of SERVOS
    joint_model: str = 'rigid'    # law B and HOSMO, JOINT_MODELS

    def key(self) -> str:
        kp, kd = SERVOS[self.servo]
        return (f'{self.gains}-L{self.L:g}-h{self.period:g}-kp{kp:g}-kd{kd:g}-'
                f'{self.joint_model}')

    def changes(self) -> List[str]:
        """Printed settings this configuration changes (the period does not count)."""
        shown = {'gains': ('gains', self.gains), 'L': ('L', f'{self.L:g}'),
                 'servo': ('servo', self.servo), 'joint_model': ('joint', self.joint_model)}
        return [f'{label} {value}' for k, (label, value) in shown.items()
                if getattr(self, k) != getattr(PRINT, k)]

    def overrides(self, duration: float) -> Dict[str, Any]:
        """``load_scenario`` overrides: the top-level period reaches the controller, the HOSMO,
        the plant and the mocap; gains and L win over the gains file's hosmo section."""
        kp, kd = SERVOS[self.servo]
        plant: Dict[str, Any] = {'joint_model': 'torque_pd', 'joint_kp': kp, 'joint_kd': kd}
        ov: Dict[str, Any] = {'plant': plant}
        if self.period != CONTRACT_PERIOD_S:
            plant['batch_steps'] = 1       # compiled batch = one control tick of dt steps
            # a pose every tick, as at 0.01 s: else the HOSMO predicts open loop between frames
            ov['mocap'] = {'rate': 1.0 / self.period}
        return {'duration': float(duration), 'control_period': float(self.period),
                'overrides': {**ov,
                              'hosmo': {'gains': self.gains, 'L': [float(self.L)],
                                        'joint_model': self.joint_model},
                              'gsta_controller': {'joint_model': self.joint_model}}}


PRINT = Config()
DEFAULT = Config(gains='homogeneous', L=0.01)
CENTRES = {'print': PRINT, 'default': DEFAULT}
FACTORS: Dict[str, Tuple[Any, ...]] = {
    'gains': ('paper', 'homogeneous'), 'L': (0.1, 0.03, 0.01), 'period': (0.01, 0.002),
    'servo': ('P', 'PD', 'PD kp x10', 'PD kd x3.16'),
    'joint_model': ('rigid', 'torque', 'base_rows')}
FULL_SERVOS = tuple(SERVOS)


@dataclass(frozen=True)
class Job:
    """One run: law B with ``config``, or law A (``config`` None)."""

    shape: str
    config: Optional[Config]

    @property
    def id(self) -> str:
        return f"{self.shape}-{'gsta' if self.config is None else self.config.key()}"


def ofat(full: bool) -> List[Tuple[str, str, Config]]:
    """(centre, factor, config) of the one-factor-at-a-time rows (factor 'centre' = itself).

    ``full`` adds the fifth servo; the default grid drops the 0.002 s run at the default
    centre (least informative: that centre is quiet already; the runs cost ~7x).
    """
    rows = []
    for cname, c in CENTRES.items():
        rows.append((cname, 'centre', c))
        for factor, values in FACTORS.items():
            if factor == 'servo' and full:
                values = FULL_SERVOS
            for v in values:
                if v == getattr(c, factor):
                    continue
                if factor == 'period' and cname == 'default' and not full:
                    continue
                rows.append((cname, factor, replace(c, **{factor: v})))
    return rows


def pairs() -> List[Tuple[str, Config]]:
    """(factors, config) for every pair of factors changed from the print at 0.01 s (the
    period never: it is not adoptable). With the OFAT rows, every configuration with one or two
    printed settings changed: what the choice needs when no single change qualifies."""
    names = [f for f in FACTORS if f != 'period']
    return [(f'{a} + {b}', replace(PRINT, **{a: va, b: vb}))
            for a, b in itertools.combinations(names, 2)
            for va in FACTORS[a] for vb in FACTORS[b]
            if va != getattr(PRINT, a) and vb != getattr(PRINT, b)]


def grid(full: bool, with_pairs: bool = False) -> List[Config]:
    """Every law-B configuration to run: the OFAT rows, with ``with_pairs`` every two-factor
    change from the print, and with ``full`` the whole grid."""
    cfgs = [c for _, _, c in ofat(full)]
    if with_pairs or full:
        cfgs += [c for _, c in pairs()]
    if full:
        cfgs += [Config(*v) for v in itertools.product(
            FACTORS['gains'], FACTORS['L'], FACTORS['period'], FULL_SERVOS,
            FACTORS['joint_model'])]
    return list(dict.fromkeys(cfgs))


# --------------------------------------------------------------------------------------------
# one run (a worker process)
# --------------------------------------------------------------------------------------------
def run_job(job: Job, duration: float) -> Dict[str, Any]:
    """Run ``job`` for ``duration`` [s]; its metrics, or ``diverged`` with the reason."""
    out: Dict[str, Any] = {'id': job.id, 'shape': job.shape,
                           'law': 'gsta' if job.config is None else 'gsta_hosmo',
                           'config': None if job.config is None else asdict(job.config),
                           'duration_s': float(duration)}
    wall0 = time.monotonic()
    try:
        sc = case(job.shape, out['law'], overrides={'duration': float(duration)}
                  if job.config is None else job.config.overrides(duration))
        loop = ClosedLoop(sc)
        res = loop.run()
        keep = res.t >= sc.transient_s - 1e-9
        f = res.command[keep]
        if not (np.isfinite(f).all() and np.isfinite(res.position).all()):
            raise FloatingPointError('non-finite thrust command or pose')
        s = summarize(res, sc.transient_s)
        tk = res.t[keep]
        edges = np.arange(tk[0], tk[-1] + 1e-9, WINDOW_S)
        out.update(
            diverged=False,
            thrust_rms_N=float(np.sqrt(np.mean(f ** 2))),
            saturated_fraction=float(np.mean(np.any(
                np.abs(f) >= loop.plant.max_thrust * (1 - 1e-6), axis=1))),
            swings_per_s=float((band_crossings(f, BAND_N) / float(tk[-1] - tk[0])).max()),
            peak_hz=peak_frequency(f, sc.control_period),
            window_thrust_rms_N=[
                [float(a), float(np.sqrt(np.mean(f[(tk >= a) & (tk < a + WINDOW_S)] ** 2)))]
                for a in edges[:-1]],
            rms={**{k: 1e3 * s['position_error_m'][k]['rms'] for k in DOFS[:3]},   # [mm]
                 **{k: s['attitude_error_deg'][k]['rms'] for k in DOFS[3:]}})       # [deg]
        if not all(math.isfinite(v) for v in out['rms'].values()):
            raise FloatingPointError('non-finite tracking error')
    except Exception as exc:       # a diverged run is a row, not a crash of the study
        out.update(diverged=True, error=f'{type(exc).__name__}: {exc}')
    out['wall_s'] = round(time.monotonic() - wall0, 1)
    return out


def peak_frequency(f: np.ndarray, dt: float) -> float:
    """Frequency [Hz] of the largest spectral peak (above 0.05 Hz) of the thruster column with
    the largest AC part; ``f`` (N, m) sampled every ``dt`` [s]."""
    ac = f - f.mean(axis=0)
    j = int(np.argmax(np.sum(ac ** 2, axis=0)))
    spec = np.abs(np.fft.rfft(ac[:, j]))
    freq = np.fft.rfftfreq(ac.shape[0], dt)
    spec[freq < 0.05] = 0.0
    return float(freq[int(np.argmax(spec))])


# --------------------------------------------------------------------------------------------
# criteria, choice, table, figure
# --------------------------------------------------------------------------------------------
def judge(r: Dict[str, Any], law_a: Optional[Dict[str, Any]]) -> None:
    """Add ``thrust_ok`` and ``tracking_ok`` (None where unknown) to a law-B result."""
    if r.get('diverged'):
        r['thrust_ok'] = r['tracking_ok'] = False
        return
    r['thrust_ok'] = bool(r['thrust_rms_N'] < THRUST_RMS_MAX_N
                          and r['swings_per_s'] < SWINGS_MAX_PER_S)
    if law_a is None or law_a.get('diverged'):
        r['tracking_ok'] = None
    else:
        r['tracking_ok'] = all(
            r['rms'][d] <= max(law_a['rms'][d], POS_FLOOR_MM if d in DOFS[:3] else ATT_FLOOR_DEG)
            for d in ACTUATED[r['shape']])


def _eligible(r: Dict[str, Any]) -> bool:
    return bool(r.get('thrust_ok') and r.get('tracking_ok')
                and r['config']['period'] == CONTRACT_PERIOD_S)


def choose(results: Dict[str, Dict[str, Any]]) -> Dict[str, Any]:
    """The chosen configuration per shape and for both shapes (None: no run qualifies)."""
    def n_changes(cfg: Dict[str, Any]) -> int:
        return len(Config(**cfg).changes())
    out: Dict[str, Any] = {}
    by_key: Dict[str, List[Dict[str, Any]]] = {}
    for r in results.values():
        if r['law'] == 'gsta_hosmo':
            by_key.setdefault(Config(**r['config']).key(), []).append(r)
    for shape in SHAPES:
        ok = [r for r in results.values()
              if r['shape'] == shape and r['law'] == 'gsta_hosmo' and _eligible(r)]
        best = min(ok, key=lambda r: (n_changes(r['config']), r['thrust_rms_N']), default=None)
        out[shape] = None if best is None else best['id']
    both = [rs for rs in by_key.values()
            if len(rs) == len(SHAPES) and all(_eligible(r) for r in rs)]
    best = min(both, key=lambda rs: (n_changes(rs[0]['config']),
                                     max(r['thrust_rms_N'] for r in rs)), default=None)
    out['both'] = None if best is None else Config(**best[0]['config']).key()
    return out


def _fmt(v: Optional[float], digits: int = 3) -> str:
    if v is None or not math.isfinite(v):
        return '—'
    return f'{v:.{digits}g}'


def _mark(v: Optional[bool]) -> str:
    return '—' if v is None else ('yes' if v else 'no')


def _table_row(shape: str, centre: str, factor: str, value: str, r: Dict[str, Any]) -> str:
    """One run's row of :func:`table`."""
    if r['law'] == 'gsta':
        ch, tok, trk = '(law A)', '', ''
    else:
        ch = ', '.join(Config(**r['config']).changes()) or 'none'
        tok, trk = _mark(r.get('thrust_ok')), _mark(r.get('tracking_ok'))
    if r.get('diverged'):
        cells = ['diverged: ' + r.get('error', '')[:60]] + [''] * 10
    else:
        cells = [_fmt(r['thrust_rms_N']), _fmt(r['saturated_fraction'], 2),
                 _fmt(r['swings_per_s']), _fmt(r['peak_hz'], 2)] + \
            [_fmt(r['rms'][d]) for d in DOFS]
    return ('| ' + ' | '.join([shape, centre, factor, value, ch] + cells
                              + [tok, trk, _fmt(r['wall_s'])]) + ' |')


def table(results: Dict[str, Dict[str, Any]], full: bool) -> str:
    """One markdown table: per shape, law A, each centre's rows, the two-factor changes from
    the print (if run), then (--full) the rest."""
    lines = ['| shape | centre | factor | value | changes vs print | thrust RMS [N] | sat. frac. '
             '| swings/s | peak f [Hz] | x [mm] | y [mm] | z [mm] | roll [°] | pitch [°] | yaw [°] '
             '| thrust ok | tracking ≤ A | wall [s] |\n' + '|---' * 18 + '|']
    shown = set()
    for shape in SHAPES:
        a = results.get(Job(shape, None).id)
        if a is not None:
            lines.append(_table_row(shape, '—', 'law A', 'gsta', a))
        for centre, factor, cfg in ofat(full):
            r = results.get(Job(shape, cfg).id)
            if r is None:
                continue
            shown.add(r['id'])
            val = '' if factor == 'centre' else str(getattr(cfg, factor))
            lines.append(_table_row(shape, centre, factor, val, r))
        for factors, cfg in pairs():
            r = results.get(Job(shape, cfg).id)
            if r is None or r['id'] in shown:
                continue
            shown.add(r['id'])
            lines.append(_table_row(shape, 'print', factors, ', '.join(
                str(getattr(cfg, f)) for f in factors.split(' + ')), r))
        lines += [_table_row(shape, 'grid', '—', Config(**r['config']).key(), r)
                  for r in sorted(results.values(), key=lambda r: r['id'])
                  if r['shape'] == shape and r['law'] == 'gsta_hosmo' and r['id'] not in shown]
    return '\n'.join(lines)


def choice_text(ch: Dict[str, Any], results: Dict[str, Dict[str, Any]]) -> str:
    """The "choice" section: what :func:`choose` found, with the numbers behind it."""
    lines = ['## Choice', '',
             f'Among law-B runs at the contract period {CONTRACT_PERIOD_S:g} s with thrust RMS '
             f'< {THRUST_RMS_MAX_N:g} N, < {SWINGS_MAX_PER_S:g} swings/s through ±{BAND_N:g} N '
             f'and every actuated DOF tracked no worse than law A (or below {POS_FLOOR_MM:g} mm '
             f'/ {ATT_FLOOR_DEG:g}°): the fewest printed settings changed (gain set, L, servo, '
             'joint model), ties by thrust RMS.', '']
    for shape in SHAPES:
        rid = ch.get(shape)
        if rid is None:
            lines.append(f'- {shape}: no run qualifies.')
            continue
        r = results[rid]
        cfg = Config(**r['config'])
        lines.append(f"- {shape}: `{cfg.key()}` — changes: {', '.join(cfg.changes()) or 'none'}"
                     f"; thrust RMS {r['thrust_rms_N']:.2f} N, {r['swings_per_s']:.3g} swings/s.")
    if ch.get('both') is None:
        lines.append('- both shapes with one configuration: none qualifies on both.')
    else:
        cfg = next(Config(**r['config']) for r in results.values()
                   if r['config'] and Config(**r['config']).key() == ch['both'])
        lines.append(f"- both shapes: `{ch['both']}` — changes: "
                     f"{', '.join(cfg.changes()) or 'none'}.")
    fast = [r for r in results.values() if r['law'] == 'gsta_hosmo' and not r.get('diverged')
            and r['config']['period'] != CONTRACT_PERIOD_S and r.get('thrust_ok')
            and r.get('tracking_ok')]
    if fast:
        lines.append('- reported, not adoptable (period 0.002 s): ' + ', '.join(
            f"{r['shape']} `{Config(**r['config']).key()}` ({r['thrust_rms_N']:.2f} N)"
            for r in fast) + '.')
    return '\n'.join(lines)


def figure(results: Dict[str, Dict[str, Any]], full: bool, path: Path) -> None:
    """Thrust RMS and swings/s per OFAT row, one column of panels per shape, log scale."""
    fig, axes = pyplot().subplots(2, len(SHAPES), figsize=(7 * len(SHAPES), 8), squeeze=False)
    colours = {'print': 'tab:red', 'default': 'tab:blue'}
    for j, shape in enumerate(SHAPES):
        labels, rms, sw, col = [], [], [], []
        for centre, factor, cfg in ofat(full):
            r = results.get(Job(shape, cfg).id)
            if r is None:
                continue
            labels.append(f'{centre}: centre' if factor == 'centre' else
                          f'{centre}: {factor} {getattr(cfg, factor)}')
            div = r.get('diverged')
            rms.append(np.nan if div else max(r['thrust_rms_N'], 1e-2))
            sw.append(np.nan if div else max(r['swings_per_s'], 1e-3))   # 0 drawn at the floor
            col.append(colours[centre])
        x = np.arange(len(labels))
        for i, (vals, lim, name) in enumerate(((rms, THRUST_RMS_MAX_N, 'thrust RMS [N]'),
                                              (sw, SWINGS_MAX_PER_S, 'swings/s through ±5 N'))):
            ax = axes[i, j]
            ax.bar(x, vals, color=col)
            ax.axhline(lim, color='k', lw=0.8, ls='--')
            ax.set(yscale='log', ylabel=name)
            ax.set_xticks(x, labels, rotation=75, fontsize=7)
            ax.set_title(f'{shape} (red: around the print, blue: around the default)',
                         fontsize=9)
    save_figure(fig, path)


# --------------------------------------------------------------------------------------------
# command line
# --------------------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog='study_law_b.sh', description=__doc__.split('\n')[0])
    ap.add_argument('--out', default=None, help='output directory (default '
                    'runs/study_law_b-<time>)')
    ap.add_argument('--duration', type=float, default=200.0,
                    help=f'simulated seconds per run (>= {MIN_DURATION_S:g}: the reference '
                    'changes at 100 s)')
    ap.add_argument('--pairs', action='store_true',
                    help='also every two-factor change from the print at 0.01 s (42 runs more, '
                    '~10 min): all configurations with <= 2 printed settings changed')
    ap.add_argument('--full', action='store_true',
                    help='the whole factorial grid (2 x 3 x 2 x 5 x 3 per shape; hours)')
    ap.add_argument('--workers', type=int, default=2, help='parallel run processes')
    ap.add_argument('--reuse', action='store_true',
                    help='take the runs already in DIR/runs (same duration) instead of '
                    'running them again (e.g. --pairs after a default study)')
    return ap


def run_study(jobs: Sequence[Job], duration: float, workers: int, out: Path,
              reuse: bool = False) -> Dict[str, Dict[str, Any]]:
    """Run ``jobs`` (longest first) in ``workers`` processes; each result also to
    ``out/runs/<id>.json`` as it finishes. ``reuse``: a job whose file is there with the same
    duration is read, not run."""
    (out / 'runs').mkdir(parents=True, exist_ok=True)
    results: Dict[str, Dict[str, Any]] = {}
    if reuse:
        for j in jobs:
            f = out / 'runs' / f'{j.id}.json'
            if f.is_file():
                r = json.loads(f.read_text())
                if r.get('duration_s') == duration:
                    results[j.id] = r
        print(f'study_law_b: {len(results)} runs reused from {out / "runs"}', flush=True)
    order = sorted((j for j in jobs if j.id not in results),
                   key=lambda j: 0 if j.config is None else -1.0 / j.config.period)
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futs = {pool.submit(run_job, j, duration): j for j in order}
        for n, fut in enumerate(as_completed(futs), 1):
            j = futs[fut]
            try:
                r = fut.result()
            except Exception as exc:         # a worker that died: still a row
                r = {'id': j.id, 'shape': j.shape, 'diverged': True, 'wall_s': float('nan'),
                     'duration_s': float(duration),
                     'law': 'gsta' if j.config is None else 'gsta_hosmo',
                     'config': None if j.config is None else asdict(j.config),
                     'error': f'{type(exc).__name__}: {exc}'}
            results[r['id']] = r
            (out / 'runs' / f"{r['id']}.json").write_text(json.dumps(r, indent=2))
            what = 'diverged' if r.get('diverged') else f"thrust RMS {r['thrust_rms_N']:.2f} N"
            print(f"study_law_b: [{n}/{len(order)}] {r['id']}: {what} ({r['wall_s']} s)",
                  flush=True)
    return results


def _other_forms(args: List[str]) -> Optional[int]:
    """``--review`` (law_b_review.py) and ``--robustness-report DIR`` (robust_partial.py): the
    study's other forms; None: neither."""
    if '--review' in args:          # the review of the departure's assumptions
        from aiauv_control.tools.studies import law_b_review
        return law_b_review.main(args)
    if any(a.startswith('--robustness-report') for a in args):   # a sweep's distributions
        from aiauv_control.tools.studies import robust_partial
        return robust_partial.main(args)
    return None


def main(argv: Optional[List[str]] = None) -> int:
    other = _other_forms(sys.argv[1:] if argv is None else list(argv))
    if other is not None:
        return other
    ns = build_parser().parse_args(argv)
    if not ns.duration >= MIN_DURATION_S:
        return fail('study_law_b', f'--duration must be >= {MIN_DURATION_S:g} s (the '
                    f'reference changes at 100 s), got {ns.duration:g}')
    if ns.workers < 1:
        return fail('study_law_b', '--workers must be >= 1')
    try:       # the scenarios the study runs: a malformed one is exit 2 before any run
        for shape in SHAPES:
            for law in PAPER_LAWS:
                case(shape, law)
    except ScenarioError as exc:
        return fail('study_law_b', f'malformed scenario: {exc}')
    out = Path(ns.out) if ns.out else stamped_dir('study_law_b')
    out.mkdir(parents=True, exist_ok=True)
    wall0 = time.monotonic()
    jobs = [Job(s, None) for s in SHAPES] + [Job(s, c) for s in SHAPES
                                             for c in grid(ns.full, ns.pairs)]
    print(f'study_law_b: {len(jobs)} runs of {ns.duration:g} s, {ns.workers} workers -> {out}',
          flush=True)
    results = run_study(jobs, ns.duration, ns.workers, out, ns.reuse)
    for r in results.values():
        if r['law'] == 'gsta_hosmo':
            judge(r, results.get(Job(r['shape'], None).id))
    ch = choose(results)
    wall = time.monotonic() - wall0
    text = (f'# Law B: one factor at a time around the print and the default\n\n'
            f'{ns.duration:g} s per run, metrics after the 20 s transient; centres: print = '
            f'`{PRINT.key()}`, default = `{DEFAULT.key()}`. Tracking RMS per DOF; thrust = '
            f'commanded, all thrusters; swings/s = the worst thruster. Wall time {wall:.0f} s '
            f'({ns.workers} workers).\n\n{table(results, ns.full)}\n\n'
            f'{choice_text(ch, results)}\n')
    (out / 'study.md').write_text(text)
    (out / 'study.json').write_text(json.dumps(
        {'duration_s': ns.duration, 'full': ns.full, 'workers': ns.workers,
         'wall_s': round(wall, 1), 'centres': {k: asdict(v) for k, v in CENTRES.items()},
         'criteria': {'thrust_rms_max_N': THRUST_RMS_MAX_N,
                      'swings_max_per_s': SWINGS_MAX_PER_S, 'band_N': BAND_N,
                      'tracking_floor_mm_deg': [POS_FLOOR_MM, ATT_FLOOR_DEG]},
         'choice': ch, 'results': list(results.values())}, indent=2))
    try:
        figure(results, ns.full, out / 'study.png')
    except Exception as exc:                 # the table is the result; a figure is extra
        print(f'study_law_b: figure failed: {type(exc).__name__}: {exc}', file=sys.stderr)
    print(text)
    print(f'study_law_b: wall time {wall:.0f} s -> {out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
