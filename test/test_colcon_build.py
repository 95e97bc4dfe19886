"""The workspace builds with colcon (from the venv) and every declared executable is installed
to ``install/<pkg>/lib/<pkg>/`` and runs from the install space: starts, spins, answers a
message, exits 0 on SIGINT.

The build goes to a pytest tmp dir; the executables run with PYTHONPATH and AMENT_PREFIX_PATH
from ``install/setup.sh`` only (the source tree is removed from PYTHONPATH), so what is tested
is the install space. All nodes start at once, each in a namespace of its own (``/t_<exe>``),
so their contract topics do not mix; three ROS domains (37-39) keep the global ``/clock``
of the plant, the trajectory's test clock and the replayer's recorded clock apart. The
motion-capture bridges are fed by the fake camera servers of ``aiauv_sim.cameras`` (in this
process, streaming a body at 50 Hz) instead of topics.
"""
from __future__ import annotations

import ast
import os
import signal
import subprocess
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
from mcap.reader import make_reader
from mcap_ros2.writer import Writer
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from aiauv_description.ros import message_objects as M
from aiauv_description.vehicle import load_vehicle
from aiauv_sim.cameras.natnet_server import NatNetServer
from aiauv_sim.cameras.qtm_server import QtmServer

pytestmark = pytest.mark.ros

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ('aiauv_description', 'aiauv_sim', 'aiauv_control', 'aiauv_observers',
            'aiauv_allocation')
COLCON = Path(os.environ.get('AIAUV_VENV') or ROOT / '.venv') / 'bin' / 'colcon'
ANSWER_TIMEOUT = 120.0  # [s] wall, for all 15 executables to start and answer (2 loaded cores)
MIN_SPIN = 2.0          # [s] wall a node must stay alive after it started


def entry_points():
    """``[(pkg, executable, module)]`` from the console_scripts of every package's setup.py."""
    out = []
    for pkg in PACKAGES:
        tree = ast.parse((ROOT / pkg / 'setup.py').read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Dict):
                for k, v in zip(node.keys, node.values):
                    if isinstance(k, ast.Constant) and k.value == 'console_scripts':
                        for elt in v.elts:
                            name, target = (s.strip() for s in elt.value.split('=', 1))
                            out.append((pkg, name, target.split(':')[0]))
    return out


ENTRY_POINTS = entry_points()


# --- what each executable is sent and must answer ------------------------------------------
def _inputs():
    spec = load_vehicle()
    zj = np.zeros(spec.n_joints)
    z6 = np.zeros(6)
    p0, q0 = [0.0, 0.0, -1.0], [0.0, 0.0, 0.0, 1.0]
    return {
        'ground_truth': lambda: M.odometry(0.0, p0, q0, z6[:3], z6[3:]),
        'mocap': lambda: M.pose_stamped(0.0, p0, q0),
        'joint_states': lambda: M.joint_state(0.0, spec.joint_names, zj, zj, zj),
        'wrench': lambda: M.wrench_stamped(0.0, z6),
        'estimate': lambda: M.odometry(0.0, p0, q0, z6[:3], z6[3:]),
        'reference': lambda: M.base_reference(0.0, p0, q0, z6, z6),
        'joint_reference': lambda: M.joint_trajectory(0.0, spec.joint_names, [(zj, zj, zj)]),
        'thruster_state': lambda: M.joint_state(0.0, spec.thruster_names,   # healthy (1), 0 N
                                                position=np.ones(spec.n_thrusters),
                                                effort=np.zeros(spec.n_thrusters)),
        'clock': lambda: M.clock(0.0),
        'thruster_demand': lambda: M.joint_state(0.0, spec.thruster_names,
                                                 effort=np.zeros(spec.n_thrusters)),
    }


