"""The one node base: parameters, tick pairing, stamp checks, watchdog, graph watch, main().

Every AIAUV node is a :class:`TickNode`. It declares its parameters from its package's
parameter file (:mod:`aiauv_description.ros.params`), names its inputs (:class:`Input`) and
gets, once per tick, the parsed inputs in one call of its ``on_tick(t_k, values)``:

* **Lockstep** (docs/interfaces.md, "Lockstep"): the n-th message on each input belongs to tick n
  (:class:`TickSync`); when every input has one, their stamps are compared (a difference is a
  lost, duplicated or foreign message: ``stamp_mismatch``), each is parsed, and ``on_tick`` runs
  with ``None`` for a rejected one (counted), so every tick still gets exactly one output (the
  node's "no new data" form). An input missing for ``lockstep_timeout`` s of wall time ends the
  node naming the topic.
* **Real time**: a valid message of the *trigger* input runs ``on_tick`` with the newest valid
  value of every other input (a *side* input only updates that value); a rejected message, on
  either, starts nothing and changes no state. The trigger is subscribed last, so an executor
  that finds a side input and the trigger ready together takes the side input first. A
  message whose stamp goes back on its input or lies far ahead of its time now
  (:mod:`aiauv_description.ros.stamps`) is rejected too (``rejected_stamp``): a stale
  replay or a far-future stamp from another process would otherwise move the node's clock.
* **Unpaired** inputs (``paired=False``, sporadic ones such as a run-time setpoint), in both
  modes: never part of a tick's pairing; a valid message only replaces their latest value,
  which every tick sees (``None`` before the first). In real time its stamp must be 0
  (unstamped) or near the node's tick (:mod:`~aiauv_description.ros.stamps`).
* **By stamp** (``add_inputs(..., by_stamp=depth)``, inputs off the critical path such as the
  visualizer's), in both modes: keep-last ``depth``, best-effort subscriptions (never awaited,
  never pacing a publisher); the messages of one header stamp, one per input, make a tick
  (:class:`StampSync`), older incomplete stamps are dropped (``skipped``), no watchdog.
* **Graph watch**: a second publisher on an input topic (rclpy 7.1's message info carries no
  publisher id, so the graph is the way) is counted (``foreign_publishers``) and warned about;
  in lockstep, where it would shift the tick pairing, it ends the run naming the topic.

The tick time ``t_k`` is the stamp of the node's clock input (unreadable: the previous tick's).
"""
from __future__ import annotations

import array
import cProfile
import faulthandler
import gc
import os
import signal
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Dict, Mapping, Optional, Sequence

import rclpy
import rclpy.logging
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from aiauv_description.messages import wire
from aiauv_description.messages.objects import TOPICS, InvalidMessage
from aiauv_description.ros.diagnostics import Diagnostics
from aiauv_description.ros.node_args import build_args, node_options
from aiauv_description.ros.params import (
    ROS_BUILTIN,
    ParameterError,
    ParamSpec,
    check_file,
    node_specs,
    require,
)
from aiauv_description.ros.stamp_sync import StampSync, TickSync
from aiauv_description.ros.stamps import StampGuard
from aiauv_description.vehicle import load_vehicle, package_config

MODES = ('lockstep', 'realtime')

#: Keep-last depth in real time (contract, "QoS").
REALTIME_DEPTH = 50

_WARN_PERIOD = 5.0   # [s] wall, throttle of repeated warnings
_GRAPH_PERIOD = 1.0  # [s] wall, period of the graph watch

_ROS_TYPE = {'bool': Parameter.Type.BOOL, 'integer': Parameter.Type.INTEGER,
             'double': Parameter.Type.DOUBLE, 'string': Parameter.Type.STRING,
             'bool_array': Parameter.Type.BOOL_ARRAY,
             'integer_array': Parameter.Type.INTEGER_ARRAY,
             'double_array': Parameter.Type.DOUBLE_ARRAY,
             'string_array': Parameter.Type.STRING_ARRAY}


