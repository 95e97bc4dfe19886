"""A node container: several AIAUV nodes in one process, one executor (``--compose``).

What a ROS 2 component container does for C++ components, for rclpy nodes: each node is still
its own ``rclpy.node.Node`` with its own name, namespace, parameters (its own
``--params-file`` and ``-p`` arguments, no global ones: :func:`aiauv_description.ros.node.
composed`) and topics; they share one process, one DDS participant and one
:class:`~aiauv_description.ros.executor.LeanExecutor`, so a delivery between two of them
costs no process switch, and their messages still go through the rmw (the recording is the
same as with one process per node).

``python -m aiauv_description.ros.container SPEC.yaml``, where ``SPEC.yaml`` lists the nodes
in build order::

    nodes:
      - name: plant                          # the node's name (for messages only)
        class: aiauv_sim.plant_node:PlantNode
        args: [--ros-args, -r, __ns:=/aiauv, --params-file, params/plant.yaml]

Failure: a node whose constructor or callback raises ends the container. The traceback is
printed, then the line ``container: node NAME failed (exit code N): ...`` (a
:class:`ParameterError` gives 2, a ``SystemExit`` its code, anything else 1), which the
pipeline's launcher reads to name the node. A node that ends on purpose (``SystemExit(0)``: the
plant after the last tick) ends the container with code 0, as its process would end alone.

Shutdown (the end, SIGINT or SIGTERM): every publisher's messages are acknowledged (at most
5 s), a hosted recorder (a node with ``finish()``) drains what is still queued until its topics
have been quiet for 0.5 s, then writes its summary and closes its file, and every node is
destroyed.

Environment: :data:`~aiauv_description.ros.node.CPU_REPORT_ENV` prints ``cpu: <node> <s>``
for each node's callbacks and ``cpu: <container>/executor <s>`` for the rest (waits, the
wait set), :data:`~aiauv_description.ros.node.PROFILE_ENV` writes ``<container>.prof``.
:data:`RAISE_ENV` is a fault injection for tests.
"""
from __future__ import annotations

import cProfile
import gc
import importlib
import os
import signal
import sys
import threading
import time
import traceback
from pathlib import Path
from typing import Any, Dict, List, Optional

import rclpy
import yaml
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.signals import SignalHandlerOptions

from aiauv_description.ros.node import CPU_REPORT_ENV, PROFILE_ENV, make_executor
from aiauv_description.ros.node_args import composed
from aiauv_description.ros.params import ParameterError

#: Fault injection (tests): ``NAME:K`` makes node NAME's tick callback raise a RuntimeError at
#: its K-th tick, as a bug in its code would.
RAISE_ENV = 'AIAUV_CONTAINER_RAISE'
#: [s] of quiet (no message to a hosted recorder) that ends the drain at shutdown, and its bound.
DRAIN_QUIET, DRAIN_MAX = 0.5, 60.0


class NodeFailed(Exception):
    """A hosted node raised: its name and the exit code its own process would have had."""

    def __init__(self, name: str, code: int, text: str):
        super().__init__(text)
        self.name, self.code, self.text = name, code, text


def load_spec(path: str) -> List[Dict[str, Any]]:
    """The ``nodes`` of a container spec file (module docstring), checked (a key it does not
    know is an error naming it)."""
    data = yaml.safe_load(Path(path).read_text())
    nodes = data.get('nodes') if isinstance(data, dict) else None
    if not isinstance(nodes, list) or not nodes:
        raise ParameterError(f'{path}: expected a non-empty list "nodes"')
    for k in data:
        if k != 'nodes':
            raise ParameterError(f'{path}: top-level key {k!r}: unknown (a container spec holds '
                                 'only "nodes")')
    for i, e in enumerate(nodes):
        if not (isinstance(e, dict) and isinstance(e.get('name'), str)
                and ':' in str(e.get('class', '')) and isinstance(e.get('args', []), list)):
            raise ParameterError(f'{path}: each node needs name, class (module:Class), args')
        for k in e:
            if k not in ('name', 'class', 'args'):
                raise ParameterError(f'{path}: nodes[{i}].{k}: unknown key (allowed: name, '
                                     'class, args)')
    return nodes


