"""``run_pipeline.sh --vehicle`` with the mock driver, as in a lab (ROS_DOMAIN_ID 49).

A fake QTM (``aiauv_sim.cameras.qtm_server``) streams a vehicle floating 10 cm from the
reference. The test is the operator: it sees zero thrust while the supervisor is disarmed, arms
it and sees the law push the base back (thrust against the offset), stops it through the stop
topic and sees zero thrust again, then ends the run with Ctrl-C. No plant, no mocap model, no
``/clock``. The recording holds the supervisor's transitions.
"""
from __future__ import annotations

import os
import signal
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from std_msgs.msg import Bool
from std_srvs.srv import SetBool

from aiauv_control.scenario import case
from aiauv_control.tools.run.hil import free_port
from aiauv_control.tools.run.vehicle import write_mocap_params
from aiauv_description.recording import iter_messages
from aiauv_description.ros import message_objects as m
from aiauv_description.ros.node import contract_qos
from aiauv_description.ros.testing import PeerNode
from aiauv_description.rotations import quat_to_rot
from aiauv_description.vehicle import load_vehicle
from aiauv_sim.cameras.qtm_server import QtmServer

pytestmark = pytest.mark.ros

ROOT = Path(__file__).resolve().parents[1]
DOMAIN = 49


def _stream(server: QtmServer, position_m, quat, stop: threading.Event) -> None:
    """100 Hz frames of a still body (QTM units: mm), on a camera clock of its own."""
    R, k, t0 = quat_to_rot(np.asarray(quat)), 0, time.monotonic()
    while not stop.is_set():
        k += 1
        server.push(k, int((time.monotonic() - t0 + 50.0) * 1e6),
                    {'aiauv': (np.asarray(position_m) * 1000.0, R)})
        time.sleep(0.01)


def _efforts(msgs, names):
    return [m.joint_state_to_arrays(x, names)['effort'] for x in msgs]


def test_vehicle_mode_arms_pushes_back_and_stops(tmp_path):
    sc = case('c_shape', 'gsta')
    r0 = sc.trajectory().sample(0.0)
    offset = np.array([0.10, 0.0, 0.0])             # 10 cm ahead of the reference in x
    server = QtmServer('127.0.0.1', free_port(), ['aiauv']).start()
    stop = threading.Event()
    feeder = threading.Thread(target=_stream, args=(server, r0.position + offset,
                                                    r0.quat_xyzw, stop), daemon=True)
    feeder.start()
    params = write_mocap_params(tmp_path / 'qtm.yaml', 'qualisys_bridge',
                                {'port': server.port, 'body': 'aiauv'})
    out = tmp_path / 'run'
    env = dict(os.environ, ROS_DOMAIN_ID=str(DOMAIN), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    proc = subprocess.Popen(
        ['bash', str(ROOT / 'scripts/run_pipeline.sh'), '--vehicle', '--mocap', 'qualisys',
         '--mocap-params', str(params), '--driver', 'mock', '--duration', '120',
         '--out', str(out)], cwd=ROOT, env=env, stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT, text=True, start_new_session=True)
    h = PeerNode(DOMAIN, qos=contract_qos('realtime'))
    names = load_vehicle().thruster_names
    try:
        cmd = h.subscribe('thruster_command')
        arm = h.node.create_client(SetBool, '/aiauv/safety/arm')
        stop_pub = h.node.create_publisher(Bool, '/aiauv/safety/stop', 10)
        # disarmed: commands flow (the supervisor's watchdog and the chain), all zero
        assert h.spin_until(lambda: len(cmd) >= 50, 60.0), _tail(proc)
        assert max(np.abs(f).max() for f in _efforts(cmd, names)) == 0.0
        assert arm.wait_for_service(timeout_sec=10.0)
        fut = arm.call_async(SetBool.Request(data=True))
        assert h.spin_until(lambda: fut.done(), 10.0) and fut.result().success, _tail(proc)
        n = len(cmd)
        # armed: the law pushes the base back towards the reference (world -x; the vehicle's
        # body x is world x at the start pose's yaw), with thrust that grows from zero
        assert h.spin_until(lambda: len(cmd) > n + 100, 20.0), _tail(proc)
        f = _efforts(cmd[n:], names)
        assert max(np.abs(x).max() for x in f) > 0.1
        assert max(np.abs(x).max() for x in f[:3]) < 5.0      # bumpless: no lunge on arming
        stop_pub.publish(Bool(data=True))
        assert h.spin_until(lambda: np.abs(_efforts(cmd[-1:], names)[0]).max() == 0.0, 5.0)
        k = len(cmd)
        h.spin_for(0.5)
        assert all(np.abs(x).max() == 0.0 for x in _efforts(cmd[k:], names))   # latched
    finally:
        h.close()
        os.killpg(proc.pid, signal.SIGINT)
        text, _ = proc.communicate(timeout=60)
        stop.set()
        server.stop()
    assert proc.returncode == 0, text
    states = [x for x in iter_messages(out / 'run.mcap', ['/aiauv/safety/state'])]
    assert states, 'the supervisor\'s state is recorded'
    assert not any(x.topic == '/aiauv/ground_truth/odom'
                   for x in iter_messages(out / 'run.mcap', ['/aiauv/ground_truth/odom']))


def _tail(proc) -> str:
    return f'pipeline still running: {proc.poll() is None}'
