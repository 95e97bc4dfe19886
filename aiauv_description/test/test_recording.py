"""MCAP writer: rosbag2 layout, CDR as rclpy's, crash safety, recovery, tick rule."""
import os
import random
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, Transform, Twist, WrenchStamped
from mcap.reader import make_reader
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import (
    JointTrajectory,
    JointTrajectoryPoint,
    MultiDOFJointTrajectory,
    MultiDOFJointTrajectoryPoint,
)

from aiauv_description import recording as rec


def _stamp(msg, ns):
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
    return msg


def _random_messages(seed=3):
    """One message of every contract type, with random contents and odd string lengths
    (so that alignment padding occurs in many places)."""
    r = random.Random(seed)
    f = lambda: r.uniform(-1e3, 1e3)  # noqa: E731
    s = lambda: 'n' * r.randint(0, 7)  # noqa: E731
    o = _stamp(Odometry(), 1_234_567_891)
    o.header.frame_id, o.child_frame_id = 'world', 'base_link'
    o.pose.pose.position.x, o.pose.pose.orientation.w = f(), 1.0
    o.pose.covariance = np.array([f() for _ in range(36)])
    o.twist.twist.angular.z = f()
    js = _stamp(JointState(), 5)
    js.header.frame_id = s()
    js.name = [s() for _ in range(8)]
    js.position, js.velocity = [f() for _ in range(8)], [f() for _ in range(3)]
    js.effort = []
    ref = MultiDOFJointTrajectory(joint_names=['base_link'])
    pt = MultiDOFJointTrajectoryPoint(transforms=[Transform()], velocities=[Twist()],
                                      accelerations=[Twist()])
    pt.transforms[0].translation.y, pt.transforms[0].rotation.w = f(), 1.0
    pt.velocities[0].linear.x = f()
    ref.points = [pt]
    jt = JointTrajectory(joint_names=[s() for _ in range(14)])
    jt.points = [JointTrajectoryPoint(positions=[f() for _ in range(14)],
                                      velocities=[f() for _ in range(14)]),
                 JointTrajectoryPoint(effort=[f()])]
    w = _stamp(WrenchStamped(), 999)
    w.wrench.force.x, w.wrench.torque.z = f(), f()
    d = DiagnosticArray(status=[DiagnosticStatus(
        level=DiagnosticStatus.WARN, name=s(), message=s(),
        values=[KeyValue(key=s(), value=s()) for _ in range(3)])])
    c = Clock()
    c.clock.sec, c.clock.nanosec = 12, 340_000_000
    p = _stamp(PoseStamped(), 7)
    p.pose.position.z = f()
    return [o, js, ref, jt, w, d, c, p, JointState()]


def test_full_definition_is_rosbag2_concatenation():
    text = rec.full_definition('nav_msgs/msg/Odometry')
    own = (rec.share_dirs()[0] / 'nav_msgs' / 'msg' / 'Odometry.msg').read_text()
    assert text.startswith(own)
    blocks = text.split('\n' + '=' * 80 + '\n')
    names = [b.splitlines()[0] for b in blocks[1:]]
    # every nested type once, named as the referring field writes it
    assert sorted(names) == sorted(
        f'MSG: {t}' for t in ['std_msgs/Header', 'builtin_interfaces/Time',
                              'geometry_msgs/PoseWithCovariance', 'geometry_msgs/Pose',
                              'geometry_msgs/Point', 'geometry_msgs/Quaternion',
                              'geometry_msgs/TwistWithCovariance', 'geometry_msgs/Twist',
                              'geometry_msgs/Vector3'])
    # depth first: Header's own dependency follows it directly
    assert names.index('MSG: builtin_interfaces/Time') == names.index('MSG: std_msgs/Header') + 1


def test_unknown_type_is_a_clear_error():
    with pytest.raises(rec.RecordingError, match='nope_msgs'):
        rec.full_definition('nope_msgs/msg/Thing')
    with pytest.raises(rec.RecordingError, match='expected'):
        rec.normalize_type('Odometry')


def test_cdr_identical_to_rclpy_serializer():
    """recording.serialize (mcap_ros2's encoder built from the schema text): rmw_fastrtps reads
    it back to the same message, and its bytes equal rmw's wherever rmw initialises them (it
    leaves alignment padding, zero here, and the slack after the message, from its buffer's
    size estimate, uninitialised)."""
    for msg in _random_messages():
        mine = rec.serialize(msg)
        theirs = serialize_message(msg)
        assert len(theirs) >= len(mine), type(msg).__name__
        assert all(x == y for x, y in zip(mine, theirs) if x), type(msg).__name__
        assert deserialize_message(mine, type(msg)) == msg, type(msg).__name__
    # and the bytes are really compared: a changed value changes them
    o = _random_messages()[0]
    a = rec.serialize(o)
    o.pose.pose.position.x += 1.0
    assert rec.serialize(o) != a


