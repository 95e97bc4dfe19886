"""The live view: its WebSocket server (the bridge alone: channels, decoding, a stalled client,
a late client of the latched URDF), then a running lockstep pipeline (``run_pipeline.sh
--view``): a Foxglove client gets the advertised channels with their ROS 2 schemas and decodes
the CDR it receives, and a client that subscribes and then stops reading does not stall the
run, which keeps its speed and records exactly what a run without a view records."""
from __future__ import annotations

import re
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory

from aiauv_control.tools.bench.runs import lockstep_factor
from aiauv_control.tools.bench.view_client import ViewClient
from aiauv_control.tools.run.pipeline import Pipeline, build_parser, resolve_scenario
from aiauv_description.messages import wire
from aiauv_description.recording import read_topics
from aiauv_description.recording.schemas import encoder
from aiauv_description.visualization.live_view import LiveBridge
from aiauv_description.visualization.scene import load_visualizer_params


def _decoder(channel: dict):
    return DecoderFactory().decoder_for('cdr', Schema(
        id=1, name=channel['schemaName'], encoding=channel['schemaEncoding'],
        data=channel['schema'].encode()))


def _wait(pred, timeout=10.0):
    t0 = time.monotonic()
    while not pred():
        assert time.monotonic() - t0 < timeout, 'timed out'
        time.sleep(0.02)


def test_bridge_serves_cdr_with_its_schema_and_a_stalled_client_blocks_nothing():
    bridge = LiveBridge(port=0, backlog=64)
    # the server's subscribe events, (client, topic): its listener is looked up per call
    registered = set()
    on_subscribe = bridge.on_subscribe

    def record_subscribe(client, channel):
        registered.add((client.id, channel.topic))
        on_subscribe(client, channel)
    bridge.on_subscribe = record_subscribe
    try:
        bridge.advertise('/aiauv/ground_truth/odom', 'nav_msgs/msg/Odometry')
        bridge.advertise('/robot_description', 'std_msgs/msg/String')
        url = f'ws://127.0.0.1:{bridge.port}'
        reader = ViewClient(url, min_channels=2).start()
        stalled = ViewClient(url, read=False, min_channels=2).start()
        _wait(lambda: len(bridge.wanted()) == 2)
        _wait(lambda: len(reader.subscribed) == 2 and len(stalled.subscribed) == 2)
        _wait(lambda: len(registered) == 4)  # both clients' subscriptions, server side
        urdf = encoder('std_msgs/msg/String')({'data': '<robot name="eelume"/>'})
        bridge.forward('/robot_description', urdf)
        # 5000 odometries as fast as possible: forward() never waits for a client
        t0 = time.monotonic()
        n = 5_000
        for k in range(n):
            bridge.forward('/aiauv/ground_truth/odom',
                           wire.odometry(k * 0.01, [k * 1e-3, 0, -1], [0, 0, 0, 1],
                                         [0.1, 0, 0], [0, 0, 0]))
        elapsed = time.monotonic() - t0
        # wall time is the property (forward() does not wait): 5000 take well under 1 s; a
        # forward blocked on the stalled client would wait for ever, 10 s bounds it
        assert elapsed < 10.0, f'{elapsed:.1f} s for {n} messages: forwarding blocked'
        _wait(lambda: any(t == int(round((n - 1) * 0.01 * 1e9)) for t, _ in
                          reader.messages.get('/aiauv/ground_truth/odom', [])))
        assert stalled.error is None and reader.error is None
        chans = {c['topic']: c for c in reader.channels.values()}
        dec = _decoder(chans['/aiauv/ground_truth/odom'])
        got = reader.messages['/aiauv/ground_truth/odom']
        for log_time, payload in got[-50:]:
            msg = dec(payload)
            assert log_time == msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
            k = round(log_time / 1e7)
            assert np.isclose(msg.pose.pose.position.x, k * 1e-3)
            assert np.isclose(msg.twist.twist.linear.x, 0.1)
        # a client that subscribes after the only URDF still gets it (transient local)
        late = ViewClient(url, min_channels=2, topics=['/robot_description']).start()
        # (the node's loop calls resend_latched every period; here the test does)
        _wait(lambda: bridge.resend_latched() or '/robot_description' in late.messages)
        text = _decoder(chans['/robot_description'])(late.messages['/robot_description'][0][1])
        assert text.data == '<robot name="eelume"/>'
        for c in (reader, stalled, late):
            c.stop()
    finally:
        bridge.close()


