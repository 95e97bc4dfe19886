"""Sweep specs (``aiauv_control/config/sweeps/*.yaml``) and one sample's run, without Dask.

A spec names the cases (scenario files, optionally with another law / estimator), the number
of samples, how they are drawn and, per uncertain parameter, a distribution or a grid. Each
sample is one one-process run (:mod:`aiauv_control.tools.run.closed_loop`, the same cores as the
pipeline) of its resolved scenario: the case's scenario with the sample's values written into its
existing keys (the plant's truth only: ``plant_perturbation``, ``overrides.plant``,
``overrides.mocap``, ``initial_state``, ``seed``; the controller keeps its nominal model). Layout::

    sweep:
      name: str                      # default: the file's stem
      description: str
      cases: [FILE.yaml | {scenario: FILE.yaml, law: ..., estimator: ..., name: ...}, ...]
      samples: N                     # draws per case (and per grid point), >= 1
      sampling: lhs | random         # Latin hypercube over the distributions, or i.i.d.
      seed: int                      # the spec's seed: draws and per-sample run seeds
      duration: S                    # optional [s]; default: each case's
      divergence_threshold_m: 2.0    # a base position error above this (after the transient)
      record_worst: k                # rerun the k worst samples with a recording afterwards
      retries: 2                     # Dask retries of a sample
      parameters:                    # name: distribution (see PARAMETERS, DISTRIBUTIONS)
        added_mass_scale: {uniform: [0.7, 1.3]}
        thruster_delay: {grid: [0.0, 0.1]}

Sample ``i`` of a case has the id ``<case>-<i:04d>``; ``i = g * samples + j`` with ``g`` the
grid point and ``j`` the draw. Draw ``j`` is the same in every case and at every grid point
(common random numbers: laws are compared on the same plants). With ``random`` each draw comes
from ``SeedSequence([seed, j])`` alone; with ``lhs`` row ``j`` of one design of ``samples``
rows seeded by ``seed`` (so it depends on the sample count, which the sweep's guard fixes).
The run seed (mocap noise, outliers) of draw ``j`` is ``SeedSequence([seed, j])``'s unless
``seed`` is a swept parameter. :class:`SpecError` names the file and the key of a malformed
spec; a key it does not know is refused at every level.
"""
from __future__ import annotations

import copy
import functools
import hashlib
import itertools
import json
import math
import os
import socket
import tempfile
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, List, Optional, Tuple

import numpy as np
import yaml

from aiauv_control.laws import law_names
from aiauv_control.scenario import (
    EKF_NOISE_KEYS,
    ScenarioError,
    check_int,
    check_mapping,
    check_number,
    find_file,
    load_scenario,
    read_document,
    shipped_dir,
)
from aiauv_control.tools.common import given
from aiauv_control.tools.report.metrics import rms_max
from aiauv_control.tools.run.closed_loop import ClosedLoop, summarize
from aiauv_control.tools.run.pipeline import load_for_law
from aiauv_description.vehicle import package_config
from aiauv_observers.estimators import estimator_names

