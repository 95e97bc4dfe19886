"""Replayer (executable ``replayer``, ``scripts/replay.sh``): republish an MCAP recording.

``replay.sh FILE.mcap [--rate R] [--topics T ...] [--delay S] [--wait-subscribers] [--isolated]``

The replay is for the user's own tools (rviz, Foxglove, ``ros2 topic echo``), so it publishes
on the caller's ``ROS_DOMAIN_ID`` (0 when unset) with the caller's discovery range;
``--isolated`` (handled by ``replay.sh``) keeps the scripts' own localhost-only domain instead.
The domain used is printed first.

The recorded CDR bytes are published unchanged (``Publisher.publish(bytes)``), each type
taken from its channel's schema name (``pkg/msg/Type``, imported as the Python class).
Timing: the message with log time t goes out at wall time T0 + (t − t_first)/R, so the
original timing is kept, scaled by R. ``/clock`` comes from the recording's ``/clock`` if
it has one; otherwise one ``/clock`` is published per distinct log time, before the
messages of that time (so sim-time subscribers see time advance as in the run).

The file is streamed (a killed, truncated recording replays up to its last chunk); a
small reorder window sorts messages by log time, since a lockstep recording may hold a
message slightly after one of a later tick.
"""
from __future__ import annotations

import argparse
import heapq
import os
import sys
import time
from typing import Dict, Iterator, List, Optional, Sequence, Tuple

import rclpy
from builtin_interfaces.msg import Time
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from aiauv_description import recording
from aiauv_description.ros.node import contract_qos

#: Reorder window [ns of log time]: messages are released in log-time order once the file
#: has advanced this far past them.
REORDER_WINDOW_NS = 1_000_000_000


def ordered_messages(path: str, topics: Optional[Sequence[str]] = None,
                     contents: Optional[recording.StreamContents] = None
                     ) -> Iterator[Tuple[int, str, bytes]]:
    """``(log_time_ns, topic, cdr_bytes)`` in log-time order (stable within a time)."""
    contents = contents if contents is not None else recording.StreamContents()
    heap: List[Tuple[int, int, str, bytes]] = []
    for seq, (rec, ch) in enumerate(recording.channel_records(path, topics or None, contents)):
        heapq.heappush(heap, (rec.log_time, seq, ch.topic, rec.data))
        while heap and heap[0][0] < rec.log_time - REORDER_WINDOW_NS:
            t, _, topic, data = heapq.heappop(heap)
            yield t, topic, data
    for t, _, topic, data in sorted(heap):   # the rest, in the order the heap pops it
        yield t, topic, data


def channel_types(path: str) -> Dict[str, str]:
    """Topic → ``pkg/msg/Type`` of every channel of a file (streaming pass)."""
    contents = recording.scan(path)
    return {ch.topic: contents.schemas[ch.schema_id].name
            for ch in contents.channels.values() if ch.schema_id in contents.schemas}


class Replayer(Node):
    """Publishers for the replayed topics and the timed publishing loop."""

    def __init__(self, path: str, rate: float, types: Dict[str, str], qos_mode: str):
        super().__init__('replayer')
        self.path, self.rate, self.types = path, rate, types
        self.topics = list(types)
        qos = contract_qos(qos_mode)
        self.pubs = {t: self.create_publisher(recording.message_class(ty), t, qos)
                     for t, ty in types.items()}
        self.synth_clock = '/clock' not in types
        if self.synth_clock:
            self.pubs['/clock'] = self.create_publisher(Clock, '/clock', qos)
        self.published: Dict[str, int] = {t: 0 for t in self.pubs}

    def wait_for_subscribers(self, timeout_s: float) -> bool:
        """Wait until every replayed topic has a subscriber (bounded by ``timeout_s``)."""
        t_end = time.monotonic() + timeout_s
        while time.monotonic() < t_end:
            if all(p.get_subscription_count() > 0 for t, p in self.pubs.items()
                   if t in self.types):
                return True
            time.sleep(0.05)
        return False

    def play(self) -> int:
        """Publish every message at its scaled time; returns the number published."""
        t0_wall: Optional[float] = None
        t0_log = 0
        last_clock: Optional[int] = None
        n = 0
        for t_log, topic, data in ordered_messages(self.path, self.topics):
            if t0_wall is None:
                t0_wall, t0_log = time.monotonic(), t_log
            due = t0_wall + (t_log - t0_log) * 1e-9 / self.rate
            delay = due - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            if self.synth_clock and t_log != last_clock:
                sec, nsec = divmod(int(t_log), 1_000_000_000)   # exact ns (not float s)
                self.pubs['/clock'].publish(Clock(clock=Time(sec=sec, nanosec=nsec)))
                self.published['/clock'] += 1
                last_clock = t_log
            self.pubs[topic].publish(bytes(data))
            self.published[topic] += 1
            n += 1
        return n


