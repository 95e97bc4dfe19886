"""``aiauv_description visualizer``: the vehicle as markers, in the spirit of robot_state_publisher.

Thin wrapper of :mod:`aiauv_description.visualization.scene`. Inputs (all stamped t_k, paired by
stamp, keep-last best-effort: the node may skip ticks and never paces a run; it is outside
the lockstep ready barrier): the base pose (``ground_truth/odom`` or ``estimate/odom``, parameter
``source``), ``joint_states`` (positions), ``thrusters/state`` (produced thrust, effort),
``reference`` and, with ``ghost_joints``, ``joint_reference``. For every tick k with
k % ``every_n_ticks`` == 0 whose inputs all arrived it publishes one
``visualization_msgs/MarkerArray`` on ``visualization/vehicle``, every marker stamped t_k in
``world``. At start it publishes the URDF once on ``/robot_description`` (``std_msgs/String``,
transient local, reliable, depth 1: a late subscriber gets it, as from robot_state_publisher).

Bad input (NaN, wrong joint count, unknown names, malformed bytes) is rejected and counted
(``rejected_<input>``); a tick with a rejected or missing input is not drawn (``not_drawn``),
as is an estimate's "no data" form; ticks dropped before pairing are ``skipped``; input
messages stamped off the ``control_period`` grid are ``off_grid`` (warned: a wrong period).
Counters on ``/diagnostics``; nothing crashes the node.
"""
from __future__ import annotations

import sys
from typing import Any, Dict

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from aiauv_description.messages import markers as wire_markers
from aiauv_description.messages import wire
from aiauv_description.messages.objects import ROBOT_DESCRIPTION_TOPIC, TOPICS
from aiauv_description.model import build_model
from aiauv_description.ros.node import (
    LATCHED_QOS,
    Input,
    TickNode,
    as_parameter_error,
    run,
    vehicle_or_error,
)
from aiauv_description.ros.params import require
from aiauv_description.urdf import vehicle_to_urdf
from aiauv_description.visualization.scene import VehicleVisualizer, load_visualizer_params

#: Markers out: keep-last, so a slow subscriber loses frames instead of blocking the node.
MARKER_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                        reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)


class VisualizerNode(TickNode):
    """The ``visualizer`` node (see the module docstring)."""

    def __init__(self):
        super().__init__('visualizer', 'aiauv_description',
                         counters=('drawn', 'not_drawn', 'skipped', 'rejected_draw',
                                   'off_grid'))
        p = self.params
        require(p, {'source': (lambda v: v in ('ground_truth', 'estimate'),
                               "must be 'ground_truth' or 'estimate'"),
                    'control_period': (lambda v: v > 0, 'must be > 0 [s]'),
                    'input_depth': (lambda v: v >= 1, 'must be >= 1'),
                    'batch_period_s': (lambda v: 0.0 <= v <= 0.1, 'must be in [0, 0.1] s')})
        self.batch_period = p['batch_period_s']     # read by ros.node.run
        spec = vehicle_or_error(p['vehicle_file'])
        self.core = VehicleVisualizer(build_model(spec),
                                      as_parameter_error(lambda: load_visualizer_params(
                                          overrides=p)))
        self.urdf_pub = self.create_publisher(ROBOT_DESCRIPTION_TOPIC[1],
                                              ROBOT_DESCRIPTION_TOPIC[0], LATCHED_QOS)
        self.urdf_pub.publish(wire_markers.string(vehicle_to_urdf(spec)))
        name, typ = TOPICS['vehicle_markers']
        self.pub = self.create_publisher(typ, name, MARKER_QOS)
        self.source = p['source']
        joints, thrusters = spec.joint_names, spec.thruster_names
        inputs = [
            Input(self.source, lambda b: None if wire.header(b)[1] == ''
                  else wire.odometry_to_arrays(b)[1:3]),
            Input('joint_states', lambda b: wire.joint_state_to_arrays(
                b, joints, fields=('position',), required=('position',))['position']),
            Input('thruster_state', lambda b: wire.joint_state_to_arrays(
                b, thrusters, fields=('effort',), required=('effort',))['effort']),
            Input('reference', lambda b: wire.base_reference_to_arrays(b)[1:3])]
        if p['ghost_joints']:
            inputs.append(Input('joint_reference', lambda b: wire.joint_trajectory_to_arrays(
                b, joints, 1)[1][0][0]))
        self._dt_ns = int(round(p['control_period'] * 1e9))
        self.add_inputs(inputs, self.on_tick, clock='joint_states', by_stamp=p['input_depth'],
                        accept=self._drawn_tick)
        self.get_logger().info(
            f"visualizer: {self.source} pose, every {self.core.p.every_n_ticks} tick(s) of "
            f"{p['control_period']:g} s, trail {self.core.p.trail_length} points, URDF on "
            f'{ROBOT_DESCRIPTION_TOPIC[0]}')

    def _drawn_tick(self, stamp_ns: int) -> bool:
        k, rest = divmod(stamp_ns + self._dt_ns // 2, self._dt_ns)
        if abs(rest - self._dt_ns // 2) >= 1000:      # not on a tick (1 µs): never drawn
            n = self.diag.count('off_grid')
            self.warn('off_grid', f'input stamped {stamp_ns * 1e-9:.6f} s is not on the '
                      f'{self._dt_ns * 1e-9:g} s tick grid ({n} messages so far): is '
                      "control_period the run's?")
            self.diag.tick(stamp_ns * 1e-9)           # counters out even if nothing is drawn
            return False
        return self.core.draws(k)

    def on_tick(self, t_k: float, x: Dict[str, Any]) -> None:
        """One drawn tick: the inputs of stamp t_k (None = rejected) -> one MarkerArray."""
        self.diag.counters['skipped'] = self.stamp_sync.skipped
        pose, ref = x[self.source], x['reference']
        if pose is None or ref is None or x['joint_states'] is None \
                or x['thruster_state'] is None or x.get('joint_reference', ()) is None:
            self.diag.count('not_drawn')
            self.diag.tick(t_k)
            return
        try:
            markers = self.core.draw(pose[0], pose[1], x['joint_states'], x['thruster_state'],
                                     ref[0], ref[1], x.get('joint_reference'))
        except ValueError as exc:
            n = self.diag.count('rejected_draw')
            self.warn('draw', f'tick {t_k:.3f} s not drawn ({n} so far): {exc}')
            self.diag.tick(t_k)
            return
        self.pub.publish(wire_markers.marker_array(t_k, markers))
        self.diag.count('drawn')
        self.done(t_k)


def main(args=None):
    sys.exit(run(VisualizerNode, args))


if __name__ == '__main__':
    main()
