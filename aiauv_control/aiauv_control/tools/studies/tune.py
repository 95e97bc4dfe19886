"""``scripts/tune.sh``: fair tuning of the baseline laws on the sweep engine.

Every law named in the tuning spec (``aiauv_control/config/tuning/fair.yaml``) gets the same
procedure and budget on the same case:

0. ``DIR/spec.json`` guards the directory: another spec there is refused (exit 2) unless
   ``--restart``; each law's runs are in ``DIR/<law>/round<k>/results.jsonl``;
1. each of its factors multiplies some of its gains' ``centre`` values; a run is a point of the
   log box ``[1/spread, spread]^d`` of factors;
2. round 1 runs the centre (every factor 1) and a Latin hypercube of ``rounds[0] - 1`` points
   of the whole box; round 2 a Latin hypercube of ``rounds[1]`` points in the box around round
   1's best, ``shrink`` times as wide in log (clipped to the whole box);
3. the best run over both rounds (lowest :func:`cost`) gives the tuned gains.

Each run is a sample of :mod:`aiauv_control.tools.sweep.spec` (``run_sample``: the one-process
run, its divergence guard and its metrics), the gains in the scenario's
``overrides.gsta_controller``; rounds run on Dask through
:func:`aiauv_control.tools.sweep.engine.execute` (resumable: each finished run is in
``DIR/<law>/round<k>/results.jsonl`` at once). A law none of whose runs tracks is not tuned
(no file; exit 1). ``DIR/tuning.md`` lists every run with its cost terms,
``DIR/tuned/<law>.yaml`` is the best gains as a ROS 2 parameter file and
``DIR/tuning.png`` the cost of each run per law.

The cost only sees the tuning case: the lab variant, the other shapes and the robustness sweep
are the comparison's held-out set (:mod:`.compare`).
"""
from __future__ import annotations

import argparse
import copy
import datetime
import hashlib
import json
import math
import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence

import numpy as np
import yaml

from aiauv_control.laws import law_names
from aiauv_control.scenario import (
    ScenarioError,
    check_mapping,
    check_number,
    find_file,
    load_scenario,
    read_document,
    shipped_dir,
)
from aiauv_control.tools.common import fail, pyplot, save_figure
from aiauv_control.tools.studies.robust_partial import lost_by
from aiauv_control.tools.sweep.engine import add_cluster_options, cluster, execute
from aiauv_control.tools.sweep.spec import SpecError, _case
from aiauv_description.vehicle import load_vehicle, package_config

#: The shipped tuning spec.
DEFAULT_SPEC = 'tuning/fair.yaml'
_TOP = ('name', 'description', 'scenario', 'duration', 'seed', 'spread', 'rounds', 'shrink',
        'cost', 'divergence_threshold_m', 'retries', 'laws')
COST_KEYS = ('position_rms_m', 'attitude_rms_deg', 'energy_N2', 'variation_N_per_s')


class TuningError(ValueError):
    """A malformed tuning spec; the message names the key."""


@dataclass
class LawSpace:
    """One law's search space: centre gains and the factors that scale them."""

    law: str
    centre: Dict[str, List[float]]
    factors: Dict[str, Dict[str, List[int]]]

    def gains(self, point: Dict[str, float]) -> Dict[str, List[float]]:
        """The gains of a point (factor name -> factor): each factor's indices scaled."""
        g = copy.deepcopy(self.centre)
        for name, f in point.items():
            for key, idx in self.factors[name].items():
                for i in idx:
                    g[key][i] *= f
        return g


@dataclass
class TuningSpec:
    name: str
    description: str
    scenario: str
    duration: float
    seed: int
    spread: float
    rounds: List[int]
    shrink: float
    cost: Dict[str, float]
    divergence_threshold_m: float
    retries: int
    laws: Dict[str, LawSpace]
    raw: Dict[str, Any]
    scenario_path: Path

    def digest(self) -> str:
        """What a tuning directory's guard compares (the spec as loaded)."""
        return hashlib.sha256(json.dumps(self.raw, sort_keys=True).encode()).hexdigest()


