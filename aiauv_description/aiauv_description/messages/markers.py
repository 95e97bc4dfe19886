"""CDR bytes of the visualization topics: ``visualization_msgs/MarkerArray``,
``std_msgs/String`` (the URDF on ``/robot_description``) and ``tf2_msgs/TFMessage`` (``/tf``).

Part of :mod:`aiauv_description.messages.wire` (the one implementation of the message conversions,
same layout rules and helpers), in a module of its own only because ``wire.py`` is at the
project's module-size limit. Builders only: nothing of the project reads these topics back
(viewers and the tests decode them with their own readers) but the recorder, which needs the
stamp of the markers (:func:`marker_array_stamp_ns`: a MarkerArray has no header of its
own). Checked byte for byte against rclpy's serialization of equal message objects
(``test_wire_markers.py``).
"""
from __future__ import annotations

import struct
from typing import Dict, Optional, Sequence, Tuple

import numpy as np

from ..rotations import rot_to_quat
from .wire import D7, ENCAP, TIME, U32, WORLD_FRAME, InvalidMessage, pad, put_string, put_time

_I3 = struct.Struct('<3i')
_D3 = struct.Struct('<3d')
_F4 = struct.Struct('<4f')


def _tail() -> bytes:
    """A Marker's fields after ``colors``, all empty (texture_resource, texture, uv
    coordinates, text, mesh_resource, mesh_file, mesh_use_embedded_materials = False).

    They start 4-aligned and hold nothing wider than 4 bytes, so their bytes do not depend
    on where they start: built once."""
    buf = bytearray(ENCAP)
    put_string(buf, '')                 # texture_resource
    put_time(buf, 0.0)                  # texture.header.stamp
    put_string(buf, '')                 # texture.header.frame_id
    put_string(buf, '')                 # texture.format
    pad(buf, 4)
    buf += U32.pack(0)                  # texture.data
    buf += U32.pack(0)                  # uv_coordinates
    put_string(buf, '')                 # text
    put_string(buf, '')                 # mesh_resource
    put_string(buf, '')                 # mesh_file.filename
    pad(buf, 4)
    buf += U32.pack(0)                  # mesh_file.data
    buf += b'\x00'                       # mesh_use_embedded_materials
    return bytes(buf[4:])


_TAIL = _tail()


_IDENT: Dict[Tuple[str, str, int, int], bytes] = {}


def _ident(frame_id: str, ns: str, mid: int, mtype: int) -> bytes:
    """frame_id, ns, id, type, action ADD: after the 4-aligned stamp, 4-byte items only, so
    their bytes do not depend on where they start (cached: a viewer's markers keep them)."""
    key = (frame_id, ns, mid, mtype)
    blob = _IDENT.get(key)
    if blob is None:
        tmp = bytearray(ENCAP)
        put_string(tmp, frame_id)
        put_string(tmp, ns)
        pad(tmp, 4)
        tmp += _I3.pack(mid, mtype, 0)
        blob = bytes(tmp[4:])
        if len(_IDENT) > 1024:
            _IDENT.clear()
        _IDENT[key] = blob
    return blob


def marker_array(t: float, markers: Sequence, frame_id: str = WORLD_FRAME) -> bytes:
    """``visualization_msgs/MarkerArray`` of :class:`aiauv_description.visualization.scene.Marker`
    objects, every header stamped ``t`` [s] in ``frame_id``; action ADD, lifetime 0 (until
    replaced), not frame-locked."""
    buf = bytearray(ENCAP)
    buf += U32.pack(len(markers))
    for mk in markers:
        put_time(buf, t)
        buf += _ident(frame_id, mk.ns, int(mk.id), int(mk.type))
        pad(buf, 8)
        buf += D7.pack(*[float(x) for x in mk.pose[0:7]])
        buf += _D3.pack(*[float(x) for x in mk.scale[0:3]])
        buf += _F4.pack(*[float(x) for x in mk.color[0:4]])
        buf += bytes(8)                                        # lifetime 0
        buf += b'\x00'                                         # frame_locked
        pts = mk.points
        pad(buf, 4)
        buf += U32.pack(0 if pts is None else len(pts))
        if pts is not None and len(pts):
            pad(buf, 8)
            buf += np.ascontiguousarray(pts, dtype='<f8').reshape(-1, 3).tobytes()
        cols = mk.colors
        pad(buf, 4)
        buf += U32.pack(0 if cols is None else len(cols))
        if cols is not None and len(cols):
            buf += np.ascontiguousarray(cols, dtype='<f4').reshape(-1, 4).tobytes()
        buf += _TAIL
    return bytes(buf)


def tf_message(t: float, transforms: Sequence) -> bytes:
    """``tf2_msgs/TFMessage`` of ``(parent, child, parent_T_child 4x4)`` triples, all stamped
    ``t`` [s] (its schema is written by hand: ``recording.schemas.HAND_DEFINITIONS``)."""
    buf = bytearray(ENCAP)
    buf += U32.pack(len(transforms))
    for parent, child, T in transforms:
        put_time(buf, t)
        put_string(buf, parent)
        put_string(buf, child)
        pad(buf, 8)
        buf += _D3.pack(*[float(x) for x in T[0:3, 3]])
        buf += struct.pack('<4d', *[float(x) for x in rot_to_quat(T[0:3, 0:3])])
    return bytes(buf)


def marker_array_stamp_ns(b) -> Optional[int]:
    """Header stamp [ns] of the first marker of a MarkerArray (None: no marker); raises
    InvalidMessage on malformed bytes."""
    try:
        if len(b) < 8 or b[0] != 0 or b[1] != 1:
            raise InvalidMessage('not little-endian CDR (encapsulation header)')
        (n,) = U32.unpack_from(b, 4)
        if n == 0:
            return None
        sec, nsec = TIME.unpack_from(b, 8)
    except struct.error as exc:
        raise InvalidMessage(f'marker array: malformed CDR ({exc})') from exc
    return sec * 1_000_000_000 + nsec


def string(text: str) -> bytes:
    """``std_msgs/String``."""
    buf = bytearray(ENCAP)
    put_string(buf, text)
    return bytes(buf)
