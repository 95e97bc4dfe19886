"""Shared rclpy helpers for every AIAUV node: the contract's QoS, parameters, diagnostics, main().

This is the only rclpy-facing module of ``aiauv_description``; the cores never import it.
"""
from __future__ import annotations

import array
import math
import os
import sys
import time
from typing import Any, Callable, Dict, Iterable, Optional

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

MODES = ('lockstep', 'realtime')

#: Keep-last depth in real time (contract, "QoS").
REALTIME_DEPTH = 50


class ParameterError(ValueError):
    """A parameter (file) value that the node refuses at start-up; the message names the key."""


def contract_qos(mode: str) -> QoSProfile:
    """QoS of every contract topic (INTERFACES.md, "QoS").

    Parameters
    ----------
    mode : {'lockstep', 'realtime'}
        Lockstep: reliable, keep-all (the slowest subscriber paces the run, nothing is
        overwritten). Real time: reliable, keep-last 50.
    """
    if mode == 'lockstep':
        return QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
    if mode == 'realtime':
        return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=REALTIME_DEPTH,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
    raise ParameterError(f"parameter 'mode': expected one of {MODES}, got {mode!r}")


def declare(node: Node, name: str, default: Any, description: str) -> Any:
    """Declare a parameter with a descriptor and return its value.

    A value of the wrong type in a parameter file makes rclpy raise at declaration; the
    exception is re-raised as :class:`ParameterError` naming the key.
    """
    try:
        return node.declare_parameter(
            name, default, ParameterDescriptor(description=description)).value
    except Exception as exc:  # rclpy raises several types; all mean "bad value for this key"
        raise ParameterError(f"parameter '{name}': {exc}") from exc


def check_no_unknown_parameters(node: Node) -> None:
    """Fail start-up if the parameter file gave a key this node does not declare (a typo)."""
    overrides = getattr(node, '_parameter_overrides', {}) or {}
    unknown = sorted(k for k in overrides if not node.has_parameter(k))
    if unknown:
        raise ParameterError(
            f"node '{node.get_name()}': unknown parameter(s) {unknown} in the parameter file")


def stamp_to_sec(stamp) -> float:
    """builtin_interfaces/Time → seconds (float)."""
    return stamp.sec + stamp.nanosec * 1e-9


def sec_to_stamp(t: float, msg_time_cls=None):
    """Seconds → builtin_interfaces/Time, rounded to the nanosecond (deterministic)."""
    from builtin_interfaces.msg import Time
    ns = int(round(t * 1e9))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


#: Environment variable with the lockstep ready handshake of a pipeline run (set by the
#: launcher, JSON): ``{"subscribers": {topic: N}, "publishers": {topic: N}, "nodes": [fqn]}``.
#: Every node's :class:`Diagnostics` then reports on /diagnostics, until its first tick,
#: whether each of its publishers has matched N subscribers and each subscription N
#: publishers (both sides of every pair must match before a VOLATILE first message can be
#: trusted to arrive); the plant starts tick 0 once every node in ``nodes`` reports ready.
READY_ENV = 'AIAUV_READY'