def contract_qos(mode: str) -> QoSProfile:
    """QoS of every contract topic (docs/interfaces.md, "QoS").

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


#: QoS of the latched ``/robot_description`` (robot_state_publisher's: reliable, transient
#: local, depth 1), for its publisher (visualizer) and its subscribers (recorder, live view).
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)


def params_files(argv: Sequence[str]) -> list:
    """The ``--params-file`` arguments of a command line (inside ``--ros-args ... [--]``)."""
    files, ros = [], False
    for i, a in enumerate(argv):
        if a == '--ros-args':
            ros = True
        elif a == '--':
            ros = False
        elif ros and a == '--params-file' and i + 1 < len(argv):
            files.append(argv[i + 1])
    return files


def declare_parameters(node: Node, specs: Mapping[str, ParamSpec],
                       argv: Optional[Sequence[str]] = None) -> Dict[str, Any]:
    """Declare ``specs`` on ``node`` (type, description, read-only) and return the values.

    A ``--params-file`` of ``argv`` (default ``sys.argv``) without a section that matches the
    node (e.g. a bare ``plant:``, which rcl reads as ``/plant``, given to ``/aiauv/plant``)
    is an error: rcl would silently leave the node on its defaults; so are a section for no
    node of the project and a key the node does not have (:func:`~aiauv_description.ros.
    params.check_file`: the message names the file).
