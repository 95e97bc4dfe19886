"""Monte Carlo sweeps (tools/sweep/engine.py): the same rows on a LocalCluster and on a localhost
scheduler with two worker processes; an interrupted sweep resumes with every sample exactly
once; a killed worker's sample is retried; a malformed spec fails before any run, naming the
key; a diverging sample is a failed row and the sweep finishes. Short samples (25-40 s with
the cases' 20 s transient) keep the whole file near a minute (55 s CPU); the tests on a real
cluster are marked slow (scripts/test.sh runs them, --fast does not)."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from aiauv_control.scenario import load_scenario
from aiauv_control.tools.run import simulate
from aiauv_control.tools.sweep import engine as sweep
from aiauv_control.tools.sweep.spec import SpecError, apply_parameters, draws, load_spec, tasks

VOLATILE = ('wall_time_s', 'cpu_time_s', 'host', 'pid')


def _spec(tmp: Path, name: str = 'spec', **over) -> Path:
    s = {'name': name, 'cases': ['c_shape_gsta.yaml', 'c_shape_gsta_hosmo.yaml'],
         'samples': 2, 'sampling': 'lhs', 'seed': 5, 'duration': 30.0,
         'parameters': {'added_mass_scale': {'uniform': [0.7, 1.3]},
                        'drag_scale': {'uniform': [0.7, 1.3]},
                        'current_speed': {'uniform': [0.0, 0.1]},
                        'current_direction_deg': {'uniform': [-180.0, 180.0]}}}
    s.update(over)
    f = tmp / f'{name}.yaml'
    f.write_text(yaml.safe_dump({'sweep': s}))
    return f


def _rows(out: Path):
    lines = (out / 'results.jsonl').read_text().splitlines()
    return [json.loads(x) for x in lines]


def _stable(rows):
    return {r['id']: {k: v for k, v in r.items() if k not in VOLATILE} for r in rows}


@pytest.fixture(scope='module')
def scheduler(tmp_path_factory):
    """A localhost `dask scheduler` and two `dask worker` processes (each under its nanny)."""
    from dask.distributed import Client  # lazy: Dask only for a sweep
    d = tmp_path_factory.mktemp('cluster')
    dask_cli = str(Path(sys.executable).parent / 'dask')
    f = d / 'scheduler.json'
    procs = [subprocess.Popen([dask_cli, 'scheduler', '--host', '127.0.0.1', '--port', '0',
                               '--no-dashboard', '--scheduler-file', str(f)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        t0 = time.monotonic()
        while not f.exists() and time.monotonic() - t0 < 30:
            time.sleep(0.1)
        addr = json.loads(f.read_text())['address']
        for i in range(2):
            procs.append(subprocess.Popen(
                [dask_cli, 'worker', addr, '--nthreads', '1', '--nworkers', '1',
                 '--no-dashboard', '--name', f'w{i}'],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        with Client(addr, timeout=30) as c:
            c.wait_for_workers(2, timeout=60)
        yield addr
    finally:
        # the workers first, then the scheduler: a worker whose scheduler is already gone
        # spends about 8 s trying to reach it before it exits
        for group in (procs[1:], procs[:1]):
            for p in group:
                p.terminate()
            for p in group:
                try:
                    p.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    p.kill()


def test_lhs_strata_and_random_draws_stand_alone(tmp_path):
    """Latin hypercube: each of N equal strata of every parameter holds exactly one draw.
    Random sampling: a draw depends on the spec seed and its index only."""
    spec = load_spec(_spec(tmp_path, samples=7))
    d = draws(spec)
    u = np.array([(x['added_mass_scale'] - 0.7) / 0.6 for x in d])
    assert sorted(np.floor(u * 7).astype(int)) == list(range(7))
    r5 = draws(load_spec(_spec(tmp_path, 'r5', samples=5, sampling='random')))
    r3 = draws(load_spec(_spec(tmp_path, 'r3', samples=3, sampling='random')))
    assert r5[:3] == r3
    t = tasks(spec)
    assert len({x['id'] for x in t}) == 14
    assert t[0]['params'] == t[7]['params']           # the same plant for both laws


def test_sample_changes_only_the_plants_truth(tmp_path):
    """Scales and current reach the plant; the controller keeps the nominal vehicle; the EKF's
    R follows a swept mocap noise (the loader would refuse a disagreement)."""
    case = load_spec(_spec(tmp_path)).cases[0]
    s = apply_parameters(case.mapping, {'added_mass_scale': 1.3, 'drag_scale': 0.7,
                                        'current_speed': 0.1, 'current_direction_deg': 90.0,
                                        'mocap_position_noise_std': 0.002,
                                        'initial_offset_y': 0.2})
    f = tmp_path / 's.yaml'
    f.write_text(yaml.safe_dump({'scenario': s}))
    sc = load_scenario(f)
    pl = sc.node_parameters('plant')
    assert pl['added_mass_scale'] == 1.3 and pl['drag_scale'] == 0.7
    np.testing.assert_allclose(pl['current_world'], [0.0, 0.1, 0.0], atol=1e-12)
    assert pl['initial_position'][1] == pytest.approx(0.2)
    assert sc.node_parameters('ekf')['position_noise_std'] == 0.002
    assert sc.controller_params().vehicle_file == '' and sc.vehicle_file == ''


@pytest.mark.parametrize('over, key', [
    ({'parameters': {'added_mas_scale': {'uniform': [0.7, 1.3]}}},
     'sweep.parameters.added_mas_scale'),
    ({'parameters': {'drag_scale': {'uniform': [1.3, 0.7]}}}, 'sweep.parameters.drag_scale'),
    ({'parameters': {'thruster_delay': {'grid': []}}}, 'sweep.parameters.thruster_delay'),
    ({'samples': -3}, 'sweep.samples'),
    ({'duration': 15.0}, 'sweep.duration'),
    ({'cases': ['no_such_case.yaml']}, 'sweep.cases[0].scenario'),
])
def test_malformed_spec_fails_before_any_run(tmp_path, capsys, over, key):
    out = tmp_path / 'out'
    assert sweep.main([str(_spec(tmp_path, **over)), '--out', str(out)]) == 2
    assert key in capsys.readouterr().err
    assert not out.exists()                          # nothing ran, nothing was written


@pytest.mark.slow
def test_local_cluster_and_scheduler_give_the_same_rows(tmp_path, scheduler):
    f = _spec(tmp_path, samples=1, duration=25.0)
    a, b = tmp_path / 'local', tmp_path / 'remote'
    assert sweep.main([str(f), '--workers', '2', '--out', str(a), '--no-progress']) == 0
    assert sweep.main([str(f), '--scheduler', scheduler, '--out', str(b),
                       '--no-progress']) == 0
    ra, rb = _rows(a), _rows(b)
    assert len(ra) == 2 and all(r['status'] == 'ok' for r in ra)
    assert _stable(ra) == _stable(rb)
    md = (a / 'sweep.md').read_text()
    assert '## c_shape / gsta_hosmo (hosmo)' in md and 'p99' in md
    assert (a / 'plots' / 'params.png').stat().st_size > 0
    # a sample reruns alone (simulate.sh --scenario DIR/samples/<id>.yaml): the same numbers
    assert sorted(p.stem for p in (a / 'samples').glob('*.yaml')) == sorted(_stable(ra))
    r = ra[-1]
    assert simulate.main(['--scenario', str(a / r['scenario_file']), '--no-record',
                          '--out', str(tmp_path / 'rerun')]) == 0
    alone = json.loads((tmp_path / 'rerun' / 'summary.json').read_text())
    assert alone['position_error_m'] == r['metrics']['position_error_m']
    assert alone['thrust']['peak_N'] == r['metrics']['thrust']['peak_N']
    # the same DIR with another sample count is refused
    assert sweep.main([str(f), '--samples', '3', '--out', str(a), '--no-progress']) == 2


@pytest.mark.slow
def test_interrupted_sweep_resumes_every_sample_once(tmp_path, scheduler):
    f = _spec(tmp_path, cases=['c_shape_gsta.yaml'], samples=3, duration=25.0)
    out = tmp_path / 'out'
    env = dict(os.environ)
    p = subprocess.Popen([sys.executable, '-m', 'aiauv_control.tools.sweep.engine', str(f),
                          '--scheduler', scheduler, '--out', str(out), '--no-progress'],
                         env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    res = out / 'results.jsonl'
    t0 = time.monotonic()
    while time.monotonic() - t0 < 60 and not (res.exists() and res.read_text().count('\n')):
        time.sleep(0.1)
    os.kill(p.pid, signal.SIGKILL)               # the sweep process dies mid-sweep
    p.wait()
    first = res.read_text().splitlines()
    assert 1 <= len(first) < 3
    with res.open('a') as fh:
        fh.write('{"id": "c_shape_gsta-00')       # a half-written last line
    assert sweep.main([str(f), '--scheduler', scheduler, '--out', str(out),
                       '--no-progress']) == 0
    rows = _rows(out)
    ids = [r['id'] for r in rows]
    assert sorted(ids) == sorted(t['id'] for t in tasks(load_spec(f)))   # each exactly once
    assert res.read_text().splitlines()[:len(first)] == first            # kept, not rerun


@pytest.mark.slow
def test_killed_worker_sample_is_retried(tmp_path, scheduler):
    from dask.distributed import Client  # lazy: Dask only for a sweep
    f = _spec(tmp_path, cases=['c_shape_gsta.yaml'], samples=2, duration=40.0)
    out = tmp_path / 'out'
    result = {}
    th = threading.Thread(target=lambda: result.update(rc=sweep.main(
        [str(f), '--scheduler', scheduler, '--out', str(out), '--no-progress'])))
    th.start()
    killed = None
    with Client(scheduler, timeout=30) as c:
        t0 = time.monotonic()
        while killed is None and time.monotonic() - t0 < 60:
            busy = {w: ks for w, ks in c.processing().items() if ks}
            if busy:
                w, keys = next(iter(busy.items()))
                # into the sample's run: killed once the worker executes it (a task assigned
                # to a worker has not necessarily started; a fixed 0.5 s could also miss a
                # sample of about a second, which then finished on the worker killed after it)
                running, pid = c.run(lambda dask_worker: (dask_worker.state.executing_count,
                                                          os.getpid()), workers=[w])[w]
                if running:
                    os.kill(pid, signal.SIGKILL)
                    killed = (pid, keys[0])
            time.sleep(0.05)
    th.join(timeout=120)
    assert killed is not None and result.get('rc') == 0
    rows = {r['id']: r for r in _rows(out)}
    assert len(rows) == 2 and all(r['status'] == 'ok' for r in rows.values())
    victim = next(i for i in rows if str(killed[1]).endswith(i))
    assert rows[victim]['pid'] != killed[0]            # finished by another worker process


@pytest.mark.slow
def test_diverging_sample_is_a_failed_row(tmp_path, scheduler):
    """A 3 m/s current sweeps the vehicle away (50 N thrusters): that sample fails as
    diverged with its scenario; the still-water sample is unaffected; the sweep finishes."""
    f = _spec(tmp_path, cases=['c_shape_gsta.yaml'], samples=1, duration=25.0,
              parameters={'current_speed': {'grid': [0.0, 3.0]}})
    out = tmp_path / 'out'
    assert sweep.main([str(f), '--scheduler', scheduler, '--out', str(out), '--no-progress',
                       '--record-worst', '1']) == 0
    rows = {r['params']['current_speed']: r for r in _rows(out)}
    assert rows[0.0]['status'] == 'ok' and rows[0.0]['metrics']['base_error_max_m'] < 0.1
    bad = rows[3.0]
    assert bad['status'] == 'failed' and bad['diverged'] and 'diverged' in bad['error']
    assert bad['scenario']['scenario']['name'] == bad['id']       # its scenario, with it
    assert 'failed 1 (50.0 %)' in (out / 'sweep.md').read_text()
    # the worst sample is rerun with a recording, the other is not
    assert [p.name for p in (out / 'recordings').iterdir()] == [bad['id']]
    assert (out / 'recordings' / bad['id'] / 'run.mcap').stat().st_size > 0


def test_spec_error_names_key_in_api(tmp_path):
    with pytest.raises(SpecError, match=r'sweep\.parameters\.current_speed'):
        load_spec(_spec(tmp_path, parameters={'current_speed': {'normal': [0.0, 0.1]}}))


def test_guard_refuses_another_spec_unless_restart(tmp_path):
    """DIR/spec.json pins the spec: another sample count is refused naming it; --restart
    clears the old rows and samples."""
    out = tmp_path / 'out'
    a = load_spec(_spec(tmp_path, samples=2))
    sweep.prepare_dir(out, a, restart=False)
    (out / 'results.jsonl').write_text('{"id": "c_shape_gsta-0000"}\n')
    (out / 'samples').mkdir()
    sweep.prepare_dir(out, a, restart=False)                  # the same spec: resume
    assert (out / 'results.jsonl').exists()
    b = load_spec(_spec(tmp_path, samples=3))
    with pytest.raises(SpecError, match='samples'):
        sweep.prepare_dir(out, b, restart=False)
    sweep.prepare_dir(out, b, restart=True)
    assert not (out / 'results.jsonl').exists() and not (out / 'samples').exists()
    assert json.loads((out / 'spec.json').read_text())['spec']['samples'] == 3


class _Cluster:
    """A client whose futures come back done (``ok`` rows, no run) or cancelled, as Dask
    cancels every future of a client that lost its scheduler."""

    def __init__(self, cancel):
        self.cancel, self.submitted = cancel, []

    def submit(self, fn, task, **kw):
        from distributed.client import FutureCancelledError  # lazy: Dask only for a sweep
        self.submitted.append(task['id'])
        row = {k: task[k] for k in ('id', 'case', 'index', 'shape', 'law', 'estimator',
                                    'params')}
        row.update(status='ok', error=None, diverged=False, metrics={'base_error_max_m': 0.01})
        exc = FutureCancelledError(kw['key'], 'scheduler-connection-lost') \
            if task['id'] in self.cancel else None
        return type('Done', (), {'result': lambda self: (_ for _ in ()).throw(exc) if exc
                                 else row})()

    def close(self):
        pass


def test_a_sample_the_cluster_cancelled_is_no_result_and_the_resume_runs_it(
        tmp_path, monkeypatch):
    """A lost scheduler cancels the futures: no `failed` row for them (a resume would skip
    it), exit 1, and the same command then runs exactly those."""
    import dask.distributed  # lazy: Dask only for a sweep
    f = _spec(tmp_path, cases=['c_shape_gsta.yaml'], samples=3)
    ids = [t['id'] for t in tasks(load_spec(f))]
    first = _Cluster(cancel=set(ids[1:]))
    monkeypatch.setattr(dask.distributed, 'as_completed', lambda futs: list(futs))
    monkeypatch.setattr(sweep, 'dask_client', lambda ns: (first, None))
    out = tmp_path / 'out'
    assert sweep.main([str(f), '--out', str(out), '--no-progress']) == 1
    assert [r['id'] for r in _rows(out)] == ids[:1]
    again = _Cluster(cancel=set())
    monkeypatch.setattr(sweep, 'dask_client', lambda ns: (again, None))
    sweep.main([str(f), '--out', str(out), '--no-progress'])
    assert again.submitted == ids[1:]
    assert sorted(r['id'] for r in _rows(out)) == sorted(ids)


def test_an_unreadable_guard_is_refused_naming_it(tmp_path, capsys):
    out = tmp_path / 'out'
    out.mkdir()
    (out / 'spec.json').write_text('{"sha256": "ab')          # a half-written guard
    assert sweep.main([str(_spec(tmp_path)), '--out', str(out)]) == 2
    assert 'spec.json: unreadable' in capsys.readouterr().err


def test_parameters_reordered_are_another_sweep(tmp_path):
    """The draws follow the order of the parameters (the hypercube's columns): the same spec
    reordered gives the same ids other plants, so a DIR of the first refuses it."""
    a = load_spec(_spec(tmp_path, samples=4))
    f = tmp_path / 'b.yaml'
    data = yaml.safe_load(_spec(tmp_path, samples=4).read_text())
    data['sweep']['parameters'] = dict(reversed(list(data['sweep']['parameters'].items())))
    f.write_text(yaml.safe_dump(data, sort_keys=False))
    b = load_spec(f)
    assert a.digest() == b.digest()                   # the hash alone does not see it
    assert [d['drag_scale'] for d in draws(a)] != [d['drag_scale'] for d in draws(b)]
    out = tmp_path / 'out'
    sweep.prepare_dir(out, a, restart=False)
    with pytest.raises(SpecError, match='order of parameters'):
        sweep.prepare_dir(out, b, restart=False)