def _write_run(path, n_ticks=200, **kw):
    r = rec.McapRecorder(path, metadata={'scenario': {'shape': 'c_shape', 'duration': 2.0},
                                         'seed': {'seed': '7'},
                                         'provenance': rec.collect_provenance()}, **kw)
    for k in range(n_ticks):
        ns = k * 10_000_000
        c = Clock()
        c.clock.sec, c.clock.nanosec = divmod(ns, 1_000_000_000)
        r.write_msg('/clock', c, ns)
        o = _stamp(Odometry(), ns)
        o.pose.pose.position.x = 0.01 * k
        r.write_msg('/aiauv/ground_truth/odom', o, ns)
        js = _stamp(JointState(), ns)
        js.name = [f'thruster_{i}' for i in range(1, 8)]
        js.effort = [float(k)] * 7
        r.write_msg('/aiauv/thrusters/state', js, ns)
    return r


def test_rosbags_reads_types_counts_qos_and_values(tmp_path):
    from rosbags.highlevel import AnyReader  # lazy: rosbags, the independent reader, only here
    path = tmp_path / 'run.mcap'
    _write_run(path, 150).close()
    with AnyReader([path]) as reader:
        conns = {c.topic: c for c in reader.connections}
        assert {t: (c.msgtype, c.msgcount) for t, c in conns.items()} == {
            '/clock': ('rosgraph_msgs/msg/Clock', 150),
            '/aiauv/ground_truth/odom': ('nav_msgs/msg/Odometry', 150),
            '/aiauv/thrusters/state': ('sensor_msgs/msg/JointState', 150)}
        qos = conns['/clock'].ext.offered_qos_profiles[0]
        assert qos.reliability.name == 'RELIABLE' and qos.history.name == 'KEEP_ALL'
        xs, times = [], []
        for conn, t, raw in reader.messages(connections=[conns['/aiauv/ground_truth/odom']]):
            m = reader.deserialize(raw, conn.msgtype)
            xs.append(m.pose.pose.position.x)
            times.append(t)
            assert t == m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
    assert np.allclose(xs, 0.01 * np.arange(150))
    assert times == sorted(times)
    # the mcap summary says profile ros2, schemas ros2msg, channels cdr
    with open(path, 'rb') as f:
        reader = make_reader(f)
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
    assert {s.encoding for s in summary.schemas.values()} == {'ros2msg'}
    assert {c.message_encoding for c in summary.channels.values()} == {'cdr'}
    assert summary.statistics.message_count == 450


def test_metadata_and_read_topics(tmp_path):
    path = tmp_path / 'run.mcap'
    _write_run(path, 20).close()
    meta = rec.read_metadata(path)
    assert meta['scenario'] == {'shape': 'c_shape', 'duration': '2.0'}
    assert meta['seed'] == {'seed': '7'}
    assert set(meta['provenance']) >= {'git_commit', 'version.numpy', 'version.mcap'}
    assert 'serialized_metadata' in meta['rosbag2']
    topics = rec.read_topics(path, ['/aiauv/thrusters/state'])
    assert list(topics) == ['/aiauv/thrusters/state']
    msgs = topics['/aiauv/thrusters/state']
    assert [m.log_time_ns for m in msgs] == [k * 10_000_000 for k in range(20)]
    assert list(msgs[5].msg.effort) == [5.0] * 7


def test_write_errors_lose_nothing(tmp_path):
    r = _write_run(tmp_path / 'run.mcap', 3)
    with pytest.raises(rec.RecordingError, match='not added'):
        r.write_raw('/nope', b'\x00\x01\x00\x00', 0)
    with pytest.raises(rec.RecordingError, match='already recorded'):
        r.add_topic('/clock', 'nav_msgs/msg/Odometry')
    with pytest.raises(rec.RecordingError, match='is rosgraph_msgs/msg/Clock'):
        r.write_msg('/clock', Odometry(), 0)
    r.close()
    assert rec.read_topics(tmp_path / 'run.mcap')['/clock'][-1].log_time_ns == 20_000_000


KILLER = textwrap.dedent('''
    import os, signal, sys, time
    from aiauv_description import recording as rec
    from nav_msgs.msg import Odometry
    r = rec.McapRecorder(sys.argv[1], metadata={'scenario': {'name': 'killed'}},
                         flush_period_s=0.25)
    t0 = time.monotonic(); k = 0
    while time.monotonic() - t0 < 1.5:          # 200 messages/s of wall time
        o = Odometry(); o.header.stamp.sec = k
        r.write_msg('/odom', o, k * 10_000_000)
        k += 1
        time.sleep(0.005)
    print(k, flush=True)
    os.kill(os.getpid(), signal.SIGKILL)
''')