"""
    if argv is None:      # a container's node: its own command line (ros.node_args)
        argv = build_args()
        argv = argv if argv is not None else _ARGV or sys.argv
    for path in params_files(argv):     # ParameterError naming the file, section and key
        check_file(path, node.get_fully_qualified_name(), specs)
    return _declare(node, specs)


def _declare(node: Node, specs: Mapping[str, ParamSpec]) -> Dict[str, Any]:
    """See :func:`declare_parameters`.

    The node's parameter overrides (``--params-file``, ``-p``) are checked first: a key the
    node does not have, or a value of the wrong type, raises :class:`ParameterError` naming
    it (exit 2). An integer given for a double is taken as that double. Parameters are read
    once at start-up, so they are read-only: a ``set_parameters`` from elsewhere is refused
    instead of being silently ignored. An empty-list default is declared with dynamic typing
    (rclpy types ``[]`` as a byte array), its value checked by its spec.
    """
    overrides = node._parameter_overrides       # rclpy 7.1: name -> Parameter, from rcl
    unknown = sorted(k for k in overrides if k not in specs and k not in ROS_BUILTIN)
    if unknown:
        raise ParameterError(f"node '{node.get_fully_qualified_name()}': unknown parameter(s) "
                             f"{unknown}; known: {', '.join(sorted(specs))}")
    values: Dict[str, Any] = {}
    for name, spec in specs.items():
        value = spec.default
        if name in overrides:
            given = overrides[name].value
            value = spec.coerce(list(given) if isinstance(given, array.array) else given)
        dynamic = isinstance(spec.default, list) and not spec.default
        if not dynamic:
            overrides[name] = Parameter(name, _ROS_TYPE[spec.kind], value)
        node.declare_parameter(name, value, ParameterDescriptor(
            description=spec.description, read_only=True, dynamic_typing=dynamic))
        values[name] = value
    return values


@dataclass
class Input:
    """One input of a :class:`TickNode`.

    Attributes
    ----------
    key : str
        Key of :data:`aiauv_description.messages.objects.TOPICS` (or any name, with ``topic``).
    parse : callable(bytes) -> value
        CDR bytes -> the core's input; raises :class:`InvalidMessage` to reject.
    trigger : bool
        Real time: a valid message steps the node.
    prefill : bytes, optional
        Lockstep: an input of tick k-1; this is its message for tick 0 (and the real-time
        value before the first message).
    stamped : bool
        Lockstep: its stamp must equal the tick's (False for the k-1 inputs).
    counter : str, optional
        Diagnostics counter of a rejection (default ``rejected_<key>``).
    topic : (name, type), optional
        Default ``TOPICS[key]``.
    paired : bool
        False: a sporadic input outside the tick pairing (module docstring, "Unpaired"): never
        queued in lockstep, never awaited, never a trigger; a second publisher is only warned
        about, since it cannot shift the pairing.
    """

    key: str
    parse: Callable[[bytes], Any]
    trigger: bool = False
    prefill: Optional[bytes] = None
    stamped: bool = True
    counter: Optional[str] = None
    topic: Optional[tuple] = None
    paired: bool = True


class TickNode(Node):
    """Base of every AIAUV node (see the module docstring).

    Parameters
    ----------
    name : str
        Node name; its parameters come from ``<package>/config/<name>.yaml``.
    package : str
        Package whose ``config/`` holds the node's parameter file.
    counters : sequence of str
        Diagnostics counters of the node (``published``, ``stamp_mismatch`` and
        ``foreign_publishers`` are added).
    kinds : mapping, optional
        Element types of the file's empty-list parameters (see ``params.node_specs``).
    """

    def __init__(self, name: str, package: str, counters: Sequence[str] = (),
                 kinds: Optional[Mapping[str, str]] = None,
                 param_file: Optional[Path] = None,
                 specs: Optional[Callable[[Callable[[str], Any]], Mapping[str, ParamSpec]]] = None):
        super().__init__(name, **node_options())
        self.param_file = param_file or package_config(package, name + '.yaml')
        if specs is None:
            declared = node_specs(self.param_file, self.get_fully_qualified_name(), kinds)
        else:    # the declarations depend on a value given (the controller's law)
            declared = specs(self.given)
        self.params = declare_parameters(self, declared)
        self.mode = self.params.get('mode', 'lockstep')
        self.qos = contract_qos(self.mode)
        if 'lockstep_timeout' in self.params:
            require(self.params, {'lockstep_timeout': (lambda v: v > 0, 'must be > 0 [s]')})
        self.diag = Diagnostics(self, ['published', 'stamp_mismatch', 'foreign_publishers',
                                       'rejected_stamp', *counters])
        self.t_k = 0.0                 # [s] time of the current tick (stamp of the clock input)
        self._inputs: Dict[str, Input] = {}
        self._latest: Dict[str, tuple] = {}   # real time: key -> (value, monotonic rx time)
        self._stamps = StampGuard()            # real time: the stamp rules
        self._last_warn: Dict[str, float] = {}
        self._foreign: Dict[str, int] = {}
        self.sync: Optional[TickSync] = None
        self.stamp_sync: Optional[StampSync] = None
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)

    # --- helpers ------------------------------------------------------------------------------
    def given(self, name: str) -> Any:
        """The value of parameter ``name`` given on the command line or in a parameter file
        (before it is declared); None if not given."""
        p = self._parameter_overrides.get(name)
        return None if p is None else p.value

    def warn(self, key: str, text: str, period: float = _WARN_PERIOD) -> None:
        """Warn, at most once per ``period`` s of wall time per ``key``."""
        now = time.monotonic()
        if now - self._last_warn.get(key, -1e9) > period:
            self._last_warn[key] = now
            self.get_logger().warning(text)

    def publisher(self, key: str):
        """Publisher of contract topic ``key`` with the run's QoS."""
        name, typ = TOPICS[key]
        return self.create_publisher(typ, name, self.qos)

    def done(self, t: float) -> None:
        """End of a tick: count it and publish the counters when a second is complete."""
        self.diag.count('published')
        self.diag.tick(t)

    def steady_timer(self, period: float, callback: Callable[[], None]):
        """A timer on the wall (steady) clock."""
        return self.create_timer(period, callback, clock=self._steady)

    def expect_inputs(self) -> None:
        """Lockstep: a tick was published and its inputs are now due (arms the watchdog even
        before the first input arrives; the plant calls it after each tick it sends)."""
        self._started = self._is_clock = True
        if self._waiting_since is None:
            self._waiting_since = time.monotonic()

    def latest(self, key: str) -> Optional[tuple]:
        """Real time: ``(value, monotonic reception time)`` of the newest valid message."""
        return self._latest.get(key)

    # --- inputs ------------------------------------------------------------------------------
    def add_inputs(self, inputs: Sequence[Input], on_tick: Callable[[float, Dict[str, Any]], None],
                   clock: str, by_stamp: Optional[int] = None,
                   accept: Optional[Callable[[int], bool]] = None) -> None:
        """Subscribe ``inputs`` (raw CDR; the trigger last) and run ``on_tick(t_k, values)``
        once per tick; ``clock`` names the input whose stamp is the tick time.

        ``by_stamp``: pair by header stamp instead, with keep-last ``by_stamp`` best-effort
        subscriptions, in both modes (module docstring, "By stamp"); ``accept(stamp_ns)``
        selects the stamps paired at all."""
        self._on_tick, self._clock_key = on_tick, clock
        self._inputs = {i.key: i for i in inputs}
        self._unpaired = [i.key for i in inputs if not i.paired]
        if any(i.trigger and not i.paired for i in inputs):
            raise ValueError('an unpaired input cannot be a trigger')
        for i in inputs:
            if i.prefill is not None:
                self._latest[i.key] = (i.parse(i.prefill), time.monotonic())
        qos = self.qos
        if by_stamp is not None:
            self.stamp_sync = StampSync([i.key for i in inputs if i.paired], self._stamp_tick,
                                        by_stamp, accept)
            qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=by_stamp,
                             reliability=ReliabilityPolicy.BEST_EFFORT,
                             durability=DurabilityPolicy.VOLATILE)
        elif self.mode == 'lockstep':
            self.sync = TickSync([i.key for i in inputs if i.paired], self._lockstep_tick,
                                 {i.key: i.prefill for i in inputs if i.prefill is not None})
            self._waiting_since: Optional[float] = None
            self._ticks_seen = 0
            self._started = self._is_clock = False
            timeout = self.params['lockstep_timeout']
            self.steady_timer(min(1.0, max(0.05, timeout / 10.0)), self._watchdog)
        for i in sorted(inputs, key=lambda i: i.trigger):
            name, typ = i.topic or TOPICS[i.key]
            sub = self.create_subscription(typ, name, lambda b, k=i.key: self._on_message(k, b),
                                           qos, raw=True)
            i.topic = (sub.topic_name, typ)
        self.steady_timer(_GRAPH_PERIOD, self._watch_graph)

    def _parse(self, key: str, data: bytes) -> Any:
        """Parse one message; a rejection is counted, warned about and returns ``_REJECTED``."""
        inp = self._inputs[key]
        try:
            return inp.parse(data)
        except InvalidMessage as exc:
            n = self.diag.count(inp.counter or f'rejected_{key}')
            self.warn(key, f'{inp.topic[0]} rejected ({n} so far): {exc}')
            return _REJECTED

    def _on_message(self, key: str, data: bytes) -> None:
        if self.stamp_sync is not None and key not in self._unpaired:
            try:
                ns = wire.stamp_ns(data)
            except InvalidMessage as exc:
                inp = self._inputs[key]
                n = self.diag.count(inp.counter or f'rejected_{key}')
                self.warn(key, f'{inp.topic[0]} rejected ({n} so far): {exc}')
                return
            self.stamp_sync.push(key, data, ns)
            return
        if key in self._unpaired:
            value = self._parse(key, data)
            if value is not _REJECTED and (self.sync is not None
                                           or self._stamp_ok(key, data, unpaired=True)):
                self._latest[key] = (value, time.monotonic())
            return
        if self.sync is not None:
            self._push_sync(key, data)
            return
        value = self._parse(key, data)
        if value is _REJECTED or not self._stamp_ok(key, data):
            return                              # real time: starts nothing, changes nothing
        self._latest[key] = (value, time.monotonic())
        if key == self._clock_key:
            self.t_k = wire.stamp(data, self.t_k)
        if self._inputs[key].trigger and all(k in self._latest for k in self._inputs
                                             if k not in self._unpaired):
            self._on_tick(self.t_k, self._with_unpaired({k: v[0] for k, v in
                                                         self._latest.items()}))

    def _push_sync(self, key: str, data: bytes) -> None:
        """Lockstep: the message to the tick pairing; since when the tick waits (watchdog)."""
        self._started = True
        self.sync.push(key, data)
        pending = self.sync.pending()
        if self.sync.ticks != self._ticks_seen:
            self._ticks_seen = self.sync.ticks
            self._waiting_since = time.monotonic() if pending or self._is_clock else None
        elif pending and self._waiting_since is None:
            self._waiting_since = time.monotonic()

    def _stamp_ok(self, key: str, data: bytes, unpaired: bool = False) -> bool:
        """Real time: :class:`~aiauv_description.ros.stamps.StampGuard`; a refused stamp is
        counted as ``rejected_stamp`` and warned about."""
        try:
            ns = wire.stamp_ns(data)
        except InvalidMessage:      # its parser accepted it: nothing to compare
            return True
        why = (self._stamps.check_unpaired(key, ns, self.t_k) if unpaired
               else self._stamps.check(key, ns, time.monotonic_ns()))
        if why is None:
            return True
        n = self.diag.count('rejected_stamp')
        self.warn(f'stamp_{key}', f'{self._inputs[key].topic[0]} rejected ({n} so far): stamp '
                  f'{ns * 1e-9:.3f} s {why}')
        return False

    def _with_unpaired(self, values: Dict[str, Any]) -> Dict[str, Any]:
        """``values`` plus the latest value of every unpaired input (None before the first)."""
        for k in self._unpaired:
            values[k] = self._latest[k][0] if k in self._latest else None
        return values

    def expected_stamp_ns(self) -> Optional[int]:
        """Lockstep: the stamp every input of this tick must carry; None = the inputs must
        agree with each other (the plant, which is the clock, overrides this)."""
        return None

    def _lockstep_tick(self, batch: Dict[str, bytes]) -> None:
        self._check_stamps(batch)
        self._stamp_tick(0, batch)

    def _stamp_tick(self, _stamp_ns: int, batch: Dict[str, bytes]) -> None:
        self.t_k = wire.stamp(batch[self._clock_key], self.t_k)
        values = {}
        for k, data in batch.items():
            v = self._parse(k, data)
            values[k] = None if v is _REJECTED else v
        self._on_tick(self.t_k, self._with_unpaired(values))

    def _check_stamps(self, batch: Dict[str, bytes]) -> None:
        stamps = {}
        for k, data in batch.items():
            if self._inputs[k].stamped:
                try:
                    stamps[k] = wire.stamp_ns(data)
                except InvalidMessage:   # unreadable: its parser rejects and counts it
                    pass
        expected = self.expected_stamp_ns()
        values = set(stamps.values()) | ({expected} if expected is not None else set())
        if len(values) > 1:
            self.diag.count('stamp_mismatch')
            self.warn('stamp_mismatch', 'lockstep inputs of one tick carry different stamps '
                      '(lost, duplicated or foreign messages?): '
                      + ', '.join(f'{k} {v * 1e-9:.3f} s' for k, v in stamps.items())
                      + (f' (tick {expected * 1e-9:.3f} s)' if expected is not None else ''))

    def _watchdog(self) -> None:
        timeout = self.params['lockstep_timeout']
        if not self._started or self._waiting_since is None \
                or time.monotonic() - self._waiting_since <= timeout:
            return
        missing = [self._inputs[k].topic[0] for k, n in self.sync.backlog().items() if n == 0]
        text = (f'lockstep timeout: no message on {missing} for {timeout:g} s '
                f'(tick {self.sync.ticks})')
        self.get_logger().error(text)
        raise SystemExit(text)

    def _watch_graph(self) -> None:
        inputs = {i.topic[0]: i for i in self._inputs.values()}
        for sub in self.subscriptions:
            if sub.topic_name not in inputs:
                continue
            expected = self.diag.expected_publishers(sub.topic_name)
            n = sub.get_publisher_count()
            if n <= expected or self._foreign.get(sub.topic_name, 0) >= n:
                continue
            self._foreign[sub.topic_name] = n
            self.diag.count('foreign_publishers')
            text = (f'{n} publishers on input {sub.topic_name}, expected {expected}: another '
                    'process on this ROS domain publishes it')
            if self.sync is not None and inputs[sub.topic_name].paired:
                text += '; in lockstep it would shift the tick pairing, so the run ends'
                self.get_logger().error(text)
                raise SystemExit(text)
            self.get_logger().warning(text)