def _failed(name: str, exc: BaseException) -> NodeFailed:
    """Print what a failing node raised (the traceback, unless it ended on purpose); the exit
    code its own process would have had."""
    if isinstance(exc, ParameterError):
        code, text = 2, f'error: {exc}'
    elif isinstance(exc, SystemExit):
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
        text = '' if exc.code in (None, 0) or isinstance(exc.code, int) else f'error: {exc.code}'
    else:
        traceback.print_exception(exc, file=sys.stderr)
        code, text = 1, f'{type(exc).__name__}: {exc}'
    return NodeFailed(name, code, text)


def _inject_raise(name: str, node) -> None:
    """:data:`RAISE_ENV`: wrap ``node``'s tick callback so that it raises at tick K."""
    target, _, k = os.environ.get(RAISE_ENV, '').partition(':')
    if target != name or not hasattr(node, '_on_tick'):
        return
    on_tick, count = node._on_tick, [0]

    def raising(t, values):
        count[0] += 1
        if count[0] >= int(k or 1):
            raise RuntimeError(f'{RAISE_ENV}: injected failure of node {name} at tick {count[0]}')
        return on_tick(t, values)
    node._on_tick = raising


class Container:
    """The nodes of one spec, built and spun in one executor (module docstring)."""

    def __init__(self, spec: List[Dict[str, Any]], label: str):
        self.spec, self.label = spec, label
        # nodes off the critical path (recorder, visualizer) beside it are read in batches
        self.executor = make_executor(batch_nodes=True)
        self.nodes: Dict[str, Any] = {}       # name -> node, in build order
        self._stop = False

    def on_signal(self, signum, frame) -> None:
        self._stop = True

    def build(self) -> None:
        """Build every node in order (its own command line); a failure names the node."""
        for e in self.spec:
            module, _, cls = e['class'].partition(':')
            try:
                factory = getattr(importlib.import_module(module), cls)
                with composed([str(a) for a in e.get('args', [])]):
                    node = factory()
            except BaseException as exc:
                raise _failed(e['name'], exc) from exc
            _inject_raise(e['name'], node)
            self.nodes[e['name']] = node
            self.executor.add_node(node)

    def _name_of(self, node) -> str:
        return next((name for name, n in self.nodes.items() if n is node), '?')

    def _batch_period(self) -> float:
        """Only nodes off the critical path (each with a ``batch_period``, e.g. a recorder and
        a visualizer) may be read in batches; one node without lets every wake-up count."""
        periods = [getattr(n, 'batch_period', 0.0) for n in self.nodes.values()]
        return min(periods) if periods and all(p > 0.0 for p in periods) else 0.0

    def spin(self) -> None:
        """Spin until a signal, a node's end or failure (raises :class:`NodeFailed`)."""
        batch = self._batch_period()
        ex = self.executor
        while not self._stop and rclpy.ok():
            try:
                ex.spin_once(timeout_sec=0.1)
            except (KeyboardInterrupt, ExternalShutdownException):
                return
            except BaseException as exc:
                raise _failed(self._name_of(ex.failed_node), exc) from exc
            if batch:
                time.sleep(batch)       # what arrives meanwhile is taken in one wake-up

    def drain(self, without=None) -> None:
        """Shutdown: let every message out, then a hosted recorder read what is queued."""
        nodes = [n for n in self.nodes.values() if n is not without]
        deadline = time.monotonic() + 5.0
        for n in nodes:
            for pub in n.publishers:
                try:
                    pub.wait_for_all_acked(Duration(seconds=max(0.0, deadline - time.monotonic())))
                except Exception:      # a context already shut down: nothing more goes out
                    break
        recorders = [n for n in nodes if hasattr(n, 'finish') and hasattr(n, 'last_rx')]
        if not recorders:
            return
        if without is not None and without in self.executor.get_nodes():
            self.executor.remove_node(without)
        cap = time.monotonic() + DRAIN_MAX
        while rclpy.ok() and time.monotonic() < cap and \
                time.monotonic() - max(r.last_rx for r in recorders) < DRAIN_QUIET:
            try:
                self.executor.spin_once(timeout_sec=0.02)
            except BaseException as exc:   # shutting down: another node's error changes nothing
                name = self._name_of(self.executor.failed_node)
                print(f'container: during the drain, node {name} raised '
                      f'{type(exc).__name__}: {exc}', file=sys.stderr)
                break

    def close(self) -> None:
        """Finish the recorders (summary, close), destroy every node (each guarded)."""
        for name, n in self.nodes.items():
            if hasattr(n, 'finish'):
                try:
                    n.finish()
                except Exception:
                    print(f'container: node {name}: finish failed', file=sys.stderr)
                    traceback.print_exc()
        for n in reversed(list(self.nodes.values())):
            try:
                if n in self.executor.get_nodes():
                    self.executor.remove_node(n)
                n.destroy_node()
            except Exception:
                pass
        self.executor.shutdown()


