"""Unchecked field access to contract messages, for reports over whole recordings.

The report reads ~10^6 messages of a 900 s recording and wants NaN rows kept (it filters and
counts them itself), so these return the raw floats without :mod:`wire`'s contract checks; they
share its CDR layout helpers. Malformed bytes still raise ``InvalidMessage``.
"""
from __future__ import annotations

import struct
from typing import List, Optional, Tuple

from aiauv_description.messages.wire import (  # the CDR layout helpers of the one conversion module
    D6,
    D7,
    NAMES,
    U32,
    align,
    get_doubles,
    get_string,
    header,
    malformed,
)


# The report reads ~10^6 messages of a 900 s recording and wants NaN rows kept (it filters and
# counts them itself), so these return the raw floats without the contract checks. Malformed
# bytes still raise InvalidMessage.
def odometry_pose(b) -> Tuple[int, tuple]:
    """``(stamp [ns], (x, y, z, qx, qy, qz, qw))`` of an Odometry, unchecked."""
    ns, _frame, o = header(b)
    try:
        _child, o = get_string(b, o)
        return ns, D7.unpack_from(b, align(o, 8))
    except (struct.error, UnicodeDecodeError, IndexError) as exc:
        raise malformed('odometry', exc) from exc


def wrench_values(b) -> Tuple[int, tuple]:
    """``(stamp [ns], (Fx, Fy, Fz, Mx, My, Mz))`` of a WrenchStamped, unchecked."""
    ns, _frame, o = header(b)
    try:
        return ns, D6.unpack_from(b, align(o, 8))
    except struct.error as exc:
        raise malformed('wrench', exc) from exc


def joint_state_fields(b) -> Tuple[int, List[str], tuple, tuple, tuple]:
    """``(stamp [ns], names, position, velocity, effort)`` of a JointState, unchecked."""
    ns, _frame, o = header(b)
    try:
        names, o = NAMES.get(b, o)
        position, o = get_doubles(b, o)
        velocity, o = get_doubles(b, o)
        effort, o = get_doubles(b, o)
    except (struct.error, UnicodeDecodeError, IndexError) as exc:
        raise malformed('joint state', exc) from exc
    return ns, names, position, velocity, effort


def base_reference_pose(b) -> Tuple[int, Optional[tuple]]:
    """``(stamp [ns], (x, y, z, qx, qy, qz, qw))`` of the first transform of the first point
    of a MultiDOFJointTrajectory (None if there is none), unchecked."""
    ns, _frame, o = header(b)
    try:
        _names, o = NAMES.get(b, o)
        o = align(o, 4)
        # no point, or a point without a transform (the count after the point count)
        if U32.unpack_from(b, o)[0] == 0 or U32.unpack_from(b, o + 4)[0] == 0:
            return ns, None
        return ns, D7.unpack_from(b, align(o + 8, 8))
    except (struct.error, UnicodeDecodeError, IndexError) as exc:
        raise malformed('reference', exc) from exc


def joint_trajectory_positions(b) -> Tuple[int, List[str], Optional[tuple]]:
    """``(stamp [ns], joint_names, positions of the first point)`` (None without a point),
    unchecked."""
    ns, _frame, o = header(b)
    try:
        names, o = NAMES.get(b, o)
        o = align(o, 4)
        (n,) = U32.unpack_from(b, o)
        if n == 0:
            return ns, names, None
        positions, _o = get_doubles(b, o + 4)
    except (struct.error, UnicodeDecodeError, IndexError) as exc:
        raise malformed('joint trajectory', exc) from exc
    return ns, names, positions