#: Swept parameters: name -> (unit, domain). Domains: 'pos' > 0, 'nonneg' >= 0, 'prob' in
#: [0, 1], 'real', 'int' (an integer >= 0). Where each goes: :func:`apply_parameters`.
PARAMETERS: Dict[str, Tuple[str, str]] = {
    'added_mass_scale': ('-', 'pos'),        # plant_perturbation (plant.yaml)
    'drag_scale': ('-', 'pos'),
    'current_speed': ('m/s', 'nonneg'),      # overrides.plant.current_world, horizontal
    'current_direction_deg': ('deg', 'real'),  # from world x towards y
    'mocap_position_noise_std': ('m', 'nonneg'),   # overrides.mocap (mocap.yaml); the EKF's
    'mocap_orientation_noise_std': ('rad', 'nonneg'),  # R follows (scenario.py)
    'mocap_latency': ('s', 'nonneg'),      # whole control periods (mocap.yaml), else it fails
    'mocap_outlier_probability': ('-', 'prob'),
    'thruster_delay': ('s', 'nonneg'),       # overrides.plant (plant.yaml)
    'thruster_time_constant': ('s', 'nonneg'),
    'initial_offset_x': ('m', 'real'),       # initial_state = reference initial + offset
    'initial_offset_y': ('m', 'real'),
    'initial_offset_z': ('m', 'real'),
    'initial_offset_roll_deg': ('deg', 'real'),
    'initial_offset_pitch_deg': ('deg', 'real'),
    'initial_offset_yaw_deg': ('deg', 'real'),
    'seed': ('-', 'int'),                    # the run's seed (mocap noise, outliers)
}
#: uniform/loguniform/integers: [lo, hi] (integers inclusive); normal: [mean, std];
#: choice: values drawn at random; grid: every value (a product over grid parameters).
DISTRIBUTIONS = ('uniform', 'loguniform', 'normal', 'integers', 'choice', 'grid')
SAMPLINGS = ('lhs', 'random')
_TOP = ('name', 'description', 'cases', 'samples', 'sampling', 'seed', 'duration',
        'divergence_threshold_m', 'record_worst', 'retries', 'parameters')
DEFAULT_DIVERGENCE_M = 2.0


class SpecError(ValueError):
    """A malformed sweep spec; the message names the key."""


#: A finite number (``positive``: > 0), else a SpecError naming the key.
_number = functools.partial(check_number, error=SpecError)
#: An integer >= its minimum, else a SpecError naming the key.
_int = functools.partial(check_int, error=SpecError)


@dataclass
class Case:
    """One scenario of the sweep (its resolved mapping, before any sample's values)."""

    name: str
    mapping: Dict[str, Any]    # the ``scenario`` mapping, self-contained (no extends)
    shape: str
    law: str
    estimator: str
    transient_s: float


@dataclass
class Spec:
    """A validated spec; ``raw`` is what the guard hashes (with the overrides applied)."""

    name: str
    description: str
    cases: List[Case]
    samples: int
    sampling: str
    seed: int
    duration: Optional[float]
    divergence_threshold_m: float
    record_worst: int
    retries: int
    parameters: Dict[str, Dict[str, Any]]
    raw: Dict[str, Any]

    @property
    def grid(self) -> List[Dict[str, Any]]:
        """Every grid point (one empty point without grid parameters)."""
        names = [k for k, d in self.parameters.items() if 'grid' in d]
        return [dict(zip(names, vals)) for vals in
                itertools.product(*(self.parameters[k]['grid'] for k in names))]

    @property
    def per_case(self) -> int:
        return len(self.grid) * self.samples

    def digest(self) -> str:
        return hashlib.sha256(json.dumps(self.raw, sort_keys=True).encode()).hexdigest()


def _in_domain(v: float, domain: str, where: str) -> None:
    bad = {'pos': v <= 0, 'nonneg': v < 0, 'prob': not 0 <= v <= 1, 'real': False,
           'int': v < 0 or v != int(v)}[domain]
    if bad:
        what = {'pos': '> 0', 'nonneg': '>= 0', 'prob': 'in [0, 1]', 'int': 'an integer >= 0'}
        raise SpecError(f'{where}: {v:g} is outside the parameter\'s range ({what[domain]})')


