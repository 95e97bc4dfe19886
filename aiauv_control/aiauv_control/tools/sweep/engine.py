"""``scripts/sweep.sh SPEC.yaml``: Monte Carlo robustness sweeps of the one-process run on Dask.

Every sample (:mod:`.spec`) is one :func:`.spec.run_sample` task: a Dask
``LocalCluster`` of this machine's cores by default (one worker process per core, one thread
each), or an existing cluster with ``--scheduler tcp://HOST:PORT``. Dask does the scheduling:
``client.submit`` per sample with ``retries``, and a worker that dies mid-sample has its task
rescheduled by the scheduler (up to ``distributed.scheduler.allowed-failures`` deaths). This is
the only module of the project that imports Dask.

Nothing is lost (``DIR`` = ``--out``, default ``runs/sweep-<spec stem>``):

- each finished sample is appended to ``DIR/results.jsonl`` at once (flush + fsync);
- ``DIR/spec.json`` holds the spec as run (after ``--samples`` / ``--duration``) and its
  hash: the same command again resumes (runs only the ids not in results.jsonl, a half-written
  last line is dropped); another spec or sample count in that DIR is refused (exit 2) unless
  ``--restart``;
- each sample's resolved scenario is ``DIR/samples/<id>.yaml`` (``scripts/simulate.sh
  --scenario`` reruns it alone); a failed sample's row carries its error and its scenario.

Then ``DIR/sweep.md`` and ``DIR/plots/`` (:mod:`.report`), and recordings of the
``record_worst`` worst samples (rerun here, ``DIR/recordings/<id>/run.mcap``).

Exit codes: 0 finished (failed samples are results); 1 the cluster failed (a sample Dask
cancelled, e.g. on a lost scheduler, is no result: it stays missing for the resume); 2 bad
arguments, a malformed spec (named key) or a DIR of another spec; 130 interrupted (rerun to
resume).
"""
from __future__ import annotations

import argparse
import contextlib
import json
import logging
import os
import shutil
import sys
import time
from concurrent.futures import CancelledError
from pathlib import Path
from typing import Any, Dict, Iterator, List, Optional, Tuple

import yaml
from tqdm import tqdm

from aiauv_control.scenario import load_scenario
from aiauv_control.tools.common import fail
from aiauv_control.tools.run.simulate import run_one
from aiauv_control.tools.sweep.report import worst, write_report
from aiauv_control.tools.sweep.spec import (
    ROW_KEYS,
    Spec,
    SpecError,
    load_spec,
    run_sample,
    tasks,
)


def read_results(path: Path, ids: Optional[set] = None) -> Tuple[List[Dict[str, Any]], int]:
    """Rows of ``results.jsonl`` (first row per id; ids outside ``ids`` dropped) and the
    number of lines dropped (a half-written last line, garbage). The file is rewritten
    without them, so that appending goes on after a whole line."""
    if not path.exists():
        return [], 0
    data = path.read_bytes()
    rows, seen, bad = [], set(), 0
    for line in data.split(b'\n'):
        if not line.strip():
            continue
        try:
            r = json.loads(line)
        except ValueError:
            bad += 1
            continue
        if not isinstance(r, dict) or 'id' not in r or r['id'] in seen or (
                ids is not None and r['id'] not in ids):
            bad += 1
            continue
        seen.add(r['id'])
        rows.append(r)
    if bad or (data and not data.endswith(b'\n')):
        tmp = path.with_suffix('.jsonl.tmp')
        tmp.write_text(''.join(json.dumps(r) + '\n' for r in rows))
        os.replace(tmp, path)
    return rows, bad


def _append(fh, row: Dict[str, Any]) -> None:
    fh.write(json.dumps(row) + '\n')
    fh.flush()
    os.fsync(fh.fileno())


def prepare_dir(out: Path, spec: Spec, restart: bool) -> None:
    """Create ``out`` or check that it holds this spec (SpecError if not, unless restart)."""
    guard = out / 'spec.json'
    if guard.exists() and not restart:
        try:
            old = json.loads(guard.read_text())
        except ValueError as exc:
            raise SpecError(f'{guard}: unreadable ({exc}); pass --restart to start over, or '
                            'another --out') from exc
        diff = []
        if old.get('sha256') != spec.digest():
            diff = [k for k in sorted(set(old.get('spec', {})) | set(spec.raw))
                    if old.get('spec', {}).get(k) != json.loads(json.dumps(spec.raw)).get(k)]
        elif list(old.get('spec', {}).get('parameters', {})) != list(spec.parameters):
            # the hash sorts keys, but the draws follow the parameters' order (a Latin
            # hypercube's columns, the grid's product): reordered, the same ids are other plants
            diff = ['the order of parameters']
        if diff:
            raise SpecError(f'{out}: holds another sweep (differs in: {", ".join(diff)}); '
                            'pass --restart to start over, or another --out')
        return
    if restart and out.exists():
        for name in ('results.jsonl', 'spec.json', 'sweep.md'):
            (out / name).unlink(missing_ok=True)
        for name in ('samples', 'plots', 'recordings'):
            shutil.rmtree(out / name, ignore_errors=True)
    out.mkdir(parents=True, exist_ok=True)
    tmp = guard.with_suffix('.json.tmp')       # atomic: a killed sweep leaves no half guard
    tmp.write_text(json.dumps({'sha256': spec.digest(), 'spec': spec.raw}, indent=1))
    os.replace(tmp, guard)