_REJECTED = object()
_ARGV: Optional[list] = None     # the command line run() was given (None: sys.argv)


# --- main() -----------------------------------------------------------------------------------
#: ``lean`` (default, :class:`aiauv_description.ros.executor.LeanExecutor`) or
#: ``single_threaded`` (rclpy's own, for comparison: ``AIAUV_EXECUTOR=single_threaded``).
EXECUTOR_ENV = 'AIAUV_EXECUTOR'
#: A directory where :func:`run` writes a cProfile of each node's spin (``<node>.prof``).
PROFILE_ENV = 'AIAUV_PROFILE'
#: When set, :func:`run` prints ``cpu: <node> <s>`` on stderr at exit (the spin's CPU time).
CPU_REPORT_ENV = 'AIAUV_CPU_REPORT'


def make_executor(batch_nodes: bool = False):
    """The executor :func:`run` spins (see :data:`EXECUTOR_ENV`); ``batch_nodes``: see
    :class:`~aiauv_description.ros.executor.LeanExecutor` (a container's).

    The lean executor relies on rclpy internals: when :func:`~aiauv_description.ros.executor.
    lean_problem` finds the version or a name different, rclpy's ``SingleThreadedExecutor``
    is used instead, with one warning naming what differs.
    """
    kind = os.environ.get(EXECUTOR_ENV, 'lean') or 'lean'
    if kind == 'lean':
        try:     # names the module itself needs: another rclpy may fail its very import
            # lazy: an import failure falls back to rclpy (make_executor)
            from aiauv_description.ros.executor import LeanExecutor, lean_problem
            problem = lean_problem()
        except (ImportError, AttributeError) as exc:
            problem = f'{type(exc).__name__}: {exc}'
        if problem is None:
            return LeanExecutor(batch_nodes=batch_nodes)
        rclpy.logging.get_logger('aiauv_executor').warning(
            f"lean executor disabled: {problem}; falling back to rclpy's "
            'SingleThreadedExecutor (slower)')
        kind = 'single_threaded'
    if kind == 'single_threaded':
        return SingleThreadedExecutor()
    raise ParameterError(f"environment {EXECUTOR_ENV}: expected 'lean' or 'single_threaded', "
                         f"got {kind!r}")