def _distribution(name: str, d: Any, where: str) -> Dict[str, Any]:
    """Validate one parameter's distribution; a plain number is a constant."""
    domain = PARAMETERS[name][1]
    if not isinstance(d, dict):
        v = _number(d, where)
        _in_domain(v, domain, where)
        return {'constant': v}
    _known_distributions(d, where)
    if len(d) != 1 or next(iter(d)) not in DISTRIBUTIONS:
        raise SpecError(f'{where}: expected one of {{{", ".join(DISTRIBUTIONS)}: ...}} or a '
                        f'number, got {d!r}')
    kind, args = next(iter(d.items()))
    w = f'{where}.{kind}'
    if not isinstance(args, list) or (kind not in ('choice', 'grid') and len(args) != 2):
        raise SpecError(f'{w}: expected a list' + ('' if kind in ('choice', 'grid')
                                                    else ' [lo, hi]' if kind != 'normal'
                                                    else ' [mean, std]'))
    vals = [_number(a, f'{w}[{i}]') for i, a in enumerate(args)]
    if kind in ('choice', 'grid'):
        if not vals:
            raise SpecError(f'{w}: empty list of values')
        _all_in_domain(vals, domain, w)
    elif kind == 'normal':
        if vals[1] <= 0:
            raise SpecError(f'{w}: std must be > 0, got {vals[1]:g}')
        if domain != 'real':
            raise SpecError(f'{w}: a normal distribution is unbounded; {name} must stay '
                            f'{domain} (use uniform)')
    else:
        _check_range(kind, vals, domain, w)
    return {kind: vals}


def _known_distributions(d: Dict[str, Any], where: str) -> None:
    for k in d:
        if k not in DISTRIBUTIONS:
            raise SpecError(f'{where}.{k}: unknown distribution (known: '
                            f'{", ".join(DISTRIBUTIONS)})')


def _all_in_domain(vals: List[float], domain: str, w: str) -> None:
    for i, v in enumerate(vals):
        _in_domain(v, domain, f'{w}[{i}]')


def _check_range(kind: str, vals: List[float], domain: str, w: str) -> None:
    """The ``[lo, hi]`` of a uniform, loguniform or integers distribution."""
    lo, hi = vals
    if not lo < hi:
        raise SpecError(f'{w}: empty range [{lo:g}, {hi:g}] (lo must be < hi)')
    if kind == 'loguniform' and lo <= 0:
        raise SpecError(f'{w}: loguniform needs lo > 0, got {lo:g}')
    if kind == 'integers' and (lo != int(lo) or hi != int(hi)):
        raise SpecError(f'{w}: expected integer bounds')
    _all_in_domain(vals, domain, w)


def _portable(path: Path) -> str:
    """A gains/vehicle path a worker elsewhere resolves: relative to aiauv_control/config."""
    root = package_config('aiauv_control', 'gsta_controller.yaml').parent.resolve()
    try:
        return str(Path(path).resolve().relative_to(root))
    except ValueError:
        return str(Path(path).resolve())


def _case_entry(entry: Any, where: str) -> Dict[str, Any]:
    """A case of the spec as a mapping (a plain file name is its ``scenario``), keys checked."""
    if isinstance(entry, str):
        entry = {'scenario': entry}
    if not isinstance(entry, dict):
        raise SpecError(f'{where}: expected a file name or {{scenario, law, estimator}}')
    return check_mapping(entry, where, ('scenario', 'law', 'estimator', 'name'), error=SpecError)


def _case_overrides(entry: Dict[str, Any], where: str, duration: Optional[float]
                    ) -> Dict[str, Any]:
    """The scenario overrides of a case: its law, estimator and the spec's duration."""
    for key, names in (('law', law_names()), ('estimator', estimator_names())):
        if key in entry and entry[key] not in names:
            raise SpecError(f'{where}.{key}: expected one of {names}, got {entry[key]!r}')
    return given(law=entry.get('law'), estimator=entry.get('estimator'), duration=duration)


