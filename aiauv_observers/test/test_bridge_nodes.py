"""The motion-capture bridges as real processes: the real client libraries (``qtm-rt``,
``natnet``) against the fake servers of ``aiauv_sim.cameras`` (QTM RT over TCP, NatNet 4.1 over
UDP), real ``mocap/pose`` messages received by a test node.

For each system one bridge and one server serve the tests that share them (a node costs a
second to start); each test sends its own frames on a capture clock that runs with the wall
clock (the rig's ``stream``) and waits for its own events:

* a pose in world (each lab frame's default transform), stamped at its capture time; the
  stream's rate and latency on ``/diagnostics``;
* malformed packets counted, nothing published, no NaN ever;
* an untracked body and a large residual counted, nothing published;
* a capture-clock jump refused (``relock_frames`` frames), counted, then stamped right again;
* QTM: a dropped TCP connection reconnected; Motive: a server gone silent reconnected
  (``stream_timeout``); poses resume;
* a body that leaves the server's list counted as ``unknown_body``, and found again;
* an unknown body at start-up: exit 2 naming it and the server's bodies; Ctrl-C: exit 0;
* lockstep or an unknown QoS: exit 2 naming the parameter.

ROS domains 25-28 (outside the pipeline runs' leased 70-101).
"""
from __future__ import annotations

import math
import time
from typing import Callable, Dict, List, Optional, Sequence

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import QoSProfile, ReliabilityPolicy

from aiauv_description.ros import message_objects as M
from aiauv_description.ros.node import contract_qos
from aiauv_description.ros.testing import NodeProcess, PeerNode, diagnostics_counters
from aiauv_description.rotations import euler_to_rot, quat_to_euler
from aiauv_sim.cameras.natnet_server import NatNetServer
from aiauv_sim.cameras.qtm_server import QtmServer

pytestmark = pytest.mark.ros
DIAG_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
BODY = 'aiauv'
BODIES = ['other', BODY]
TIMEOUT = 10.0          # [s] wall, the longest wait for one expected event (bounds a failure)
YAW = math.radians(30.0)
#: Where both systems' frames put the body in world: 1 m along x, 2 m along y, 0.5 m under
#: the origin, yawed 30 deg.
WORLD_POSITION = [1.0, 2.0, -0.5]