def test_sigkill_loses_at_most_a_flush_period_and_recover_indexes(tmp_path):
    path = tmp_path / 'killed.mcap'
    p = subprocess.run([sys.executable, '-c', KILLER, str(path)], capture_output=True,
                       text=True, timeout=60, env=os.environ.copy())
    assert p.returncode == -signal.SIGKILL, p.stderr
    written = int(p.stdout.split()[0])
    contents = rec.StreamContents({}, {}, [], [], False, '')
    got = [m.log_time for m in rec.iter_records(path, contents)]
    assert contents.truncated  # no summary, no footer
    rate = written / 1.5       # messages per second of wall time
    lost = written - len(got)
    assert 0 <= lost <= rate * 1.0, (written, len(got))  # "about 1 s at most"
    assert got == [k * 10_000_000 for k in range(len(got))]  # a clean prefix
    assert rec.read_metadata(path)['scenario'] == {'name': 'killed'}
    # recover(): an indexed reader opens it with every streamed message
    out = tmp_path / 'fixed.mcap'
    info = rec.recover(path, out)
    assert info['messages'] == len(got) and info['truncated']
    from rosbags.highlevel import AnyReader  # lazy: rosbags, the independent reader, only here
    with AnyReader([out]) as reader:
        assert [c.msgcount for c in reader.connections] == [len(got)]
        assert reader.connections[0].msgtype == 'nav_msgs/msg/Odometry'
    meta = rec.read_metadata(out)
    assert meta['scenario'] == {'name': 'killed'} and meta['recovery']['truncated'] == 'true'


def test_cut_file_reads_up_to_last_chunk_and_recovers(tmp_path):
    full = tmp_path / 'full.mcap'
    _write_run(full, 400, chunk_size=8 * 1024, compression='none').close()
    data = full.read_bytes()
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(data[:int(len(data) * 0.6)])  # inside a chunk, no summary
    all_msgs = [(m.channel_id, m.log_time, m.data) for m in rec.iter_records(full)]
    contents = rec.StreamContents({}, {}, [], [], False, '')
    part = [(m.channel_id, m.log_time, m.data) for m in rec.iter_records(cut, contents)]
    assert contents.truncated and 0 < len(part) < len(all_msgs)
    assert part == all_msgs[:len(part)]          # byte-identical prefix
    assert len(part) > 0.5 * len(all_msgs) - 3 * 8 * 1024 / 100  # lost < a few chunks
    info = rec.recover(cut)                      # default output name
    fixed = Path(info['out'])
    assert fixed.name == 'cut.recovered.mcap'
    with open(fixed, 'rb') as f:
        summary = make_reader(f).get_summary()
    assert summary.statistics.message_count == len(part)
    assert len(summary.chunk_indexes) >= 1
    # recovering a complete file keeps everything
    assert rec.recover(full, tmp_path / 'same.mcap')['messages'] == len(all_msgs)


def test_tick_aligner_contract_rule():
    """n-th message of a topic = tick n, even when it arrives before its /clock, and a
    stamp later than its tick resynchronises the topic."""
    a = rec.TickAligner(free_topics={'/diagnostics'})
    out = a.on_message('/gt', b'g0', 0)          # before /clock 0: waits
    assert out == []
    assert [o[2] for o in a.on_clock(0)] == [0]   # released with tick 0
    assert a.on_clock(10) == []
    # mocap stamped with an earlier measurement time still belongs to its tick
    assert a.on_message('/mocap', b'm0', 0) == [('/mocap', b'm0', 0, 0)]
    assert a.on_message('/mocap', b'm1', 0) == [('/mocap', b'm1', 10, 0)]
    assert a.on_message('/gt', b'g1', 10) == [('/gt', b'g1', 10, 10)]
    # a lagging topic: tick-0 message taken after /clock 10 still gets tick 0
    assert a.on_message('/alloc', b'a0', 0) == [('/alloc', b'a0', 0, 0)]
    # free topics get the latest clock
    assert a.on_message('/diagnostics', b'd', 3) == [('/diagnostics', b'd', 10, 3)]
    # a topic that missed ticks (stamp 30 at count 0) jumps to the tick stamped like it
    a.on_clock(20)
    a.on_clock(30)
    assert a.on_message('/late', b'l', 30) == [('/late', b'l', 30, 30)]
    assert a.resyncs == 1
    a.on_message('/gt', b'g2', 20)
    assert a.on_message('/gt', b'g3', 40) == []   # waits for /clock 40
    assert a.drain() == [('/gt', b'g3', 30, 40)]
