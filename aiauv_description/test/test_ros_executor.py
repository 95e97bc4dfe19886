"""LeanExecutor: the same delivery semantics as rclpy's executor for what the nodes use.

Two nodes in one process, one executor, real DDS traffic (ROS_DOMAIN_ID 47, localhost).
"""
import os
import time

import pytest

os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

import rclpy  # noqa: E402
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue  # noqa: E402
from rcl_interfaces.srv import SetParameters  # noqa: E402
from rclpy.clock import Clock, ClockType  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402
from rclpy.task import Future  # noqa: E402
from std_msgs.msg import Int64  # noqa: E402

from aiauv_description.ros.executor import LeanExecutor  # noqa: E402
from aiauv_description.ros.node import contract_qos  # noqa: E402

pytestmark = pytest.mark.ros


@pytest.fixture
def ctx():
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=47)
    yield context
    rclpy.try_shutdown(context=context)


def _spin_until(ex, cond, timeout=10.0):
    t_end = time.monotonic() + timeout
    while not cond() and time.monotonic() < t_end:
        ex.spin_once(timeout_sec=0.05)
    return cond()


def test_messages_in_order_raw_info_timers_services_tasks(ctx):
    a = rclpy.create_node('lean_a', context=ctx)
    b = rclpy.create_node('lean_b', context=ctx)
    b.declare_parameter('gain', 1.0)
    ex = LeanExecutor(context=ctx)
    ex.add_node(a)
    ex.add_node(b)
    qos = contract_qos('lockstep')
    typed, raw, infos = [], [], []
    subs = [b.create_subscription(Int64, 'numbers', lambda m: typed.append(m.data), qos),
            b.create_subscription(Int64, 'numbers',
                                  lambda d, info: (raw.append(d), infos.append(info)),
                                  qos, raw=True)]
    pub = a.create_publisher(Int64, 'numbers', qos)
    # both directions of the DDS match: the writer's and each reader's
    assert _spin_until(ex, lambda: pub.get_subscription_count() == 2 and
                       all(s.get_publisher_count() == 1 for s in subs))
    n = 500
    for k in range(n):
        pub.publish(Int64(data=k))
    assert _spin_until(ex, lambda: len(typed) == n and len(raw) == n)
    assert typed == list(range(n))                     # keep-all, reliable: all, in order
    assert raw == [serialize_message(Int64(data=k)) for k in range(n)]   # CDR bytes unchanged
    seqs = [i['publication_sequence_number'] for i in infos]
    assert seqs == sorted(seqs) and len(set(seqs)) == n

    # a steady timer, and a one-shot that destroys itself (the wait set is rebuilt)
    ticks, once = [], []
    a.create_timer(0.02, lambda: ticks.append(time.monotonic()),
                   clock=Clock(clock_type=ClockType.STEADY_TIME))

    def one_shot():
        once.append(1)
        a.destroy_timer(shot)
    shot = a.create_timer(0.01, one_shot)
    t0 = time.monotonic()
    _spin_until(ex, lambda: time.monotonic() - t0 > 0.5, timeout=1.0)
    assert once == [1]
    # the timer's period is what is tested: 0.5 s / 0.02 s = 25 ticks, 15..26 allowed (a
    # loaded machine delays ticks, it never adds any)
    assert 15 <= len(ticks) <= 26

    # the parameter services answer (what `ros2 param set` uses)
    cli = a.create_client(SetParameters, '/lean_b/set_parameters')
    assert _spin_until(ex, cli.service_is_ready)
    req = SetParameters.Request(parameters=[Parameter(
        name='gain', value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE,
                                          double_value=2.5))])
    fut = cli.call_async(req)
    ex.spin_until_future_complete(fut, timeout_sec=5.0)
    assert fut.done() and fut.result().results[0].successful
    assert b.get_parameter('gain').value == 2.5

    # tasks and guard conditions
    done = []
    ex.create_task(lambda: done.append('task'))
    gc = a.create_guard_condition(lambda: done.append('guard'))
    gc.trigger()
    assert _spin_until(ex, lambda: set(done) == {'task', 'guard'}, timeout=2.0)
    ex.shutdown()
    a.destroy_node()
    b.destroy_node()


def test_shutdown_of_the_context_ends_spin(ctx):
    node = rclpy.create_node('lean_c', context=ctx)
    ex = LeanExecutor(context=ctx)
    ex.add_node(node)
    node.create_timer(0.05, lambda: rclpy.try_shutdown(context=ctx))
    t0 = time.monotonic()
    try:
        ex.spin()
    except rclpy.executors.ExternalShutdownException:
        pass
    assert time.monotonic() - t0 < 2.0
    node.destroy_node()


def test_nodes_added_late_entities_destroyed_mid_pass_and_waiting_coroutines(ctx):
    a = rclpy.create_node('lean_d', context=ctx)
    ex = LeanExecutor(context=ctx)
    ex.add_node(a)
    ex.spin_once(timeout_sec=0.01)                     # the wait set exists
    b = rclpy.create_node('lean_e', context=ctx)      # a node added after the first spin
    ex.add_node(b)
    qos = contract_qos('lockstep')
    got = {'first': [], 'second': []}
    subs = {}

    def first(msg):  # destroys the second subscription, ready in the same pass
        got['first'].append(msg.data)
        if 'second' in subs:
            b.destroy_subscription(subs.pop('second'))
    b.create_subscription(Int64, 'both', first, qos)
    subs['second'] = b.create_subscription(Int64, 'both',
                                           lambda m: got['second'].append(m.data), qos)
    pub = a.create_publisher(Int64, 'both', qos)
    # both directions of the DDS match: the writer's and each reader's
    assert _spin_until(ex, lambda: pub.get_subscription_count() == 2 and
                       all(s.get_publisher_count() == 1 for s in b.subscriptions))
    for k in range(3):
        pub.publish(Int64(data=k))
    assert _spin_until(ex, lambda: len(got['first']) == 3)
    assert got['first'] == [0, 1, 2] and len(got['second']) <= 3  # no crash on the stale one

    # a coroutine callback that waits on a future is refused, not spun on forever
    pending = Future()

    async def waits():
        await pending
    a.create_timer(0.01, waits)
    with pytest.raises(RuntimeError, match='awaited a pending future'):
        _spin_until(ex, lambda: False, timeout=1.0)
    ex.shutdown()
    a.destroy_node()
    b.destroy_node()
