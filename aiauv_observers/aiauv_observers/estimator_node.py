"""The one estimator node: any estimator of the registry (:mod:`aiauv_observers.estimators`)
as a ROS 2 node; ``ekf``, ``hosmo`` and ``ground_truth_relay`` are this node on their entry.

Its inputs are the entry's ``reads``:

* ``ground_truth`` (ground_truth/odom): the trigger and the clock when read; an invalid one
  (NaN, bad quaternion) is rejected (``rejected_invalid``);
* ``mocap`` (mocap/pose): the trigger otherwise. A pose with an empty frame_id is the mocap's
  valid "no data" marker: the estimator gets no measurement (``no_data``). An invalid pose is
  rejected (``rejected_invalid``);
* ``joint_states``: the tick time (its stamp, the plant's) and the joints;
* ``wrench``: the controller's wrench of tick k-1 (a zero wrench for tick 0; in lockstep its
  stamp is the previous tick's, so not checked).

In lockstep a tick with a rejected input is still served (the estimator's "no new data"
form), in real time a rejected trigger starts nothing.

Its outputs are the entry's ``publishes``: estimate/odom (the estimate with its covariance,
if any) and a state topic (``hosmo``: estimate/hosmo, a JointTrajectory with ``joint_names`` =
the vehicle's 6+(n-1) state names and the points of ``EstimatorOutput.state``). Before the
first estimate, or for an estimate with a non-finite value (``nonfinite_output``), the "no
estimate" Odometry (empty frame_id, :func:`~aiauv_description.messages.wire.no_data_odometry`)
and a JointTrajectory without points. The entry names the node's counters
(``node_counters``) and counts its own per tick (:meth:`Estimator.count`).
"""
from __future__ import annotations

import sys
from typing import Any, Callable, Dict, List, Mapping, Type

import numpy as np

from aiauv_description.messages import wire
from aiauv_description.model import build_model
from aiauv_description.ros.node import Input, TickNode, as_parameter_error, run, vehicle_or_error
from aiauv_observers.estimators import EstimatorInputs, estimator_class, params_file

#: Parsed mocap/pose "no data" marker (a valid message: the estimator predicts).
NO_DATA = object()


def parse_mocap(data: bytes):
    """mocap/pose CDR -> ``(stamp, position, quat_xyzw)`` or :data:`NO_DATA`; raises
    InvalidMessage."""
    return NO_DATA if wire.header(data)[1] == '' else wire.pose_stamped_to_arrays(data)


class EstimatorNode(TickNode):
    """The node of the registry's estimator ``ESTIMATOR`` (see the module docstring)."""

    ESTIMATOR = ''
    #: How joint_states is checked (:func:`~aiauv_description.messages.wire.
    #: joint_state_to_arrays`'s keywords): a bad message is rejected.
    JOINT_STATES: Mapping[str, Any] = {'required': ('position',)}

    def __init__(self):
        cls = estimator_class(self.ESTIMATOR)
        super().__init__(cls.node, 'aiauv_observers', kinds=cls.param_kinds,
                         param_file=params_file(cls), counters=cls.node_counters)
        needs_vehicle = cls.uses_model or 'joint_states' in cls.reads   # not the relay
        spec = vehicle_or_error(self.params['vehicle_file']) if needs_vehicle else None
        # the estimator checks its parameters against the vehicle (e.g. HOSMO's 6+(n-1) states)
        self.core = as_parameter_error(lambda: cls.from_params(
            self.params, build_model(spec) if cls.uses_model else None))
        self.pub = self.publisher('estimate')
        state = next((k for k in cls.publishes if k != 'estimate'), None)
        self.pub_state = self.publisher(state) if state else None
        self.state_names = spec.state_names if state else None
        clock = next(k for k in ('ground_truth', 'joint_states', 'mocap') if k in cls.reads)
        self.add_inputs(self.inputs(cls.reads, spec), self.on_tick, clock=clock)

    def inputs(self, reads, spec) -> List[Input]:
        """The node's inputs of ``reads``, the trigger last."""
        make = {
            'ground_truth': lambda: Input('ground_truth', wire.odometry_to_arrays, trigger=True,
                                          counter='rejected_invalid'),
            'joint_states': lambda: Input('joint_states', lambda b: wire.joint_state_to_arrays(
                b, spec.joint_names, **self.JOINT_STATES)),
            'wrench': lambda: Input('wrench', lambda b: wire.wrench_to_array(b)[1],
                                    stamped=False, prefill=wire.wrench_stamped(0.0, np.zeros(6))),
            # not stamp-checked: a pose carries its measurement time t_m <= t_k (latency), and
            # the "no data" marker an old stamp
            'mocap': lambda: Input('mocap', parse_mocap, trigger='ground_truth' not in reads,
                                   stamped=False, counter='rejected_invalid'),
        }
        return [make[k]() for k in make if k in reads]

    def on_tick(self, t_k: float, x: Dict[str, Any]) -> None:
        pose = x.get('mocap')
        if pose is NO_DATA:
            self.diag.count('no_data')
            pose = None
        out = self.core.step(t_k, EstimatorInputs(x.get('ground_truth'), pose,
                                                  x.get('joint_states'), x.get('wrench')))
        for counter, n in self.core.count(out).items():
            self.diag.count(counter, n)
        # no node publishes NaN
        good = out.has_estimate and all(np.isfinite(a).all() for a in out.arrays())
        if out.has_estimate and not good:
            self.diag.count('nonfinite_output')
        self.pub.publish(wire.odometry(t_k, out.position, out.quat_xyzw, out.v_body, out.w_body,
                                       out.P_pose, out.P_twist)
                         if good else wire.no_data_odometry(t_k))
        if self.pub_state is not None:
            self.pub_state.publish(wire.joint_trajectory(t_k, self.state_names,
                                                         out.state if good else []))
        self.done(t_k)


def main_of(node_class: Type[EstimatorNode]) -> Callable[..., None]:
    """The console script ``main(args=None)`` of ``node_class``."""
    def main(args=None):
        sys.exit(run(node_class, args))
    return main
