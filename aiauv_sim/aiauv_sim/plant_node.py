"""``aiauv_sim plant``: the hydrodynamic plant as a ROS 2 node (thin wrapper of aiauv_sim.plant).

Per control tick t_k = k * control_period it publishes, all stamped t_k (INTERFACES.md):
``/clock``, ``ground_truth/odom`` (base pose in ``world``, body twist in ``base_link``),
``joint_states`` (q, q_dot, effort = servo torque) and ``thrusters/state`` (effort = thrust
produced). It takes ``thrusters/command`` (JointState, effort = thrust [N] per thruster name)
and ``joint_reference`` (JointTrajectory, one point q_d, q_d_dot, q_d_ddot for the joint
servos). Inputs are subscribed raw and outputs published as CDR bytes, both through
``aiauv_description.ros.wire`` (no message objects: speed). The per-tick computation is one core call, ``Plant.advance(f, q_d, q_d_dot,
control_period)``, so the one-process run gives the same numbers.

Lockstep handshake (default, parameter ``mode``):

1. Ready barrier: tick 0 is sent only when every topic of ``ready_topics`` (``topic`` or
   ``topic:N``) has a publisher and N subscribers in the graph, the plant's own endpoints on
   them are matched (``get_subscription_count()`` / ``get_publisher_count()``), and - in a
   pipeline run, whose launcher sets the ``AIAUV_READY`` handshake (ros_node.READY_ENV) -
   every other node of the run has reported on ``/diagnostics`` that each of ITS publishers
   has matched all of its subscribers and each subscription its publisher (the graph can
   show an endpoint seconds before DDS has matched it, and a VOLATILE first message sent
   before the match is lost); then ``ready_settle`` s (wall) more. Not passed within
   ``ready_timeout`` s of start-up: exit code 1 naming what is still unmatched. Empty ``ready_topics`` =
   the plant's own topics but ``thrusters/state``.
2. After publishing tick k the plant waits for the k-th ``thrusters/command`` AND the k-th
   ``joint_reference`` (TickSync: the n-th message on a topic belongs to tick n, whatever its
   stamp; a differing stamp is only counted as ``stamp_mismatch``), integrates to t_k+1 and
   publishes tick k+1.
3. A bad command (NaN/inf, wrong length, unknown or missing names) is rejected, counted and
   warned about; the tick is still served, with ZERO thrust (the safe choice: a thruster that
   gets garbage stops), so the run never deadlocks. A bad joint reference is rejected the same
   way and the servos keep the last good q_d (the initial joint angles before the first).
4. Watchdog (wall clock): no complete input for ``lockstep_timeout`` s -> exit code 1 with an
   error naming the missing topic(s).
5. ``duration`` > 0: after publishing the tick at t = duration the plant waits for that
   tick's command too (so every node has computed the whole last tick, as in the one-process
   run), does not integrate it, waits (up to 5 s) for its subscribers to acknowledge and
   exits with code 0. In real time it exits right after publishing that tick.

Real time: a wall (steady) timer at ``control_period``; the newest command is used, and one
older than ``command_timeout`` s of wall time (or none yet) gives zero thrust (counted as
``stale``, warned throttled). No ready barrier.

Counters on ``/diagnostics`` (once per simulated second): published, rejected (commands and
joint references), rejected_command, rejected_joint_reference, stale, stamp_mismatch, overrun
(real time: a tick that took longer than the control period of wall time).
"""
from __future__ import annotations

import math
import sys
import time
from typing import Any, Dict, List, Optional

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.expand_topic_name import expand_topic_name
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from aiauv_description.ros import messages as M
from aiauv_description.ros import wire
from aiauv_description.ros.node import (MODES, Diagnostics, ready_spec, ParameterError, TickSync,
                                        check_no_unknown_parameters, contract_qos,
                                        declare_from_file, run)
from aiauv_description.rotations import euler_to_quat
from aiauv_description.vehicle import load_vehicle, package_config

NODE_NAME = 'plant'