DURATION = 20.0   # s simulated: two progress lines (10, 20 s), the speed between them (the
#                   stalled client's backlog is full within a second)


def _run(out: Path, view: bool, clients=()):
    sc = resolve_scenario(build_parser().parse_args(['--duration', f'{DURATION:g}']))
    out.mkdir(parents=True)
    pipe = Pipeline(sc, 'lockstep', out, quiet=True, view_port=0 if view else None)
    started = []
    if clients:
        # the live view prints its port (port 0: any free one) once it listens

        def attach():
            log = out / 'logs' / 'live_view.log'
            t0 = time.monotonic()
            while time.monotonic() - t0 < 60:
                m = re.search(r'ws://[\d.]+:(\d+)', log.read_text() if log.exists() else '')
                if m:
                    for kw in clients:
                        started.append(ViewClient(f'ws://127.0.0.1:{m.group(1)}', **kw).start())
                    return
                time.sleep(0.1)
        threading.Thread(target=attach, daemon=True).start()
    code = pipe.run()
    for c in started:
        c.stop()
    return code, lockstep_factor(out / 'logs' / 'plant.log')[2], started


@pytest.mark.ros
@pytest.mark.slow
def test_live_view_serves_the_run_and_a_stalled_viewer_costs_nothing(tmp_path):
    code0, base, _ = _run(tmp_path / 'base', view=False)
    assert code0 == 0
    # min_channels: the run's 14 topics appear in the graph within a second or two
    code, with_view, (reader, stalled) = _run(
        tmp_path / 'view', view=True,
        clients=[dict(read=True, min_channels=10), dict(read=False, min_channels=10)])
    assert code == 0, (tmp_path / 'view' / 'logs' / 'live_view.log').read_text()
    assert reader.error is None and stalled.error is None, (reader.error, stalled.error)

    # channels: the run's topics, each with its ROS 2 schema; CDR messages that decode
    topics = {c['topic']: c for c in reader.channels.values()}
    for t in ('/aiauv/ground_truth/odom', '/aiauv/joint_states', '/aiauv/reference',
              '/aiauv/thrusters/state', '/aiauv/control/sliding_surface', '/diagnostics'):
        assert t in topics, sorted(topics)
        assert topics[t]['encoding'] == 'cdr' and topics[t]['schemaEncoding'] == 'ros2msg'
    dec = _decoder(topics['/aiauv/ground_truth/odom'])
    got = reader.messages.get('/aiauv/ground_truth/odom', [])
    assert len(got) >= 10, {k: len(v) for k, v in reader.messages.items()}
    stamps = []
    for log_time, payload in got:
        msg = dec(payload)
        t = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
        assert msg.header.frame_id == 'world' and msg.child_frame_id == 'base_link'
        assert log_time == t            # log time = the stamp: Foxglove's clock is sim time
        assert -5.0 < msg.pose.pose.position.z < 0.0   # under water
        stamps.append(t)
    assert stamps == sorted(stamps) and stamps[-1] - stamps[0] > 5e9  # followed the run
    assert sum(len(v) for v in reader.messages.values()) > 5 * len(topics)

    # the stalled viewer did not stall the run: same speed within the machine's noise. The
    # two runs are sequential: when the first comparison fails, the baseline is taken again
    # after the view run, so that a change of the machine's load between them is not blamed
    # on the viewer (a stalled viewer that blocked the run would fail both).
    if with_view <= 0.6 * base:
        code1, base_after, _ = _run(tmp_path / 'base_after', view=False)
        assert code1 == 0
        base = min(base, base_after)
    assert with_view > 0.6 * base, f'{with_view:.2f}x with a view vs {base:.2f}x without'
    # and --view did not change the recording
    a = read_topics(tmp_path / 'base' / 'run.mcap', raw=True)
    b = read_topics(tmp_path / 'view' / 'run.mcap', raw=True)
    assert set(a) == set(b)
    markers = '/aiauv/visualization/vehicle'
    for t in a:
        # /diagnostics: its counters come from wall-clock timers; the markers: the visualizer
        # may skip a tick in either run by design (keep-last, off the critical path), and a
        # skip changes every later trail, so those are compared by the ticks drawn
        if t not in ('/diagnostics', markers):
            assert [m.msg for m in a[t]] == [m.msg for m in b[t]], t
    drawn = len(a['/aiauv/ground_truth/odom'][::load_visualizer_params().every_n_ticks])
    for run in (a, b):
        # most of them: 69 % were drawn in one run of the loaded full suite (2026-12-24)
        assert 0.5 * drawn <= len(run[markers]) <= drawn, (len(run[markers]), drawn)