def ready_spec() -> Optional[dict]:
    """The parsed :data:`READY_ENV` handshake, or None outside a pipeline run."""
    import json
    import os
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

    Nobody waits for these messages (contract); they are recorded. ``count('rejected')``
    increments a counter, ``tick(t)`` publishes when ``t`` crosses the next whole second.
    """

    def __init__(self, node: Node, keys: Iterable[str], qos: Optional[QoSProfile] = None,
                 hardware_id: str = 'aiauv'):
        self._node = node
        self.counters: Dict[str, int] = {k: 0 for k in keys}
        self._pub = node.create_publisher(
            DiagnosticArray, '/diagnostics',
            qos or QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
        self._next = 0.0
        self._hardware_id = hardware_id
        # Ready report (lockstep start-up; see ready_spec): until the first tick, say every
        # 0.25 s of wall time whether every endpoint of this node has matched its peers.
        self._ready_timer = None
        self._ready_spec = ready_spec()
        if self._ready_spec is not None:
            from rclpy.clock import Clock, ClockType
            self._ready_timer = node.create_timer(
                0.25, self._report_ready, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def unmatched(self) -> list:
        """Endpoints of this node that have not yet matched the peers the run expects."""
        spec = self._ready_spec or {}
        need_subs = spec.get('subscribers', {})
        need_pubs = spec.get('publishers', {})
        missing = []
        for pub in self._node.publishers:
            n = need_subs.get(pub.topic_name, 0)
            if n and pub.get_subscription_count() < n:
                missing.append(f'{pub.topic_name} ({pub.get_subscription_count()}/{n} subscribers)')
        for sub in self._node.subscriptions:
            n = need_pubs.get(sub.topic_name, 0)
            if n and sub.get_publisher_count() < n:
                missing.append(f'{sub.topic_name} ({sub.get_publisher_count()}/{n} publishers)')
        return missing

    def _report_ready(self) -> None:
        missing = self.unmatched()
        status = DiagnosticStatus(level=DiagnosticStatus.OK, name=self._node.get_fully_qualified_name(),
                                  message='ready' if not missing else 'waiting',
                                  hardware_id=self._hardware_id,
                                  values=[KeyValue(key='ready', value='false' if missing else 'true'),
                                          KeyValue(key='unmatched', value='; '.join(missing))])
        msg = DiagnosticArray()
        msg.status = [status]
        self._pub.publish(msg)

    def count(self, key: str, n: int = 1) -> int:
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
        status = DiagnosticStatus()
        status.name = self._node.get_fully_qualified_name()
        status.hardware_id = self._hardware_id
        bad = any(v > 0 for k, v in self.counters.items() if k != 'published')
        status.level = DiagnosticStatus.WARN if bad else DiagnosticStatus.OK
        status.message = 'counters'
        status.values = [KeyValue(key=k, value=str(v)) for k, v in sorted(self.counters.items())]
        msg = DiagnosticArray()
        msg.header.stamp = sec_to_stamp(t)
        msg.status = [status]
        self._pub.publish(msg)


#: Environment variable choosing the executor of :func:`run`: ``lean`` (default,
#: :class:`aiauv_description.ros.executor.LeanExecutor`) or ``single_threaded`` (rclpy's own,
#: for comparison: ``AIAUV_EXECUTOR=single_threaded scripts/bench_pipeline.sh``).
EXECUTOR_ENV = 'AIAUV_EXECUTOR'


#: Environment variable: a directory where :func:`run` writes a cProfile of each node's spin
#: (``<node name>.prof``); for profiling a pipeline run, off by default.
PROFILE_ENV = 'AIAUV_PROFILE'


#: Environment variable: when set, :func:`run` prints ``cpu: <node> <s>`` on stderr at exit,
#: the CPU time the node's spin used (start-up excluded); the pipeline benchmark sums these.
CPU_REPORT_ENV = 'AIAUV_CPU_REPORT'


def report_cpu(node: Node, cpu0: float) -> None:
    """Print the spin's CPU time if :data:`CPU_REPORT_ENV` is set (see there)."""
    if os.environ.get(CPU_REPORT_ENV):
        print(f'cpu: {node.get_name()} {time.process_time() - cpu0:.3f} s', file=sys.stderr,
              flush=True)


def freeze_startup_objects() -> None:
    """Move everything built at start-up (modules, CasADi/Pinocchio models, the node) out of
    the garbage collector's reach (:func:`gc.freeze`), so that its full collections, which
    would otherwise walk those ~10^5 objects every few seconds, stay short: they were the
    multi-millisecond stalls in the real-time latency tail."""
    import gc
    gc.collect()
    gc.freeze()


def make_executor():
    """The executor :func:`run` spins (see :data:`EXECUTOR_ENV`)."""
    kind = os.environ.get(EXECUTOR_ENV, 'lean') or 'lean'
    if kind == 'lean':
        from aiauv_description.ros.executor import LeanExecutor
        return LeanExecutor()
    if kind == 'single_threaded':
        from rclpy.executors import SingleThreadedExecutor
        return SingleThreadedExecutor()
    raise ParameterError(f"environment {EXECUTOR_ENV}: expected 'lean' or 'single_threaded', "
                         f"got {kind!r}")