def parse_args(argv: Sequence[str]) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog='replay.sh', description='Republish an MCAP recording '
                                'with its original timing (scaled by --rate) and /clock.')
    p.add_argument('file', help='the .mcap recording')
    p.add_argument('--rate', type=float, default=1.0, help='time scale: 2 = twice as fast')
    p.add_argument('--topics', nargs='+', default=None, help='replay only these topics')
    p.add_argument('--delay', type=float, default=1.0,
                   help='wall time [s] to wait before the first message (discovery)')
    p.add_argument('--wait-subscribers', action='store_true',
                   help='wait (up to 10 s) until every replayed topic has a subscriber')
    p.add_argument('--qos', choices=['realtime', 'lockstep'], default='realtime',
                   help='contract QoS of the publishers (default realtime: keep-last 50)')
    p.add_argument('--isolated', action='store_true',
                   help="publish in the scripts' localhost-only domain (the caller's "
                   "ROS_DOMAIN_ID if set, else one of their own) instead of the caller's domain "
                   "and discovery range (replay.sh sets the environment)")
    a = p.parse_args(list(argv))
    if not a.rate > 0.0:
        p.error(f'--rate must be > 0, got {a.rate}')
    if a.delay < 0.0:
        p.error(f'--delay must be >= 0, got {a.delay}')
    return a


def replayed_types(path: str, topics: Optional[Sequence[str]]) -> Dict[str, str]:
    """Topic → type of the topics to replay (all, or ``topics``); SystemExit naming any
    topic the file does not have."""
    types = channel_types(path)
    if not topics:
        return types
    missing = [t for t in topics if t not in types]
    if missing:
        raise SystemExit(f'replay: topics not in {path}: {missing}')
    return {t: types[t] for t in topics}


def main(args: Optional[List[str]] = None) -> int:
    argv = sys.argv if args is None else args
    a = parse_args(rclpy.utilities.remove_ros_args(argv)[1:])
    print(f"replay: ROS domain {os.environ.get('ROS_DOMAIN_ID') or '0'}, discovery range "
          f"{os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE') or 'default'}"
          f"{' (isolated)' if a.isolated else ''}", flush=True)
    try:   # the file and topics are checked before joining the ROS graph
        types = replayed_types(a.file, a.topics)
    except FileNotFoundError as exc:
        print(f'error: {exc}', file=sys.stderr)
        return 2
    except SystemExit as exc:
        print(f'error: {exc.code}', file=sys.stderr)
        return 2
    rclpy.init(args=argv)
    node = None
    try:
        node = Replayer(a.file, a.rate, types, a.qos)
        if a.wait_subscribers and not node.wait_for_subscribers(10.0):
            node.get_logger().warn('not every topic has a subscriber; replaying anyway')
        time.sleep(a.delay)
        n = node.play()
        time.sleep(0.2)  # let reliable writers hand over the last samples
        node.get_logger().info(f'replayed {n} messages from {a.file} at rate {a.rate}')
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
