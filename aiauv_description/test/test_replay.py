"""scripts/replay.sh into a real subscriber: same bytes, /clock, timing scaled by --rate, on the
caller's ROS domain (these tests set their own, never the machine's domain 0 traffic)."""
import os
import subprocess
import threading
from pathlib import Path

import numpy as np
import pytest
import rclpy
from nav_msgs.msg import Odometry
from rclpy.executors import SingleThreadedExecutor
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock

from aiauv_description import recording as rec
from aiauv_description.ros.node import contract_qos
from aiauv_description.ros.testing import wait_for

pytestmark = pytest.mark.ros

DOMAIN_ID = '66'
ROOT = Path(__file__).resolve().parents[2]
DT = 0.02          # tick of the synthetic recording [s]
N_TICKS = 40


@pytest.fixture(scope='module')
def ros():
    os.environ['ROS_DOMAIN_ID'] = DOMAIN_ID
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    rclpy.init()
    yield rclpy
    rclpy.try_shutdown()


def _recording(path, with_clock=True):
    r = rec.McapRecorder(path)
    for k in range(N_TICKS):
        ns = int(round(k * DT * 1e9))
        if with_clock:
            c = Clock()
            c.clock.sec, c.clock.nanosec = divmod(ns, 1_000_000_000)
            r.write_msg('/clock', c, ns)
        o = Odometry()
        o.header.stamp.sec, o.header.stamp.nanosec = divmod(ns, 1_000_000_000)
        o.pose.pose.position.x = float(k)
        r.write_msg('/aiauv/ground_truth/odom', o, ns)
    r.close()


class _Sink:
    """Raw subscriber on /clock and the odometry: bytes, and when the replay published each
    (the sample's source timestamp, set by the replay's writer: the replay's timing, not when
    this process's executor got around to the callback, which on a loaded machine bunches)."""

    def __init__(self, rclpy, name):

        self.node = rclpy.create_node(name)
        self.got = {'/clock': [], '/aiauv/ground_truth/odom': []}
        q = contract_qos('lockstep')
        for topic, cls in (('/clock', Clock), ('/aiauv/ground_truth/odom', Odometry)):
            self.node.create_subscription(
                cls, topic,
                lambda d, info, t=topic: self.got[t].append((info['source_timestamp'] * 1e-9, d)),
                q, raw=True)
        self.ex = SingleThreadedExecutor()
        self.ex.add_node(self.node)
        self._stop = False
        self.th = threading.Thread(target=self._spin, daemon=True)
        self.th.start()

    def _spin(self):
        while not self._stop:
            self.ex.spin_once(timeout_sec=0.05)

    def wait_all(self, n, timeout=15.0):
        """Until ``n`` messages of every topic arrived (the replay has exited by then; the
        deadline only bounds a failure)."""
        wait_for(lambda: all(len(v) >= n for v in self.got.values()), timeout,
                 f'{n} messages on each of {list(self.got)} '
                 f'(got {[len(v) for v in self.got.values()]})')

    def close(self):
        self._stop = True
        self.th.join(5)
        self.ex.shutdown()
        self.node.destroy_node()