def run(node_factory: Callable[[], Node], args: Optional[list] = None) -> int:
    """The ros2/demos ``main()``: init, spin, clean shutdown on Ctrl-C or external shutdown.

    A :class:`ParameterError` raised while the node is built is printed and gives exit code 2.
    The node spins on :func:`make_executor` (the lean executor unless told otherwise).
    """
    rclpy.init(args=args)
    node = None
    code = 0
    try:
        executor = make_executor()
        node = node_factory()
        executor.add_node(node)
        freeze_startup_objects()
        profile_dir = os.environ.get(PROFILE_ENV)
        if profile_dir:  # a benchmark's per-node profile of the spin (not of start-up)
            import cProfile
            profiler = cProfile.Profile(time.process_time)  # CPU, not wall: 2 cores, 8 processes
            try:
                profiler.runcall(executor.spin)
            finally:
                os.makedirs(profile_dir, exist_ok=True)
                profiler.dump_stats(os.path.join(profile_dir, f'{node.get_name()}.prof'))
        else:
            cpu0 = time.process_time()
            try:
                executor.spin()
            finally:
                report_cpu(node, cpu0)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ParameterError as exc:
        print(f'error: {exc}', file=sys.stderr)
        code = 2
    except Exception:
        # Ctrl-C / SIGTERM shut the context down while a callback (a wall timer) was
        # publishing: that callback then fails on the invalid context. That is a clean stop.
        if node is not None and not node.context.ok():
            pass
        else:
            raise
    except SystemExit as exc:  # a node that ends the run on purpose (e.g. a lockstep timeout)
        code = int(exc.code) if isinstance(exc.code, int) else 1
        if not isinstance(exc.code, int) and exc.code is not None:
            print(f'error: {exc.code}', file=sys.stderr)
    finally:
        # A DDS teardown that hangs (seen once in ~30 SIGINT stops under test) must not leave
        # the process behind: give destroy + shutdown 5 s, then exit with the code we have.
        import threading
        guard = threading.Timer(5.0, os._exit, args=(code if isinstance(code, int) else 1,))
        guard.daemon = True
        guard.start()
        try:
            if node is not None:
                node.destroy_node()
            rclpy.try_shutdown()
        finally:
            guard.cancel()
    return code


class TickSync:
    """Lockstep input matching (INTERFACES.md, "Lockstep"): the n-th message on each input
    topic belongs to tick n, so a node keeps one FIFO per input and computes once every input
    has a message for the next tick.

    Parameters
    ----------
    inputs : iterable of str
        Input keys.
    callback : callable(dict[str, msg]) -> None
        Called once per tick with one message per input, in tick order.
    prefill : dict[str, msg], optional
        Inputs that belong to the previous tick (the HOSMO's wrench of tick k-1): their
        message for tick 0 is given here (e.g. a zero wrench).

    In real time, use :meth:`latest` instead: the trigger input computes with the newest
    message of every other input.
    """

    def __init__(self, inputs: Iterable[str], callback: Callable[[Dict[str, Any]], None],
                 prefill: Optional[Dict[str, Any]] = None):
        from collections import deque
        self._queues = {k: deque() for k in inputs}
        self._callback = callback
        self._latest: Dict[str, Any] = {}
        for k, msg in (prefill or {}).items():
            self._queues[k].append(msg)
            self._latest[k] = msg
        self.ticks = 0

    def push(self, key: str, msg: Any) -> None:
        """Queue ``msg`` on input ``key``; run the callback for every complete tick."""
        self._queues[key].append(msg)
        self._latest[key] = msg
        while all(self._queues.values()):
            batch = {k: q.popleft() for k, q in self._queues.items()}
            self.ticks += 1
            self._callback(batch)

    def latest(self, key: str) -> Any:
        """Newest message received on ``key`` (``None`` before the first)."""
        return self._latest.get(key)

    def backlog(self) -> Dict[str, int]:
        return {k: len(q) for k, q in self._queues.items()}


def check_tick_stamps(node: Node, diag: 'Diagnostics', batch: Dict[str, Any],
                      keys: Iterable[str]) -> bool:
    """Lockstep: the inputs ``keys`` of one tick (raw CDR) must carry the same header stamp.

    The tick rule pairs the n-th messages of the inputs; a stamp that differs means a message
    was lost, duplicated or came from someone else on the domain, and every later tick is
    misaligned. That is counted (``stamp_mismatch`` on /diagnostics, which the report lists)
    and warned about, never silent. Returns True if the stamps agree.
    """
    from aiauv_description.ros import wire
    stamps = {}
    for k in keys:
        try:
            stamps[k] = wire.stamp_ns(batch[k])
        except Exception:  # unreadable: the parser of that input rejects and counts it
            continue
    if len(set(stamps.values())) <= 1:
        return True
    diag.count('stamp_mismatch')
    node.get_logger().warn(
        'lockstep inputs of one tick carry different stamps (lost, duplicated or foreign '
        'messages?): ' + ', '.join(f'{k} {v * 1e-9:.3f} s' for k, v in stamps.items()),
        throttle_duration_sec=5.0)
    return False


