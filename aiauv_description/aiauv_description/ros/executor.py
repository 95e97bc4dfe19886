"""A lean single-threaded rclpy executor for the pipeline's nodes.

Why: rclpy's :class:`~rclpy.executors.SingleThreadedExecutor` (Jazzy, rclpy 7) rebuilds its wait
set from every entity of every node, wraps every callback in a :class:`~rclpy.task.Task`
coroutine and triggers its own guard condition twice per callback, which makes the next
wait return at once and rebuild everything again. For a node with a dozen entities that is
some hundreds of microseconds of Python per message; the lockstep pipeline moves about 25
messages a tick through seven processes on the critical path and into the recorder, so it
was bounded by that overhead (≈ 8 ms a tick, 1.3x real time on two cores).

:class:`LeanExecutor` keeps the same semantics for what these nodes use - subscriptions
(typed and raw, with or without ``MessageInfo``), timers (any clock), services (the parameter
services), clients, guard conditions, waitables (the QoS event handlers), tasks created with
:meth:`create_task`, SIGINT and context shutdown - but

* builds the wait set once and rebuilds it only when an entity is created or destroyed
  (rclpy's nodes wake their executor then, through its guard condition);
* takes every queued message of a ready subscription in one go (up to ``burst``), so a
  backlog costs one wait, not one per message;
* calls callbacks directly (a callback that returns a coroutine is run to completion; one
  that waits on a future is refused with an error);
* polls the waitables (the QoS event handlers: every subscription and publisher has one,
  the recorder ~50) and the services (each node's seven parameter and type-description
  services) at most every ``event_period`` seconds instead of at every wake-up: their
  statuses and requests wait in the rmw until taken, so nothing is lost; an event is
  reported, a ``ros2 param`` request answered, up to ``event_period`` later;
* polls the slow timers (period >= ``event_period``: watchdogs, graph watches, flushes, ready
  reports) with them, so such a timer fires up to ``event_period`` late; faster timers (a
  real-time tick) are in every wait. With several nodes in one process (a container) a wake-up
  then costs a wait set of their subscriptions and fast timers alone.

Callback groups are ignored (one thread: nothing runs concurrently anyway).

It uses rclpy internals (the pybind ``WaitSet``, entity handles, a few private attributes of
``Executor``, ``Subscription``, ``Future``, ``Client``), written against rclpy 7.1 (Jazzy).
:func:`lean_problem` checks the version and every one of those names at start-up, and
:func:`aiauv_description.ros.node.make_executor` falls back to rclpy's own
``SingleThreadedExecutor`` with one warning when anything differs: slower, never silently
wrong.
"""
from __future__ import annotations

import inspect
import math
import time
from importlib import metadata
from typing import Any, Dict, Optional, Tuple

from rclpy.client import Client
from rclpy.exceptions import InvalidHandle
from rclpy.executors import Executor, ExternalShutdownException
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.subscription import Subscription
from rclpy.task import Future
from rclpy.waitable import NumberOfEntities

#: rclpy versions the internals below were written and tested against (major.minor).
SUPPORTED_RCLPY = ('7.1',)

#: (object, attribute) pairs of rclpy's that :class:`LeanExecutor` relies on, beyond the
#: public API. Checked by :func:`lean_problem`.
_REQUIRED: tuple = (
    (_rclpy, 'WaitSet'), (_rclpy.WaitSet, 'clear_entities'), (_rclpy.WaitSet, 'add_subscription'),
    (_rclpy.WaitSet, 'add_timer'), (_rclpy.WaitSet, 'add_client'), (_rclpy.WaitSet, 'add_service'),
    (_rclpy.WaitSet, 'add_guard_condition'), (_rclpy.WaitSet, 'wait'),
    (_rclpy.WaitSet, 'get_ready_entities'), (_rclpy.Subscription, 'take_message'),
    (_rclpy.Timer, 'is_timer_ready'), (_rclpy.Timer, 'call_timer'),
    (_rclpy.Service, 'service_take_request'), (_rclpy.Client, 'take_response'),
    (Subscription, '_callback_type'), (Subscription, 'CallbackType'),
    (Executor, '_is_shutdown'), (Executor, '_tasks'), (Executor, '_tasks_lock'),
    (Executor, '_guard'), (Executor, '_sigint_gc'), (Executor, '_context'),
)


