"""Recorder node (executable ``recorder``): every contract topic into one MCAP file.

Thin wrapper around :mod:`aiauv_description.recording`: raw subscriptions (the CDR bytes
off the wire are written unchanged, no deserialize/serialize round trip), the contract's
QoS, and the log-time rule of the mode:

- ``lockstep``: the tick the message belongs to, by the contract's rule "the n-th message
  on a topic belongs to tick n" (:class:`~aiauv_description.recording.TickAligner`);
  ``/diagnostics`` and ``/aiauv/setpoint`` (not one per tick) get the latest ``/clock``,
  ``/aiauv/thrusters/health`` (event-driven, stamped with its tick) its stamp;
  the visualizer's markers (every N ticks, keep-last: not one per tick) get the stamp of
  their markers, the URDF on ``/robot_description`` the run's first tick.
- ``realtime``: the wall-clock receive time (the rmw's reception timestamp of the sample,
  so reading in batches does not shift it). Drops are counted from the rmw's
  message-lost events and from gaps in the publication sequence numbers, counted per
  publisher (:class:`~aiauv_description.recording.sequence.SequenceGaps`: rclpy's message
  info has no publisher id, so the streams are told apart by their numbers and times), and
  published on ``/diagnostics`` (counters ``received``, ``lost_events``, ``sequence_gaps``,
  ``publisher_streams``: the publisher streams seen on all topics). The URDF
  gets the recorder's start.

``/robot_description`` is subscribed transient local (reliable, depth 1), as it is published,
so the URDF is recorded whenever the recorder joins.

Publish time is the header stamp (the ``/clock`` value for ``/clock``).

Shutdown: SIGINT and SIGTERM (also when Ctrl-C reaches the whole process group) set a
flag; the spin loop drains what is queued, writes the summary and closes the file. SIGKILL
cannot be caught: the file is then readable by a streaming reader up to its last chunk
(chunks close every ``flush_period_s``) and ``scripts/recover.sh`` re-indexes it.
"""
from __future__ import annotations

import cProfile
import gc
import json
import os
import signal
import sys
import time
from pathlib import Path
from typing import Dict, List, Optional

import rclpy
import yaml
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from aiauv_description import recording
from aiauv_description.messages import markers as wire_markers
from aiauv_description.messages import wire
from aiauv_description.messages.objects import InvalidMessage
from aiauv_description.messages.topics import TABLE
from aiauv_description.recording.sequence import SequenceGaps
from aiauv_description.ros.diagnostics import Diagnostics
from aiauv_description.ros.node import (
    CPU_REPORT_ENV,
    LATCHED_QOS,
    PROFILE_ENV,
    contract_qos,
    declare_parameters,
    make_executor,
)
from aiauv_description.ros.node_args import node_options
from aiauv_description.ros.params import ParameterError, node_specs, require
from aiauv_description.vehicle import package_config

#: Recorded topics relative to the vehicle namespace, from the topic table: name -> type.
NAMESPACED_TOPICS: Dict[str, str] = {t.name: t.type for t in TABLE
                                     if t.recorded and not t.name.startswith('/')}
#: Global recorded topics.
GLOBAL_TOPICS: Dict[str, str] = {t.name: t.type for t in TABLE
                                 if t.recorded and t.name.startswith('/')}
#: Topics logged at their header stamp in lockstep (keep-last, off the critical path: no tick
#: pairing).
STAMP_TOPICS_RELATIVE = tuple(t.name for t in TABLE if t.log_time == 'stamp' and t.qos == 'view')
#: The latched URDF (transient local; logged at the run's start).
DESCRIPTION_TOPIC = next(t.name for t in TABLE if t.log_time == 'start')
#: Topics not published once per tick (their lockstep log time is the latest /clock).
FREE_TOPICS = tuple(t.name for t in TABLE if t.log_time == 'clock')
#: Event topics stamped with the tick they are published at (the plant's thruster health: at
#: tick 0 and when a fault starts): their lockstep log time is their stamp, so the recording
#: does not depend on whether the tick's /clock arrived first (and equals the one-process run's).
EVENT_TOPICS_RELATIVE = tuple(t.name for t in TABLE
                              if t.log_time == 'stamp' and t.qos == 'contract')


def contract_topics(namespace: str = '/aiauv') -> Dict[str, str]:
    """Fully qualified topic → ``pkg/msg/Type`` of every contract topic."""
    ns = '/' + namespace.strip('/') if namespace.strip('/') else ''
    return {**GLOBAL_TOPICS, **{f'{ns}/{rel}': t for rel, t in NAMESPACED_TOPICS.items()}}


