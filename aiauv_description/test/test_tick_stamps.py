"""check_tick_stamps: a misaligned lockstep tick is counted and warned about, never silent."""
import numpy as np
import rclpy

from aiauv_description.ros import wire
from aiauv_description.ros.node import Diagnostics, check_tick_stamps


def test_mismatched_stamps_are_counted():
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=48)
    try:
        node = rclpy.create_node('stamps', context=ctx)
        diag = Diagnostics(node, ['stamp_mismatch'])
        names = [f'thruster_{i}' for i in range(1, 8)]
        same = {'wrench': wire.wrench_stamped(0.5, np.zeros(6)),
                'joint_states': wire.joint_state(0.5, names, effort=np.zeros(7))}
        assert check_tick_stamps(node, diag, same, same.keys())
        assert diag.counters['stamp_mismatch'] == 0
        shifted = dict(same, joint_states=wire.joint_state(0.51, names, effort=np.zeros(7)))
        assert not check_tick_stamps(node, diag, shifted, shifted.keys())
        broken = dict(same, wrench=b'\x00\x01')   # unreadable: left to the parser, not counted
        assert check_tick_stamps(node, diag, broken, broken.keys())
        assert diag.counters['stamp_mismatch'] == 1
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)