def _report_cpu(label: str, cpu: Dict[str, float], spin: float) -> None:
    """``cpu:`` lines: each node's callbacks, and the rest of the ``spin`` CPU seconds (the
    executor's own)."""
    for name, s in cpu.items():
        if name:
            print(f'cpu: {name} {s:.3f} s', file=sys.stderr)
    rest = spin - sum(cpu.values())
    print(f'cpu: {label}/executor {rest:.3f} s', file=sys.stderr, flush=True)


def main(argv: Optional[List[str]] = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if len(argv) != 1:
        print('usage: python -m aiauv_description.ros.container SPEC.yaml', file=sys.stderr)
        return 2
    label = Path(argv[0]).stem
    try:
        spec = load_spec(argv[0])
    except (OSError, yaml.YAMLError, ParameterError) as exc:
        print(f'container: {exc}', file=sys.stderr)
        return 2
    rclpy.init(args=[], signal_handler_options=SignalHandlerOptions.NO)
    box = Container(spec, label)
    signal.signal(signal.SIGINT, box.on_signal)
    signal.signal(signal.SIGTERM, box.on_signal)
    report = bool(os.environ.get(CPU_REPORT_ENV))
    if report:
        box.executor.cpu = {}
    profiler = None
    code, ended = 0, None
    cpu0 = cpu1 = time.process_time()
    try:
        box.build()
        gc.collect()   # see ros.node.run: start-up objects out of the full collections
        gc.freeze()
        print(f'container {label}: {", ".join(box.nodes)} ready', file=sys.stderr, flush=True)
        cpu0 = time.process_time()
        if os.environ.get(PROFILE_ENV):
            profiler = cProfile.Profile(time.process_time)
            profiler.enable()
        box.spin()
    except NodeFailed as exc:
        code, ended = exc.code, box.nodes.get(exc.name)
        if exc.code != 0:
            print(f'container: node {exc.name} failed (exit code {exc.code})'
                  + (f': {exc.text}' if exc.text else ''), file=sys.stderr, flush=True)
        else:
            print(f'container: node {exc.name} ended (exit code 0)', file=sys.stderr, flush=True)
    finally:
        cpu1, cpu = time.process_time(), dict(box.executor.cpu or {})
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        if profiler is not None:
            profiler.disable()
            os.makedirs(os.environ[PROFILE_ENV], exist_ok=True)
            profiler.dump_stats(os.path.join(os.environ[PROFILE_ENV], f'{label}.prof'))
        # as ros.node.run: a DDS teardown that hangs must not leave the process behind
        guard = threading.Timer(DRAIN_MAX + 15.0, os._exit, args=(code or 1,))
        guard.daemon = True
        guard.start()
        try:
            box.drain(without=ended)
            if report:     # the spin's CPU (not start-up, not the drain)
                _report_cpu(label, cpu, cpu1 - cpu0)
            box.close()
            rclpy.try_shutdown()
        finally:
            guard.cancel()
    return code


if __name__ == '__main__':
    sys.exit(main())
