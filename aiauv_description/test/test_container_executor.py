"""What a node container needs of LeanExecutor and of the node base: several nodes with their own
command lines in one process, the node whose callback raised named, a batched (off-path) node
read in batches beside a node read at every wake-up, nothing lost.

Real DDS traffic in one process (ROS_DOMAIN_ID 102, localhost).
"""
import os
import time

import pytest

os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')

import rclpy  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402
from std_msgs.msg import Int64  # noqa: E402

from aiauv_description.ros.executor import LeanExecutor  # noqa: E402
from aiauv_description.ros.node import contract_qos  # noqa: E402
from aiauv_description.ros.node_args import composed, node_options  # noqa: E402

pytestmark = pytest.mark.ros


@pytest.fixture
def ctx():
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=102)
    yield context
    rclpy.try_shutdown(context=context)


def _node(name: str, ctx, args=None) -> Node:
    with composed(args or []):
        return Node(name, context=ctx, **node_options())


def _wait_matched(ex, pub, n: int, timeout: float = 10.0) -> None:
    t_end = time.monotonic() + timeout
    while pub.get_subscription_count() < n and time.monotonic() < t_end:
        ex.spin_once(timeout_sec=0.05)
    assert pub.get_subscription_count() == n


def test_each_node_gets_its_own_command_line(ctx):
    a = _node('a', ctx, ['--ros-args', '-r', '__ns:=/one', '-p', 'x:=1'])
    b = _node('b', ctx, ['--ros-args', '-r', '__ns:=/two', '-p', 'x:=2'])
    try:
        assert (a.get_fully_qualified_name(), b.get_fully_qualified_name()) == ('/one/a', '/two/b')
        assert a.declare_parameter('x', 0).value == 1 and b.declare_parameter('x', 0).value == 2
        assert node_options() == {}      # outside composed(): the process's own arguments
    finally:
        a.destroy_node()
        b.destroy_node()


def test_the_node_whose_callback_raised_is_named(ctx):
    ex = LeanExecutor(context=ctx)
    good, bad = _node('good', ctx), _node('bad', ctx)
    got = []
    good.create_subscription(Int64, '/t', lambda m: got.append(m.data), contract_qos('lockstep'))

    def fails(m):
        raise ValueError(f'bad node saw {m.data}')
    bad.create_subscription(Int64, '/t', fails, contract_qos('lockstep'))
    pub = good.create_publisher(Int64, '/t', contract_qos('lockstep'))
    for n in (good, bad):
        ex.add_node(n)
    try:
        _wait_matched(ex, pub, 2)
        pub.publish(Int64(data=7))
        with pytest.raises(ValueError, match='bad node saw 7'):
            t_end = time.monotonic() + 10.0
            while time.monotonic() < t_end:
                ex.spin_once(timeout_sec=0.05)
        assert ex.failed_node is bad
        ex.spin_once(timeout_sec=0.0)     # a later pass without failure names nobody
        assert ex.failed_node is None
    finally:
        ex.shutdown()
        good.destroy_node()
        bad.destroy_node()


def test_a_batched_node_is_read_in_batches_and_loses_nothing(ctx):
    ex = LeanExecutor(context=ctx, batch_nodes=True)
    ex.cpu = {}
    fast, slow = _node('fast', ctx), _node('slow', ctx)
    slow.batch_period = 0.2           # [s] as the recorder's batch_period_s
    seen = {'fast': [], 'slow': []}
    for n in (fast, slow):
        n.create_subscription(Int64, '/b', lambda b, k=n.get_name(): seen[k].append(
            (time.monotonic(), b)), contract_qos('lockstep'), raw=True)
        ex.add_node(n)
    pub = fast.create_publisher(Int64, '/b', contract_qos('lockstep'))
    try:
        _wait_matched(ex, pub, 2)
        ex.spin_once(timeout_sec=0.0)
        sent = [serialize_message(Int64(data=k)) for k in range(20)]
        for data in sent:                 # one message every 20 ms, for 0.4 s
            pub.publish(data)
            t_end = time.monotonic() + 0.02
            while time.monotonic() < t_end:
                ex.spin_once(timeout_sec=max(0.0, t_end - time.monotonic()))
        t_end = time.monotonic() + 1.0
        while len(seen['slow']) < len(sent) and time.monotonic() < t_end:
            ex.spin_once(timeout_sec=0.05)
        assert [b for _, b in seen['fast']] == sent == [b for _, b in seen['slow']]
        # the fast node took each message within its 20 ms; the batched one took them in a
        # few bursts (one read per 0.2 s), several messages at the same moment
        reads = {round(t, 3) for t, _ in seen['slow']}
        assert len(reads) <= 5 < len({round(t, 3) for t, _ in seen['fast']})
        assert set(ex.cpu) >= {'fast', 'slow'}     # CPU counted per node
    finally:
        ex.shutdown()
        fast.destroy_node()
        slow.destroy_node()