def _case(entry: Any, spec_dir: Path, where: str, duration: Optional[float]) -> Case:
    entry = _case_entry(entry, where)
    path = find_file(entry.get('scenario'), (spec_dir, shipped_dir()), f'{where}.scenario',
                     'scenario file', SpecError)
    ov = _case_overrides(entry, where, duration)
    try:
        sc = load_for_law(path, ov)
    except ScenarioError as exc:
        raise SpecError(f'{where}: {exc}') from exc
    name = entry.get('name') or sc.name + ''.join(
        f'+{ov[k]}' for k in ('law', 'estimator') if k in entry and entry[k] not in sc.name)
    if not isinstance(name, str) or not name.replace('_', '').replace('+', '').isalnum():
        raise SpecError(f'{where}.name: expected letters, digits, _ or +, got {name!r}')
    mapping = copy.deepcopy(sc.raw)
    mapping.pop('gains_file', None)
    if sc.gains_file is not None:       # none: the law has no gains per shape (the baselines)
        mapping['gains_file'] = _portable(sc.gains_file)
    if sc.vehicle_file:
        mapping['vehicle_file'] = _portable(Path(sc.vehicle_file))
    mapping.update(law=sc.law, estimator=sc.estimator, duration=sc.duration)
    return Case(name=name, mapping=mapping, shape=sc.shape, law=sc.law,
                estimator=sc.estimator, transient_s=sc.transient_s)


def _read_spec(path: Path) -> Dict[str, Any]:
    """The ``sweep:`` mapping of a spec file, its keys checked."""
    return dict(check_mapping(read_document(path, 'sweep', SpecError, 'spec', 'a sweep spec'),
                              'sweep', _TOP, error=SpecError))


def _parameters(params: Any, W: str) -> Dict[str, Dict[str, Any]]:
    """The spec's ``parameters``: each one's distribution, validated."""
    if not isinstance(params, dict):
        raise SpecError(f'{W}.parameters: expected a mapping')
    dists = {}
    for k, d in params.items():
        if k not in PARAMETERS:
            raise SpecError(f'{W}.parameters.{k}: unknown parameter (known: '
                            f'{", ".join(PARAMETERS)})')
        dists[k] = _distribution(k, d, f'{W}.parameters.{k}')
    if 'seed' in dists and next(iter(dists['seed'])) in ('uniform', 'loguniform', 'normal'):
        raise SpecError(f'{W}.parameters.seed: expected integers, choice, grid or a number')
    return dists


def _cases(entries: Any, path: Path, dur: Optional[float], W: str) -> List[Case]:
    """The spec's ``cases``, loaded: names unique, each run longer than its transient."""
    if not isinstance(entries, list) or not entries:
        raise SpecError(f'{W}.cases: expected a non-empty list of scenario files')
    cases = [_case(e, path.resolve().parent, f'{W}.cases[{i}]', dur)
             for i, e in enumerate(entries)]
    names = [c.name for c in cases]
    for i, c in enumerate(cases):
        if names.index(c.name) != i:
            raise SpecError(f'{W}.cases[{i}]: case {c.name!r} twice')
        if c.mapping['duration'] <= c.transient_s:
            raise SpecError(f'{W}.duration: {c.mapping["duration"]:g} s is not longer than '
                            f'case {c.name}\'s metrics.transient_s ({c.transient_s:g} s)')
    return cases


def load_spec(path: Any, samples: Optional[int] = None, duration: Optional[float] = None
              ) -> Spec:
    """Load and validate a sweep spec; ``samples`` / ``duration`` override it.

    Raises
    ------
    SpecError
        Naming the file and the key (a key unknown at any level, beside ``sweep:`` too, an
        unknown parameter or distribution, empty range, negative count, a duration not longer
        than a case's ``metrics.transient_s``, a case scenario that does not load).
    """
    path = Path(path)
    try:
        return _validated(path, _read_spec(path), samples, duration)
    except SpecError as exc:
        if str(exc).startswith(f'{path}:'):
            raise
        raise SpecError(f'{path}: {exc}') from exc


