"""aiauv_description.messages.markers: the visualization topics' bytes are the standard
serialization of message objects built field by field here (the oracle): equal to mcap_ros2's
encoder byte for byte, read back by rclpy (rmw_fastrtps) as the oracle, and equal to rclpy's
own serialization in every byte rmw initialises (it leaves padding uninitialised)."""
import numpy as np
import pytest
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Pose, Quaternion, Vector3
from mcap_ros2._dynamic import generate_dynamic
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import ColorRGBA, Header, String
from visualization_msgs.msg import Marker, MarkerArray

from aiauv_description import recording as R
from aiauv_description.messages import markers as WM
from aiauv_description.messages import wire as W
from aiauv_description.recording.schemas import full_definition
from aiauv_description.visualization.scene import ARROW, CYLINDER, LINE_STRIP
from aiauv_description.visualization.scene import Marker as Mk


def _f32(v):
    """float32 values as Python floats (ColorRGBA is float32: what a reader gets back)."""
    return [float(np.float32(x)) for x in v]


def _oracle(t, markers, frame='world'):
    ns = int(round(t * 1e9))
    stamp = Time(sec=ns // 10**9, nanosec=ns % 10**9)
    out = []
    for mk in markers:
        p = [float(x) for x in mk.pose]
        m = Marker(header=Header(stamp=stamp, frame_id=frame), ns=mk.ns, id=mk.id,
                   type=mk.type, action=Marker.ADD,
                   pose=Pose(position=Point(x=p[0], y=p[1], z=p[2]),
                             orientation=Quaternion(x=p[3], y=p[4], z=p[5], w=p[6])),
                   scale=Vector3(x=float(mk.scale[0]), y=float(mk.scale[1]),
                                 z=float(mk.scale[2])),
                   color=ColorRGBA(**dict(zip('rgba', _f32(mk.color)))))
        if mk.points is not None:
            m.points = [Point(x=float(a), y=float(b), z=float(c)) for a, b, c in mk.points]
        if mk.colors is not None:
            m.colors = [ColorRGBA(**dict(zip('rgba', _f32(c)))) for c in mk.colors]
        out.append(m)
    return MarkerArray(markers=out)


def _random_markers(rng, n_strip):
    out = []
    # odd string lengths and every marker kind, so each alignment case occurs
    for i, (ns, typ) in enumerate([('links', CYLINDER), ('thrusters', ARROW), ('abc', CYLINDER),
                                   ('trail', LINE_STRIP), ('x', ARROW)]):
        q = rng.normal(size=4)
        pts = cols = None
        if typ == LINE_STRIP:
            pts = rng.normal(size=(n_strip, 3))
            cols = rng.uniform(size=(n_strip, 4))
        out.append(Mk(ns, i, typ, np.concatenate([rng.normal(size=3), q / np.linalg.norm(q)]),
                      rng.uniform(size=3), rng.uniform(size=4), pts, cols))
    return out


@pytest.mark.parametrize('n_strip', [0, 1, 5])
def test_marker_array_is_the_standard_serialization(n_strip):
    rng = np.random.default_rng(n_strip)
    for t in (0.0, 1.23, 456.789):
        markers = _random_markers(rng, n_strip)
        ours, msg = WM.marker_array(t, markers), _oracle(t, markers)
        _same(ours, msg)


def _same(ours, msg):
    assert ours == R.serialize(msg)                              # mcap_ros2, byte for byte
    assert deserialize_message(ours, type(msg)) == msg           # rmw reads ours
    theirs = serialize_message(msg)
    assert len(theirs) >= len(ours)
    assert all(x == y for x, y in zip(ours, theirs) if x)       # rmw's initialised bytes


def test_empty_array_and_string():
    _same(WM.marker_array(2.0, []), MarkerArray())
    for text in ('', 'a', '<robot name="x"/>\n', 'ü' * 7):
        _same(WM.string(text), String(data=text))


def test_stamp_of_the_markers_and_malformed_bytes():
    rng = np.random.default_rng(1)
    data = WM.marker_array(12.34, _random_markers(rng, 2))
    assert WM.marker_array_stamp_ns(data) == 12_340_000_000
    assert WM.marker_array_stamp_ns(WM.marker_array(5.0, [])) is None   # no marker, no stamp
    for cut in (0, 3, 8, 11):
        with pytest.raises(W.InvalidMessage):
            WM.marker_array_stamp_ns(data[:cut])


def test_tf_message_is_its_hand_written_schema():
    """/tf: no rclpy type (tf2_msgs is not on PyPI); mcap_ros2's encoder built from the schema
    text the recordings embed is the oracle, byte for byte."""
    rng = np.random.default_rng(4)
    trs = []
    for parent, child in [('world', 'base_link'), ('base_link', 'link_2'), ('l', 'thruster_1')]:
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        T = np.eye(4)
        T[:3, :3] = _rot(q)
        T[:3, 3] = rng.normal(size=3)
        trs.append((parent, child, T, q))
    ours = WM.tf_message(3.5, [(p, c, T) for p, c, T, _ in trs])
    msg = {'transforms': [
        {'header': {'stamp': {'sec': 3, 'nanosec': 500_000_000}, 'frame_id': p},
         'child_frame_id': c,
         'transform': {'translation': dict(zip('xyz', T[:3, 3].tolist())),
                       'rotation': dict(zip('xyzw', _same_sign(_quat_of(ours, k), q)))}}
        for k, (p, c, T, q) in enumerate(trs)]}
    assert ours == R.encoder('tf2_msgs/msg/TFMessage')(msg)


def _rot(q):
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _quat_of(data, k):
    """The k-th transform's quaternion as written (for its sign and last bits)."""

    dec = generate_dynamic('tf2_msgs/msg/TFMessage', full_definition('tf2_msgs/msg/TFMessage'))
    r = dec['tf2_msgs/msg/TFMessage'](data).transforms[k].transform.rotation
    return np.array([r.x, r.y, r.z, r.w])


def _same_sign(written, q):
    """The written quaternion equals the rotation's to rounding (either sign)."""
    s = 1.0 if written @ q > 0 else -1.0
    np.testing.assert_allclose(written, s * q, atol=1e-12)
    return written.tolist()
