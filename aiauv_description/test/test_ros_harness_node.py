"""The shared node-test harness itself: what a node subprocess sees, exit codes and signals,
separate output streams, and the /diagnostics counter parsing. No ROS traffic (the children
are plain Python), so no ROS domain is used."""
import json
import os
import signal
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from aiauv_description.ros import message_objects as M
from aiauv_description.ros.diagnostics import READY_ENV
from aiauv_description.ros.testing import (
    NS,
    PACKAGES,
    PYTHON,
    ROOT,
    NodeProcess,
    diagnostics_counters,
    node_env,
    ready_env,
    recorded,
)

pytestmark = pytest.mark.ros

CHILD_ENV = """
import json, os, sys
import aiauv_allocation, aiauv_control, aiauv_description, aiauv_observers, aiauv_sim
print(json.dumps({'argv': sys.argv[1:], 'domain': os.environ['ROS_DOMAIN_ID'],
                  'range': os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'],
                  'pythonpath': os.environ['PYTHONPATH'].split(os.pathsep)}))
print('to stderr', file=sys.stderr)
sys.exit(3)
"""

# prints 'ready' once its SIGINT handler is in place; exits 0 on SIGINT, or ignores it
CHILD_SIGNAL = """
import signal, sys, time
if sys.argv[1] == 'ignore':
    signal.signal(signal.SIGINT, signal.SIG_IGN)
else:
    signal.signal(signal.SIGINT, lambda *a: sys.exit(0))
print('ready', flush=True)
time.sleep(30)
"""


def _ready(proc, timeout=10.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and 'ready' not in proc.stdout():
        time.sleep(0.02)
    return 'ready' in proc.stdout()


def test_node_env_and_command_line_as_the_nodes_get_them(tmp_path):
    f = tmp_path / 'p.yaml'
    proc = NodeProcess([PYTHON, '-c', CHILD_ENV], 63, ['-p', 'a:=1'], params_file=f)
    try:
        assert proc.wait(30.0) == 3 and proc.returncode == 3, proc.output()
        seen = json.loads(proc.stdout().splitlines()[0])
    finally:
        proc.stop()
    # namespace remap first, then the parameter file, then the caller's ROS arguments
    assert seen['argv'] == ['--ros-args', '-r', f'__ns:={NS}', '--params-file', str(f),
                            '-p', 'a:=1']
    assert seen['domain'] == '63' and seen['range'] == 'LOCALHOST'
    assert seen['pythonpath'][:len(PACKAGES)] == [str(ROOT / p) for p in PACKAGES]
    # stderr is kept apart from stdout (the control tests look for errors in stderr only)
    assert 'to stderr' in proc.stderr() and 'to stderr' not in proc.stdout()
    assert proc.streams() == (proc.stdout(), proc.stderr())
    before = dict(os.environ)
    env = node_env(7, {'AIAUV_READY': '{}'})
    assert env['ROS_DOMAIN_ID'] == '7' and env['AIAUV_READY'] == '{}'
    assert env['PYTHONUNBUFFERED'] == '1' and 'RMW_IMPLEMENTATION' in env
    assert dict(os.environ) == before            # the test process's environment is untouched


def test_no_namespace_remap_when_asked():
    proc = NodeProcess([PYTHON, '-c', 'import sys; print(sys.argv[1:])'], 63, ['-p', 'b:=2'],
                       namespace=None)
    assert proc.wait(30.0) == 0, proc.output()
    assert proc.stdout().strip() == "['--ros-args', '-p', 'b:=2']"


def test_sigint_exit_code_and_kill_of_a_node_that_ignores_it():
    clean = NodeProcess([PYTHON, '-c', CHILD_SIGNAL, 'exit'], 63)
    deaf = NodeProcess([PYTHON, '-c', CHILD_SIGNAL, 'ignore'], 63)
    try:
        assert _ready(clean) and _ready(deaf), clean.output() + deaf.output()
        assert clean.alive() and clean.sigint() == 0 and not clean.alive()
        with pytest.raises(AssertionError, match='did not exit on signal'):
            deaf.send_signal(signal.SIGINT, timeout=0.5)
        assert deaf.returncode == -signal.SIGKILL        # killed after the timeout
        assert deaf.stop() == -signal.SIGKILL            # idempotent on an ended process
    finally:
        clean.stop()
        deaf.stop()
    deaf2 = NodeProcess([PYTHON, '-c', CHILD_SIGNAL, 'ignore'], 63)
    assert _ready(deaf2), deaf2.output()
    t0 = time.monotonic()
    assert deaf2.stop(timeout=0.5) == -signal.SIGKILL and time.monotonic() - t0 < 5.0


def _status(name, **values):
    return DiagnosticStatus(name=name, values=[KeyValue(key=k, value=str(v))
                                               for k, v in values.items()])


def test_diagnostics_counters_are_the_last_integer_status_of_the_node():
    msgs = [DiagnosticArray(status=[_status('/aiauv/ekf', rejected=0, published=10)]),
            DiagnosticArray(status=[_status('/aiauv/hosmo', rejected=5),
                                    _status('/aiauv/ekf', rejected=1, published=20)]),
            # a start-up ready report of the same node is not a counter status
            DiagnosticArray(status=[_status('/aiauv/ekf', ready='true', unmatched='')])]
    assert diagnostics_counters(msgs, '/aiauv/ekf') == {'rejected': 1, 'published': 20}
    assert diagnostics_counters(msgs, '/aiauv/hosmo') == {'rejected': 5}
    assert diagnostics_counters(msgs, 'ekf') is None          # fully qualified names only
    assert diagnostics_counters([], '/aiauv/ekf') is None


def test_ready_env_is_the_launchers_handshake_for_one_node():
    """Contract keys, (topic, type) pairs and names, made absolute in the contract namespace;
    one peer on each (the test), in the JSON the nodes read (ros.diagnostics.ready_spec)."""
    env = ready_env(['estimate', M.CLOCK_TOPIC], ['mocap', 'setpoint', '/diagnostics'])
    assert list(env) == [READY_ENV]
    assert json.loads(env[READY_ENV]) == {
        'subscribers': {'/aiauv/estimate/odom': 1, '/clock': 1},
        'publishers': {'/aiauv/mocap/pose': 1, '/aiauv/setpoint': 1, '/diagnostics': 1}}
    assert json.loads(ready_env()[READY_ENV]) == {'subscribers': {}, 'publishers': {}}


def test_recorded_counts_a_topic_in_a_file_being_written_and_none_before_it(tmp_path):
    from nav_msgs.msg import Odometry
    from rosgraph_msgs.msg import Clock

    from aiauv_description.recording import McapRecorder
    path = tmp_path / 'run.mcap'
    assert recorded(path, '/clock') == 0                           # no file yet
    r = McapRecorder(path, flush_period_s=3600.0)                 # chunks closed by hand
    try:
        for k in range(5):
            r.write_msg('/clock', Clock(), k)
            r.write_msg('/aiauv/ground_truth/odom', Odometry(), k)
        assert r.flush(force=True)                                 # a complete chunk
        r.write_msg('/clock', Clock(), 5)                          # in the open chunk
        assert recorded(path, '/clock') == 5 and recorded(path, '/aiauv/ground_truth/odom') == 5
    finally:
        r.close()
    assert recorded(path, '/clock') == 6                           # closed: all of it
