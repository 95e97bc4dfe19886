"""Node-test helpers (aiauv_observers, aiauv_allocation): a real node as a subprocess and an
in-test rclpy peer in its own context. ROS domains 50-59, localhost discovery."""
from __future__ import annotations

import os
import signal
import subprocess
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
    env = dict(os.environ)
    pp = [str(ROOT / p) for p in PACKAGES] + ([env['PYTHONPATH']] if env.get('PYTHONPATH') else [])
    env.update(PYTHONPATH=os.pathsep.join(pp), ROS_DOMAIN_ID=str(domain),
               ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', PYTHONUNBUFFERED='1')
    env.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
    return env


class NodeProcess:
    """``python -m <module> --ros-args -r __ns:=/aiauv <ros_args>`` in its own domain."""

    def __init__(self, module: str, domain: int, ros_args: Sequence[str] = ()):
        self._log = tempfile.TemporaryFile()
        self.proc = subprocess.Popen(
            [PYTHON, '-m', module, '--ros-args', '-r', f'__ns:={NS}', *ros_args],
            env=node_env(domain), stdout=self._log, stderr=subprocess.STDOUT, cwd=str(ROOT))

    def wait(self, timeout: float) -> int:
        return self.proc.wait(timeout=timeout)

    def output(self) -> str:
        self._log.seek(0)
        return self._log.read().decode(errors='replace')

    def stop(self) -> Optional[int]:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                return self.proc.wait(timeout=10.0)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
                return None
        return self.proc.returncode


class Peer:
    """In-test rclpy node (own context and domain) with publishers and recording subscribers."""

    def __init__(self, domain: int, name: str = 'test_peer'):
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = Node(name, namespace=NS, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.received: Dict[str, List] = {}
        self.pubs = {}

    def subscribe(self, key: str, msg_type, topic: str, qos) -> None:
        self.received[key] = []
        self.node.create_subscription(msg_type, topic,
                                      lambda msg, k=key: self.received[k].append(msg), qos)

    def publisher(self, key: str, msg_type, topic: str, qos) -> None:
        self.pubs[key] = self.node.create_publisher(msg_type, topic, qos)

    def publish(self, key: str, msg) -> None:
        self.pubs[key].publish(msg)

    def spin_until(self, predicate: Callable[[], bool], timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.02)
        return predicate()

    def wait_matched(self, proc: NodeProcess, timeout: float = 20.0) -> bool:
        """Every publisher has a subscriber and every subscription a publisher."""
        def ok():
            if proc.proc.poll() is not None:
                return True
            return (all(p.get_subscription_count() > 0 for p in self.pubs.values()) and
                    all(self.node.count_publishers(s.topic_name) > 0
                        for s in self.node.subscriptions))
        return self.spin_until(ok, timeout) and proc.proc.poll() is None

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def counters(diag_msgs, node_fqn: str) -> Optional[Dict[str, int]]:
    """Counters of the last /diagnostics status named ``node_fqn`` (e.g. '/aiauv/ekf')."""
    last = None
    for msg in diag_msgs:
        for st in msg.status:
            if st.name == node_fqn:
                last = {kv.key: int(kv.value) for kv in st.values}
    return last