def _spin(executor, node: Node) -> None:
    # lazy: an import failure falls back to rclpy (make_executor)
    from aiauv_description.ros.executor import LeanExecutor
    # a node that reads in batches (visualizer); only an executor that drains every queue per
    # wake-up may sleep between them (rclpy's runs one callback per spin_once)
    batch = getattr(node, 'batch_period', 0.0) if isinstance(executor, LeanExecutor) else 0.0

    def loop() -> None:
        if batch <= 0.0:
            return executor.spin()
        while executor.context.ok():
            executor.spin_once(timeout_sec=0.1)
            time.sleep(batch)        # what arrives meanwhile is taken in one wake-up

    profile_dir = os.environ.get(PROFILE_ENV)
    if profile_dir:  # a benchmark's per-node profile of the spin (not of start-up)
        profiler = cProfile.Profile(time.process_time)  # CPU, not wall: 2 cores, 8 processes
        try:
            profiler.runcall(loop)
        finally:
            os.makedirs(profile_dir, exist_ok=True)
            profiler.dump_stats(os.path.join(profile_dir, f'{node.get_name()}.prof'))
        return
    cpu0 = time.process_time()
    try:
        loop()
    finally:
        if os.environ.get(CPU_REPORT_ENV):
            print(f'cpu: {node.get_name()} {time.process_time() - cpu0:.3f} s', file=sys.stderr,
                  flush=True)