#: Node keys with the value used if config/plant.yaml does not list them (it should).
NODE_DEFAULTS: Dict[str, tuple] = {
    'mode': ('lockstep', "'lockstep' (input-driven ticks, keep-all QoS) | 'realtime' (wall timer)"),
    'control_period': (0.01, '[s] control tick; a whole number of integration steps dt'),
    'vehicle_file': ('', "vehicle YAML; '' = the paper's aiauv_description/config/eelume.yaml"),
    'initial_position': ([0.0, 0.0, -1.0], '[m] initial base position in world (z up)'),
    'initial_rpy': ([0.0, 0.0, 0.0], '[rad] initial base roll, pitch, yaw (R = Rz Ry Rx)'),
    'initial_joint_angles': ([], "[rad] initial joint angles; [] = zeros"),
    'command_timeout': (0.1, '[s] wall time after which a real-time command is stale -> 0 N'),
    'lockstep_timeout': (30.0, '[s] wall time waiting for a tick input before exiting 1'),
    'ready_settle': (1.0, '[s] wall time after the ready barrier before tick 0'),
    'ready_timeout': (120.0, '[s] wall time after start-up before an unpassed barrier exits 1'),
    'ready_topics': ([], "topics that must be matched before tick 0; [] = the plant's own"),
    'duration': (0.0, '[s] simulated time after which the plant exits 0; 0 = forever'),
}

#: Keys that this node adds to config/plant.yaml's section (not passed to load_plant_params).
EXTRA_KEYS = ('duration',)

#: Default ready barrier: the plant's own topics (thrusters/state only has the recorder).
DEFAULT_READY_TOPICS = ('/clock', M.TOPICS['ground_truth'][0], M.TOPICS['joint_states'][0],
                        M.TOPICS['thruster_command'][0], M.TOPICS['joint_reference'][0])

_WARN_PERIOD = 1.0  # [s] wall, throttle of repeated warnings


