"""Diagnostics counters, the lockstep ready report and the plant's ready barrier.

Every node publishes its counters on ``/diagnostics`` once per second of simulated time
(contract: recorded, nobody waits for them). In a pipeline run the launcher sets the ready
handshake :data:`READY_ENV`; until its first tick each node then reports whether all of its
endpoints have matched their peers, and the plant (:class:`ReadyBarrier`) sends tick 0 only
when every node has: the ROS graph shows an endpoint seconds before DDS matches it under load,
and a VOLATILE first message sent before the match would be lost.
"""
from __future__ import annotations

import json
import math
import os
import time
from typing import Dict, Iterable, List, Optional, Sequence, Tuple

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.expand_topic_name import expand_topic_name
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from aiauv_description.messages.objects import DIAGNOSTICS_TOPIC, to_stamp
from aiauv_description.ros.params import ParameterError

#: Environment variable with the lockstep ready handshake of a pipeline run (set by the
#: launcher, JSON): ``{"subscribers": {topic: N}, "publishers": {topic: N}, "nodes": [fqn]}``.
READY_ENV = 'AIAUV_READY'

_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


def reliable_matched(node: Node, pub) -> int:
    """Matched subscriptions of ``pub`` that are reliable, i.e. not a viewer's.

    Viewers (the visualizer, the live view) subscribe best effort and must not stand in for
    a real consumer at the ready barrier. DDS reports only a total match count, so the
    best-effort readers the graph knows are taken off it, and the result never exceeds the
    reliable readers the graph knows (a viewer matched before the graph lists it is then not
    counted as a consumer either).
    """
    infos = node.get_subscriptions_info_by_topic(pub.topic_name)
    reliable = sum(1 for i in infos if i.qos_profile.reliability == ReliabilityPolicy.RELIABLE)
    return min(pub.get_subscription_count() - (len(infos) - reliable), reliable)


def reliable_subscribers(node: Node, topic: str) -> int:
    """Reliable subscriptions of ``topic`` in the graph (viewers' best-effort ones left out)."""
    return sum(1 for i in node.get_subscriptions_info_by_topic(topic)
               if i.qos_profile.reliability == ReliabilityPolicy.RELIABLE)


def ready_spec() -> Optional[dict]:
    """The parsed :data:`READY_ENV` handshake, or None outside a pipeline run."""
    text = os.environ.get(READY_ENV)
    if not text:
        return None
    try:
        spec = json.loads(text)
    except ValueError as exc:
        raise ParameterError(f'environment {READY_ENV}: not JSON: {exc}') from exc
    return spec if isinstance(spec, dict) else None