# executable -> (domain, extra ROS args, inputs sent once matched, topic key expected back)
PLAN = {
    'plant': (38, ['-p', 'mode:=realtime', '-p', 'compiled:=false'], [], 'ground_truth'),
    'mocap': (38, [], ['ground_truth'], 'mocap'),
    'ground_truth_relay': (38, [], ['ground_truth'], 'estimate'),
    'ekf': (38, [], ['mocap', 'joint_states'], 'estimate'),
    'hosmo': (38, [], ['mocap', 'joint_states'], 'hosmo'),
    'hosmo_quaternion': (38, [], ['mocap', 'joint_states'], 'hosmo_quaternion'),
    'gsta_controller': (38, [], ['estimate', 'reference', 'joint_reference', 'joint_states'],
                        'wrench'),
    'allocator': (38, [], ['wrench', 'joint_states', 'thruster_state'], 'thruster_demand'),
    # beside the replayer (its /clock is no input here): the allocator's demand and the
    # trajectory's joint reference would be second publishers of its lockstep inputs
    'safety_supervisor': (37, [], ['joint_states', 'mocap', 'joint_reference',
                                   'thruster_demand'], 'thruster_command'),
    'trajectory': (39, [], ['estimate', 'joint_states', 'clock'], 'reference'),
    'recorder': (38, [], ['joint_states'], None),   # answer: the topic is in its file
    'replayer': (37, [], [], 'clock'),              # answer: the recording's /clock
    'visualizer': (38, [], ['ground_truth', 'joint_states', 'thruster_state', 'reference',
                            'joint_reference'], 'vehicle_markers'),
    'qualisys_bridge': (38, [], [], 'mocap'),       # input: the fake QTM (SERVED)
    'optitrack_bridge': (38, [], [], 'mocap'),      # input: the fake Motive (SERVED)
    'mock_driver': (38, [], [], 'joint_states'),    # its own timer
}
#: The bridges' fake camera servers: executable -> (server class, its port parameter).
SERVED = {'qualisys_bridge': (QtmServer, 'port'), 'optitrack_bridge': (NatNetServer,
                                                                     'command_port')}
CLI = {'urdf_generator'}
#: Nodes with a lockstep watchdog (``lockstep_timeout``): given one tick, they would end the run
#: after 30 s, which a loaded machine reaches before every node of the test has answered.
WATCHDOG = {'mocap', 'ground_truth_relay', 'ekf', 'hosmo', 'hosmo_quaternion', 'gsta_controller',
            'allocator', 'safety_supervisor', 'trajectory'}


def _write_clock_recording(path: Path, seconds: float = 120.0, rate: float = 10.0) -> None:
    """An MCAP with /clock only (rosbag2 layout), for the replayer."""
    msgdef = ('builtin_interfaces/Time clock\n' + '=' * 80 +
              '\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n')
    with open(path, 'wb') as fh:
        w = Writer(fh)
        schema = w.register_msgdef('rosgraph_msgs/msg/Clock', msgdef)
        for k in range(int(seconds * rate)):
            ns = int(round(k / rate * 1e9))
            w.write_message('/clock', schema, {'clock': {'sec': ns // 10**9,
                                                          'nanosec': ns % 10**9}},
                            log_time=ns, publish_time=ns)
        w.finish()


def _install_env(domain: int):
    env = {k: v for k, v in os.environ.items()
           if k not in ('PYTHONPATH', 'AMENT_PREFIX_PATH', 'COLCON_PREFIX_PATH')}
    env.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               PYTHONUNBUFFERED='1')
    env.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
    env.setdefault('AIAUV_CACHE', str(ROOT / '.cache'))
    return env


class Started:
    def __init__(self, install: Path, pkg: str, exe: str, args, domain: int):
        self.exe, self.domain = exe, domain
        self.out = tempfile.TemporaryFile()
        script = f'source "{install}/setup.sh" && exec "{install}/{pkg}/lib/{pkg}/{exe}" "$@"'
        self.proc = subprocess.Popen(['bash', '-c', script, exe, *args], env=_install_env(domain),
                                     stdout=self.out, stderr=subprocess.STDOUT, cwd=str(install))
        self.t0 = time.monotonic()
        self.sent = 0.0
        self.answered = False
        self.alive_after_spin = None
        self.rc = None

    def output(self) -> str:
        self.out.seek(0)
        return self.out.read().decode(errors='replace')[-4000:]