def _number(values: Dict[str, Any], key: str, lo: float = 0.0, strict: bool = True) -> float:
    v = values[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
            or (v <= lo if strict else v < lo):
        rel = '>' if strict else '>='
        raise ParameterError(f"parameter '{key}': expected a number {rel} {lo}, got {v!r}")
    return float(v)


def _vector(values: Dict[str, Any], key: str, n: Optional[int]) -> np.ndarray:
    v = values[key]
    try:
        arr = np.array([float(x) for x in v if not isinstance(x, (bool, str, bytes))],
                       dtype=float)
        ok = len(arr) == len(v)
    except TypeError:
        ok = False
    if not ok or (n is not None and len(arr) != n) or not np.all(np.isfinite(arr)):
        want = f'{n} numbers' if n is not None else 'numbers'
        raise ParameterError(f"parameter '{key}': expected {want}, got {v!r}")
    return arr


#: Simulated time between two progress lines [s].
PROGRESS_PERIOD = 10.0


class PlantNode(Node):
    """ROS wrapper of :class:`aiauv_sim.plant.Plant` with the lockstep / real-time tick."""

    def __init__(self):
        super().__init__(NODE_NAME)
        from aiauv_sim import plant as core  # noqa: the core may be slow to import (CasADi)
        path = package_config('aiauv_sim', 'plant.yaml')
        values = declare_from_file(self, path, NODE_NAME, extra=NODE_DEFAULTS)
        file_keys = [k for k in values if k not in EXTRA_KEYS]

        self.mode = values['mode']
        if self.mode not in MODES:
            raise ParameterError(f"parameter 'mode': expected one of {MODES}, got {self.mode!r}")
        if not isinstance(values['vehicle_file'], str):
            raise ParameterError("parameter 'vehicle_file': expected a string (path or '')")
        try:
            self.spec = load_vehicle(values['vehicle_file'] or None)
        except Exception as exc:
            raise ParameterError(f"parameter 'vehicle_file': {exc}") from exc
        try:
            self.params = core.load_plant_params(
                path, overrides={k: values[k] for k in file_keys})
        except (ValueError, TypeError, KeyError) as exc:
            raise ParameterError(str(exc)) from exc
        self.control_period = _number(values, 'control_period')
        ratio = self.control_period / self.params.dt
        if abs(ratio - round(ratio)) > 1e-6:
            raise ParameterError(f"parameter 'control_period': {self.control_period} s is not a "
                                 f"whole number of integration steps dt = {self.params.dt} s")
        self.command_timeout = _number(values, 'command_timeout')
        self.lockstep_timeout = _number(values, 'lockstep_timeout')
        self.ready_settle = _number(values, 'ready_settle', strict=False)
        self.ready_timeout = _number(values, 'ready_timeout')
        duration = _number(values, 'duration', strict=False)
        self.n_ticks = int(math.ceil(duration / self.control_period - 1e-9)) if duration else 0
        position = _vector(values, 'initial_position', 3)
        rpy = _vector(values, 'initial_rpy', 3)
        q0 = _vector(values, 'initial_joint_angles', None)
        nj = self.spec.n_joints
        if len(q0) == 0:
            q0 = np.zeros(nj)
        elif len(q0) != nj:
            raise ParameterError(f"parameter 'initial_joint_angles': expected {nj} angles (or []) "
                                 f"for vehicle '{self.spec.name}', got {len(q0)}")
        ready = values['ready_topics']
        if not isinstance(ready, (list, tuple)) or not all(isinstance(s, str) and s for s in ready):
            raise ParameterError(f"parameter 'ready_topics': expected a list of topic names, "
                                 f"got {ready!r}")
        check_no_unknown_parameters(self)

        self.plant = core.Plant(self.spec, self.params)
        self.plant.reset(position, euler_to_quat(rpy), q0)
        self.joint_names = list(self.spec.joint_names)
        self.thruster_names = list(self.spec.thruster_names)
        self.zero_thrust = np.zeros(len(self.thruster_names))
        self.q_d = q0.copy()
        self.q_d_dot = np.zeros(nj)
        self.k = 0

        qos = contract_qos(self.mode)
        self.diag = Diagnostics(self, ('published', 'rejected', 'rejected_command',
                                       'rejected_joint_reference', 'stale', 'stamp_mismatch',
                                       'overrun'))
        # Lockstep ready handshake of a pipeline run (ros_node.READY_ENV): tick 0 waits until
        # every node of the run reports that all of its endpoints have matched their peers.
        self._ready_spec = ready_spec()
        self._ready_nodes: Dict[str, bool] = {}
        if self._ready_spec is not None:
            self._ready_nodes = {n: False for n in self._ready_spec.get('nodes', [])}
            self._ready_sub = self.create_subscription(
                M.DIAGNOSTICS_TOPIC[1], M.DIAGNOSTICS_TOPIC[0], self._on_ready_report,
                QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
        clock_topic, clock_type = M.CLOCK_TOPIC
        self.pubs = {
            'clock': self.create_publisher(clock_type, clock_topic, qos),
            'ground_truth': self.create_publisher(M.TOPICS['ground_truth'][1],
                                                  M.TOPICS['ground_truth'][0], qos),
            'joint_states': self.create_publisher(M.TOPICS['joint_states'][1],
                                                  M.TOPICS['joint_states'][0], qos),
            'thruster_state': self.create_publisher(M.TOPICS['thruster_state'][1],
                                                    M.TOPICS['thruster_state'][0], qos),
        }
        self.subs = {
            'command': self.create_subscription(
                M.TOPICS['thruster_command'][1], M.TOPICS['thruster_command'][0],
                lambda m: self._on_input('command', m), qos, raw=True),
            'joint_reference': self.create_subscription(
                M.TOPICS['joint_reference'][1], M.TOPICS['joint_reference'][0],
                lambda m: self._on_input('joint_reference', m), qos, raw=True),
        }
        # entries 'topic' or 'topic:N' (N = subscribers the barrier waits for, default 1:
        # the launcher names the recorder among them, so no first message escapes it)
        self._ready_topics = []
        for entry in (ready or DEFAULT_READY_TOPICS):
            name, _, n = entry.partition(':')
            if n and not n.isdigit():
                raise ParameterError(f"parameter 'ready_topics': {entry!r}: expected "
                                     "'topic' or 'topic:N' with N subscribers")
            self._ready_topics.append((self._expand(name), int(n) if n else 1))
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._last_warn: Dict[str, float] = {}
        self._latest: Dict[str, Any] = {}       # real time: newest good input and its wall time
        self._ready_since: Optional[float] = None
        self._started_at = time.monotonic()
        self._waiting_since: Optional[float] = None
        self._sync = TickSync(('command', 'joint_reference'), self._on_tick)
        self.get_logger().info(
            f'plant: {len(self.joint_names)} joints, {len(self.thruster_names)} thrusters, '
            f'mode {self.mode}, control period {self.control_period:g} s, dt {self.params.dt:g} s,'
            f' duration {duration:g} s')
        if self.mode == 'lockstep':
            self._timer = self.create_timer(0.02, self._wait_ready, clock=self._steady)
        else:
            self._publish_tick()
            self._timer = self.create_timer(self.control_period, self._on_wall_tick,
                                            clock=self._steady)

    # --- helpers --------------------------------------------------------------------------
    def _expand(self, topic: str) -> str:
        return expand_topic_name(topic, self.get_name(), self.get_namespace())

    def _warn(self, key: str, text: str) -> None:
        now = time.monotonic()
        if now - self._last_warn.get(key, -1e9) > _WARN_PERIOD:
            self._last_warn[key] = now
            self.get_logger().warning(text)

    def _parse_command(self, msg) -> np.ndarray:
        f = wire.joint_state_to_arrays(msg, self.thruster_names, fields=('effort',),
                                       required=('effort',))['effort']
        return f

    def _parse_joint_reference(self, msg):
        _, pts = wire.joint_trajectory_to_arrays(msg, self.joint_names, 1)
        return pts[0][0], pts[0][1]

    def _use_input(self, key: str, msg, t_expected: Optional[float]):
        """Parse one input; on a contract violation count, warn and return None."""
        try:
            if key == 'command':
                value = self._parse_command(msg)
            else:
                value = self._parse_joint_reference(msg)
        except M.InvalidMessage as exc:
            self.diag.count('rejected')
            self.diag.count('rejected_' + key)
            self._warn('rejected_' + key, f'rejected {key} ({self.diag.counters["rejected_" + key]}'
                       f' so far): {exc}')
            return None
        if t_expected is not None and \
                M.stamp_ns(M.to_stamp(t_expected)) != wire.stamp_ns(msg):
            self.diag.count('stamp_mismatch')
            self._warn('stamp_mismatch', f'{key} for tick {self.k} (t = {t_expected:.3f} s) is '
                       f'stamped {wire.stamp(msg):.3f} s')
        return value

    def _publish_tick(self) -> None:
        s = self.plant.state()
        t = self.k * self.control_period
        # critical path first: ground truth (-> estimator -> controller), /clock (-> trajectory
        # -> controller), joint states (controller, allocator); thruster state feeds the recorder
        self.pubs['ground_truth'].publish(wire.odometry(t, s.position, s.quat_xyzw, s.v_body,
                                                        s.w_body))
        self.pubs['clock'].publish(wire.clock(t))
        self.pubs['joint_states'].publish(wire.joint_state(t, self.joint_names, s.q, s.q_dot,
                                                           s.tau_joint))
        self.pubs['thruster_state'].publish(wire.joint_state(t, self.thruster_names,
                                                             effort=s.thrust))
        self.diag.count('published')
        self.diag.tick(t)
        self._waiting_since = time.monotonic()
        self._progress(t)
        if self.n_ticks and self.k >= self.n_ticks and self.mode == 'realtime':
            self._finish(t)

    def _progress(self, t: float) -> None:
        """Log simulated time and real-time factor every PROGRESS_PERIOD of simulated time
        (the pipeline script shows these lines while a long run goes on)."""
        now = time.monotonic()
        if self.k == 0:
            self._progress_wall0, self._next_progress = now, PROGRESS_PERIOD
            return
        if t + 1e-9 < self._next_progress:
            return
        self._next_progress += PROGRESS_PERIOD
        rtf = t / max(now - self._progress_wall0, 1e-9)
        self.get_logger().info(f'progress: t = {t:.1f} s, real-time factor {rtf:.1f}x')

    def _finish(self, t: float) -> None:
        self.diag.tick(t, force=True)
        deadline = time.monotonic() + 5.0
        for pub in [*self.pubs.values(), self.diag._pub]:
            pub.wait_for_all_acked(Duration(seconds=max(0.0, deadline - time.monotonic())))
        self.get_logger().info(f'plant: run over at t = {t:g} s ({self.k} ticks)')
        raise SystemExit(0)

    def _advance(self, f: np.ndarray) -> None:
        try:
            self.plant.advance(f, self.q_d, self.q_d_dot, self.control_period)
        except (FloatingPointError, ValueError) as exc:  # a diverged simulation ends the run
            text = f'plant: integration failed at tick {self.k}: {exc}'
            self.get_logger().error(text)
            raise SystemExit(text) from exc
        self.k += 1
        self._publish_tick()

    # --- lockstep -----------------------------------------------------------------------
    def _wait_ready(self) -> None:
        if self._ready_since is None:
            missing = self._unmatched()
            if missing:
                self._warn('ready', f'ready barrier: waiting for {missing}')
                if time.monotonic() - self._started_at > self.ready_timeout:
                    text = (f'ready barrier not passed after {self.ready_timeout:g} s '
                            f'(ready_timeout): still unmatched {missing}')
                    self.get_logger().error(text)
                    raise SystemExit(text)
                return
            self._ready_since = time.monotonic()
            return
        if time.monotonic() - self._ready_since < self.ready_settle:
            return
        self._timer.cancel()
        self.destroy_timer(self._timer)
        self.get_logger().info('plant: ready barrier passed, tick 0')
        self._publish_tick()
        self._timer = self.create_timer(min(1.0, self.lockstep_timeout / 4.0), self._watchdog,
                                        clock=self._steady)

    def _on_ready_report(self, msg) -> None:
        for st in msg.status:
            if st.name in self._ready_nodes:
                vals = {kv.key: kv.value for kv in st.values}
                if 'ready' in vals:
                    self._ready_nodes[st.name] = vals['ready'] == 'true'

    def _unmatched(self) -> List[str]:
        """Ready-barrier topics that still lack a publisher, a subscriber or a match."""
        missing = [f'node {n}' for n, ok in self._ready_nodes.items() if not ok]
        if self._ready_spec is not None:
            missing += self.diag.unmatched()
        own_pubs = {p.topic_name: p for p in self.pubs.values()}
        own_subs = {s.topic_name: s for s in self.subs.values()}
        for topic, n_subs in self._ready_topics:
            if self.count_publishers(topic) < 1 or self.count_subscribers(topic) < n_subs:
                missing.append(topic)
            elif topic in own_pubs and own_pubs[topic].get_subscription_count() < 1:
                missing.append(topic)
            elif topic in own_subs and own_subs[topic].get_publisher_count() < 1:
                missing.append(topic)
        return missing

    def _on_input(self, key: str, msg) -> None:
        if self.mode == 'lockstep':
            self._sync.push(key, msg)
            return
        value = self._use_input(key, msg, None)
        if value is not None:
            self._latest[key] = (value, time.monotonic())

    def _on_tick(self, batch: Dict[str, Any]) -> None:
        t = self.k * self.control_period
        if self.n_ticks and self.k >= self.n_ticks:
            # Lockstep: the run ends once the last tick's command is in, so every node has
            # computed (and the recorder has seen) the whole last tick, as in the one-process run.
            self._finish(t)
        f = self._use_input('command', batch['command'], t)
        ref = self._use_input('joint_reference', batch['joint_reference'], t)
        if ref is not None:
            self.q_d, self.q_d_dot = ref
        self._advance(self.zero_thrust if f is None else f)

    def _watchdog(self) -> None:
        waited = time.monotonic() - (self._waiting_since or time.monotonic())
        if waited <= self.lockstep_timeout:
            return
        names = {'command': self.subs['command'].topic_name,
                 'joint_reference': self.subs['joint_reference'].topic_name}
        missing = [names[k] for k, n in self._sync.backlog().items() if n == 0]
        text = (f'lockstep timeout: no message on {", ".join(missing)} for tick {self.k} '
                f'(t = {self.k * self.control_period:.3f} s) after {waited:.1f} s '
                f'(lockstep_timeout = {self.lockstep_timeout:g} s)')
        self.get_logger().error(text)
        raise SystemExit(text)

    # --- real time -----------------------------------------------------------------------
    def _on_wall_tick(self) -> None:
        now = time.monotonic()
        cmd = self._latest.get('command')
        if cmd is None or now - cmd[1] > self.command_timeout:
            self.diag.count('stale')
            age = 'none received' if cmd is None else f'{now - cmd[1]:.3f} s old'
            self._warn('stale', f'thruster command stale ({age}, command_timeout = '
                       f'{self.command_timeout:g} s): zero thrust')
            f = self.zero_thrust
        else:
            f = cmd[0]
        ref = self._latest.get('joint_reference')
        if ref is not None:
            self.q_d, self.q_d_dot = ref[0]
        self._advance(f)
        if time.monotonic() - now > self.control_period:  # slower than real time
            self.diag.count('overrun')
            self._warn('overrun', f'tick took {time.monotonic() - now:.4f} s > control period '
                       f'{self.control_period:g} s: slower than real time (compiled: '
                       f'{self.params.compiled})')


def main(args=None):
    sys.exit(run(PlantNode, args))


if __name__ == '__main__':
    main()