def _workers(v: str) -> int:
    n = int(v)
    if n < 1:
        raise argparse.ArgumentTypeError('must be >= 1')
    return n


def add_cluster_options(ap: argparse.ArgumentParser, out_help: str, restart_help: str) -> None:
    """The options every command on the engine takes: ``--workers``, ``--scheduler``, ``--out``,
    ``--restart`` and ``--no-progress`` (what :func:`dask_client` and :func:`execute` read)."""
    ap.add_argument('--workers', type=_workers,
                    help='LocalCluster worker processes (default: cores)')
    ap.add_argument('--scheduler', help='tcp://HOST:PORT of a running Dask scheduler')
    ap.add_argument('--out', help=out_help)
    ap.add_argument('--restart', action='store_true', help=restart_help)
    ap.add_argument('--no-progress', action='store_true', help='no progress bar')


@contextlib.contextmanager
def cluster(ns: argparse.Namespace, client=None) -> Iterator[Any]:
    """``client``, or one of :func:`dask_client` closed (with its LocalCluster) on exit."""
    if client is not None:
        yield client
        return
    client, local = dask_client(ns)
    try:
        yield client
    finally:
        client.close()
        if local is not None:
            local.close()


def dask_client(ns: argparse.Namespace):
    """A Dask client: of ``--scheduler``, or of a new LocalCluster (closed with it)."""
    import dask  # lazy: Dask only for a sweep
    from dask.distributed import Client, LocalCluster  # lazy: Dask only for a sweep
    if ns.scheduler:
        return Client(ns.scheduler, timeout=30), None
    n = ns.workers or os.cpu_count() or 1
    with dask.config.set({'distributed.scheduler.allowed-failures': 3}):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=logging.ERROR)
    return Client(cluster), cluster


def _record_worst(spec: Spec, out: Path, rows: List[Dict[str, Any]], k: int) -> List[str]:
    """Rerun the ``k`` worst samples here with a recording (DIR/recordings/<id>/)."""
    for r in worst(rows, k):
        dest = out / 'recordings' / r['id']
        if (dest / 'run.mcap').exists():
            continue
        sc = load_scenario(out / 'samples' / f"{r['id']}.yaml")
        try:
            run_one(sc, dest, record=True, quiet=True)
        except Exception as exc:   # a diverging run's recording ends where the run failed
            print(f"sweep: recording {r['id']}: {type(exc).__name__}: {exc}", file=sys.stderr)
    return [r['id'] for r in worst(rows, k)]


def _write_samples(out: Path, todo_all: List[Dict[str, Any]]) -> None:
    """``DIR/samples/<id>.yaml``: each sample's resolved scenario (kept if already there)."""
    (out / 'samples').mkdir(exist_ok=True)
    for t in todo_all:
        f = out / 'samples' / f"{t['id']}.yaml"
        if not f.exists():
            f.write_text(yaml.safe_dump(t['scenario'], sort_keys=False))


def _sample_row(fut, t: Dict[str, Any]) -> Optional[Dict[str, Any]]:
    """The result row of a finished task ``t``; None if the cluster cancelled it."""
    try:
        return fut.result()
    except CancelledError:
        return None
    except Exception as exc:   # the task was lost: every retry's worker died
        return dict({k: t[k] for k in ROW_KEYS}, status='failed', diverged=False, metrics=None,
                    error=f'{type(exc).__name__}: {exc}', wall_time_s=None)


def _collect(futures: Dict[Any, Dict[str, Any]], results: Path, rows: List[Dict[str, Any]],
             lost: List[str], failed: int, bar, total: int) -> int:
    """Append each finished future's row to ``results`` (and ``rows``) as it comes; a task the
    cluster cancelled goes to ``lost``. Returns the failed count."""
    from dask.distributed import as_completed  # lazy: Dask only for a sweep
    with results.open('a') as fh:
        for fut in as_completed(futures):
            t = futures.pop(fut)
            row = _sample_row(fut, t)
            if row is None:            # the cluster dropped it (scheduler lost): not the
                lost.append(t['id'])   # sample's failure; left for the resume
                continue
            if row['status'] != 'ok':
                failed += 1
                row['scenario'] = t['scenario']
            row['scenario_file'] = f"samples/{t['id']}.yaml"
            _append(fh, row)
            rows.append(row)
            bar.set_postfix(done=len(rows), failed=failed, remaining=total - len(rows),
                            refresh=False)
            bar.update(1)
    return failed