# --- parameters declared from a package's parameter file (added for aiauv_sim's nodes) ------
def param_file_section(path, node_name: str):
    """``(values, descriptions)`` of section ``node_name`` (or ``/**``) of a ROS 2 parameter file.

    ``descriptions`` maps each key to the comment on its line (``key: value  # comment``), so
    the YAML's comments are the parameters' descriptors (one source of truth).
    """
    import re

    import yaml
    with open(path, 'r', encoding='utf-8') as fh:
        text = fh.read()
    data = yaml.safe_load(text) or {}
    values = None
    for key in (node_name, '/' + node_name, '/**'):
        sec = data.get(key) if isinstance(data, dict) else None
        if isinstance(sec, dict) and isinstance(sec.get('ros__parameters'), dict):
            values = dict(sec['ros__parameters'])
            break
    if values is None:
        raise ParameterError(f"{path}: no '{node_name}: ros__parameters:' section")
    descriptions: Dict[str, str] = {}
    block: list = []  # comment lines right above a key describe it when it has no trailing one
    previous = ''
    for line in text.splitlines():
        stripped = line.strip()
        if not stripped:
            block = []
            continue
        if stripped.startswith('#'):
            comment = stripped.lstrip('#').strip()
            if not comment.startswith('---'):  # section rulers are not descriptions
                block.append(comment)
            continue
        m = re.match(r'^\s+([A-Za-z_][A-Za-z0-9_]*):[^#]*(?:#\s*(.*))?$', line)
        if m and m.group(1) in values and m.group(1) not in descriptions:
            # a key right under another one without a comment of its own shares that comment
            previous = (m.group(2) or ' '.join(block)).strip() or previous
            descriptions[m.group(1)] = previous
        block = []
    return values, descriptions


def declare_from_file(node: Node, path, section: str,
                      extra: Optional[Dict[str, tuple]] = None) -> Dict[str, Any]:
    """Declare every key of a parameter-file section (plus ``extra``: name -> (default,
    description)) with its comment as descriptor; return the values after overrides.

    The descriptors allow dynamic typing (an integer where a float is meant, an empty list),
    so the node's own loader must validate every value and raise :class:`ParameterError`
    naming the key.
    """
    values, descriptions = param_file_section(path, section)
    items = [(k, v, descriptions.get(k, f'see {path}')) for k, v in values.items()]
    items += [(k, d, desc) for k, (d, desc) in (extra or {}).items() if k not in values]
    out: Dict[str, Any] = {}
    for name, default, desc in items:
        try:
            value = node.declare_parameter(
                name, default, ParameterDescriptor(description=desc, dynamic_typing=True)).value
        except Exception as exc:
            raise ParameterError(f"parameter '{name}': {exc}") from exc
        # arrays come back as array.array / tuples: plain lists for the cores' loaders
        out[name] = list(value) if isinstance(value, (tuple, array.array)) else value
    return out


class LockstepWatchdog:
    """Steady-clock watchdog: a started lockstep tick whose inputs stay incomplete for longer
    than ``timeout`` [s] ends the node (SystemExit, non-zero) naming the missing topics."""

    def __init__(self, node: Node, sync: TickSync, topics: Dict[str, str], timeout: float):
        self.sync, self.topics, self.timeout = sync, topics, float(timeout)
        self.started = False
        self.waiting_since = None
        self._ticks = 0
        node.create_timer(min(1.0, max(0.05, self.timeout / 10.0)), self._check,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))

    def pushed(self) -> None:
        self.started = True
        now = time.monotonic()
        pending = any(self.sync.backlog().values())
        if self.sync.ticks != self._ticks:
            self._ticks = self.sync.ticks
            self.waiting_since = now if pending else None
        elif pending and self.waiting_since is None:
            self.waiting_since = now

    def _check(self) -> None:
        if not self.started or self.waiting_since is None:
            return
        if time.monotonic() - self.waiting_since > self.timeout:
            missing = [self.topics[k] for k, n in self.sync.backlog().items() if n == 0]
            raise SystemExit(f'lockstep timeout: no message on {missing} for '
                             f'{self.timeout:g} s (tick {self.sync.ticks})')