def _validated(path: Path, s: Dict[str, Any], samples: Optional[int],
               duration: Optional[float]) -> Spec:
    """:func:`load_spec` of the ``sweep:`` mapping ``s`` of ``path``."""
    W = 'sweep'
    s.update(given(samples=samples, duration=duration))
    n = _int(s.get('samples'), f'{W}.samples', 1) if 'samples' in s else None
    if n is None:
        raise SpecError(f'{W}.samples: missing')
    sampling = s.get('sampling', 'lhs')
    if sampling not in SAMPLINGS:
        raise SpecError(f'{W}.sampling: expected one of {SAMPLINGS}, got {sampling!r}')
    seed = _int(s.get('seed', 0), f'{W}.seed', 0)
    dur = (None if s.get('duration') is None
           else _number(s['duration'], f'{W}.duration', positive=True))
    thr = _number(s.get('divergence_threshold_m', DEFAULT_DIVERGENCE_M),
                  f'{W}.divergence_threshold_m', positive=True)
    record_worst = _int(s.get('record_worst', 0), f'{W}.record_worst', 0)
    retries = _int(s.get('retries', 2), f'{W}.retries', 0)
    dists = _parameters(s.get('parameters') or {}, W)
    cases = _cases(s.get('cases'), path, dur, W)
    raw = {k: s[k] for k in s if k not in ('description',)}
    raw.update(samples=n, duration=dur, cases=[c.mapping for c in cases], parameters=dists)
    return Spec(name=str(s.get('name', path.stem)), description=str(s.get('description', '')),
                cases=cases, samples=n, sampling=sampling, seed=seed, duration=dur,
                divergence_threshold_m=thr, record_worst=record_worst, retries=retries,
                parameters=dists, raw=raw)


# --------------------------------------------------------------------------------------------
# sampling
# --------------------------------------------------------------------------------------------
def _from_unit(d: Dict[str, Any], u: float) -> float:
    """The value of distribution ``d`` at quantile ``u`` in [0, 1)."""
    kind, a = next(iter(d.items()))
    if kind == 'constant':
        return a
    if kind == 'uniform':
        return a[0] + u * (a[1] - a[0])
    if kind == 'loguniform':
        return float(math.exp(math.log(a[0]) + u * (math.log(a[1]) - math.log(a[0]))))
    if kind == 'normal':
        from scipy.stats import norm  # lazy: scipy only for normal / LHS draws
        return float(a[0] + a[1] * norm.ppf(min(max(u, 1e-12), 1 - 1e-12)))
    if kind == 'integers':
        return float(min(int(a[0] + math.floor(u * (a[1] - a[0] + 1))), int(a[1])))
    return a[min(int(u * len(a)), len(a) - 1)]          # choice


def draws(spec: Spec) -> List[Dict[str, float]]:
    """The ``samples`` draws of the non-grid parameters (see the module docstring)."""
    names = [k for k, d in spec.parameters.items() if 'grid' not in d]
    if spec.sampling == 'lhs' and names:
        from scipy.stats import qmc  # lazy: scipy only for normal / LHS draws
        U = qmc.LatinHypercube(d=len(names), seed=np.random.default_rng(spec.seed)).random(
            spec.samples)
    else:
        U = np.array([np.random.default_rng(np.random.SeedSequence([spec.seed, j])).random(
            len(names)) for j in range(spec.samples)]).reshape(spec.samples, len(names))
    return [{k: _from_unit(spec.parameters[k], float(U[j, i])) for i, k in enumerate(names)}
            for j in range(spec.samples)]


def run_seed(spec_seed: int, draw: int) -> int:
    """The run seed of draw ``draw`` (reproducible from the spec seed and the draw alone)."""
    return int(np.random.SeedSequence([spec_seed, draw]).generate_state(1)[0] % (2 ** 31))


def _apply_plant(values: Dict[str, float], pp: Dict[str, Any], plant: Dict[str, Any]) -> None:
    """The plant's truth: its perturbation factors, the current, the thruster response."""
    pp.update({k: float(values[k]) for k in ('added_mass_scale', 'drag_scale') if k in values})
    if 'current_speed' in values or 'current_direction_deg' in values:
        v = float(values.get('current_speed', 0.0))
        a = math.radians(float(values.get('current_direction_deg', 0.0)))
        plant['current_world'] = [v * math.cos(a), v * math.sin(a), 0.0]
    plant.update({k: float(values[k]) for k in ('thruster_delay', 'thruster_time_constant')
                  if k in values})