def _space(law: str, v: Any, where: str) -> LawSpace:
    v = check_mapping(v, where, ('centre', 'factors'), ('centre', 'factors'), error=TuningError)
    centre = {}
    for k, vals in check_mapping(v['centre'], f'{where}.centre', error=TuningError).items():
        if not isinstance(vals, list) or not vals:
            raise TuningError(f'{where}.centre.{k}: expected a non-empty list of numbers')
        centre[k] = [check_number(x, f'{where}.centre.{k}[{i}]', positive=True,
                                  error=TuningError) for i, x in enumerate(vals)]
    factors = {}
    for name, keys in check_mapping(v['factors'], f'{where}.factors', error=TuningError).items():
        keys = check_mapping(keys, f'{where}.factors.{name}', error=TuningError)
        if not keys:
            raise TuningError(f'{where}.factors.{name}: names no gain')
        for k, idx in keys.items():
            if k not in centre:
                raise TuningError(f'{where}.factors.{name}.{k}: not a key of the centre')
            if not isinstance(idx, list) or not idx or any(
                    not isinstance(i, int) or not 0 <= i < len(centre[k]) for i in idx):
                raise TuningError(f'{where}.factors.{name}.{k}: expected indices into the '
                                  f'{len(centre[k])} values of centre.{k}, got {idx!r}')
        factors[name] = {k: list(idx) for k, idx in keys.items()}
    if not factors:
        raise TuningError(f'{where}.factors: empty')
    return LawSpace(law=law, centre=centre, factors=factors)


def load_tuning(path: Any) -> TuningSpec:
    """Load and check a tuning spec (:class:`TuningError` naming the file and the key)."""
    path = Path(path)
    W = 'tuning'
    try:
        s = dict(check_mapping(read_document(path, W, TuningError, 'tuning spec',
                                             'a tuning spec'), W, _TOP, _TOP[2:],
                               error=TuningError))
        rounds = s['rounds']
        if (not isinstance(rounds, list) or len(rounds) != 2
                or any(not isinstance(n, int) or n < 1 for n in rounds)):
            raise TuningError(f'{W}.rounds: expected [n1, n2], two counts >= 1, got {rounds!r}')
        shrink = check_number(s['shrink'], f'{W}.shrink', positive=True, error=TuningError)
        if shrink > 1:
            raise TuningError(f'{W}.shrink: expected a number in (0, 1], got {shrink:g}')
        spread = check_number(s['spread'], f'{W}.spread', positive=True, error=TuningError)
        if spread <= 1:
            raise TuningError(f'{W}.spread: expected a number > 1, got {spread:g}')
        cost = check_mapping(s['cost'], f'{W}.cost', COST_KEYS, COST_KEYS, error=TuningError)
        laws = check_mapping(s['laws'], f'{W}.laws', error=TuningError)
        for law in laws:
            if law not in law_names():
                raise TuningError(f'{W}.laws.{law}: not a registered law ({law_names()})')
        seed = s['seed']
        if not isinstance(seed, int) or seed < 0:
            raise TuningError(f'{W}.seed: expected an integer >= 0, got {seed!r}')
        retries = s['retries']
        if not isinstance(retries, int) or retries < 0:
            raise TuningError(f'{W}.retries: expected an integer >= 0, got {retries!r}')
        scen = find_file(s['scenario'], (path.resolve().parent, shipped_dir()),
                         f'{W}.scenario', 'scenario file', TuningError)
        try:
            load_scenario(scen)
        except ScenarioError as exc:
            raise TuningError(f'{W}.scenario: {exc}') from exc
        return TuningSpec(
            name=str(s['name']), description=str(s['description']), scenario=str(s['scenario']),
            duration=check_number(s['duration'], f'{W}.duration', positive=True,
                                  error=TuningError),
            seed=seed, spread=spread, rounds=list(rounds), shrink=shrink,
            cost={k: check_number(v, f'{W}.cost.{k}', positive=True, error=TuningError)
                  for k, v in cost.items()},
            divergence_threshold_m=check_number(s['divergence_threshold_m'],
                                                f'{W}.divergence_threshold_m', positive=True,
                                                error=TuningError),
            retries=retries,
            laws={law: _space(law, v, f'{W}.laws.{law}') for law, v in laws.items()}, raw=s,
            scenario_path=scen)
    except TuningError as exc:
        raise TuningError(f'{path}: {exc}') from exc


