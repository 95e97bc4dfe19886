"""The whole closed loop in one process, without ROS: fast scenario sweeps.

Calls the same cores in the same order as the lockstep pipeline (INTERFACES.md, "Lockstep";
DESIGN.md, "The data, one control tick") and passes every value through the same contract
messages and the same conversions (:mod:`aiauv_description.ros.messages`) the nodes use, so a run
here and a lockstep pipeline run of the same scenario and seed give the same numbers (tested
to 1e-9). One tick k:

1. plant state → ``/clock``, ``ground_truth/odom``, ``joint_states``, ``thrusters/state``
2. mocap core → ``mocap/pose`` (fresh, repeated with its old stamp, or the no-data marker)
3. estimator core (ground-truth relay, EKF or HOSMO with the wrench of tick k−1) →
   ``estimate/odom`` (+ ``estimate/hosmo``)
4. trajectory core → ``reference``, ``joint_reference``
5. controller core (with the allocation error of tick k−1) → ``control/wrench``,
   ``control/sliding_surface``
6. allocation core → ``thrusters/command``, ``allocation/error``
7. plant core integrates t_k → t_k+1 with the command and q_d.

Only the 6 base components of τ go to allocation; the joints follow q_d through the plant's
own servos (paper Sec. V-A).
"""
from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, List, Optional

import numpy as np

from aiauv_allocation.allocation import NODE_KEYS as ALLOC_KEYS, Allocator, load_allocator_params
from aiauv_description.ros import messages as m
from aiauv_description.model import build_model
from aiauv_description.rotations import euler_to_quat
from aiauv_description.vehicle import load_vehicle
from aiauv_observers.ekf import NODE_KEYS as EKF_KEYS, Ekf, load_ekf_params
from aiauv_observers.hosmo import NODE_KEYS as HOSMO_KEYS, HosmoEstimator, load_hosmo_params
from aiauv_sim.mocap import NODE_KEYS as MOCAP_KEYS, Mocap, load_mocap_params
from aiauv_sim.plant import NODE_KEYS as PLANT_KEYS, Plant, load_plant_params

from aiauv_control.laws import (BaseReference, Controller, Estimate, HosmoState, JointMeasurement,
                   JointReference)
from aiauv_control.scenario import Scenario

NS = '/aiauv'


def _topic(key: str) -> str:
    return f'{NS}/{m.TOPICS[key][0]}'


def _core_overrides(values: Dict[str, Any], node_keys) -> Dict[str, Any]:
    return {k: v for k, v in values.items() if k not in node_keys and k != 'duration'}


def _no_data_odometry(t: float):
    """The estimators' "no estimate yet" marker (stamp t, empty frame_id)."""
    return m.odometry(t, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], [0.0] * 3, [0.0] * 3,
                      frame_id='')


@dataclass
class RunResult:
    """Time series of a run (one row per tick) and its summary."""

    t: np.ndarray
    position: np.ndarray          # (N, 3) true base position, world [m]
    quat: np.ndarray              # (N, 4) true base attitude (x, y, z, w)
    position_d: np.ndarray        # (N, 3) reference position
    quat_d: np.ndarray            # (N, 4) reference attitude
    q: np.ndarray                 # (N, n-1) joint angles [rad]
    q_d: np.ndarray               # (N, n-1) joint references [rad]
    thrust: np.ndarray            # (N, m) produced thrust [N]
    command: np.ndarray           # (N, m) commanded thrust [N]
    alloc_error: np.ndarray       # (N, 6) desired minus achievable wrench
    tau: np.ndarray               # (N, 6) desired base wrench
    est_position: np.ndarray      # (N, 3) estimated position (NaN: no estimate)
    summary: Dict[str, Any] = field(default_factory=dict)
    wall_time: float = float('nan')