def _apply_initial_offsets(s: Dict[str, Any], values: Dict[str, float]) -> None:
    """The initial state: the reference's initial pose plus the sample's offsets."""
    offs = {k: float(values[f'initial_offset_{k}']) for k in
            ('x', 'y', 'z', 'roll_deg', 'pitch_deg', 'yaw_deg') if f'initial_offset_{k}' in values}
    if not offs:
        return
    ini = s['reference']['initial']
    ist = s['initial_state'] = s.get('initial_state') or {}
    for key, dofs in (('position', ('x', 'y', 'z')), ('rpy_deg', ('roll_deg', 'pitch_deg',
                                                                    'yaw_deg'))):
        ist[key] = [float(v) + offs.get(k, 0.0)
                    for v, k in zip(ist.get(key, [ini[k] for k in dofs]), dofs)]


def apply_parameters(mapping: Dict[str, Any], values: Dict[str, float]) -> Dict[str, Any]:
    """The case's ``scenario`` mapping with a sample's values in their scenario keys."""
    s = copy.deepcopy(mapping)
    ov = s.setdefault('overrides', {})
    plant, mocap = ov.setdefault('plant', {}), ov.setdefault('mocap', {})
    _apply_plant(values, s.setdefault('plant_perturbation', {}), plant)
    for k in ('position_noise_std', 'orientation_noise_std', 'latency', 'outlier_probability'):
        if f'mocap_{k}' in values:
            mocap[k] = float(values[f'mocap_{k}'])
            if k in EKF_NOISE_KEYS and mocap[k] > 0:      # the filter's R is the sensor's
                ov.setdefault('ekf', {})[k] = mocap[k]
    _apply_initial_offsets(s, values)
    if 'seed' in values:
        s['seed'] = int(values['seed'])
    for k in [k for k, v in ov.items() if v == {}]:
        del ov[k]
    return s


def tasks(spec: Spec) -> List[Dict[str, Any]]:
    """One task per (case, sample): id, case, index, the values and the resolved scenario."""
    grid, dr = spec.grid, draws(spec)
    out = []
    for case in spec.cases:
        for g, point in enumerate(grid):
            for j, values in enumerate(dr):
                i = g * spec.samples + j
                vals = {**values, **point}
                vals.setdefault('seed', run_seed(spec.seed, j))
                sid = f'{case.name}-{i:04d}'
                sc = apply_parameters(case.mapping, vals)
                sc.update(name=sid, description=f'sweep {spec.name}, {case.name}, sample {i}')
                out.append({'id': sid, 'case': case.name, 'index': i, 'shape': case.shape,
                            'law': case.law, 'estimator': case.estimator, 'params': vals,
                            'scenario': {'scenario': sc}, 'transient_s': case.transient_s,
                            'divergence_threshold_m': spec.divergence_threshold_m,
                            'retries': spec.retries})
    return out


# --------------------------------------------------------------------------------------------
# one sample (runs on a Dask worker: plain data in, plain data out)
# --------------------------------------------------------------------------------------------
#: A result row's keys from its task (then the run's: status, metrics, ...).
ROW_KEYS = ('id', 'case', 'index', 'shape', 'law', 'estimator', 'params')


class Diverged(RuntimeError):
    """The base left the reference by more than the spec's threshold."""


def _finite(x: Any) -> bool:
    if isinstance(x, dict):
        return all(_finite(v) for v in x.values())
    if isinstance(x, (list, tuple)):
        return all(_finite(v) for v in x)
    return not isinstance(x, float) or math.isfinite(x)


