"""The topics' message classes (from the topic table), frames and stamps. No rclpy here.

The conversions themselves live in one place, :mod:`aiauv_description.messages.wire` (CDR bytes ↔
numpy), used by the nodes and the one-process run alike. Their object forms (``odometry``,
``odometry_to_arrays``, ...: rclpy message objects, through rclpy's serialization) are ROS
plumbing: :mod:`aiauv_description.ros.message_objects`.
"""
from __future__ import annotations

from typing import Dict, Tuple

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, WrenchStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, String
from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory
from visualization_msgs.msg import MarkerArray

from aiauv_description.messages.topics import BY_KEY, TABLE
from aiauv_description.messages.wire import BASE_FRAME, WORLD_FRAME, InvalidMessage

__all__ = ['BASE_FRAME', 'WORLD_FRAME', 'InvalidMessage', 'TOPICS', 'CLOCK_TOPIC',
           'DIAGNOSTICS_TOPIC', 'ROBOT_DESCRIPTION_TOPIC', 'type_name', 'to_stamp',
           'from_stamp', 'stamp_ns']

#: Message classes of the topic table's types.
_CLASSES = {f'{c.__module__.split(".")[0]}/msg/{c.__name__}': c for c in (
    Odometry, JointState, PoseStamped, JointTrajectory, MultiDOFJointTrajectory, WrenchStamped,
    DiagnosticArray, MarkerArray, Clock, String, Bool)}
#: Topics relative to the vehicle namespace (default ``/aiauv``), from the topic table
#: (:mod:`aiauv_description.messages.topics`): key → (name, type).
TOPICS: Dict[str, Tuple[str, type]] = {t.key: (t.name, _CLASSES[t.type]) for t in TABLE
                                       if not t.name.startswith('/')}
#: Global topics.
CLOCK_TOPIC = (BY_KEY['clock'].name, Clock)
DIAGNOSTICS_TOPIC = (BY_KEY['diagnostics'].name, DiagnosticArray)
#: The URDF, once, transient local (as robot_state_publisher publishes it).
ROBOT_DESCRIPTION_TOPIC = (BY_KEY['robot_description'].name, String)


def type_name(msg_type: type) -> str:
    """``nav_msgs/msg/Odometry`` for the class ``Odometry``."""
    mod = msg_type.__module__.split('.')[0]
    return f'{mod}/msg/{msg_type.__name__}'


def to_stamp(t: float) -> Time:
    """Seconds → ``builtin_interfaces/Time``, rounded to the nanosecond (as wire's stamps)."""
    ns = int(round(float(t) * 1e9))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def from_stamp(stamp: Time) -> float:
    """``builtin_interfaces/Time`` → seconds (the same float as ``wire.stamp``)."""
    return stamp.sec + stamp.nanosec * 1e-9


def stamp_ns(stamp: Time) -> int:
    """``builtin_interfaces/Time`` → integer nanoseconds (exact)."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec
