"""The lean executor cannot break silently: a different rclpy (version or a private name it
relies on) falls back to rclpy's own executor with one warning; and, on real DDS traffic
(ROS_DOMAIN_ID 18, localhost), QoS events and a burst on many subscriptions are delivered."""
import os
import sys
import time

import pytest

os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

import rclpy  # noqa: E402
from rclpy.event_handler import SubscriptionEventCallbacks  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.impl.implementation_singleton import rclpy_implementation  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from std_msgs.msg import Int64  # noqa: E402

from aiauv_description.ros import executor as lean  # noqa: E402
from aiauv_description.ros import node as base  # noqa: E402
from aiauv_description.ros.node import contract_qos  # noqa: E402


@pytest.fixture
def default_context():
    rclpy.init(domain_id=18)        # make_executor() builds on the default context
    yield
    rclpy.try_shutdown()


def test_installed_rclpy_passes_the_guard(default_context):
    assert lean.lean_problem() is None
    assert isinstance(base.make_executor(), lean.LeanExecutor)


@pytest.mark.parametrize('break_it, named', [
    (lambda mp: mp.setattr(lean, 'rclpy_version', lambda: '8.0.2'), 'rclpy 8.0.2'),
    (lambda mp: mp.delattr(rclpy.task.Future, '_set_executor'), 'Future._set_executor'),
    (lambda mp: mp.delattr(rclpy_implementation.WaitSet, 'get_ready_entities'),
     'WaitSet.get_ready_entities'),
    (lambda mp: mp.setattr(lean, 'inspect', _no_source), 'Executor._sigint_gc'),
])
def test_a_mismatch_falls_back_to_rclpys_executor_with_one_warning(default_context, monkeypatch,
                                                                     break_it, named):
    warnings = []
    monkeypatch.setattr(rclpy.logging, 'get_logger', lambda name: _Logger(warnings))
    break_it(monkeypatch)
    problem = lean.lean_problem()
    assert problem is not None and named in problem
    ex = base.make_executor()
    assert type(ex) is SingleThreadedExecutor
    assert len(warnings) == 1 and named in warnings[0] and 'SingleThreadedExecutor' in warnings[0]


def test_an_rclpy_the_executor_module_cannot_even_import_falls_back_too(default_context,
                                                                          monkeypatch):
    """Another rclpy may lack a name the module needs at import (``WaitSet``, an exception
    class): the same fallback, not a crash of every node."""
    warnings = []
    monkeypatch.setattr(rclpy.logging, 'get_logger', lambda name: _Logger(warnings))
    monkeypatch.setitem(sys.modules, 'aiauv_description.ros.executor', None)  # import fails
    assert type(base.make_executor()) is SingleThreadedExecutor
    assert len(warnings) == 1 and 'aiauv_description.ros.executor' in warnings[0]


class _Logger:
    def __init__(self, sink):
        self.sink = sink

    def warning(self, text):
        self.sink.append(text)


class _no_source:
    """``inspect`` whose getsource finds nothing: the private instance attributes (assigned
    in rclpy's ``__init__``, seen only in its source) then count as missing."""

    @staticmethod
    def getsource(obj):
        raise OSError('no source')

    iscoroutine = staticmethod(lambda x: False)


@pytest.mark.ros
def test_qos_events_and_a_burst_on_many_subscriptions():
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=18)
    try:
        a = rclpy.create_node('guard_a', context=ctx)
        b = rclpy.create_node('guard_b', context=ctx)
        ex = lean.LeanExecutor(context=ctx, event_period=0.05)
        ex.add_node(a)
        ex.add_node(b)
        # QoS event: a best-effort publisher cannot serve a reliable subscription
        incompatible = []
        b.create_subscription(Int64, 'strict', lambda m: None,
                              QoSProfile(depth=5, reliability=ReliabilityPolicy.RELIABLE),
                              event_callbacks=SubscriptionEventCallbacks(
                                  incompatible_qos=lambda info: incompatible.append(info)))
        a.create_publisher(Int64, 'strict',
                           QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT))
        # a burst: 24 topics x 200 messages, keep-all reliable, published before any spin
        qos = contract_qos('lockstep')
        n_topics, n_msgs = 24, 200
        got = {k: [] for k in range(n_topics)}
        pubs, subs = [], []
        for k in range(n_topics):
            subs.append(b.create_subscription(Int64, f'burst_{k}',
                                              lambda m, k=k: got[k].append(m.data), qos))
            pubs.append(a.create_publisher(Int64, f'burst_{k}', qos))
        # both directions of the DDS match (each writer's and each reader's), and the event
        t_end = time.monotonic() + 15.0
        while time.monotonic() < t_end and not (
                all(p.get_subscription_count() == 1 for p in pubs) and
                all(s.get_publisher_count() == 1 for s in subs) and incompatible):
            ex.spin_once(timeout_sec=0.05)
        assert incompatible and incompatible[0].total_count >= 1   # the event was delivered
        assert all(s.get_publisher_count() == 1 for s in subs)
        for i in range(n_msgs):
            for p in pubs:
                p.publish(Int64(data=i))
        t_end = time.monotonic() + 15.0
        while time.monotonic() < t_end and sum(map(len, got.values())) < n_topics * n_msgs:
            ex.spin_once(timeout_sec=0.05)
        assert all(got[k] == list(range(n_msgs)) for k in got), {k: len(v) for k, v in got.items()}
        ex.shutdown()
        a.destroy_node()
        b.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