# --------------------------------------------------------------------------------------------
# the procedure (pure)
# --------------------------------------------------------------------------------------------
def cost(metrics: Optional[Dict[str, Any]], scales: Dict[str, float], duration_s: float,
         n_thrusters: int) -> Dict[str, float]:
    """The cost J of a run's metrics and its four terms (``J`` = inf when ``metrics`` is None,
    i.e. the run failed or diverged, or the run is lost: :func:`.robust_partial.lost_by`).

    ``duration_s`` is the time the metrics cover (after the transient) [s], over which the
    thrust energy [N^2 s] becomes a mean square per thruster [N^2].
    """
    inf = {'J': math.inf, 'position': math.inf, 'attitude': math.inf, 'energy': math.inf,
           'variation': math.inf}
    if metrics is None or lost_by(metrics):
        return inf
    th = metrics['thrust']
    terms = {
        'position': metrics['base_error_rms_m'] / scales['position_rms_m'],
        'attitude': metrics['attitude_error_angle_deg']['rms'] / scales['attitude_rms_deg'],
        'energy': th['energy_N2s'] / (duration_s * n_thrusters) / scales['energy_N2'],
        'variation': th['total_variation_N_per_s'] / scales['variation_N_per_s'],
    }
    if not all(math.isfinite(v) for v in terms.values()):
        return inf
    return {'J': float(sum(terms.values())), **{k: float(v) for k, v in terms.items()}}


def _lhs(n: int, d: int, seed: Sequence[int]) -> np.ndarray:
    """``n`` points of a Latin hypercube in [0, 1)^d (one stratum per point and dimension)."""
    rng = np.random.default_rng(list(seed))
    u = (np.argsort(rng.random((d, n)), axis=1).T + rng.random((n, d))) / n
    return u


def round_points(space: LawSpace, spec: TuningSpec, k: int, law_index: int,
                 best: Optional[Dict[str, float]] = None) -> List[Dict[str, float]]:
    """The factor points of round ``k`` (0 or 1) of a law (see the module docstring)."""
    names = list(space.factors)
    d, ls = len(names), math.log(spec.spread)
    if k == 0:
        u = _lhs(spec.rounds[0] - 1, d, (spec.seed, law_index, 0))
        logs = [np.zeros(d)] + [(2.0 * row - 1.0) * ls for row in u]
    else:
        c = np.array([math.log(best[n]) for n in names])
        lo = np.maximum(c - spec.shrink * ls, -ls)
        hi = np.minimum(c + spec.shrink * ls, ls)
        u = _lhs(spec.rounds[1], d, (spec.seed, law_index, 1))
        logs = [lo + row * (hi - lo) for row in u]
    return [{n: float(math.exp(x[i])) for i, n in enumerate(names)} for x in logs]


def round_tasks(spec: TuningSpec, k: int, points: Dict[str, List[Dict[str, float]]]
                ) -> List[Dict[str, Any]]:
    """The sweep-engine tasks of round ``k``: one per law and point (id ``<law>-r<k>-<i>``)."""
    out = []
    for law, pts in points.items():
        try:
            case = _case({'scenario': str(spec.scenario_path), 'law': law},
                         spec.scenario_path.parent, 'tuning.scenario', spec.duration)
        except SpecError as exc:
            raise TuningError(str(exc)) from exc
        for i, p in enumerate(pts):
            sid = f'{law}-r{k + 1}-{i:02d}'
            sc = copy.deepcopy(case.mapping)
            sc.setdefault('overrides', {})['gsta_controller'] = spec.laws[law].gains(p)
            sc.update(name=sid, description=f'tuning {spec.name}, {law}, round {k + 1}, run {i}')
            out.append({'id': sid, 'case': f'tune_{law}', 'index': i, 'shape': case.shape,
                        'law': law, 'estimator': case.estimator, 'params': p,
                        'scenario': {'scenario': sc}, 'transient_s': case.transient_s,
                        'divergence_threshold_m': spec.divergence_threshold_m,
                        'retries': spec.retries})
    return out


def scored(rows: Sequence[Dict[str, Any]], spec: TuningSpec, transient_s: float,
           n_thrusters: int) -> List[Dict[str, Any]]:
    """``rows`` with their cost (``cost`` key), sorted by J then id."""
    out = []
    for r in rows:
        m = r.get('metrics') if r.get('status') == 'ok' else None
        out.append(dict(r, cost=cost(m, spec.cost, spec.duration - transient_s, n_thrusters)))
    return sorted(out, key=lambda r: (r['cost']['J'], r['id']))


# --------------------------------------------------------------------------------------------
# output
# --------------------------------------------------------------------------------------------
def tuned_file(law: str, gains: Dict[str, List[float]], row: Dict[str, Any], spec: TuningSpec
               ) -> str:
    """The tuned gains as a ROS 2 parameter file (section ``/**/gsta_controller``)."""
    head = (f'# Law {law}: gains of run {row["id"]} of scripts/tune.sh ({spec.name}, '
            f'{datetime.date.today().isoformat()}), J = {row["cost"]["J"]:.4g}.\n')
    body = {'/**/gsta_controller': {'ros__parameters': {
        k: [float(f'{x:.4g}') for x in v] for k, v in gains.items()}}}
    return head + yaml.safe_dump(body, sort_keys=False, default_flow_style=None)