class Rig:
    """A bridge, its fake server and the test node; subclasses speak one system."""

    MODULE = NODE = ''
    DOMAIN = 0
    PERIOD = 0.01            # [s] between frames, 100 Hz
    RESIDUAL_OVER = 0.0      # a residual above the default 5 mm, in the system's unit

    def __init__(self, domain: int, extra: Sequence[str] = ()):
        self.server = self.make_server().start()
        self.proc = NodeProcess(self.MODULE, domain, [
            *self.server_args(self.server), '-p', 'latency_floor:=0.0',
            '-p', 'reconnect_initial:=0.1', '-p', 'reconnect_max:=0.4',
            '-p', 'stream_timeout:=0.0', *extra])
        self.peer = PeerNode(domain)
        self.poses = self.peer.subscribe('mocap', M.TOPICS['mocap'][1], M.TOPICS['mocap'][0],
                                         contract_qos('realtime'))
        self.diag = self.peer.subscribe('diag', DiagnosticArray, '/diagnostics', DIAG_QOS)
        self.t0 = time.time()
        self.clock_shift = 100.0            # [s] the capture clock's reading at the start
        self.frame = 0

    # --- the system (subclasses) --------------------------------------------------------------
    @classmethod
    def make_server(cls):
        raise NotImplementedError

    @staticmethod
    def server_args(server) -> List[str]:
        raise NotImplementedError

    def streaming(self) -> bool:
        """The bridge is a client the server sends frames to."""
        raise NotImplementedError

    def send(self, frame_number: int, capture: float, value) -> None:
        """One frame of the body (``value`` None: untracked) at ``capture`` [s]."""
        raise NotImplementedError

    @staticmethod
    def good(residual: Optional[float] = None):
        """The body at :data:`WORLD_POSITION`, yawed :data:`YAW`, in the system's frame."""
        raise NotImplementedError

    # --- helpers ------------------------------------------------------------------------------
    def spin(self, seconds: float) -> None:
        self.peer.spin_for(seconds)

    def spin_until(self, pred: Callable[[], bool], timeout: float = TIMEOUT) -> bool:
        return self.peer.spin_until(pred, timeout, self.proc)

    def wait_streaming(self) -> bool:
        """The bridge streams and its poses reach the test node (frames sent until one does:
        what it publishes before both sides of the match hold is lost)."""
        if not self.spin_until(self.streaming, 30.0):
            return False
        deadline = time.monotonic() + 30.0
        while not self.poses and time.monotonic() < deadline and self.proc.alive():
            self.stream(self.good(), 1)
        self.spin_until(lambda: self.counters() is not None, 5.0)
        return bool(self.poses) and self.proc.alive()

    def stream(self, value, n: int) -> List[float]:
        """Send ``n`` frames, :attr:`PERIOD` apart; returns the wall time of each capture (the
        capture clock is that time from the start, plus :attr:`clock_shift`)."""
        sent = []
        for _ in range(n):
            self.frame += 1
            # the capture clock counts on the system clock, which the bridge's receive times
            # are read from: a step of the system clock (seen on this test machine) moves both
            now = time.time()
            sent.append(now)
            self.send(self.frame, now - self.t0 + self.clock_shift, value)
            self.spin(self.PERIOD)
        return sent

    def stream_until(self, pred: Callable[[], bool]) -> bool:
        """Send good frames until ``pred()`` holds (the bridge may be reconnecting meanwhile:
        the server streams on, as a camera system does)."""
        deadline = time.monotonic() + TIMEOUT
        while not pred() and time.monotonic() < deadline and self.proc.alive():
            self.stream(self.good(), 1)
        return pred()

    def stream_until_poses(self, n: int) -> bool:
        """:meth:`stream_until` ``n`` poses have arrived."""
        return self.stream_until(lambda: len(self.poses) >= n)

    def wait_poses(self, n: int) -> bool:
        return self.spin_until(lambda: len(self.poses) >= n)

    def counters(self) -> Optional[Dict[str, int]]:
        return diagnostics_counters(self.diag, self.NODE)

    def wait_counter(self, key: str, value: int) -> bool:
        return self.spin_until(lambda: (self.counters() or {}).get(key, 0) >= value)

    def status(self, suffix: str) -> Optional[Dict[str, str]]:
        """The values of the node's last ``<node>/<suffix>`` status."""
        last = None
        for m in self.diag:
            for st in m.status:
                if st.name == f'{self.NODE}/{suffix}':
                    last = {kv.key: kv.value for kv in st.values}
        return last

    def close(self) -> None:
        code = self.proc.stop()
        self.peer.close()
        self.server.stop()
        assert code == 0, self.proc.output()


class QtmRig(Rig):
    MODULE = 'aiauv_observers.bridges.qualisys_bridge_node'
    NODE = '/aiauv/qualisys_bridge'
    DOMAIN = 25
    RESIDUAL_OVER = 9.0      # [mm]

    @classmethod
    def make_server(cls):
        return QtmServer('127.0.0.1', 0, BODIES)

    @staticmethod
    def server_args(server) -> List[str]:
        return ['-p', f'port:={server.port}']

    def streaming(self) -> bool:
        return self.server.streaming_clients() > 0

    def send(self, frame_number, capture, value) -> None:
        self.server.push(frame_number, int(round(capture * 1e6)), {BODY: value})

    @staticmethod
    def good(residual=None):
        # QTM's lab frame is Z up like world; millimetres
        return ([1000.0, 2000.0, -500.0], euler_to_rot([0.0, 0.0, YAW]),
                0.3 if residual is None else residual)


class MotiveRig(Rig):
    MODULE = 'aiauv_observers.bridges.optitrack_bridge_node'
    NODE = '/aiauv/optitrack_bridge'
    DOMAIN = 27
    RESIDUAL_OVER = 0.009    # [m]

    @classmethod
    def make_server(cls):
        return NatNetServer('127.0.0.1', 0, BODIES)

    @staticmethod
    def server_args(server) -> List[str]:
        return ['-p', f'command_port:={server.command_port}']

    def streaming(self) -> bool:
        return self.server.clients() > 0

    def send(self, frame_number, capture, value) -> None:
        self.server.push(frame_number, capture, {BODY: value})

    @staticmethod
    def good(residual=None):
        # Motive's default frame is Y up: world (x, y, z) is Motive (x, -z, y); the yaw is
        # about Motive's up axis
        return ([1.0, -0.5, -2.0], [0.0, math.sin(YAW / 2), 0.0, math.cos(YAW / 2)],
                0.0003 if residual is None else residual)


