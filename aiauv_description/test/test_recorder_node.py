"""Recorder node as a real subprocess: records a test publisher, finishes its file on SIGINT
and SIGTERM, leaves a streamable file on SIGKILL."""
import json
import signal
import time
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from aiauv_description import recording as rec
from aiauv_description.messages.objects import DIAGNOSTICS_TOPIC
from aiauv_description.ros.node import contract_qos
from aiauv_description.ros.testing import NodeProcess, PeerNode, recorded, wait_for

pytestmark = pytest.mark.ros

DOMAIN_ID = 63
#: The test publisher's topics. The recorder is given the pipeline's ready handshake for them
#: (AIAUV_READY): it reports on /diagnostics once its own subscriptions have matched them, the
#: reader side, which a publisher's subscription count does not show (a sample sent before the
#: reader matched is lost, VOLATILE).
PUBLISHED = ('/clock', '/aiauv/ground_truth/odom', '/aiauv/thrusters/state')


def _start_recorder(path, mode='lockstep', extra=()):
    # the recorder in its own namespace (no __ns remap): the topics it records are absolute
    ready = json.dumps({'publishers': {t: 1 for t in PUBLISHED}, 'subscribers': {}})
    return NodeProcess('aiauv_description.recording.recorder_node', DOMAIN_ID,
                       [*extra, '-p', f'output:={path}', '-p', f'mode:={mode}'], namespace=None,
                       env={'AIAUV_READY': ready})


class _Publisher:
    """/clock, ground truth and thruster state, published tick by tick like the plant."""

    def __init__(self, mode='lockstep'):

        self.peer = PeerNode(DOMAIN_ID, name=f'test_pub_{mode}', namespace='/')
        q = contract_qos(mode)
        self.clock = self.peer.publisher('clock', Clock, PUBLISHED[0], q)
        self.odom = self.peer.publisher('odom', Odometry, PUBLISHED[1], q)
        self.thr = self.peer.publisher('thr', JointState, PUBLISHED[2], q)
        self.diag = self.peer.subscribe(DIAGNOSTICS_TOPIC)
        self.types = Clock, Odometry, JointState
        self.sent = []
        self.sent_wall = []

    def wait_matched(self, proc, timeout=60.0):
        """Until both sides matched: these publishers their reader, and the recorder's readers
        these publishers (its ready report, every 0.25 s until its first tick)."""
        pubs = (self.clock, self.odom, self.thr)

        def ready():
            return all(p.get_subscription_count() > 0 for p in pubs) and any(
                st.name == '/recorder' and any(kv.key == 'ready' and kv.value == 'true'
                                               for kv in st.values)
                for m in self.diag for st in m.status)
        if not self.peer.spin_until(ready, timeout, proc):
            raise AssertionError(f'recorder never matched the test publishers:\n{proc.output()}')

    def publish_ticks(self, n, dt_ns=10_000_000, clock_last_every=3):
        Clock, Odometry, JointState = self.types
        for k in range(n):
            ns = k * dt_ns
            c = Clock()
            c.clock.sec, c.clock.nanosec = divmod(ns, 1_000_000_000)
            o = Odometry()
            o.header.stamp = c.clock
            o.pose.pose.position.x = 0.5 * k
            j = JointState()
            j.header.stamp = c.clock
            j.name = ['thruster_1', 'thruster_2']
            j.effort = [float(k), -float(k)]
            # the tick rule must hold even if /clock is taken after the tick's data
            sent_wall = time.time_ns()  # just before the odometry goes out
            if k % clock_last_every == 0:
                self.odom.publish(o)
                self.clock.publish(c)
            else:
                self.clock.publish(c)
                self.odom.publish(o)
            self.thr.publish(j)
            self.sent.append((ns, o, j))
            self.sent_wall.append(sent_wall)
            time.sleep(0.002)

    def close(self):
        self.peer.close()


def _wait_written(path, proc, n, topic='/aiauv/ground_truth/odom', timeout=30.0):
    """Until the file, read as a stream while the recorder runs (complete chunks only: one
    closes every flush period), holds ``n`` messages of ``topic``: everything published has
    then reached the recorder."""
    def written():
        if proc.poll() is not None:
            raise AssertionError(f'recorder exited:\n{proc.output()}')
        return recorded(path, topic) >= n
    wait_for(written, timeout, f'{n} messages of {topic} in {path}:\n{proc.output()}')


def _summary(path):
    with open(path, 'rb') as f:
        return make_reader(f).get_summary()