def execute(todo_all: List[Dict[str, Any]], out: Path, ns: argparse.Namespace, name: str,
            key: str, client=None) -> Tuple[List[Dict[str, Any]], int]:
    """Run the tasks of ``todo_all`` missing in ``out/results.jsonl`` on Dask.

    Parameters
    ----------
    todo_all : list of dict
        Tasks (:func:`.spec.tasks`' layout); each finished one is appended at once.
    out : Path
        The directory of ``results.jsonl`` and ``samples/``; rows of other ids are dropped.
    ns : argparse.Namespace
        ``scheduler``, ``workers``, ``no_progress`` (:func:`dask_client`).
    name, key : str
        The label of the progress line; the Dask key prefix (unique per task set).
    client : dask.distributed.Client, optional
        A client to use (not closed); else one of :func:`dask_client`, closed at the end.

    Returns
    -------
    rows, code
        Every row of the tasks (earlier and new); 0, 1 (the cluster cancelled some: rerun) or
        130 (interrupted: rerun to resume).
    """
    results = out / 'results.jsonl'
    rows, dropped = read_results(results, {t['id'] for t in todo_all})
    if dropped:
        print(f'sweep: dropped {dropped} line(s) of {results}: unreadable, repeated or of '
              'another task set (rerun)', flush=True)
    have = {r['id'] for r in rows}
    _write_samples(out, todo_all)
    todo = [t for t in todo_all if t['id'] not in have]
    print(f'sweep: {name}: {len(todo_all)} samples, {len(have)} done, {len(todo)} to run -> '
          f'{out}', flush=True)
    failed = sum(r['status'] != 'ok' for r in rows)
    if not todo:
        return rows, 0
    t0 = time.monotonic()
    lost: List[str] = []
    with cluster(ns, client) as client:
        try:
            futures = {client.submit(run_sample, t, key=f"sweep-{key}-{t['id']}", pure=False,
                                     retries=t['retries']): t for t in todo}
            bar = tqdm(total=len(todo_all), initial=len(have), unit='run', dynamic_ncols=True,
                       disable=ns.no_progress, file=sys.stderr)
            failed = _collect(futures, results, rows, lost, failed, bar, len(todo_all))
            bar.close()
        except KeyboardInterrupt:
            print(f'\nsweep: interrupted; {len(rows)} of {len(todo_all)} in {results}; the '
                  'same command resumes', file=sys.stderr)
            return rows, 130
    wall = time.monotonic() - t0
    print(f'sweep: {len(todo)} samples in {wall:.1f} s ({60 * len(todo) / wall:.2f} runs '
          f'per minute), {failed} failed in all', flush=True)
    if lost:
        return rows, fail('sweep', f'{len(lost)} sample(s) cancelled by the cluster, not run '
                          f'(first: {lost[0]}); the same command runs them', 1)
    return rows, 0


def run_sweep(spec: Spec, out: Path, ns: argparse.Namespace, client=None) -> int:
    """Run what is missing in ``out``; write the report. Returns the exit code."""
    todo_all = tasks(spec)
    rows, code = execute(todo_all, out, ns, f'{spec.name} ({len(spec.cases)} case(s) x '
                         f'{spec.per_case})', spec.digest()[:10], client)
    if code:
        return code
    recorded = _record_worst(spec, out, rows, ns.record_worst if ns.record_worst is not None
                             else spec.record_worst)
    md = write_report(spec, out, rows, recorded, ns.spec)
    failed = sum(r['status'] != 'ok' for r in rows)
    print(f'sweep: {len(rows)} samples, {failed} failed -> {md}', flush=True)
    return 0


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(prog='sweep.sh', description=__doc__.splitlines()[0])
    ap.add_argument('spec', help='sweep spec YAML (aiauv_control/config/sweeps/)')
    ap.add_argument('--samples', type=int, help="draws per case (overrides the spec's)")
    ap.add_argument('--duration', type=float, help="simulated time per sample [s]")
    add_cluster_options(ap, 'output directory (default runs/sweep-<spec stem>)',
                        'start DIR over (another spec)')
    ap.add_argument('--record-worst', type=int, help="record the k worst (spec's record_worst)")
    ns = ap.parse_args(argv)
    if ns.record_worst is not None and ns.record_worst < 0:
        return fail('sweep', '--record-worst: must be >= 0')
    try:
        spec = load_spec(ns.spec, ns.samples, ns.duration)
        tasks(spec)                          # every sample resolves before any run
    except SpecError as exc:
        return fail('sweep', f'malformed spec: {exc}')
    out = Path(ns.out) if ns.out else Path('runs') / f'sweep-{Path(ns.spec).stem}'
    try:
        prepare_dir(out, spec, ns.restart)
    except SpecError as exc:                  # DIR holds another sweep
        return fail('sweep', str(exc))
    except OSError as exc:
        return fail('sweep', f'{out}: {exc}')
    try:
        return run_sweep(spec, out, ns)
    except OSError as exc:
        return fail('sweep', str(exc), 1)


if __name__ == '__main__':
    sys.exit(main())