@pytest.mark.ros
def test_view_node_reads_a_topic_only_while_a_client_wants_it():
    """The node (domain 12): a contract topic in the graph is advertised, but the view holds a
    ROS subscription to it only while a Foxglove client is subscribed (and ``linger_s`` after);
    the transient-local URDF published before any client reaches a client that comes later; a
    topic announced with a type other than the contract's is not served."""
    # lazy: ROS only in the pipeline test
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String  # lazy: ROS only in the pipeline test

    from aiauv_description.ros import message_objects as M  # lazy: ROS only in the pipeline test

    # lazy: ROS only in the pipeline test
    from aiauv_description.ros.testing import NodeProcess, PeerNode
    peer = PeerNode(12)
    latched = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    peer.publisher('joint_states')
    peer.publisher('urdf', String, '/robot_description', latched)
    peer.publisher('bad', String, '/aiauv/reference')          # the contract says otherwise
    peer.publish('urdf', String(data='<robot name="eelume"/>'))
    view = NodeProcess('aiauv_description.visualization.live_view_node', 12,
                       ['-p', 'port:=0', '-p', 'linger_s:=1.0', '-p', 'graph_period_s:=0.2'])
    client = None
    try:
        assert peer.spin_until(lambda: 'ws://' in view.stdout(), 30, view), view.output()
        port = re.search(r'ws://[\d.]+:(\d+)', view.stdout()).group(1)
        subs = lambda: peer.node.count_subscribers('/aiauv/joint_states')  # noqa: E731
        # advertised (the view says so), nobody asks: no reader, nor one within a window of
        # 1 s after it (5 graph periods; a reader would be in this peer's graph by then)
        assert peer.spin_until(lambda: 'serving /aiauv/joint_states' in view.stdout(), 30,
                               view), view.output()
        peer.spin_for(1.0)
        assert subs() == 0
        client = ViewClient(f'ws://127.0.0.1:{port}', min_channels=2).start()
        names = [f'joint_{i}' for i in range(1, 9)]
        k = 0

        def published_and_received():
            nonlocal k
            k += 1
            peer.publish('joint_states', M.joint_state(k * 0.01, names, [0.1] * 8, [0] * 8,
                                                       [0] * 8))
            return subs() == 1 and '/aiauv/joint_states' in client.messages
        assert peer.spin_until(published_and_received, 20, view), view.output()
        assert peer.spin_until(lambda: '/robot_description' in client.messages, 10, view)
        chans = {c['topic']: c for c in client.channels.values()}
        assert '/aiauv/reference' not in chans and '/aiauv/joint_states' in chans
        urdf = _decoder(chans['/robot_description'])(client.messages['/robot_description'][0][1])
        assert urdf.data == '<robot name="eelume"/>'
        js = _decoder(chans['/aiauv/joint_states'])(client.messages['/aiauv/joint_states'][-1][1])
        assert list(js.name) == names and np.allclose(js.position, 0.1)
        client.stop()
        client = None
        assert peer.spin_until(lambda: subs() == 0, 15, view)  # the client left: reader gone
    finally:
        if client is not None:
            client.stop()
        assert view.sigint() == 0, view.output()
        peer.close()