class ClosedLoop:
    """Cores of every node of the pipeline, wired as the lockstep pipeline wires them."""

    def __init__(self, sc: Scenario, vehicle_file: Optional[str] = None):
        self.sc = sc
        vf = vehicle_file if vehicle_file is not None else (sc.vehicle_file or None)
        self.spec = load_vehicle(vf)
        self.am = build_model(self.spec)
        self.dt = sc.control_period
        self.joint_names = self.spec.joint_names
        self.thruster_names = self.spec.thruster_names
        self.state_names = self.spec.state_names

        pv = sc.node_parameters('plant')
        self.plant = Plant(self.spec, load_plant_params(overrides=_core_overrides(pv, PLANT_KEYS)))
        q0 = np.asarray(pv.get('initial_joint_angles') or np.zeros(self.spec.n_joints), float)
        self.plant.reset(np.asarray(pv['initial_position'], float),
                         euler_to_quat(np.asarray(pv['initial_rpy'], float)), q0)
        self.q_d, self.q_d_dot = q0.copy(), np.zeros(self.spec.n_joints)

        mv = sc.node_parameters('mocap')
        self.mocap = Mocap(load_mocap_params(None, _core_overrides(mv, MOCAP_KEYS)),
                           int(mv.get('seed', sc.seed)))
        self._last_mocap = None

        self.estimator = sc.estimator
        if sc.estimator == 'ekf':
            ev = sc.node_parameters('ekf')
            self.ekf = Ekf(load_ekf_params(overrides=_core_overrides(ev, EKF_KEYS)))
        elif sc.estimator == 'hosmo':
            hv = sc.node_parameters('hosmo')
            hp = load_hosmo_params(overrides=_core_overrides(hv, HOSMO_KEYS))
            hp.validate(self.spec.nv)
            self.hosmo = HosmoEstimator(self.am, hp)
        self._relay_last = None

        self.traj = sc.trajectory()
        self.controller = Controller(sc.controller_params(), self.spec)
        av = sc.node_parameters('allocator')
        self.allocator = Allocator.from_params(
            self.am, load_allocator_params(overrides=_core_overrides(av, ALLOC_KEYS)))
        self._prev_wrench = m.wrench_stamped(0.0, np.zeros(6))      # tick -1: zero (HOSMO)
        self._prev_alloc_err = m.wrench_stamped(0.0, np.zeros(6))   # tick -1: zero (anti-windup)

    # --- one node each -------------------------------------------------------------------
    def _mocap(self, gt) -> Any:
        t_k = m.from_stamp(gt.header.stamp)
        _, position, quat, _, _ = m.odometry_to_arrays(gt)
        out = self.mocap.step(t_k, position, quat)
        self._last_mocap = out
        if not out.has_data:
            return m.pose_stamped(0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 1.0), frame_id='')
        return m.pose_stamped(out.stamp, out.position, out.quat)

    def _estimate(self, gt, mocap, js, wrench_prev):
        t_k = m.from_stamp(js.header.stamp)
        if self.estimator == 'ground_truth':
            _, pos, quat, v, w = m.odometry_to_arrays(gt)
            return m.odometry(m.from_stamp(gt.header.stamp), pos, quat, v, w), None
        meas = None if mocap.header.frame_id == '' else m.pose_stamped_to_arrays(mocap)
        if self.estimator == 'ekf':
            out = self.ekf.step(t_k, meas)
            if not out.has_estimate:
                return _no_data_odometry(t_k), None
            return m.odometry(t_k, out.position, out.quat_xyzw, out.v_body, out.w_body,
                              out.P_pose, out.P_twist), None
        arr = m.joint_state_to_arrays(js, self.joint_names, required=('position',))
        tau = m.wrench_to_array(wrench_prev)[1]
        est = self.hosmo.step(t_k, meas, arr['position'], arr['effort'], tau)
        if not est.has_estimate:
            traj = m.joint_trajectory(t_k, self.state_names, [])
            return _no_data_odometry(t_k), traj
        h = est.hosmo
        return (m.odometry(t_k, est.position, est.quat_xyzw, est.v_body, est.w_body),
                m.joint_trajectory(t_k, self.state_names,
                                   [(h.x1_hat, h.x2_hat, h.x3_hat), (h.z1, h.z2, h.z3)]))

    def _reference(self, clock):
        t = m.from_stamp(clock.clock)
        r = self.traj.sample(t)
        return (m.base_reference(t, r.position, r.quat_xyzw, r.zeta_d, r.zeta_d_dot),
                m.joint_trajectory(t, self.joint_names, [(r.q_d, r.q_d_dot, r.q_d_ddot)]))

    def _control(self, est, hosmo, ref, jref, js, alloc_err):
        estimate = None if est.header.frame_id == '' else Estimate(*m.odometry_to_arrays(est))
        reference = BaseReference(*m.base_reference_to_arrays(ref))
        t_j, pts = m.joint_trajectory_to_arrays(jref, self.joint_names, 1)
        joint_reference = JointReference(t_j, *pts[0])
        d = m.joint_state_to_arrays(js, self.joint_names, required=('position',))
        joints = JointMeasurement(m.from_stamp(js.header.stamp), d['position'], d['velocity'],
                                  d['effort'])
        hs = None
        if hosmo is not None and len(hosmo.points) == 2:
            t_h, hp = m.joint_trajectory_to_arrays(hosmo, self.state_names, 2)
            hs = HosmoState(t_h, hp[0][0], hp[0][1], hp[0][2], hp[1][0], hp[1][1])
        step = self.controller.step(joints.t, estimate, reference, joint_reference, joints, hs,
                                    m.wrench_to_array(alloc_err)[1])
        out = step.output
        return (m.wrench_stamped(step.t, out.tau_base),
                m.joint_state(step.t, self.state_names, out.sigma, out.z, out.u_gsta), step)

    def _allocate(self, wrench, js):
        t_k = m.from_stamp(js.header.stamp)
        tau = m.wrench_to_array(wrench)[1]
        q = m.joint_state_to_arrays(js, self.joint_names, fields=('position',),
                                    required=('position',))['position']
        out = self.allocator.step(tau, q)
        return (m.joint_state(t_k, self.thruster_names, effort=out.f),
                m.wrench_stamped(t_k, out.error))

    # --- the loop ----------------------------------------------------------------------------
    def run(self, duration: Optional[float] = None, recorder=None,
            progress: Optional[Callable[[float, float], None]] = None) -> RunResult:
        """Run ``duration`` [s] (default: the scenario's) and return the time series.

        ``recorder``: an :class:`aiauv_description.recording.McapRecorder`; every message is
        written with the tick as log time, as the lockstep recorder does.
        """
        duration = self.sc.duration if duration is None else duration
        n_ticks = int(np.ceil(duration / self.dt - 1e-9))
        N = n_ticks + 1
        nj, nm = self.spec.n_joints, self.spec.n_thrusters
        rows = {k: np.full((N, w), np.nan) for k, w in (
            ('position', 3), ('quat', 4), ('position_d', 3), ('quat_d', 4), ('q', nj),
            ('q_d', nj), ('thrust', nm), ('command', nm), ('alloc_error', 6), ('tau', 6),
            ('est_position', 3))}
        t_arr = np.zeros(N)
        wall0 = time.monotonic()
        next_progress = 10.0

        def rec(topic: str, msg, t_k: float):
            if recorder is not None:
                recorder.write_msg(topic, msg, m.stamp_ns(m.to_stamp(t_k)))

        for k in range(N):
            t = k * self.dt
            s = self.plant.state()
            clock = m.clock(t)
            gt = m.odometry(t, s.position, s.quat_xyzw, s.v_body, s.w_body)
            js = m.joint_state(t, self.joint_names, s.q, s.q_dot, s.tau_joint)
            ts = m.joint_state(t, self.thruster_names, effort=s.thrust)
            rec('/clock', clock, t)
            rec(_topic('ground_truth'), gt, t)
            rec(_topic('joint_states'), js, t)
            rec(_topic('thruster_state'), ts, t)
            t_arr[k] = t
            rows['position'][k], rows['quat'][k] = s.position, s.quat_xyzw
            rows['q'][k], rows['thrust'][k] = s.q, s.thrust
            mocap = self._mocap(gt)
            rec(_topic('mocap'), mocap, t)
            est, hosmo = self._estimate(gt, mocap, js, self._prev_wrench)
            rec(_topic('estimate'), est, t)
            if hosmo is not None:
                rec(_topic('hosmo'), hosmo, t)
            ref, jref = self._reference(clock)
            rec(_topic('reference'), ref, t)
            rec(_topic('joint_reference'), jref, t)
            wrench, sigma, step = self._control(est, hosmo, ref, jref, js, self._prev_alloc_err)
            rec(_topic('wrench'), wrench, t)
            rec(_topic('sliding_surface'), sigma, t)
            cmd, err = self._allocate(wrench, js)
            rec(_topic('thruster_command'), cmd, t)
            rec(_topic('allocation_error'), err, t)
            self._prev_wrench, self._prev_alloc_err = wrench, err

            _, p_d, q_d_att, _, _ = m.base_reference_to_arrays(ref)
            rows['position_d'][k], rows['quat_d'][k] = p_d, q_d_att
            f = m.joint_state_to_arrays(cmd, self.thruster_names, fields=('effort',),
                                        required=('effort',))['effort']
            rows['command'][k], rows['alloc_error'][k] = f, m.wrench_to_array(err)[1]
            rows['tau'][k] = m.wrench_to_array(wrench)[1]
            if est.header.frame_id != '':
                rows['est_position'][k] = m.odometry_to_arrays(est)[1]
            _, jpts = m.joint_trajectory_to_arrays(jref, self.joint_names, 1)
            rows['q_d'][k] = jpts[0][0]
            # the plant keeps the last good q_d (it is always good here)
            self.q_d, self.q_d_dot = jpts[0][0], jpts[0][1]
            if k == n_ticks:
                break   # the last tick is computed by every node, but not integrated
            self.plant.advance(f, self.q_d, self.q_d_dot, self.dt)
            if progress is not None and t + self.dt >= next_progress - 1e-9:
                next_progress += 10.0
                progress(t + self.dt, time.monotonic() - wall0)
        res = RunResult(t=t_arr, **rows)
        res.wall_time = time.monotonic() - wall0
        return res


def summarize(res: RunResult, transient_s: float) -> Dict[str, Any]:
    """``summary.json``: per-DOF RMS/max tracking error after the transient, peak thrust,
    allocation error (the same metrics function as the reports)."""
    from .metrics import tracking_metrics
    ok = ~np.isnan(res.position_d[:, 0])
    return tracking_metrics(res.t[ok], res.position[ok], res.quat[ok], res.position_d[ok],
                            res.quat_d[ok], transient_s=transient_s, thrust=res.thrust,
                            t_thrust=res.t, alloc_error=res.alloc_error[ok], t_alloc=res.t[ok])