@pytest.fixture(scope='module')
def install(tmp_path_factory):
    base = tmp_path_factory.mktemp('colcon')
    cmd = [str(COLCON), '--log-base', str(base / 'log'), 'build',
           '--base-paths', *[str(ROOT / p) for p in PACKAGES],
           '--build-base', str(base / 'build'), '--install-base', str(base / 'install')]
    env = {k: v for k, v in os.environ.items() if k not in ('PYTHONPATH', 'AMENT_PREFIX_PATH')}
    r = subprocess.run(cmd, cwd=str(base), env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    return base / 'install'


class CameraServers:
    """The bridges' fake servers (:data:`SERVED`), each streaming the body ``aiauv`` at 50 Hz
    from a thread, on a capture clock that runs with the wall clock."""

    def __init__(self):
        self.servers = {exe: cls('127.0.0.1', 0, ['aiauv']).start()
                        for exe, (cls, _) in SERVED.items()}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._feed, daemon=True)
        self._thread.start()

    def args(self, exe: str) -> list:
        return ['-p', f'{SERVED[exe][1]}:={self.servers[exe].port}'] if exe in SERVED else []

    def _feed(self) -> None:
        k, t0 = 0, time.monotonic()
        while not self._stop.wait(0.02):
            k += 1
            t = time.monotonic() - t0
            self.servers['qualisys_bridge'].push(k, int(t * 1e6), {'aiauv': ([0, 0, -500],
                                                                              np.eye(3))})
            self.servers['optitrack_bridge'].push(k, t, {'aiauv': ([0, -0.5, 0],
                                                                   [0, 0, 0, 1])})

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        for s in self.servers.values():
            s.stop()


def _start_nodes(install: Path, work: Path, recording: Path, cameras: CameraServers) -> dict:
    """Every node executable of :data:`PLAN` from the install space, each in its namespace."""
    started = {}
    for pkg, exe, _ in ENTRY_POINTS:
        if exe in CLI or exe not in PLAN:
            continue
        domain, extra, _, _ = PLAN[exe]
        ns = f'/t_{exe}'
        pre = [str(recording)] if exe == 'replayer' else []
        if exe == 'recorder':
            extra = extra + ['-p', f'output:={work / "recorder.mcap"}', '-p', f'namespace:={ns}']
        if exe in WATCHDOG:   # fed one tick only: its lockstep watchdog must outlast the test
            extra = extra + ['-p', 'lockstep_timeout:=600.0']
        extra = extra + cameras.args(exe)
        started[exe] = Started(install, pkg, exe, pre + ['--ros-args', '-r', f'__ns:={ns}',
                                                        *extra], domain)
    return started


def _peer_nodes(started: dict) -> dict:
    """One peer node (context, node, executor) in each ROS domain of the started nodes."""
    peers = {}
    for d in sorted({s.domain for s in started.values()}):
        ctx = Context()
        rclpy.init(context=ctx, domain_id=d)
        node = Node(f"colcon_test_peer_{d}", context=ctx)
        ex = SingleThreadedExecutor(context=ctx)
        ex.add_node(node)
        peers[d] = (ctx, node, ex)
    return peers


def _topic(M, key: str, ns: str):
    """``(topic, type)`` of a contract topic key in namespace ``ns`` (``/clock`` is global)."""
    if key == 'clock':
        return M.CLOCK_TOPIC
    name, typ = M.TOPICS[key]
    return f'{ns}/{name}', typ


def _wiring(started: dict, peers: dict, inputs: dict) -> dict:
    """Per node: the peer's publishers of its inputs and its subscription to the answer."""

    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    wiring = {}
    for exe, s in started.items():
        _, node, _ = peers[s.domain]
        _, _, send, expect = PLAN[exe]
        ns = f'/t_{exe}'
        pubs = [(node.create_publisher(_topic(M, k, ns)[1], _topic(M, k, ns)[0], qos),
                 inputs[k]) for k in send]
        sub = None
        if expect is not None:
            name, typ = _topic(M, expect, ns)
            sub = node.create_subscription(
                typ, name, lambda m, s=s: setattr(s, 'answered', True), qos)
        wiring[exe] = (pubs, sub)
    return wiring


def _send(s: Started, pubs, sub, now: float) -> None:
    """A running node's inputs, once its topics matched, again every 2 s until it answers."""
    if s.proc.poll() is not None:
        return
    ready = all(p.get_subscription_count() > 0 for p, _ in pubs) and (
        sub is None or sub.get_publisher_count() > 0)
    if ready and not s.answered and now - s.sent > 2.0:  # resend until answered
        for p, build in pubs:
            p.publish(build())
        s.sent = now
        if sub is None and pubs:
            s.answered = True   # recorder: checked in its file after SIGINT


def _send_until_answered(started: dict, peers: dict, wiring: dict) -> None:
    """Send and spin until every node answered (or ended) and spun MIN_SPIN, at most
    ANSWER_TIMEOUT; then hand over the last samples."""
    deadline = time.monotonic() + ANSWER_TIMEOUT
    while time.monotonic() < deadline:
        for _, _, ex in peers.values():
            ex.spin_once(timeout_sec=0.01)
        now = time.monotonic()
        for exe, s in started.items():
            _send(s, *wiring[exe], now)
        if all(s.answered or s.proc.poll() is not None for s in started.values()) and \
                all(now - s.t0 > MIN_SPIN for s in started.values()):
            break
    for _ in range(20):  # hand over the last samples
        for _, _, ex in peers.values():
            ex.spin_once(timeout_sec=0.01)