def rclpy_version() -> str:
    for dist in ('rclpy', 'ros-jazzy-rclpy', 'ros_rclpy'):
        try:
            return metadata.version(dist)
        except metadata.PackageNotFoundError:
            continue
    return 'unknown'


def lean_problem() -> Optional[str]:
    """Why :class:`LeanExecutor` cannot be trusted with the installed rclpy, or None.

    The version must be one of :data:`SUPPORTED_RCLPY`, and every name of :data:`_REQUIRED`
    must exist: a class attribute, or an instance attribute the class's source assigns
    (``self._guard = ...``; rclpy sets those in ``__init__``). Also checked:
    ``Future._set_executor``, ``Client.get_pending_request``,
    ``Subscription.CallbackType.MessageOnly``.
    """
    version = rclpy_version()
    if not any(version == v or version.startswith(v + '.') for v in SUPPORTED_RCLPY):
        return f'rclpy {version} (the lean executor is written for {", ".join(SUPPORTED_RCLPY)})'
    missing = [f'{o.__name__}.{a}' for o, a in ((Future, '_set_executor'),
                                                 (Client, 'get_pending_request'))
               if not hasattr(o, a)]
    if not hasattr(getattr(Subscription, 'CallbackType', None), 'MessageOnly'):
        missing.append('Subscription.CallbackType.MessageOnly')
    sources: Dict[Any, str] = {}
    for obj, attr in _REQUIRED:
        if hasattr(obj, attr):
            continue
        if isinstance(obj, type) and attr.startswith('_'):
            if obj not in sources:
                try:
                    sources[obj] = inspect.getsource(obj)
                except (OSError, TypeError):
                    sources[obj] = ''
            if f'self.{attr} =' in sources[obj]:
                continue
        missing.append(f'{getattr(obj, "__name__", obj)}.{attr}')
    if missing:
        return f'rclpy {version} lacks {", ".join(missing)}'
    return None


def _drive(result: Any) -> Any:
    """The value of a callback: a returned coroutine is run to completion here. It must not
    wait (await a pending future): that could only be served by this very thread, so it is
    refused with an error instead of spinning forever."""
    if not inspect.iscoroutine(result):
        return result
    try:
        result.send(None)
    except StopIteration as done:
        return done.value
    result.close()
    raise RuntimeError('LeanExecutor: a coroutine callback awaited a pending future; use '
                       "rclpy's executors for callbacks that wait (AIAUV_EXECUTOR=single_threaded)")


