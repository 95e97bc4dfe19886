"""Every script's ``--help`` exits 0 and says what that script does (not what another does):
its own name and the words of its job."""
from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: script -> phrases its --help must contain (case and line breaks ignored), and must not.
JOB = {
    'bench_all.sh': (['every speed figure', 'calibration'], []),
    'bench_closed_loop.sh': (['one-process closed loop'], []),
    'bench_pipeline.sh': (['ros pipeline speed'], []),
    'bench_plant.sh': (['plant benchmark', 'one process'], []),
    'bench_view.sh': (['--view'], []),
    'bootstrap.sh': (['sourced by every script', 'requirements.lock'], []),
    'compare.sh': (['every law on one vehicle under one protocol', '--quick'], []),
    'faults.sh': (['fault matrix'], []),
    'hil.sh': (['hardware in the loop', 'real time'], []),
    'recover.sh': (['killed or truncated mcap recording'], []),
    'replay.sh': (['republish an mcap recording'], []),
    'report.sh': (['metrics and plots of a recording'], []),
    'roundoff.sh': (['round-off'], []),
    'run_node.sh': (['one node', 'ros2 run'], []),
    'run_pipeline.sh': (['separate ros 2 processes', 'mcap'], ['one process without ros']),
    'simulate.sh': (['one process without ros'], ['separate ros 2 processes']),
    'study_law_b.sh': (['law b'], []),
    'study_quaternion_hosmo.sh': (['gsta_hosmo_quaternion', 'against law b'], []),
    'suite.sh': (["six cases", "sec. v-d judged"], []),
    'sweep.sh': (['monte carlo'], []),
    'tune.sh': (['fair tuning of the baseline laws', 'sweep engine'], []),
    'test.sh': (['lint', 'tests', '--fast'], ['python -m pytest [options]']),
    'two_hosts.sh': (['two computers over dds', '--cut'], []),
    'update_lock.sh': (['requirements.lock', 'pinned'], []),
    'view.sh': (['live foxglove view'], []),
}


def test_every_script_is_listed():
    assert sorted(p.name for p in (ROOT / 'scripts').glob('*.sh')) == sorted(JOB)


@pytest.mark.parametrize('script', sorted(JOB))
def test_help_says_what_the_script_does(script):
    before = (ROOT / 'requirements.lock').read_bytes()
    r = subprocess.run(['bash', str(ROOT / 'scripts' / script), '--help'], cwd=ROOT,
                       env=dict(os.environ), capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    text = ' '.join(r.stdout.lower().split())
    must, must_not = JOB[script]
    for phrase in must:
        assert phrase in text, (script, phrase, r.stdout[:1500])
    for phrase in must_not:
        assert phrase not in text, (script, phrase)
    assert (ROOT / 'requirements.lock').read_bytes() == before     # --help changes nothing
