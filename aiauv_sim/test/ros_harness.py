"""Helpers of the node tests: start a real node as a subprocess, talk to it from an in-test node.

Each test uses a ROS domain of its own (aiauv_sim tests: 30-39) and localhost discovery.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ('aiauv_description', 'aiauv_sim', 'aiauv_control', 'aiauv_observers',
            'aiauv_allocation')
PYTHON = os.environ.get('AIAUV_PYTHON_BIN', str(ROOT / '.venv' / 'bin' / 'python'))
NS = '/aiauv'


def node_env(domain: int) -> Dict[str, str]:
    """Environment of a node subprocess: bootstrap's PYTHONPATH, its own domain, localhost."""
    env = dict(os.environ)
    pp = [str(ROOT / p) for p in PACKAGES]
    if env.get('PYTHONPATH'):
        pp.append(env['PYTHONPATH'])
    env['PYTHONPATH'] = os.pathsep.join(pp)
    env['ROS_DOMAIN_ID'] = str(domain)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
    env.setdefault('AIAUV_CACHE', str(ROOT / '.cache'))
    env['PYTHONUNBUFFERED'] = '1'
    return env


class NodeProcess:
    """A node started as ``python -m <module> --ros-args -r __ns:=/aiauv <args>``."""

    def __init__(self, module_or_argv, domain: int, ros_args: Sequence[str] = (),
                 namespace: str = NS):
        if isinstance(module_or_argv, str):
            argv = [PYTHON, '-m', module_or_argv]
        else:
            argv = list(module_or_argv)
        argv += ['--ros-args', '-r', f'__ns:={namespace}', *ros_args]
        self._out = tempfile.TemporaryFile()
        self._err = tempfile.TemporaryFile()
        self.proc = subprocess.Popen(argv, env=node_env(domain), stdout=self._out,
                                     stderr=self._err, cwd=str(ROOT))

    def wait(self, timeout: float) -> int:
        return self.proc.wait(timeout=timeout)

    def sigint(self, timeout: float = 10.0) -> int:
        self.proc.send_signal(signal.SIGINT)
        return self.proc.wait(timeout=timeout)

    def alive(self) -> bool:
        return self.proc.poll() is None

    def output(self) -> str:
        text = []
        for f in (self._out, self._err):
            f.seek(0)
            text.append(f.read().decode(errors='replace'))
        return '\n'.join(text)

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


class PeerNode:
    """An in-test rclpy node in its own context and domain, spun on demand."""

    def __init__(self, domain: int, name: str = 'test_peer'):
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = Node(name, namespace=NS, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.received: Dict[str, List] = {}

    def subscribe(self, key: str, msg_type, topic: str, qos) -> None:
        self.received[key] = []
        self.node.create_subscription(msg_type, topic,
                                      lambda m, k=key: self.received[k].append(m), qos)

    def spin_until(self, predicate: Callable[[], bool], timeout: float,
                   proc: Optional[NodeProcess] = None) -> bool:
        """Spin until ``predicate()`` (True) or ``timeout`` s of wall time (False)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.02)
        return predicate()

    def spin_for(self, seconds: float) -> None:
        self.spin_until(lambda: False, seconds)

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def diagnostics_counters(msgs, node_name: str) -> Optional[Dict[str, int]]:
    """Counters of the last /diagnostics status of ``node_name`` (fully qualified)."""
    last = None
    for m in msgs:
        for st in m.status:
            if st.name == node_name:
                last = {kv.key: int(kv.value) for kv in st.values}
    return last