def _replay(path, *args):
    env = dict(os.environ, ROS_DOMAIN_ID=DOMAIN_ID, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    p = subprocess.run(['bash', str(ROOT / 'scripts' / 'replay.sh'), str(path),
                        '--wait-subscribers', '--delay', '0.3', *args],
                       env=env, capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stdout + p.stderr
    assert f'ROS domain {DOMAIN_ID}, discovery range LOCALHOST\n' in p.stdout  # the caller's
    return p


def _span_and_steps(arrivals):
    t = np.array([a for a, _ in arrivals])
    return t[-1] - t[0], np.diff(t)


def test_replay_same_bytes_clock_and_rate_scaling(ros, tmp_path):
    path = tmp_path / 'run.mcap'
    _recording(path)
    recorded = [m.data for m in rec.iter_records(path)]
    spans = {}
    for rate, name in ((1.0, 'sink_r1'), (4.0, 'sink_r4')):
        sink = _Sink(ros, name)
        try:
            _replay(path, '--rate', str(rate))
            sink.wait_all(N_TICKS)
        finally:
            sink.close()
        odom = sink.got['/aiauv/ground_truth/odom']
        clock = sink.got['/clock']
        assert len(odom) == N_TICKS and len(clock) == N_TICKS
        # same messages, byte for byte, in order (recorded file order: clock, odom, ...)
        assert [d for _, d in odom] == recorded[1::2]
        assert [d for _, d in clock] == recorded[0::2]
        # wall-clock publication times: the replay's timing is what is tested. Tolerances: the
        # span of the 40 messages within 25 % + 30 ms of (N-1) DT / rate (scheduling on a loaded
        # 2-core machine delays single messages, not the whole span), the median step within
        # 50 % + 2 ms of DT / rate
        span, steps = _span_and_steps(odom)
        expected = (N_TICKS - 1) * DT / rate
        assert abs(span - expected) < 0.25 * expected + 0.03, (rate, span, expected)
        assert abs(np.median(steps) - DT / rate) < 0.5 * DT / rate + 0.002
        spans[rate] = span
        print(f'rate {rate}: span {span:.3f} s (expected {expected:.3f}), '
              f'median step {np.median(steps) * 1e3:.2f} ms')
    # timing scales with 1/R: the span ratio of rates 1 and 4 within 2.5..6 (4 expected)
    assert 2.5 < spans[1.0] / spans[4.0] < 6.0


def test_clock_from_log_times_when_recording_has_none(ros, tmp_path):
    path = tmp_path / 'noclock.mcap'
    _recording(path, with_clock=False)
    sink = _Sink(ros, 'sink_noclock')
    try:
        _replay(path, '--rate', '4', '--topics', '/aiauv/ground_truth/odom')
        sink.wait_all(N_TICKS)
    finally:
        sink.close()
    clocks = [deserialize_message(d, Clock).clock for _, d in sink.got['/clock']]
    ns = [c.sec * 10**9 + c.nanosec for c in clocks]
    assert ns == [int(round(k * DT * 1e9)) for k in range(N_TICKS)]
    assert len(sink.got['/aiauv/ground_truth/odom']) == N_TICKS


def test_bad_arguments_are_refused(tmp_path):
    path = tmp_path / 'run.mcap'
    _recording(path)
    env = dict(os.environ, ROS_DOMAIN_ID=DOMAIN_ID, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    p = subprocess.run(['bash', str(ROOT / 'scripts' / 'replay.sh'), str(path), '--rate', '0'],
                       env=env, capture_output=True, text=True, timeout=60)
    assert p.returncode != 0 and '--rate' in p.stderr
    p = subprocess.run(['bash', str(ROOT / 'scripts' / 'replay.sh'), str(path),
                        '--topics', '/nope'], env=env, capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and '/nope' in p.stderr


@pytest.mark.parametrize('domain, isolated, expected', [
    (DOMAIN_ID, False, f'ROS domain {DOMAIN_ID}, discovery range default\n'),
    (DOMAIN_ID, True, f'ROS domain {DOMAIN_ID}, discovery range LOCALHOST (isolated)\n'),
    (None, False, 'ROS domain 0, discovery range default\n'),
    (None, True, 'discovery range LOCALHOST (isolated)\n')])
def test_domain_is_the_callers_unless_isolated(tmp_path, domain, isolated, expected):
    """Without --isolated the caller's domain (0 when unset) and discovery range, not
    bootstrap's isolation; with it, bootstrap's. A topic the file lacks ends the replay before
    it joins the ROS graph, so no case here sends any traffic (domain 0 included)."""
    path = tmp_path / 'run.mcap'
    _recording(path)
    env = {k: v for k, v in os.environ.items()
           if k not in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE')}
    if domain is not None:
        env['ROS_DOMAIN_ID'] = domain
    p = subprocess.run(['bash', str(ROOT / 'scripts' / 'replay.sh'), str(path),
                        '--topics', '/nope'] + (['--isolated'] if isolated else []),
                       env=env, capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and '/nope' in p.stderr, p.stdout + p.stderr
    assert expected in p.stdout, p.stdout
    if domain is None and isolated:     # a domain of its own, never the machine's default
        assert int(p.stdout.split('ROS domain ')[1].split(',')[0]) != 0