def _status(r: Dict[str, Any]) -> str:
    """``ok``, ``lost (<what>)``, ``non-finite`` or the failed run's error."""
    if r['status'] != 'ok':
        return (r.get('error') or 'failed').replace('|', '/')[:60]
    if math.isfinite(r['cost']['J']):
        return 'ok'
    why = lost_by(r['metrics']) if r.get('metrics') else []
    return f"lost ({', '.join(why)})" if why else 'non-finite'


def _fmt(v: float) -> str:
    return '∞' if not math.isfinite(v) else f'{v:.3g}'


def report(spec: TuningSpec, rows_by_law: Dict[str, List[Dict[str, Any]]], wall_s: float) -> str:
    """``tuning.md``: per law its best run and every run with its factors and cost terms."""
    lines = [f'# Tuning {spec.name}: {spec.description}', '',
             f'{datetime.date.today().isoformat()}; case {spec.scenario}, {spec.duration:g} s a '
             f'run; rounds {spec.rounds[0]} + {spec.rounds[1]} runs a law; factors in '
             f'[1/{spec.spread:g}, {spec.spread:g}], round 2 within '
             f'x{spec.spread ** spec.shrink:.3g} of round 1\'s best; {wall_s:.0f} s of wall '
             'time in the invocation that wrote this (a resumed tuning: its last part).', '',
             'J = position RMS / {position_rms_m:g} m + attitude RMS / {attitude_rms_deg:g}° + '
             'thrust energy per thruster and second / {energy_N2:g} N² + total variation / '
             '{variation_N_per_s:g} N/s (∞: failed, diverged or lost).'.format(**spec.cost), '',
             '## Best per law', '',
             '| law | run | J | position | attitude | energy | variation | factors |',
             '|---|---|---|---|---|---|---|---|']
    for law, rows in rows_by_law.items():
        b = rows[0]
        c = b['cost']
        if not math.isfinite(c['J']):
            lines.append(f'| {law} | not tuned: no run tracked | ∞ | | | | | |')
            continue
        fac = ', '.join(f'{k} {v:.3g}' for k, v in b['params'].items())
        lines.append(f"| {law} | {b['id']} | {_fmt(c['J'])} | {_fmt(c['position'])} | "
                     f"{_fmt(c['attitude'])} | {_fmt(c['energy'])} | {_fmt(c['variation'])} | "
                     f'{fac} |')
    for law, rows in rows_by_law.items():
        names = list(spec.laws[law].factors)
        lines += ['', f'## {law}: every run', '',
                  '| run | J | position | attitude | energy | variation | ' +
                  ' | '.join(names) + ' | status |',
                  '|---|' + '---|' * (6 + len(names))]
        for r in rows:
            c = r['cost']
            st = _status(r)
            lines.append(f"| {r['id']} | {_fmt(c['J'])} | {_fmt(c['position'])} | "
                         f"{_fmt(c['attitude'])} | {_fmt(c['energy'])} | "
                         f"{_fmt(c['variation'])} | " +
                         ' | '.join(f"{r['params'][n]:.3g}" for n in names) + f' | {st} |')
    return '\n'.join(lines) + '\n'