def resolve_topics(entries: List[str], namespace: str) -> Dict[str, str]:
    """The ``topics`` parameter → topic → type.

    Each entry is a topic (absolute, or relative to the namespace) of the contract, or
    ``topic:pkg/msg/Type`` for any other topic. An empty list means every contract topic.
    """
    known = contract_topics(namespace)
    if not entries:
        return known
    ns = '/' + namespace.strip('/') if namespace.strip('/') else ''
    out: Dict[str, str] = {}
    for e in entries:
        name, _, type_name = e.partition(':')
        name = name.strip()
        topic = name if name.startswith('/') else f'{ns}/{name}'
        if type_name:
            try:
                recording.split_type(type_name)
            except recording.RecordingError as exc:
                raise ParameterError(f"parameter 'topics': entry {e!r}: {exc}") from exc
            out[topic] = recording.normalize_type(type_name)
        elif topic in known:
            out[topic] = known[topic]
        else:
            raise ParameterError(f"parameter 'topics': {topic!r} is not a contract topic; "
                                 "give its type as 'topic:pkg/msg/Type'")
    return out


def load_metadata_files(paths: List[str]) -> Dict[str, Dict[str, str]]:
    """Metadata files (YAML or JSON) → MCAP metadata records.

    A file whose top level maps names to mappings (``scenario: {...}``, ``parameters:
    {...}``) gives one record per name; any other file gives one record named after the
    file, holding its text under ``content``. A missing or unreadable file is an error.
    """
    out: Dict[str, Dict[str, str]] = {}
    for p in paths:
        path = Path(p)
        try:
            text = path.read_text()
            data = yaml.safe_load(text)
        except (OSError, yaml.YAMLError) as exc:
            raise ParameterError(f"parameter 'metadata_files': {p}: {exc}") from exc
        if isinstance(data, dict) and data and all(isinstance(v, dict) for v in data.values()):
            for name, rec in data.items():
                out[str(name)] = {str(k): v if isinstance(v, str) else json.dumps(v, default=str)
                                  for k, v in rec.items()}
        else:
            out[path.stem] = {'path': str(path), 'content': text}
    return out


