"""Message objects of the topics (ROS plumbing): wire's builders and parsers behind rclpy's
(de)serialization, for tests and for callbacks that receive objects.

Each object form (``odometry``, ``odometry_to_arrays``, ...) is
:mod:`aiauv_description.messages.wire`'s function of the same name, with the same arguments,
return values and :class:`InvalidMessage` rejections, on a message object instead of CDR bytes.
The topic table's names (``TOPICS``, ``to_stamp``, ...) of
:mod:`aiauv_description.messages.objects` are here too, so that one import serves a test.
"""
from __future__ import annotations

from typing import Any, Callable

from geometry_msgs.msg import PoseStamped, WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory

from aiauv_description.messages import wire
from aiauv_description.messages.objects import *  # noqa: F403  (the table, frames, stamps)
from aiauv_description.messages.objects import __all__ as _TABLE_NAMES
from aiauv_description.messages.objects import type_name

__all__ = list(_TABLE_NAMES) + [
    'clock', 'odometry', 'pose_stamped', 'joint_state', 'wrench_stamped', 'base_reference',
    'joint_trajectory', 'odometry_to_arrays', 'pose_stamped_to_arrays', 'joint_state_to_arrays',
    'wrench_to_array', 'base_reference_to_arrays', 'joint_trajectory_to_arrays']


def _builder(name: str, cls: type) -> Callable[..., Any]:
    def build(*args: Any, **kwargs: Any) -> Any:
        return deserialize_message(getattr(wire, name)(*args, **kwargs), cls)
    build.__name__ = build.__qualname__ = name
    build.__doc__ = (f'``{type_name(cls)}`` object of '
                     f':func:`aiauv_description.messages.wire.{name}` (same arguments).')
    return build


def _parser(name: str) -> Callable[..., Any]:
    def parse(msg: Any, *args: Any, **kwargs: Any) -> Any:
        return getattr(wire, name)(serialize_message(msg), *args, **kwargs)
    parse.__name__ = parse.__qualname__ = name
    parse.__doc__ = (f':func:`aiauv_description.messages.wire.{name}` of a message object (same '
                     f'further arguments, results and InvalidMessage).')
    return parse


clock = _builder('clock', Clock)
odometry = _builder('odometry', Odometry)
pose_stamped = _builder('pose_stamped', PoseStamped)
joint_state = _builder('joint_state', JointState)
wrench_stamped = _builder('wrench_stamped', WrenchStamped)
base_reference = _builder('base_reference', MultiDOFJointTrajectory)
joint_trajectory = _builder('joint_trajectory', JointTrajectory)

odometry_to_arrays = _parser('odometry_to_arrays')
pose_stamped_to_arrays = _parser('pose_stamped_to_arrays')
joint_state_to_arrays = _parser('joint_state_to_arrays')
wrench_to_array = _parser('wrench_to_array')
base_reference_to_arrays = _parser('base_reference_to_arrays')
joint_trajectory_to_arrays = _parser('joint_trajectory_to_arrays')
