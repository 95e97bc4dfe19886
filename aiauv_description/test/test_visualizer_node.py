"""The visualizer as a real process: markers for good ticks only, bad input (NaN pose, wrong
joint count, unknown names) counted and never drawn nor fatal, the URDF to a late subscriber
(transient local), the every-N-ticks selection, a stamp off the tick grid counted."""
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import QoSProfile, ReliabilityPolicy

from aiauv_description.ros import message_objects as M
from aiauv_description.ros.node import LATCHED_QOS
from aiauv_description.ros.testing import (
    NodeProcess,
    PeerNode,
    diagnostics_counters,
    ready_env,
)
from aiauv_description.urdf import vehicle_to_urdf
from aiauv_description.vehicle import load_vehicle

pytestmark = pytest.mark.ros
MODULE = 'aiauv_description.visualization.visualizer_node'
DT = 0.01
SPEC = load_vehicle()
BAD = {20: 'nan_pose', 30: 'seven_joints', 40: 'unknown_name'}
INPUTS = ('ground_truth', 'joint_states', 'thruster_state', 'reference', 'joint_reference')


def _tick(peer, k):
    t = k * DT
    p, q0, z = [0.1 * k * DT, 0.0, -1.0], [0.0, 0.0, 0.0, 1.0], np.zeros(3)
    gt = M.odometry(t, p, q0, z, z)
    names = list(SPEC.joint_names)
    qj = np.full(SPEC.n_joints, 0.1)
    if BAD.get(k) == 'nan_pose':
        gt.pose.pose.position.x = math.nan
    if BAD.get(k) == 'seven_joints':
        names, qj = names[:7], qj[:7]
    if BAD.get(k) == 'unknown_name':
        names[3] = 'joint_x'
    peer.publish('ground_truth', gt)
    if k == 50:   # a stamp off the tick grid (3 ms past a tick): ignored and counted
        peer.publish('ground_truth', M.odometry(t + 0.003, p, q0, z, z))
    peer.publish('joint_states', M.joint_state(t, names, qj, qj, qj))
    peer.publish('thruster_state', M.joint_state(t, SPEC.thruster_names,
                                                 effort=np.linspace(-50, 50, 7)))
    peer.publish('reference', M.base_reference(t, [0.0, 0.0, -1.0], q0, np.zeros(6),
                                               np.zeros(6)))
    peer.publish('joint_reference', M.joint_trajectory(t, SPEC.joint_names,
                                                       [(np.zeros(8),) * 3]))


def test_bad_input_is_counted_never_drawn_and_the_urdf_reaches_a_late_subscriber():
    # its ready report once its own side of every match holds: its best-effort inputs lose,
    # and its markers are lost to, whatever comes before
    proc = NodeProcess(MODULE, 9, ['-p', 'every_n_ticks:=2'],
                       env=ready_env(['vehicle_markers'], INPUTS))
    peer = PeerNode(9)
    try:
        got = peer.subscribe('vehicle_markers')
        diag = peer.subscribe('diag', DiagnosticArray, '/diagnostics',
                              QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
        for key in INPUTS:
            peer.publisher(key)
        assert peer.wait_ready(proc, '/aiauv/visualizer', 30.0), proc.output()
        n = 130                                   # past t = 1 s: counters on /diagnostics
        for k in range(n):
            _tick(peer, k)
            peer.spin_for(0.01)
        assert peer.spin_until(lambda: (diagnostics_counters(diag, '/aiauv/visualizer')
                                        or {}).get('drawn', 0) >= 40, 15.0), proc.output()
        marker_ticks = lambda: [round(M.stamp_ns(a.markers[0].header.stamp) * 1e-9 / DT)
                                for a in got]
        # up to the last tick drawn (markers go out in stamp order; the last stamp's inputs
        # are never overwritten by newer ones, so it is always complete and drawn)
        last = max(k for k in range(0, n, 2) if k not in BAD)
        assert peer.spin_until(lambda: last in marker_ticks(), 15.0), proc.output()
        assert proc.alive(), proc.output()
        ticks = marker_ticks()
        assert all(k % 2 == 0 for k in ticks)                 # every 2nd tick only
        assert not set(ticks) & set(BAD)                      # bad input: no marker
        assert len(ticks) >= 0.8 * (n // 2 - len(BAD))        # it may skip, but rarely here
        for a in got:
            assert {m.header.frame_id for m in a.markers} == {'world'}
            assert len({m.header.stamp.nanosec + m.header.stamp.sec * 10**9
                        for m in a.markers}) == 1
            assert sum(m.ns == 'links' for m in a.markers) == SPEC.n_links
        c = diagnostics_counters(diag, '/aiauv/visualizer')
        assert c['rejected_ground_truth'] == 1 and c['rejected_joint_states'] == 2, c
        assert c['not_drawn'] == 3 and c['off_grid'] == 1, c
        # a subscriber that joins late still gets the URDF once (transient local, depth 1)
        urdf = peer.subscribe('urdf', M.ROBOT_DESCRIPTION_TOPIC[1],
                              M.ROBOT_DESCRIPTION_TOPIC[0], LATCHED_QOS)
        assert peer.spin_until(lambda: urdf, 10.0), proc.output()
        peer.spin_for(0.3)               # a window: no second copy within it
        assert len(urdf) == 1 and urdf[0].data == vehicle_to_urdf(SPEC)
        assert ET.fromstring(urdf[0].data).tag == 'robot'
    finally:
        peer.close()
        assert proc.stop() == 0, proc.output()