class RecorderNode(Node):
    """Records the contract topics (see the module docstring)."""

    def __init__(self, **kwargs):
        super().__init__('recorder', **{**node_options(), **kwargs})   # a container's too
        self.last_rx = time.monotonic()   # wall time of the last message (drain on stop)
        p = declare_parameters(self, node_specs(package_config('aiauv_description',
                                                               'recorder.yaml'),
                                                self.get_fully_qualified_name()))
        require(p, {'batch_period_s': (lambda v: 0.0 <= v <= 0.1, 'must be in [0, 0.1] s'),
                    'flush_period_s': (lambda v: v > 0.0, 'must be > 0 s')})
        self.mode, self.batch_period = p['mode'], p['batch_period_s']
        output, namespace, topics = p['output'], p['namespace'], p['topics']
        qos = contract_qos(self.mode)  # raises ParameterError naming 'mode'
        self.topic_types = resolve_topics([t for t in topics if t], namespace)
        metadata = load_metadata_files([m for m in p['metadata_files'] if m])
        metadata.setdefault('provenance', recording.collect_provenance())
        metadata['recorder'] = {'mode': self.mode, 'namespace': namespace,
                                'log_time': 'tick (n-th message of a topic = tick n)'
                                if self.mode == 'lockstep' else 'wall-clock receive time'}
        ns = '/' + namespace.strip('/') if namespace.strip('/') else ''
        free = {r if r.startswith('/') else f'{ns}/{r}' for r in FREE_TOPICS}
        self._stamp_topics = {f'{ns}/{r}' for r in STAMP_TOPICS_RELATIVE}
        self._start_ns = time.time_ns()        # real time: the run's start for the URDF
        self._held_description: Optional[bytes] = None   # lockstep: until the first /clock
        self.aligner = recording.TickAligner(
            free_topics=free, event_topics={f'{ns}/{r}' for r in EVENT_TOPICS_RELATIVE})
        self.rec = recording.McapRecorder(output, metadata=metadata,
                                          flush_period_s=p['flush_period_s'],
                                          qos_mode=self.mode)
        self.diag = Diagnostics(self, ['received', 'written', 'lost_events', 'sequence_gaps',
                                       'publisher_streams', 'resyncs'])
        self._seq = SequenceGaps()
        self._clock_seen = False
        self._t0 = time.monotonic()
        for topic, type_name in self.topic_types.items():
            latched = topic == DESCRIPTION_TOPIC
            self.rec.add_topic(topic, type_name, LATCHED_QOS_YAML if latched else None)
            self.create_subscription(
                recording.message_class(type_name), topic, self._callback_for(topic),
                LATCHED_QOS if latched else qos, raw=True,
                event_callbacks=self._event_callbacks(topic))
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._timer = self.create_timer(0.2, self._on_timer, clock=steady)
        self.get_logger().info(f'recording {len(self.topic_types)} topics to {output} '
                               f'({self.mode})')

    # -- callbacks ---------------------------------------------------------------------------
    def _event_callbacks(self, topic: str):
        try:
            # lazy: an older rclpy has no event_handler
            from rclpy.event_handler import SubscriptionEventCallbacks
        except ImportError:  # older rclpy
            return None

        def lost(info, topic=topic):
            self.diag.count('lost_events', int(getattr(info, 'total_count_change', 1)))
        return SubscriptionEventCallbacks(message_lost=lost)

    def _callback_for(self, topic: str):
        if topic == DESCRIPTION_TOPIC:
            return self._on_description
        is_clock = topic == '/clock'
        by_stamp = topic in self._stamp_topics

        def cb(data: bytes, info):
            self.last_rx = time.monotonic()
            self.diag.count('received')
            if info is not None:
                self._check_sequence(topic, info)
            stamp = _stamp(data, by_stamp)
            if self.mode == 'realtime':
                self._write_realtime(topic, data, info, stamp, is_clock)
            else:
                self._write_lockstep(topic, data, stamp, by_stamp, is_clock)
        return cb

    def _write_realtime(self, topic: str, data: bytes, info, stamp: Optional[int],
                        is_clock: bool) -> None:
        # the rmw's reception time of the sample (wall clock), not the moment this
        # callback runs: batched reads (batch_period_s) do not shift the log times
        rx = info.get('received_timestamp') if isinstance(info, dict) else None
        self._write(topic, data, rx if rx else time.time_ns(), stamp)
        if is_clock and stamp is not None:
            self._clock_seen = True
            self.diag.tick(stamp * 1e-9)

    def _write_lockstep(self, topic: str, data: bytes, stamp: Optional[int], by_stamp: bool,
                        is_clock: bool) -> None:
        """Log time = the tick: a message waits for its tick's ``/clock`` (the aligner)."""
        if by_stamp:
            self._write(topic, data, stamp or 0, stamp or 0)
            return
        if is_clock:
            if stamp is None:
                return
            ready = [(topic, data, stamp, stamp)] + self.aligner.on_clock(stamp)
            if self._held_description is not None:
                self._write(DESCRIPTION_TOPIC, self._held_description, stamp, stamp)
                self._held_description = None
            self.diag.tick(stamp * 1e-9)
        else:
            ready = self.aligner.on_message(topic, data, stamp)
        for t, d, log, pub in ready:
            self._write(t, d, log, pub)

    def _on_description(self, data: bytes, info) -> None:
        """The URDF (no header): logged at the run's start, the first tick in lockstep."""
        self.last_rx = time.monotonic()
        self.diag.count('received')
        if self.mode == 'realtime':
            self._write(DESCRIPTION_TOPIC, data, self._start_ns, self._start_ns)
        elif self.aligner.clock_ns:
            t0 = self.aligner.clock_ns[0]
            self._write(DESCRIPTION_TOPIC, data, t0, t0)
        else:
            self._held_description = data

    def _check_sequence(self, topic: str, info) -> None:
        seq = info.get('publication_sequence_number') if isinstance(info, dict) else None
        if not seq:  # 0 / None: the rmw does not provide it
            return
        streams = self._seq.streams_seen.get(topic, 0)
        gap = self._seq.observe(topic, seq, int(info.get('source_timestamp') or 0))
        if gap:
            self.diag.count('sequence_gaps', gap)
        if self._seq.streams_seen.get(topic, 0) != streams:
            self.diag.count('publisher_streams')

    def _write(self, topic: str, data: bytes, log_ns: int, pub_ns: Optional[int]) -> None:
        self.rec.write_raw(topic, data, log_ns, pub_ns if pub_ns is not None else log_ns)
        self.diag.counters['written'] = self.diag.counters.get('written', 0) + 1

    def _on_timer(self) -> None:
        self.rec.flush()
        self.diag.counters['resyncs'] = self.aligner.resyncs
        if self.mode == 'realtime' and self._clock_seen:   # before: ready reports (barrier)
            self.diag.tick(time.monotonic() - self._t0)

    # -- shutdown ----------------------------------------------------------------------------
    def finish(self) -> None:
        """Write what still waits for its tick, the summary, and close the file."""
        if self.rec.closed:
            return
        for t, d, log, pub in self.aligner.drain():
            self._write(t, d, log, pub)
        if self._held_description is not None:     # no tick ever came
            self._write(DESCRIPTION_TOPIC, self._held_description, 0, 0)
        self.rec.add_metadata('recorder_counters', {k: str(v) for k, v in
                                                    self.diag.counters.items()})
        self.rec.close()
        self.get_logger().info(f'closed {self.rec.path}: {sum(self.rec.counts.values())} '
                               'messages')