RIGS = {'qualisys': QtmRig, 'optitrack': MotiveRig}


@pytest.fixture(scope='module')
def rigs():
    """The module's bridges, one per system, made when a test first needs it; each ends with
    Ctrl-C at the module's end, which must give exit 0 (:meth:`Rig.close`)."""
    made: Dict[str, Rig] = {}
    yield made
    for r in made.values():
        r.close()


def shared(rigs, system: str) -> Rig:
    if system not in rigs:
        cls = RIGS[system]
        rigs[system] = cls(cls.DOMAIN)
        assert rigs[system].wait_streaming(), rigs[system].proc.output()
    return rigs[system]


@pytest.fixture(params=sorted(RIGS))
def rig(request, rigs):
    return shared(rigs, request.param)


@pytest.fixture
def qtm_rig(rigs):
    return shared(rigs, 'qualisys')


def stamp(msg) -> float:
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def finite(msg) -> bool:
    p, q = msg.pose.position, msg.pose.orientation
    return all(math.isfinite(v) for v in (p.x, p.y, p.z, q.x, q.y, q.z, q.w))


def assert_stamped_at_capture(poses, sent) -> None:
    """Each stamp is the wall time its frame was captured (sent), to within the delay of the
    least delayed frame on loopback."""
    errors = [stamp(m) - w for m, w in zip(poses, sent)]
    assert len(errors) == len(sent) and all(-1e-3 < e < 0.02 for e in errors), errors


# --- both systems ------------------------------------------------------------------------------
def test_a_pose_arrives_in_world_stamped_at_its_capture_time(rig):
    n0 = len(rig.poses)
    sent = rig.stream(rig.good(), 30)
    assert rig.wait_poses(n0 + 30), rig.proc.output()
    for msg in rig.poses[n0:]:
        assert msg.header.frame_id == 'world'
        p, q = msg.pose.position, msg.pose.orientation
        np.testing.assert_allclose([p.x, p.y, p.z], WORLD_POSITION, atol=1e-6)
        np.testing.assert_allclose(quat_to_euler([q.x, q.y, q.z, q.w]), [0.0, 0.0, YAW],
                                   atol=1e-6)
    assert_stamped_at_capture(rig.poses[n0:], sent)
    # the stream's figures, once a second: 30 frames in at most two reports
    assert rig.spin_until(lambda: float((rig.status('stream') or {}).get('rate_hz', 0)) > 10.0)
    status = rig.status('stream')
    assert status['connected'] == 'true' and status['bodies'] == ', '.join(BODIES)
    assert 0.0 <= float(status['latency_mean_ms']) < 20.0


def test_malformed_packets_are_counted_and_publish_nothing(rig):
    base = rig.counters()
    n0 = len(rig.poses)
    for _ in range(3):
        rig.server.send_malformed()
    rig.stream(rig.good(), 3)
    assert rig.wait_counter('malformed', base['malformed'] + 3), rig.counters()
    assert rig.wait_poses(n0 + 3)
    rig.spin(0.2)
    assert len(rig.poses) == n0 + 3                   # only the 3 good frames
    assert all(finite(m) for m in rig.poses)


def test_an_untracked_body_or_a_large_residual_publishes_nothing(rig):
    base = rig.counters()
    n0 = len(rig.poses)
    rig.stream(None, 4)                 # QTM: NaN; Motive: tracking valid false
    rig.stream(rig.good(residual=rig.RESIDUAL_OVER), 2)
    assert rig.wait_counter('untracked', base['untracked'] + 4), rig.counters()
    assert rig.wait_counter('residual', base['residual'] + 2), rig.counters()
    assert len(rig.poses) == n0


