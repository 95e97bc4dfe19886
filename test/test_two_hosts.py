"""``scripts/two_hosts.sh``, short: the real-time pipeline split across two network namespaces
joined by a veth pair, UDP only, with multicast discovery and a link cut, and with static
peers (no multicast route at all).

Real nodes, real messages across the link: the vehicle's recorder holds the poses the lab's
mocap published and the thrust commands computed from them; the lab's recorder holds the
vehicle's states. The cut: thrust zero within the supervisor's pose timeout, the lab side's
gap as long as the cut, nothing lost on the vehicle, the base back within tolerance. After each
run nothing is left: no process in either namespace, no process of the run on this machine.
Where namespaces cannot be made this fails (the script's own clear error), it does not skip.
"""
from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest

from aiauv_description.recording import read_topics

pytestmark = pytest.mark.ros

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / 'scripts/two_hosts.sh'


def _run(out: Path, *args: str) -> dict:
    p = subprocess.run(['bash', str(SCRIPT), '--out', str(out), *args], cwd=ROOT,
                       capture_output=True, text=True, timeout=150)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    fig = json.loads((out / 'two_hosts.json').read_text())
    _nothing_left(out, fig)
    return fig


def _nothing_left(out: Path, fig: dict) -> None:
    """No process in the run's namespaces, none naming its output, no link left inside."""
    assert fig['leftover'] == {'processes': [], 'links': []}
    ids = set(fig['namespaces'].values())
    assert len(ids) == 2 and '' not in ids
    for p in Path('/proc').iterdir():
        if not p.name.isdigit():
            continue
        try:
            net = os.readlink(p / 'ns' / 'net')
            cmd = (p / 'cmdline').read_bytes()
        except OSError:
            continue            # gone meanwhile, or not ours to read
        assert net not in ids, f'process {p.name} still in a namespace of the run'
        assert str(out).encode() not in cmd, f'process {p.name} of the run still alive'


def _crossed(out: Path, fig: dict) -> None:
    """Poses made in the lab reached the vehicle; the vehicle's states reached the lab."""
    hosts = __import__('yaml').safe_load((out / 'hosts.yaml').read_text())
    assert hosts['mocap'] == 'lab' and hosts['plant'] == 'vehicle'
    rec = fig['recorded_vehicle']
    assert rec['/aiauv/mocap/pose'] > 200 and rec['/aiauv/thrusters/command'] > 200
    lab = read_topics(out / 'lab.mcap', ['/aiauv/ground_truth/odom'], raw=True)
    assert len(lab['/aiauv/ground_truth/odom']) > 200
    assert fig['latency_ms']['total']['n'] > 100
    assert 0 < fig['latency_ms']['total']['p50_ms'] < 100
    assert fig['shm_segments'] == []          # UDP only: no shared-memory segment was made
    r = fig['vehicle_recorder']
    assert r['received'] == r['written']                  # it wrote all it received
    # the vehicle's own publishers: every message the plant counted is in the recording
    assert r['lost_vs_published']['/aiauv/ground_truth/odom'] == 0


def test_multicast_with_a_link_cut(tmp_path):
    out = tmp_path / 'multicast'
    fig = _run(out, '--duration', '11', '--cut', '3:3', '--discovery', 'multicast')
    _crossed(out, fig)
    c = fig['cut']
    assert c['zero_thrust_within_pose_timeout'], c
    assert c['recovered_after_up_s'] is not None, c
    assert 2.5 <= c['lab_gap']['seconds'] < 6.0, c        # the lab heard nothing meanwhile
    # across the link only the backlog burst as it returns may lose a few of the lab's
    # poses (keep-last histories; docs/lab_guide.md, "Two computers")
    lost = fig['vehicle_recorder']['lost_vs_published']['/aiauv/mocap/pose']
    assert lost <= 0.02 * fig['recorded_vehicle']['/aiauv/mocap/pose']


def test_static_peers(tmp_path):
    out = tmp_path / 'static'
    fig = _run(out, '--duration', '6', '--discovery', 'static')
    _crossed(out, fig)
    # no cut: every message the plant, the mocap and the trajectory counted is on the vehicle
    # (the recorder's sequence_gaps are left out: a sporadic 1 or 2 shows in runs without a
    # cut and in one namespace as well, while the counts per topic say nothing is missing)
    r = fig['vehicle_recorder']
    assert r['lost_events'] == 0 and set(r['lost_vs_published'].values()) == {0}


def test_fails_clearly_without_namespaces(tmp_path):
    """An unshare that is refused (as where user namespaces are disabled): exit 1 and a
    message that says what is missing, before any node starts."""
    fake = tmp_path / 'unshare'
    fake.write_text('#!/bin/sh\necho "unshare: unshare failed: Operation not permitted" >&2\n'
                    'exit 1\n')
    fake.chmod(0o755)
    env = dict(os.environ, PATH=f"{tmp_path}:{os.environ['PATH']}")
    p = subprocess.run(['bash', str(SCRIPT), '--duration', '6', '--out', str(tmp_path / 'x')],
                       cwd=ROOT, capture_output=True, text=True, env=env, timeout=120)
    assert p.returncode == 1, p.stdout + p.stderr
    assert 'cannot make a user and network namespace' in p.stderr, p.stderr
    assert not (tmp_path / 'x' / 'logs').exists()            # no node was started