def sample_metrics(res, summary: Dict[str, Any], transient_s: float) -> Dict[str, Any]:
    """The row's metrics: per-DOF RMS/max, the base error's norm and the attitude error's
    angle (RMS, max), thrust (peak, RMS, energy, saturation, chattering), allocation and
    estimator (position) error, all after the transient."""
    keep = (res.t - res.t[0]) >= transient_s - 1e-9
    e = np.linalg.norm(res.position[keep] - res.position_d[keep], axis=1)
    thr = summary.get('thrust') or {}
    est = None
    if np.isfinite(res.est_position[keep]).all() and keep.any():
        ee = np.linalg.norm(res.est_position[keep] - res.position[keep], axis=1)
        est = {'rms': float(np.sqrt(np.mean(ee ** 2))), 'max': float(ee.max())}
    # the attitude error's angle 2 acos|<q, q_d>| [deg]: one number per tick, as the position
    # error's norm (the per-angle RMS of the summary sit beside it)
    dot = np.abs(np.sum(res.quat[keep] * res.quat_d[keep], axis=1))
    ang = np.degrees(2.0 * np.arccos(np.clip(dot, 0.0, 1.0)))
    return {
        'position_error_m': summary['position_error_m'],
        'attitude_error_deg': summary['attitude_error_deg'],
        'base_error_max_m': float(e.max()) if e.size else None,
        'base_error_rms_m': float(np.sqrt(np.mean(e ** 2))) if e.size else None,
        'attitude_error_angle_deg': rms_max(ang),
        'thrust': {k: thr.get(k) for k in ('peak_N', 'rms_N', 'energy_N2s', 'saturated_fraction',
                                           'saturated_tick_fraction',
                                           'total_variation_N_per_s', 'hf_power_share')},
        'allocation_error': summary.get('allocation_error'),
        'estimator_position_error_m': est,
    }


def run_sample(task: Dict[str, Any]) -> Dict[str, Any]:
    """Run one sample; never raises for a failing run (the row says ``failed`` and why).

    A worker process that dies takes the sample with it: Dask reschedules it elsewhere.
    """
    t0, c0 = time.monotonic(), time.process_time()
    row = dict({k: task[k] for k in ROW_KEYS}, host=socket.gethostname(), pid=os.getpid())
    thr = float(task['divergence_threshold_m'])
    try:
        with tempfile.TemporaryDirectory(prefix='aiauv-sweep-') as tmp:
            f = Path(tmp) / f'{task["id"]}.yaml'
            f.write_text(yaml.safe_dump(task['scenario'], sort_keys=False))
            sc = load_scenario(f)
        loop = ClosedLoop(sc)

        def watch(t: float, wall: float) -> None:   # every 10 s simulated: stop a lost run
            if t < sc.transient_s:
                return
            err = float(np.linalg.norm(loop.plant.state().position - loop.traj.sample(t).position))
            if not math.isfinite(err) or err > thr:
                raise Diverged(f'diverged: base error {err:.3g} m > {thr:g} m at t = {t:.0f} s')
        res = loop.run(progress=watch)
        met = sample_metrics(res, summarize(res, sc.transient_s, sc), sc.transient_s)
        if not _finite(met):
            raise Diverged('diverged: a metric is not finite')
        if met['base_error_max_m'] is not None and met['base_error_max_m'] > thr:
            raise Diverged(f'diverged: base error {met["base_error_max_m"]:.3g} m > {thr:g} m')
        row.update(status='ok', error=None, diverged=False, metrics=met)
    except Exception as exc:   # a failed sample is a result, not a lost one
        row.update(status='failed', diverged=isinstance(exc, Diverged),
                   error=f'{type(exc).__name__}: {exc}',
                   traceback=''.join(traceback.format_exception(exc)[-3:]), metrics=None)
    # the process's CPU time tells the run's cost on a shared machine, where wall time tells
    # the load
    row.update(wall_time_s=round(time.monotonic() - t0, 3),
               cpu_time_s=round(time.process_time() - c0, 3))
    return row