def test_a_capture_clock_jump_is_refused_counted_and_relocked(rig):
    base = rig.counters()
    rig.stream(rig.good(), 3)
    rig.clock_shift -= 7.0              # QTM restarted its measurement, Motive its timeline
    n0 = len(rig.poses)
    sent = rig.stream(rig.good(), 16)
    assert rig.wait_counter('clock_jump', base['clock_jump'] + 10), rig.counters()
    refused = rig.counters()['clock_jump'] - base['clock_jump']
    assert refused == 10, refused                     # relock_frames, no more
    assert rig.wait_poses(n0 + 16 - refused), rig.counters()
    assert_stamped_at_capture(rig.poses[n0:], sent[refused:])


@pytest.mark.parametrize('system', sorted(RIGS))
def test_an_unknown_body_at_start_up_stops_the_node_naming_it(system):
    cls = RIGS[system]
    with cls.make_server() as server:
        proc = NodeProcess(cls.MODULE, cls.DOMAIN + 1, [*cls.server_args(server),
                                                        '-p', 'body:=nemo'])
        try:
            assert proc.wait(30.0) == 2, proc.output()
        finally:
            proc.stop()
    err = proc.stderr()
    assert "'nemo'" in err and str(BODIES) in err, err


# --- each system's own ways of losing the stream -------------------------------------------------
def test_qtm_a_dropped_connection_reconnects_and_poses_resume(qtm_rig):
    rig = qtm_rig
    base = rig.counters()
    connections = rig.server.connections
    assert rig.server.drop_connections() == 1
    assert rig.spin_until(lambda: rig.server.connections > connections and rig.streaming(),
                          5.0), rig.proc.output()
    assert rig.wait_counter('reconnects', base['reconnects'] + 1), rig.counters()
    n0 = len(rig.poses)
    rig.stream(rig.good(), 5)
    assert rig.wait_poses(n0 + 5), rig.proc.output()


def test_qtm_a_body_that_leaves_the_list_is_counted_unknown_then_found(qtm_rig):
    # the body removed in QTM's 6D settings: one body less in the frames, the bridge reads
    # the list again, finds no body and counts every frame
    rig = qtm_rig
    connections = rig.server.connections
    rig.server.set_body_names(['other'])
    try:
        rig.stream(rig.good(), 2)
        assert rig.spin_until(lambda: rig.server.connections > connections and
                              rig.streaming(), 5.0), rig.proc.output()
        base = rig.counters()
        n0 = len(rig.poses)
        rig.stream(rig.good(), 5)
        assert rig.wait_counter('unknown_body', base['unknown_body'] + 5), rig.counters()
        assert len(rig.poses) == n0
    finally:
        rig.server.set_body_names(BODIES)             # back: found again
    assert rig.stream_until_poses(n0 + 3), rig.counters()


def test_motive_gone_silent_reconnects_and_poses_resume():
    rig = MotiveRig(MotiveRig.DOMAIN + 1, ['-p', 'stream_timeout:=0.3'])
    try:
        assert rig.wait_streaming(), rig.proc.output()
        base = rig.counters()
        connects = rig.server.connects
        assert rig.server.drop_connections() >= 1      # Motive restarted: no more frames
        n0 = len(rig.poses)                            # it streams on; the bridge hears
        assert rig.stream_until_poses(n0 + 5), rig.proc.output()   # nothing until it reconnects
        assert rig.server.connects > connects
        assert rig.wait_counter('reconnects', base['reconnects'] + 1), rig.counters()
        # the body removed in Motive: frames without it, counted; the bridge asks for the
        # model definitions again (within 1 s) and finds it once it is back
        rig.server.set_body_names(['other'])
        base = rig.counters()
        n0 = len(rig.poses)
        assert rig.stream_until(lambda: rig.counters()['unknown_body'] >= base['unknown_body']
                                + 5), rig.counters()
        assert len(rig.poses) == n0
        rig.server.set_body_names(BODIES)
        assert rig.stream_until_poses(n0 + 3), rig.counters()
    finally:
        rig.close()                                    # Ctrl-C: exit 0


@pytest.mark.parametrize('arg, key', [('mode:=lockstep', 'mode'),
                                      ('qos:=best_effort', 'qos')])
def test_a_bridge_refuses_what_a_real_time_bridge_cannot_be(arg, key):
    proc = NodeProcess(QtmRig.MODULE, QtmRig.DOMAIN + 1, ['-p', arg])
    try:
        assert proc.wait(30.0) == 2, proc.output()
    finally:
        proc.stop()
    assert f"parameter '{key}'" in proc.stderr(), proc.stderr()