def test_lockstep_records_ticks_and_closes_on_sigint(tmp_path):
    path = tmp_path / 'rec.mcap'
    meta = tmp_path / 'meta.yaml'
    meta.write_text('scenario: {shape: c_shape, duration: 1.0}\nseed: {seed: 4}\n')
    proc = _start_recorder(path, extra=('-p', f'metadata_files:=[{meta}]'))
    pub = _Publisher()
    try:
        pub.wait_matched(proc)
        pub.publish_ticks(60)
        _wait_written(path, proc, 60)
        proc.send_signal(signal.SIGINT, timeout=15)
        out = proc.output()
    finally:
        pub.close()
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, out
    summary = _summary(path)
    assert summary is not None and summary.statistics is not None, out  # finished file
    got = rec.read_topics(path)
    assert len(got['/clock']) == 60 and len(got['/aiauv/ground_truth/odom']) == 60
    # log time = the tick; publish time = the header stamp; bytes unchanged
    for (ns, o, j), mo, mj in zip(pub.sent, got['/aiauv/ground_truth/odom'],
                                  got['/aiauv/thrusters/state']):
        assert mo.log_time_ns == ns and mo.publish_time_ns == ns
        assert mj.log_time_ns == ns and list(mj.msg.effort) == list(j.effort)
        assert mo.msg.pose.pose.position.x == o.pose.pose.position.x
    raw = [m.data for m in rec.iter_records(path)
           if summary.channels[m.channel_id].topic == '/aiauv/ground_truth/odom']
    assert deserialize_message(raw[7], pub.types[1]) == pub.sent[7][1]
    meta_rec = rec.read_metadata(path)
    assert meta_rec['scenario'] == {'shape': 'c_shape', 'duration': '1.0'}
    assert meta_rec['seed'] == {'seed': '4'}
    assert 'git_commit' in meta_rec['provenance']
    assert int(meta_rec['recorder_counters']['received']) >= 180  # 3 topics x 60 ticks


def test_realtime_wall_clock_log_time_and_sigterm(tmp_path):
    path = tmp_path / 'rt.mcap'
    params = Path(__file__).resolve().parents[1] / 'config' / 'recorder.yaml'
    # long read batches: log times must still be the reception times, not the read times
    proc = _start_recorder(path, mode='realtime', extra=('--params-file', str(params),
                                                         '-p', 'batch_period_s:=0.1'))
    pub = _Publisher(mode='realtime')
    try:
        pub.wait_matched(proc)
        t_before = time.time_ns()
        pub.publish_ticks(30)
        t_after = time.time_ns()
        _wait_written(path, proc, 30)
        proc.send_signal(signal.SIGTERM, timeout=15)
        out = proc.output()
    finally:
        pub.close()
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, out
    assert _summary(path).statistics.message_count >= 90, out
    odom = rec.read_topics(path)['/aiauv/ground_truth/odom']
    assert len(odom) == 30
    # wall-clock receive time, within the publishing window (+ delivery latency)
    assert all(t_before <= m.log_time_ns <= t_after + 500_000_000 for m in odom)
    assert [m.publish_time_ns for m in odom] == [ns for ns, _, _ in pub.sent]
    # reception time, not the time of a read 0-100 ms later (that would put the median ~50 ms)
    lag_ms = np.array([m.log_time_ns - w for m, w in zip(odom, pub.sent_wall)]) * 1e-6
    assert np.all(lag_ms > -1.0), lag_ms
    assert np.median(lag_ms) < 20.0, lag_ms


def test_sigkill_leaves_streamable_file(tmp_path):
    path = tmp_path / 'killed.mcap'
    proc = _start_recorder(path)
    pub = _Publisher()
    try:
        pub.wait_matched(proc)
        pub.publish_ticks(40)
        # all in closed chunks of the running recorder (the bound on what a kill loses, one
        # flush period, is test_recording's): the kill must leave them readable
        _wait_written(path, proc, 40)
        proc.kill()
    finally:
        pub.close()
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == -signal.SIGKILL
    contents = rec.StreamContents({}, {}, [], [], False, '')
    msgs = list(rec.iter_records(path, contents))
    assert contents.truncated  # no footer: it really was killed
    topics = {contents.channels[m.channel_id].topic for m in msgs}
    assert {'/clock', '/aiauv/ground_truth/odom'} <= topics
    n_odom = sum(contents.channels[m.channel_id].topic == '/aiauv/ground_truth/odom'
                 for m in msgs)
    assert n_odom == 40
    info = rec.recover(path, tmp_path / 'fixed.mcap')
    assert _summary(tmp_path / 'fixed.mcap').statistics.message_count == info['messages']


def test_bad_parameter_fails_at_start_naming_the_key(tmp_path):
    proc = _start_recorder(tmp_path / 'x.mcap', mode='sometimes')
    proc.wait(30)
    out = proc.output()
    assert proc.returncode == 2 and "'mode'" in out