def _interrupt(started: dict) -> None:
    """SIGINT to every node still running; its exit code (or 'hung after SIGINT')."""
    for s in started.values():
        s.alive_after_spin = s.proc.poll() is None and time.monotonic() - s.t0 > MIN_SPIN
        if s.proc.poll() is None:
            s.proc.send_signal(signal.SIGINT)  # bash exec'd the node: the signal is its own
    for s in started.values():
        try:
            s.rc = s.proc.wait(timeout=15.0)
        except subprocess.TimeoutExpired:      # where it hangs: its stacks (node.run's
            s.proc.send_signal(signal.SIGUSR1)  # faulthandler) go to its output, then kill
            time.sleep(1.0)
            s.proc.kill()
            s.rc = 'hung after SIGINT (stacks at SIGUSR1 in the output)'


def _clean_up(started: dict, peers: dict) -> None:
    for ctx, node, ex in peers.values():
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    for s in started.values():
        if s.proc.poll() is None:
            s.proc.kill()


@pytest.fixture(scope='module')
def runs(install, tmp_path_factory):
    """Start every node executable from the install space at once; send, await, SIGINT."""
    work = tmp_path_factory.mktemp('runs')
    recording = work / 'clock.mcap'
    _write_clock_recording(recording)
    inputs = _inputs()
    cameras = CameraServers()
    started = _start_nodes(install, work, recording, cameras)
    peers = _peer_nodes(started)
    wiring = _wiring(started, peers, inputs)
    try:
        _send_until_answered(started, peers, wiring)
        _interrupt(started)
    finally:
        _clean_up(started, peers)
        cameras.stop()
    started['_work'] = work
    return started


def test_every_entry_point_is_installed(install):
    assert len(ENTRY_POINTS) >= 11, ENTRY_POINTS
    for pkg, exe, module in ENTRY_POINTS:
        path = install / pkg / 'lib' / pkg / exe
        assert path.is_file() and os.access(path, os.X_OK), path
        first = path.read_text().splitlines()[0]
        assert first.startswith('#!') and 'python' in first, first
        # the module the entry point names is in the install space, not only in the source
        site = list((install / pkg / 'lib').glob('python3*/site-packages'))
        assert site and (site[0] / (module.replace('.', '/') + '.py')).is_file(), module
    assert (install / 'aiauv_sim' / 'share' / 'aiauv_sim' / 'config' / 'mocap.yaml').is_file()
    assert (install / 'aiauv_sim' / 'share' / 'aiauv_sim' / 'config' / 'plant.yaml').is_file()


@pytest.mark.parametrize('exe', [e for _, e, _ in ENTRY_POINTS if e in PLAN])
def test_node_starts_spins_answers_and_exits_on_sigint(runs, exe):
    s = runs[exe]
    out = s.output()
    assert s.alive_after_spin, f'{exe} died (rc {s.proc.returncode}):\n{out}'
    assert s.answered, f'{exe} did not answer on {PLAN[exe][3]}:\n{out}'
    assert s.rc == 0, f'{exe}: exit code {s.rc} after SIGINT:\n{out}'
    if exe == 'recorder':
        with open(runs['_work'] / 'recorder.mcap', 'rb') as fh:
            topics = {ch.topic for _, ch, _ in make_reader(fh).iter_messages()}
        assert '/t_recorder/joint_states' in topics, topics


@pytest.mark.parametrize('exe', sorted(CLI))
def test_cli_tool_runs(install, tmp_path, exe):
    pkg = next(p for p, e, _ in ENTRY_POINTS if e == exe)
    out = tmp_path / 'eelume.urdf'
    script = f'source "{install}/setup.sh" && exec "{install}/{pkg}/lib/{pkg}/{exe}" -o "{out}"'
    r = subprocess.run(['bash', '-c', script], env=_install_env(37), capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 0, r.stdout + r.stderr
    text = out.read_text()
    assert '<robot' in text and 'joint_8' in text and 'base_link' in text


def test_every_declared_executable_is_covered():
    declared = {e for _, e, _ in ENTRY_POINTS}
    assert declared <= set(PLAN) | CLI, declared - set(PLAN) - CLI