def plot(rows_by_law: Dict[str, List[Dict[str, Any]]], path: Path) -> None:
    """The cost of every run in run order, per law (log scale; lost runs at the top)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4))
    for law, rows in rows_by_law.items():
        rr = sorted(rows, key=lambda r: r['id'])
        js = [r['cost']['J'] for r in rr]
        fin = [j for j in js if math.isfinite(j)]
        top = 2 * max(fin) if fin else 1.0
        ax.plot(range(len(js)), [j if math.isfinite(j) else top for j in js], 'o-', label=law,
                ms=3)
    ax.set_yscale('log')
    ax.set_xlabel('run (round 1, then round 2)')
    ax.set_ylabel('cost J')
    ax.legend()
    ax.grid(True, alpha=0.3)
    save_figure(fig, path)


# --------------------------------------------------------------------------------------------
# the command
# --------------------------------------------------------------------------------------------
def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog='tune.sh', description=__doc__.splitlines()[0])
    ap.add_argument('--spec', default=None, help=f'tuning spec (default {DEFAULT_SPEC})')
    ap.add_argument('--laws', help='comma-separated laws of the spec (default: all of them)')
    add_cluster_options(ap, 'output directory (default runs/tune; resumed if there)',
                        'start DIR over (another spec)')
    ns = ap.parse_args(argv)
    try:
        spec = load_tuning(ns.spec or package_config('aiauv_control', DEFAULT_SPEC))
    except TuningError as exc:
        return fail('tune', str(exc))
    laws = list(spec.laws) if not ns.laws else ns.laws.split(',')
    bad = [x for x in laws if x not in spec.laws]
    if bad:
        return fail('tune', f'--laws: {bad[0]!r} is not a law of the spec ({", ".join(spec.laws)})')
    out = Path(ns.out or 'runs/tune')
    guard = out / 'spec.json'
    if guard.exists() and not ns.restart:
        try:
            old = json.loads(guard.read_text()).get('sha256')
        except ValueError:
            old = None
        if old != spec.digest():
            return fail('tune', f'{out}: holds another tuning (its spec.json differs); pass '
                        '--restart to start over, or another --out')
    if ns.restart:
        for d in [out / law for law in spec.laws] + [out / 'tuned']:
            shutil.rmtree(d, ignore_errors=True)
    out.mkdir(parents=True, exist_ok=True)
    guard.write_text(json.dumps({'sha256': spec.digest(), 'spec': spec.raw}, indent=1))
    return run(spec, laws, out, ns)


def _best(rows: List[Dict[str, Any]]) -> Optional[Dict[str, Any]]:
    """The lowest finite J of ``rows`` (scored, sorted), or None."""
    return rows[0] if rows and math.isfinite(rows[0]['cost']['J']) else None


def run(spec: TuningSpec, laws: List[str], out: Path, ns: argparse.Namespace) -> int:
    """Both rounds for ``laws`` into ``out/<law>/round<k>/``; the report, the plot and the
    tuned files. Returns 1 if a law has no run that tracked (nothing is tuned for it)."""
    idx = {law: list(spec.laws).index(law) for law in laws}
    sc = load_scenario(spec.scenario_path)
    m = len(load_vehicle(sc.vehicle_file or None).thrusters)
    t0 = time.monotonic()
    rows_by_law: Dict[str, List[Dict[str, Any]]] = {law: [] for law in laws}
    with cluster(ns) as client:
        for law in laws:
            best = None
            for k in range(2):
                if k == 1 and best is None:
                    print(f'tune: {law}: no run of round 1 tracked; round 2 searches around '
                          'the centre', file=sys.stderr)
                pts = {law: round_points(spec.laws[law], spec, k, idx[law],
                                         best['params'] if best else None)}
                d = out / law / f'round{k + 1}'
                d.mkdir(parents=True, exist_ok=True)
                rows, code = execute(round_tasks(spec, k, pts), d, ns,
                                     f'tuning {spec.name} {law} round {k + 1}',
                                     f'tune-{spec.digest()[:8]}-{law}-{k}', client)
                if code:
                    return code
                rows_by_law[law] = scored(rows_by_law[law] + rows, spec, sc.transient_s, m)
                best = _best(rows_by_law[law])
    wall = time.monotonic() - t0
    (out / 'tuned').mkdir(exist_ok=True)
    untuned = []
    for law in laws:
        b = _best(rows_by_law[law])
        f = out / 'tuned' / f'{law}.yaml'
        f.unlink(missing_ok=True)                   # never a stale file of an earlier spec
        if b is None:
            untuned.append(law)
            print(f'tune: {law}: not tuned: no run of the budget tracked (every J infinite)',
                  file=sys.stderr)
            continue
        f.write_text(tuned_file(law, spec.laws[law].gains(b['params']), b, spec))
        centre = next(r for r in rows_by_law[law] if r['id'] == f'{law}-r1-00')
        print(f"tune: {law}: best {b['id']}, J = {b['cost']['J']:.4g} (the centre's: "
              f"{centre['cost']['J']:.4g})")
    (out / 'tuning.md').write_text(report(spec, rows_by_law, wall))
    plot(rows_by_law, out / 'tuning.png')
    print(f'tune: {sum(len(v) for v in rows_by_law.values())} runs, {wall:.0f} s of wall time '
          f'in this invocation -> {out / "tuning.md"}')
    return 1 if untuned else 0


if __name__ == '__main__':
    sys.exit(main())