#: rosbag2 ``offered_qos_profiles`` of /robot_description (its QoS: ros.node.LATCHED_QOS).
LATCHED_QOS_YAML = recording.qos_profiles_yaml('realtime', depth=1,
                                               durability='transient_local')


def _stamp(data: bytes, markers: bool = False) -> Optional[int]:
    """Header stamp [ns] straight from the CDR bytes (the ``clock`` field of a
    ``rosgraph_msgs/Clock``; the first marker's of a MarkerArray), or None if unreadable or
    negative (no log time then)."""
    try:
        ns = wire_markers.marker_array_stamp_ns(data) if markers else wire.stamp_ns(data)
    except InvalidMessage:
        return None
    return ns if ns is not None and ns >= 0 else None


def _spin(executor, node: RecorderNode, stop: dict, profiler) -> None:
    """Spin until a signal, then drain what is still queued."""
    gc.collect()
    gc.freeze()
    # only an executor that drains every queue per wake-up may sleep between them (rclpy's
    # own runs one callback per spin_once)
    # lazy: an import failure falls back to rclpy (make_executor)
    from aiauv_description.ros.executor import LeanExecutor
    batched = node.batch_period > 0.0 and isinstance(executor, LeanExecutor)
    if profiler is not None:
        profiler.enable()
    while not stop['flag'] and rclpy.ok():
        executor.spin_once(timeout_sec=0.1)
        if batched:
            time.sleep(node.batch_period)  # batch what arrives meanwhile (see the YAML)
    # Drain what is still queued: a lagging recorder may hold a backlog in its DDS reader
    # when the run ends, so keep reading until the topics have been quiet for 0.5 s
    # (bounded by 60 s, after which the rest is lost and the file is closed anyway).
    t_cap = time.monotonic() + 60.0
    while rclpy.ok() and time.monotonic() < t_cap and \
            time.monotonic() - max(node.last_rx, 0.0) < 0.5:
        executor.spin_once(timeout_sec=0.02)


def _report_cpu_and_profile(node: Optional[RecorderNode], cpu0: float, profiler) -> None:
    """The ``cpu:`` line (``AIAUV_CPU_REPORT``) and the profile (``AIAUV_PROFILE``)."""
    if node is not None and os.environ.get(CPU_REPORT_ENV):
        print(f'cpu: {node.get_name()} {time.process_time() - cpu0:.3f} s', file=sys.stderr,
              flush=True)
    if profiler is not None:
        profiler.disable()
        os.makedirs(os.environ[PROFILE_ENV], exist_ok=True)
        profiler.dump_stats(os.path.join(os.environ[PROFILE_ENV], 'recorder.prof'))


def main(args: Optional[List[str]] = None) -> int:
    """ros2/demos-style main, with our own SIGINT/SIGTERM handling so the file is always
    finished (rclpy's default handler would stop the spin, but not necessarily before a
    second signal or the end of the process)."""
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = {'flag': False}

    def on_signal(signum, frame):
        stop['flag'] = True

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    node: Optional[RecorderNode] = None
    code = 0
    executor = make_executor()
    profiler = cProfile.Profile(time.process_time) if os.environ.get(PROFILE_ENV) else None
    cpu0 = time.process_time()
    try:
        node = RecorderNode()
        executor.add_node(node)
        _spin(executor, node, stop, profiler)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ParameterError as exc:
        print(f'error: {exc}', file=sys.stderr)
        code = 2
    finally:
        _report_cpu_and_profile(node, cpu0, profiler)
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        if node is not None:
            try:
                node.finish()
            finally:
                executor.remove_node(node)
                node.destroy_node()
        executor.shutdown()
        rclpy.try_shutdown()
    return code


if __name__ == '__main__':
    sys.exit(main())