class LeanExecutor(Executor):
    """Single-threaded executor with a persistent wait set (see the module docstring).

    Parameters
    ----------
    context : rclpy.context.Context, optional
        Default: the global context.
    burst : int
        Most messages taken from one subscription per wake-up (fairness between topics).
    event_period : float
        [s] of steady time between two polls of the waitables (QoS events) and services.
    batch_nodes : bool
        Read the subscriptions of the nodes that have a ``batch_period`` > 0 (off the critical
        path: the recorder, the visualizer) at most every such period (the shortest), in one
        go, instead of at every wake-up: what arrives meanwhile waits in the rmw (the
        recorder's inputs are keep-all, the visualizer's keep-last ``input_depth`` ticks).
        For a container that hosts them beside the nodes of the critical path, where they
        cannot sleep between reads as in a process of their own. The other nodes' subscriptions
        are then taken one message per wake-up: in a container a lockstep input never holds
        more than one (its next comes after the whole chain has run), so a second take would
        only find the queue empty (a few us each, ~25 a tick); a message that does wait makes
        the next wait return at once.
    """

    def __init__(self, *, context=None, burst: int = 64, event_period: float = 0.1,
                 batch_nodes: bool = False) -> None:
        super().__init__(context=context)
        self._burst = int(burst)
        self._batch_nodes = bool(batch_nodes)
        self._next_batch = 0.0
        self._event_period = float(event_period)
        self._next_event_poll = 0.0
        self._dirty = True      # the entity lists are built by _rebuild before the first wait
        self._ws = None
        self._owner: Dict[int, Any] = {}   # id(entity) -> its node (a container hosts several)
        self._current: Any = None          # the entity whose callback runs
        #: The node whose callback raised out of the last :meth:`spin_once` (None: no callback
        #: raised, e.g. an interrupt during the wait): a container names it.
        self.failed_node = None
        #: node name -> CPU seconds spent in its callbacks; None (default): not measured. A
        #: container sets it to a dict for ``AIAUV_CPU_REPORT`` (two clock reads a callback).
        self.cpu: Optional[Dict[str, float]] = None

    def wake(self) -> None:
        """An entity was created or destroyed (or shutdown): rebuild the wait set."""
        self._dirty = True
        super().wake()

    def add_node(self, node) -> bool:
        self._dirty = True  # the base class triggers its guard directly, not through wake()
        return super().add_node(node)

    def remove_node(self, node) -> None:
        self._dirty = True
        super().remove_node(node)

    def _rebuild(self) -> None:
        self._dirty = False
        nodes = self.get_nodes()
        self._subs = [s for n in nodes for s in n.subscriptions]
        self._timers = [t for n in nodes for t in n.timers]
        self._services = [s for n in nodes for s in n.services]
        self._clients = [c for n in nodes for c in n.clients]
        self._node_guards = [g for n in nodes for g in n.guards]
        self._waitables = [w for n in nodes for w in n.waitables]
        self._guards = self._node_guards + [g for g in (self._guard, self._sigint_gc) if g]
        count = NumberOfEntities(len(self._subs), len(self._guards), len(self._timers),
                                 len(self._clients), len(self._services))
        for w in self._waitables:
            count += w.get_num_entities()
        slow = self._event_period * 1e9
        self._fast_handles = [t.handle for t in self._timers if t.timer_period_ns < slow]
        self._slow_handles = [t.handle for t in self._timers if t.timer_period_ns >= slow]
        batched = {id(n): float(getattr(n, 'batch_period', 0.0) or 0.0) for n in nodes} \
            if self._batch_nodes else {}
        periods = [p for p in batched.values() if p > 0.0]
        if periods and len(periods) == len(nodes):
            batched = {}      # nothing but batched nodes: their process sleeps between reads
        self._batch_period = min(periods) if batched and periods else 0.0
        self._sub_handles = [s.handle for n in nodes if batched.get(id(n), 0.0) <= 0.0
                             for s in n.subscriptions]
        self._batched_handles = [s.handle for n in nodes if batched.get(id(n), 0.0) > 0.0
                                 for s in n.subscriptions]
        one = 1 if self._batch_nodes and batched else self._burst   # see batch_nodes
        self._sub_entry = {
            s.handle.pointer: (s, s.handle, s.msg_type, s.raw,
                               s._callback_type is not Subscription.CallbackType.MessageOnly,
                               self._burst if batched.get(id(n), 0.0) > 0.0 else one)
            for n in nodes for s in n.subscriptions}
        self._client_handles = [c.handle for c in self._clients]
        self._guard_handles = [g.handle for g in self._guards]
        self._service_handles = [s.handle for s in self._services]
        self._ws = _rclpy.WaitSet(count.num_subscriptions, count.num_guard_conditions,
                                  count.num_timers, count.num_clients, count.num_services,
                                  count.num_events, self._context.handle)
        self._owner = {id(e): n for n in nodes for e in (
            n, *n.subscriptions, *n.timers, *n.services, *n.clients, *n.guards, *n.waitables)}
        self._by_ptr = {
            'timer': {t.handle.pointer: t for t in self._timers},
            'service': {s.handle.pointer: s for s in self._services},
            'client': {c.handle.pointer: c for c in self._clients},
        }

    def _run_tasks(self) -> None:
        if not self._tasks:      # the common case, without the lock (a list's truth is atomic)
            return
        with self._tasks_lock:
            tasks = list(self._tasks)
        if not tasks:
            return
        for task, _entity, node in tasks:
            if not task.executing() and not task.done():
                self._current = node
                task()
                if task.exception() is not None:
                    raise task.exception()
        with self._tasks_lock:
            self._tasks = [t for t in self._tasks if not t[0].done() and not t[0].cancelled()]

    def owner(self, entity) -> Any:
        """The node of ``entity`` (a subscription, timer, ... or a node itself), or None."""
        return self._owner.get(id(entity))

    def _call(self, entity, fn, *args) -> Any:
        """Run the callback ``fn(*args)`` of ``entity`` (its node named if it raises)."""
        self._current = entity
        if self.cpu is None:
            result = fn(*args)
            return None if result is None else _drive(result)
        t0 = time.process_time()
        try:
            return _drive(fn(*args))
        finally:
            node = self.owner(entity)
            key = node.get_name() if node is not None else ''
            self.cpu[key] = self.cpu.get(key, 0.0) + time.process_time() - t0

    def spin_once(self, timeout_sec: Optional[float] = None) -> None:
        """Wait (at most ``timeout_sec``; forever if None or < 0) and run all ready work.

        An exception of a callback propagates; :attr:`failed_node` names its node."""
        self._current = self.failed_node = None
        try:
            self._spin_once(timeout_sec)
        except BaseException:
            if self._current is not None:
                self.failed_node = self.owner(self._current)
            raise

    def _spin_once(self, timeout_sec: Optional[float]) -> None:
        if self._is_shutdown:
            return
        self._run_tasks()
        if self._dirty or self._ws is None:
            self._rebuild()
        ws = self._ws
        now, polled, poll_events = self._fill_wait_set(ws)
        ws.wait(self._timeout_ns(timeout_sec, now, polled))
        if self._is_shutdown:
            return
        if not self._context.ok():
            raise ExternalShutdownException()
        timers, subs, guards, services, clients, waitables = self._ready(ws, poll_events)
        # An entity destroyed by an earlier callback of this pass has an invalid handle: it
        # is skipped (InvalidHandle), as rclpy's executor does.
        self._run_timers(timers)
        self._run_subscriptions(subs)
        self._run_services(services)
        self._run_clients(clients)
        for gc in self._node_guards:
            if gc.handle.pointer in guards and gc.callback is not None:
                self._call(gc, gc.callback)
        self._run_waitables(waitables)

    def _fill_wait_set(self, ws) -> Tuple[float, bool, bool]:
        """This pass's wait set: every subscription (the batched ones once a batch period),
        the fast timers, clients and guards; the slow timers, services and waitables once an
        event period. ``(now, polled, poll_events)``: the time, whether there is anything
        polled, whether this pass polls it."""
        ws.clear_entities()
        add = ws.add_subscription
        for h in self._sub_handles:
            add(h)
        now = time.monotonic()
        if self._batched_handles and now >= self._next_batch:
            self._next_batch = now + self._batch_period
            for h in self._batched_handles:
                add(h)
        add = ws.add_timer
        for h in self._fast_handles:
            add(h)
        for h in self._client_handles:
            ws.add_client(h)
        add = ws.add_guard_condition
        for h in self._guard_handles:
            add(h)
        polled = bool(self._waitables or self._services or self._slow_handles)
        poll_events = polled and now >= self._next_event_poll
        if poll_events:
            self._add_polled(ws, now)
        return now, polled, poll_events

    def _add_polled(self, ws, now: float) -> None:
        """The slow timers, services and waitables, polled once an event period."""
        self._next_event_poll = now + self._event_period
        for h in self._slow_handles:
            ws.add_timer(h)
        for h in self._service_handles:
            ws.add_service(h)
        for w in self._waitables:
            w.add_to_wait_set(ws)

    def _timeout_ns(self, timeout_sec: Optional[float], now: float, polled: bool) -> int:
        """The wait's timeout [ns] (-1: forever): ``timeout_sec`` (forever if None or < 0),
        at most until the next poll and the next batched read."""
        if timeout_sec is None or timeout_sec < 0:
            timeout_sec = math.inf
        if polled:  # wake up for the next poll even when nothing arrives
            timeout_sec = min(timeout_sec, max(0.0, self._next_event_poll - now))
        if self._batched_handles:   # and for the next batched read
            timeout_sec = min(timeout_sec, max(0.0, self._next_batch - now))
        return -1 if math.isinf(timeout_sec) else int(timeout_sec * 1e9)

    def _ready(self, ws, poll_events: bool) -> tuple:
        """The ready timers, subscriptions, guards, services, clients and waitables (read
        before any callback runs)."""
        return (ws.get_ready_entities('timer') if self._fast_handles or poll_events else (),
                ws.get_ready_entities('subscription'),
                ws.get_ready_entities('guard_condition') if self._node_guards else (),
                ws.get_ready_entities('service') if poll_events and self._services else (),
                ws.get_ready_entities('client') if self._clients else (),
                [w for w in self._waitables if w.is_ready(ws)] if poll_events else ())

    def _run_timers(self, ready) -> None:
        for tmr in filter(None, map(self._by_ptr['timer'].get, ready)):   # None: not ours
            try:
                with tmr.handle:
                    if not tmr.handle.is_timer_ready():
                        continue
                    tmr.handle.call_timer()
            except InvalidHandle:
                continue
            self._call(tmr, tmr.callback)

    def _run_subscriptions(self, ready) -> None:
        """Up to each subscription's burst of messages (fewer once a callback created or
        destroyed entities)."""
        entries = self._sub_entry
        for ptr in ready:
            entry = entries.get(ptr)
            if entry is None:
                continue
            sub, handle, msg_type, raw, with_info, burst = entry
            for _ in range(burst):
                try:
                    with handle:
                        msg_info = handle.take_message(msg_type, raw)
                except InvalidHandle:
                    break
                if msg_info is None:
                    break
                if with_info:
                    self._call(sub, sub.callback, *msg_info)
                else:
                    self._call(sub, sub.callback, msg_info[0])
                if self._dirty:  # the callback created or destroyed entities
                    break

    def _run_services(self, ready) -> None:
        for srv in filter(None, map(self._by_ptr['service'].get, ready)):
            try:
                with srv.handle:
                    request, header = srv.handle.service_take_request(srv.srv_type.Request)
            except InvalidHandle:
                continue
            if header is not None:
                response = self._call(srv, srv.callback, request, srv.srv_type.Response())
                srv.send_response(response, header)

    def _run_clients(self, ready) -> None:
        for cli in filter(None, map(self._by_ptr['client'].get, ready)):
            try:
                with cli.handle:
                    header, response = cli.handle.take_response(cli.srv_type.Response)
            except InvalidHandle:
                continue
            if header is None:
                continue
            try:
                future = cli.get_pending_request(header.request_id.sequence_number)
            except KeyError:  # the request was cancelled
                continue
            future._set_executor(self)
            self._current = cli
            future.set_result(response)

    def _run_waitables(self, ready) -> None:
        for w in ready:
            try:
                data = w.take_data()
            except InvalidHandle:
                continue
            for future in getattr(w, '_futures', ()):
                future._set_executor(self)
            self._call(w, w.execute, data)

    def spin_once_until_future_complete(self, future, timeout_sec=None) -> None:
        # (spin_until_future_complete has already asked the future to wake this executor)
        timeout = getattr(timeout_sec, 'timeout', timeout_sec)
        self.spin_once(timeout)
