"""The vehicle scene in a recording, read back with rosbags (an independent reader): the
markers of a one-process ``simulate.sh --visualize`` run match a forward kinematics composed
here from the recorded joint states and pose (link poses to 1e-9), the links chain end to end,
the arrows show the recorded thrust, the ghost the recorded reference, ``/tf`` poses the URDF
there too; a lockstep pipeline
(visualizer node + recorder) writes the same marker bytes at the same log times, the URDF at
the run's start, and every per-tick topic still has one message per tick."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rosbags.highlevel import AnyReader

from aiauv_control.laws import law_class
from aiauv_description.messages.topics import lockstep_tick_topics
from aiauv_description.vehicle import load_vehicle
from aiauv_description.visualization.scene import load_visualizer_params
from aiauv_observers.estimators import estimator_class

pytestmark = pytest.mark.ros

SPEC = load_vehicle()
P = load_visualizer_params()
MARKERS, URDF = '/aiauv/visualization/vehicle', '/robot_description'
DURATION = 3.0
#: The two runs of test_lockstep_equivalence's first case (conftest ``script_runs``: one pair
#: of runs serves both files): the default scenario and law, ground truth as the estimate.
ARGS = ['--law', 'gsta', '--estimator', 'ground_truth', '--duration', str(DURATION),
        '--seed', '7']


def _read(path: Path):
    """topic -> [(log time ns, decoded message, raw bytes)], and the per-topic counts."""
    out: dict = {}
    with AnyReader([path]) as r:
        counts = {c.topic: c.msgcount for c in r.connections}
        for c, t, raw in r.messages(connections=r.connections):
            out.setdefault(c.topic, []).append((t, r.deserialize(raw, c.msgtype), bytes(raw)))
    return out, counts


# --- an independent forward kinematics (rotation matrices composed by hand) ---------------
def _rot_q(x, y, z, w):
    n = np.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _rot_axis(axis: str, a: float):
    c, s = np.cos(a), np.sin(a)
    return {'x': np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
            'y': np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
            'z': np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])}[axis]


def _chain(p, quat, q):
    """(R, origin) of every link frame, link centres, thruster (position, direction)."""
    R, o = [_rot_q(*quat)], [np.asarray(p, float)]
    for k, jt in enumerate(SPEC.joints):
        o.append(o[jt.parent] + R[jt.parent] @ jt.placement)
        R.append(R[jt.parent] @ _rot_axis(jt.axis, q[k]))
    centres = [o[i] + R[i] @ lk.centre for i, lk in enumerate(SPEC.links)]
    thr = [(o[t.link] + R[t.link] @ t.position, R[t.link] @ (t.direction / np.linalg.norm(
        t.direction))) for t in SPEC.thrusters]
    return R, centres, thr


def _pose(m):
    o = m.pose.orientation
    return (np.array([m.pose.position.x, m.pose.position.y, m.pose.position.z]),
            _rot_q(o.x, o.y, o.z, o.w))


def _check_links(markers, p, quat, q):
    R, centres, _ = _chain(p, quat, q)
    for i, m in enumerate(markers):
        pos, Rm = _pose(m)
        np.testing.assert_allclose(pos, centres[i], atol=1e-9)
        np.testing.assert_allclose(Rm[:, 2], R[i][:, 0], atol=1e-9)     # z = link axis
        np.testing.assert_allclose(Rm @ _rot_axis('y', -np.pi / 2), R[i], atol=1e-9)
        d = 2.0 * SPEC.links[i].radius
        np.testing.assert_allclose([m.scale.x, m.scale.y, m.scale.z],
                                   [d, d, SPEC.links[i].length], rtol=1e-12)
    for jt in SPEC.joints:   # the distal end of each link is the proximal end of the next
        (pa, Ra), (pb, Rb) = _pose(markers[jt.parent]), _pose(markers[jt.child])
        end = pa + 0.5 * SPEC.links[jt.parent].length * Ra[:, 2]
        start = pb - 0.5 * SPEC.links[jt.child].length * Rb[:, 2]
        np.testing.assert_allclose(end, start, atol=1e-9)


def _fields(m) -> tuple:
    """What a marker draws (its identity, pose, size and colour), for exact comparison."""
    p, o, c = m.pose.position, m.pose.orientation, m.color
    return (m.ns, m.id, m.type, m.header.frame_id, m.header.stamp.sec, m.header.stamp.nanosec,
            p.x, p.y, p.z, o.x, o.y, o.z, o.w, m.scale.x, m.scale.y, m.scale.z, c.r, c.g, c.b, c.a)


def _check_scene(topics):
    by_time = {k: {t: msg for t, msg, _ in v} for k, v in topics.items()}
    arrays = topics[MARKERS]
    assert len(arrays) == len(topics['/aiauv/ground_truth/odom'][::P.every_n_ticks])
    trail = []
    for t, arr, _ in arrays:
        stamps = {(m.header.stamp.sec, m.header.stamp.nanosec) for m in arr.markers}
        assert stamps == {divmod(t, 10**9)}                      # log time = marker stamp
        assert {m.header.frame_id for m in arr.markers} == {'world'}
        gt = by_time['/aiauv/ground_truth/odom'][t].pose.pose
        p = [gt.position.x, gt.position.y, gt.position.z]
        quat = [gt.orientation.x, gt.orientation.y, gt.orientation.z, gt.orientation.w]
        q = np.array(by_time['/aiauv/joint_states'][t].position)
        f = np.array(by_time['/aiauv/thrusters/state'][t].effort)
        group = {}
        for m in arr.markers:
            group.setdefault(m.ns, []).append(m)
        _check_links(group['links'], p, quat, q)
        _, _, thr = _chain(p, quat, q)
        for j, m in enumerate(group['thrusters']):
            pos, Rm = _pose(m)
            np.testing.assert_allclose(pos, thr[j][0], atol=1e-9)
            np.testing.assert_allclose(Rm[:, 0], np.sign(f[j] or 1.0) * thr[j][1], atol=1e-9)
            assert m.scale.x == pytest.approx(P.arrow_scale * abs(f[j]), rel=1e-12)
        ref = by_time['/aiauv/reference'][t].points[0].transforms[0]
        qd = np.array(by_time['/aiauv/joint_reference'][t].points[0].positions)
        _check_links(group['reference'], [ref.translation.x, ref.translation.y,
                                          ref.translation.z],
                     [ref.rotation.x, ref.rotation.y, ref.rotation.z, ref.rotation.w], qd)
        trail.append(p)
        pts = np.array([[pt.x, pt.y, pt.z] for pt in group['trail'][0].points])
        np.testing.assert_allclose(pts, trail[-P.trail_length:], atol=0)
    thrust = np.concatenate([np.array(m.effort) for _, m, _ in topics['/aiauv/thrusters/state']])
    # the arrows were checked on real thrust (the default case holds station with joints
    # on their references: a few mN in its first 3 s, deterministic for the seed)
    assert np.abs(thrust).max() > 1e-3


def _check_tf(topics):
    """/tf (one-process run) poses the URDF where the markers are: world -> link frames
    composed along the tree reproduce the link centres and the thruster origins."""
    by_time = {t: arr for t, arr, _ in topics[MARKERS]}
    assert [t for t, _, _ in topics['/tf']] == sorted(by_time)
    for t, msg, _ in topics['/tf']:
        parent, local = {}, {}
        for tr in msg.transforms:
            assert divmod(t, 10**9) == (tr.header.stamp.sec, tr.header.stamp.nanosec)
            T = np.eye(4)
            r, p = tr.transform.rotation, tr.transform.translation
            T[:3, :3], T[:3, 3] = _rot_q(r.x, r.y, r.z, r.w), [p.x, p.y, p.z]
            parent[tr.child_frame_id], local[tr.child_frame_id] = tr.header.frame_id, T

        def world(frame, parent=parent, local=local):
            return np.eye(4) if frame == 'world' else world(parent[frame]) @ local[frame]
        names = ['base_link'] + [lk.name for lk in SPEC.links[1:]]
        links = [m for m in by_time[t].markers if m.ns == 'links']
        for i, lk in enumerate(SPEC.links):
            T = world(names[i])
            np.testing.assert_allclose(T[:3, :3] @ lk.centre + T[:3, 3], _pose(links[i])[0],
                                       atol=1e-9)
        arrows = [m for m in by_time[t].markers if m.ns == 'thrusters']
        for j, th in enumerate(SPEC.thrusters):
            np.testing.assert_allclose(world(th.name)[:3, 3], _pose(arrows[j])[0], atol=1e-9)


def test_scene_in_the_recordings_matches_the_recorded_state(script_runs):
    script_runs.start('run_pipeline.sh', ARGS)          # meanwhile
    sim, _ = _read(script_runs.result('simulate.sh', ARGS + ['--visualize']) / 'run.mcap')
    _check_scene(sim)
    _check_tf(sim)
    assert [t for t, _, _ in sim[URDF]] == [0]
    assert sim[URDF][0][1].data.startswith('<?xml') and '<robot' in sim[URDF][0][1].data

    pipe, counts = _read(script_runs.result('run_pipeline.sh', ARGS) / 'run.mcap')
    n = int(round(DURATION / 0.01)) + 1
    # the run's per-tick topics (the topic table's, for its estimator and law) keep one
    # message per tick
    for t in lockstep_tick_topics(estimator_class('ground_truth').publishes,
                                  law_class('gsta').diagnostics_topic):
        assert counts.get(t.absolute()) == n, (t.absolute(), counts.get(t.absolute()))
    assert [t for t, _, _ in pipe[URDF]] == [0] and pipe[URDF][0][1].data == sim[URDF][0][1].data
    # the node draws what the one-process run draws, at the same log times: the same bytes
    # (rmw may add up to 3 bytes of trailing slack) as long as it skipped no tick; it may skip
    # (keep-last, off the critical path: rarely, on a loaded machine), and a skipped tick
    # is missing from every later trail, so after one the markers but the trail are compared
    sim_at = {t: (msg, raw) for t, msg, raw in sim[MARKERS]}
    times = [t for t, _, _ in pipe[MARKERS]]
    assert set(times) <= set(sim_at) and len(times) >= 0.8 * len(sim_at), (times, sorted(sim_at))
    skipped = False
    for n, (t, msg, a) in enumerate(pipe[MARKERS]):
        ref, b = sim_at[t]
        skipped = skipped or t != sorted(sim_at)[n]
        if not skipped:
            assert a[:len(b)] == b and len(a) - len(b) < 4
        assert [_fields(m) for m in msg.markers if m.ns != 'trail'] == \
            [_fields(m) for m in ref.markers if m.ns != 'trail']