class Diagnostics:
    """Counters of one node, published on ``/diagnostics`` once per second of (sim) time.

    ``count('rejected_wrench')`` increments a counter, ``tick(t)`` publishes when ``t`` [s]
    crosses the next whole second. The status is WARN while any counter but ``published``
    is non-zero (the report lists them).
    """

    def __init__(self, node: Node, keys: Iterable[str], hardware_id: str = 'aiauv'):
        self._node = node
        self.counters: Dict[str, int] = {k: 0 for k in keys}
        self.pub = node.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC[0], _QOS)
        self._next = 0.0
        self._hardware_id = hardware_id
        self._ready_spec = ready_spec()
        # until the first tick, every 0.25 s of wall time
        self._ready_timer = None if self._ready_spec is None else node.create_timer(
            0.25, self._report_ready, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def unmatched(self) -> List[str]:
        """Endpoints of this node that have not yet matched the peers the run expects."""
        spec = self._ready_spec or {}
        need_subs, need_pubs = spec.get('subscribers', {}), spec.get('publishers', {})
        missing = []
        for pub in self._node.publishers:
            n = need_subs.get(pub.topic_name, 0)
            if n and (have := reliable_matched(self._node, pub)) < n:
                missing.append(f'{pub.topic_name} ({have}/{n} subscribers)')
        for sub in self._node.subscriptions:
            n = need_pubs.get(sub.topic_name, 0)
            if n and sub.get_publisher_count() < n:
                missing.append(f'{sub.topic_name} ({sub.get_publisher_count()}/{n} publishers)')
        return missing

    def expected_publishers(self, topic: str) -> int:
        """Publishers the run expects on ``topic`` (the contract has one per topic)."""
        return int((self._ready_spec or {}).get('publishers', {}).get(topic, 1))

    def _publish(self, values: Sequence[Tuple[str, str]], message: str, level,
                 t: Optional[float] = None, suffix: str = '') -> None:
        name = self._node.get_fully_qualified_name() + (f'/{suffix}' if suffix else '')
        if isinstance(level, int):              # a `byte` field: 0 OK, 1 WARN, 2 ERROR
            level = bytes((level,))
        status = DiagnosticStatus(level=level, name=name, message=message,
                                  hardware_id=self._hardware_id,
                                  values=[KeyValue(key=k, value=v) for k, v in values])
        msg = DiagnosticArray(status=[status])
        if t is not None:
            msg.header.stamp = to_stamp(t)
        self.pub.publish(msg)

    def status(self, suffix: str, level: int, message: str, values: Sequence[Tuple[str, str]],
               t: Optional[float] = None) -> None:
        """Publish a status of its own, named ``<node>/<suffix>`` (beside the counters)."""
        self._publish(values, message, level, t, suffix)

    def _report_ready(self) -> None:
        missing = self.unmatched()
        self._publish([('ready', 'false' if missing else 'true'),
                       ('unmatched', '; '.join(missing))],
                      'waiting' if missing else 'ready', DiagnosticStatus.OK)

    def count(self, key: str, n: int = 1) -> int:
        """Add ``n`` to counter ``key`` and return its new value."""
        self.counters[key] = self.counters.get(key, 0) + n
        return self.counters[key]

    def tick(self, t: float, force: bool = False) -> None:
        """Publish the counters if ``t`` [s] reached the next whole second (or ``force``)."""
        if self._ready_timer is not None:          # the run has started: no more ready reports
            self._node.destroy_timer(self._ready_timer)
            self._ready_timer = None
        if not force and t + 1e-9 < self._next:
            return
        self._next = math.floor(t + 1e-9) + 1.0
        bad = any(v > 0 for k, v in self.counters.items() if k != 'published')
        self._publish([(k, str(v)) for k, v in sorted(self.counters.items())], 'counters',
                      DiagnosticStatus.WARN if bad else DiagnosticStatus.OK, t)


class ReadyBarrier:
    """The plant's lockstep start: tick 0 only once the run's graph has matched.

    Passed when every topic of ``topics`` (``(name, N)``: a publisher and N subscribers) is in
    the graph, the node's own endpoints on them are matched, every node of the handshake
    (:data:`READY_ENV`) reports ready, and then ``settle`` s of wall time have passed.
    :meth:`poll` returns True once passed, raises ``SystemExit`` naming what is unmatched
    after ``timeout`` s.
    """

    def __init__(self, node: Node, diag: Diagnostics, topics: Sequence[str],
                 settle: float, timeout: float):
        self._node, self._diag = node, diag
        self.settle, self.timeout = settle, timeout
        self.topics: List[Tuple[str, int]] = []
        for entry in topics:   # 'topic' or 'topic:N' (N subscribers, the recorder counted)
            name, _, n = entry.partition(':')
            if n and not n.isdigit():
                raise ParameterError(f"parameter 'ready_topics': {entry!r}: expected 'topic' "
                                     "or 'topic:N' with N subscribers")
            self.topics.append((expand_topic_name(name, node.get_name(), node.get_namespace()),
                                int(n) if n else 1))
        spec = ready_spec()
        self._nodes: Dict[str, bool] = {n: False for n in (spec or {}).get('nodes', [])}
        self._handshake = spec is not None
        self._sub = node.create_subscription(DiagnosticArray, DIAGNOSTICS_TOPIC[0],
                                             self._on_report, _QOS) if self._handshake else None
        self._started = time.monotonic()
        self._ready_since: Optional[float] = None
        self._last_warn = -1e9

    def _on_report(self, msg: DiagnosticArray) -> None:
        for st in msg.status:
            if st.name in self._nodes:
                vals = {kv.key: kv.value for kv in st.values}
                if 'ready' in vals:
                    self._nodes[st.name] = vals['ready'] == 'true'

    def unmatched(self) -> List[str]:
        """What still lacks a publisher, a subscriber or a match."""
        node = self._node
        missing = [f'node {n}' for n, ok in self._nodes.items() if not ok]
        if self._handshake:
            missing += self._diag.unmatched()
        own_pubs = {p.topic_name: p for p in node.publishers}
        own_subs = {s.topic_name: s for s in node.subscriptions}
        for topic, n_subs in self.topics:
            if node.count_publishers(topic) < 1 or reliable_subscribers(node, topic) < n_subs \
                    or (topic in own_pubs and own_pubs[topic].get_subscription_count() < 1) \
                    or (topic in own_subs and own_subs[topic].get_publisher_count() < 1):
                missing.append(topic)
        return missing

    def poll(self) -> bool:
        """Call every few ms of wall time until it returns True."""
        now = time.monotonic()
        if self._ready_since is None:
            missing = self.unmatched()
            if not missing:
                self._ready_since = now
                return False
            if now - self._last_warn > 1.0:
                self._last_warn = now
                self._node.get_logger().warning(f'ready barrier: waiting for {missing}')
            if now - self._started > self.timeout:
                text = (f'ready barrier not passed after {self.timeout:g} s (ready_timeout): '
                        f'still unmatched {missing}')
                self._node.get_logger().error(text)
                raise SystemExit(text)
            return False
        if now - self._ready_since < self.settle:
            return False
        if self._sub is not None:   # passed: no more reports wanted (nor garbage deserialized
            self._node.destroy_subscription(self._sub)    # from a foreign /diagnostics)
            self._sub = None
        return True