def run(node_factory: Callable[[], Node], args: Optional[list] = None) -> int:
    """The ros2/demos ``main()``: init, spin, clean shutdown on Ctrl-C or external shutdown.

    A :class:`ParameterError` while the node is built is printed and gives exit code 2; a
    ``SystemExit`` (a node ending the run on purpose) gives its code. Start-up objects are
    moved out of the garbage collector's reach (:func:`gc.freeze`): its full collections
    walking ~10^5 CasADi/Pinocchio objects were multi-millisecond stalls in the latency tail.
    """
    global _ARGV
    _ARGV = list(args) if args is not None else None
    # SIGUSR1 dumps every thread's Python stack to stderr from C, without the GIL: what a
    # process that hangs (in DDS or anywhere) is doing, for whoever sends it (the tests do on a
    # hang after SIGINT)
    if hasattr(signal, 'SIGUSR1'):
        faulthandler.register(signal.SIGUSR1, all_threads=True)
    rclpy.init(args=args)
    node = None
    code = 0
    try:
        executor = make_executor()
        node = node_factory()
        executor.add_node(node)
        gc.collect()
        gc.freeze()
        _spin(executor, node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ParameterError as exc:
        print(f'error: {exc}', file=sys.stderr)
        code = 2
    except SystemExit as exc:
        code = int(exc.code) if isinstance(exc.code, int) else 1
        if not isinstance(exc.code, int) and exc.code is not None:
            print(f'error: {exc.code}', file=sys.stderr)
    except Exception:
        # Ctrl-C / SIGTERM shut the context down while a callback (a wall timer) was
        # publishing: that callback then fails on the invalid context. That is a clean stop.
        if node is None or node.context.ok():
            raise
    finally:
        # A DDS teardown that hangs (seen once in ~30 SIGINT stops under test) must not leave
        # the process behind: give destroy + shutdown 5 s, then exit with the code we have.
        guard = threading.Timer(5.0, os._exit, args=(code,))
        guard.daemon = True
        guard.start()
        try:
            if node is not None:
                node.destroy_node()
            rclpy.try_shutdown()
        finally:
            guard.cancel()
    return code


def vehicle_or_error(path: str):
    """The vehicle spec of parameter ``vehicle_file`` ('' = the paper's), or ParameterError."""
    try:
        return load_vehicle(path or None)
    except Exception as exc:  # VehicleFileError, OSError, YAML errors: all "bad file"
        raise ParameterError(f"parameter 'vehicle_file': {exc}") from exc


def as_parameter_error(fn: Callable[[], Any]) -> Any:
    """Run a core's loader; its ``ValueError`` becomes a :class:`ParameterError` (exit 2)."""
    try:
        return fn()
    except ParameterError:
        raise
    except (ValueError, TypeError, KeyError, OSError) as exc:
        raise ParameterError(str(exc)) from exc
