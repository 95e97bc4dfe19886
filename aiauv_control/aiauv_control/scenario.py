"""Scenario files (``aiauv_control/config/scenarios/*.yaml``): one simulated case, fully named.

A scenario names the shape, the law, the estimator, the duration, the seed, the control period,
the Table II gains file, the reference schedule (already converted to ``world`` ENU / FLU, the
conversion written in the file), the initial state, a plant perturbation and per-node parameter
overrides. :func:`load_scenario` validates it and fails naming the file and the key
(``case.yaml: scenario.reference.changes[2].yaw_deg: expected a number``); a key it does not
know is refused at every level (beside ``scenario:`` too, in a base file, in a node's
overrides: the node's parameters, and in the gains file's sections).

Layout (plain YAML, top key ``scenario``)::

    scenario:
      extends: _base.yaml   # optional: a base file or a list of them (this file's directory,
                            # else the shipped one)
      name, description, shape, law, estimator, duration [s], seed, control_period [s],
      vehicle_file ('' = eelume; the controller's and the HOSMO's model; the plant's nominal),
      gains_file (relative to this file's directory, else to aiauv_control/config/),
      paper_frame: {d0: m}                     # z_world = -(z_paper + d0), documentation
      reference:
        initial: {x, y, z, roll_deg, pitch_deg, yaw_deg}
        changes: [{t, x?, y?, z?, roll_deg?, pitch_deg?, yaw_deg?}, ...]
        joint_angles_deg: [n-1 values]
        moving_head: {joints: [1-based], start, period, setpoints_deg: [[...], ...]}  # optional
      initial_state: {position, rpy_deg, joint_angles_deg}   # optional, default: reference(0)
      plant_perturbation: {added_mass_scale, drag_scale}      # optional, default 1.0
      metrics: {transient_s}                                  # optional, default 20 s
      thruster_faults:                                        # optional (aiauv_sim.actuators)
        detected: true        # the allocator re-solves with the plant's health; false: only
                              # the plant knows (allocator use_thruster_health: false)
        events: [{thruster: thruster_3 (or 3), t: 150.0, kind: stuck_zero | stuck_at | loss |
                  reversed, value: N (stuck_at) / fraction lost (loss)}, ...]
      events: [{t: 100.0, safety: estop | arm | disarm}, ...]  # optional: the supervisor's
                              # scheduled requests, at the first tick t_k >= t (lockstep: exact)
      overrides: {plant: {}, mocap: {}, ekf: {}, hosmo: {}, ground_truth_relay: {},
                  allocator: {}, safety_supervisor: {}, gsta_controller: {},
                  trajectory: {}}   # ROS parameter values

A simulated run is armed from tick 0: the loader gives the safety supervisor
``armed_at_start: true`` (its file's default, false, is a real vehicle's), unless
``overrides.safety_supervisor`` says otherwise; the plant's ``max_thrust`` and
``thruster_rate_limit`` overrides become the supervisor's limits too (its defaults are the
plant's own).

The EKF's measurement noise follows the sensor's (Sec. VI-B: the filter's R is the mocap's noise;
a filter that assumes half the noise gates good poses out as outliers): unless
``overrides.ekf`` sets ``position_noise_std`` / ``orientation_noise_std``, the loader sets them
from the mocap's (``overrides.mocap`` over aiauv_sim's mocap.yaml); if both are set they must
agree within :data:`EKF_NOISE_REL_TOL` (else :class:`ScenarioError`). A noise-free mocap (the
Sec. V cases) leaves the EKF its own ekf.yaml values: its R must stay > 0.

``extends`` (a file or a list of files, merged in their order; chains allowed, a cycle is an
error naming the files): the file states what differs from its bases; mappings merge key by key,
anything else (a list, a value; ``null`` resets an optional key) replaces the base's, and a
``null`` inside a mapping (``overrides: {plant: {thruster_delay: null}}``) removes the base's
key, so that the node's own default applies again. The merged mapping, top keys in layout order, is
validated as a whole, so a key no base knows is still named. Files named ``_*.yaml`` are
bases, not runnable cases: :func:`load_scenario` refuses them, :func:`shipped_scenarios` skips
them. The resolved scenario (``Scenario.raw``) has no ``extends``.

No rclpy here.
"""
from __future__ import annotations

import copy
import functools
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple, Type, Union

import numpy as np
import yaml

from aiauv_allocation.safety.supervisor import EVENT_KINDS
from aiauv_description.ros.params import (
    NAMESPACE,
    ROS_BUILTIN,
    check_sections,
    load,
    match_section,
    node_values,
    read_sections,
)
from aiauv_description.rotations import euler_to_quat
from aiauv_description.vehicle import load_vehicle, package_config
from aiauv_observers.estimators import estimator_class, estimator_names, load_params, node_names
from aiauv_sim.actuators import FAULT_KINDS, ThrusterFault, parse_faults
from aiauv_sim.mocap import KINDS

from .controller import ControllerParams, controller_specs, load_controller_params
from .laws import RegistryError, check_pair, law_class, law_names
from .trajectory import MovingHead, ReferenceSchedule, Trajectory, load_trajectory_params

#: The paper's vehicle shapes (Sec. V-B): name -> (its base scenario, a description). A case is
#: a shape and a law: its scenario is ``<shape>_<law>.yaml`` where the paper's case needs one of
#: its own (law B's moving-head schedule), else the shape's base with the law's registry gains.
SHAPES: Dict[str, Tuple[str, str]] = {
    'c_shape': ('_sec_v.yaml', 'C-shape'),
    'c_shape_moving_head': ('_c_shape_moving_head.yaml', 'C-shape with moving head'),
    'i_shape': ('_i_shape.yaml', 'I-shape'),
}
#: The paper's two laws (law A, Sec. III-A; law B, Sec. III-B), the ones its Sec. V cases run.
PAPER_LAWS: Dict[str, str] = {'gsta': 'A', 'gsta_hosmo': 'B'}
#: The paper's six Sec. V cases: every shape with both laws, as (shape, law).
PAPER_CASES: Tuple[Tuple[str, str], ...] = tuple((s, law) for s in SHAPES for law in PAPER_LAWS)
#: Nodes (besides the estimators of the registry) whose parameters a scenario may override.
FIXED_NODES = ('plant', 'mocap', 'allocator', 'safety_supervisor', 'gsta_controller',
               'trajectory')


def nodes() -> Tuple[str, ...]:
    """Every node whose parameters a scenario may override (the estimators' from the
    registry)."""
    return FIXED_NODES[:2] + node_names() + FIXED_NODES[2:]
#: The package whose ``config/<node>.yaml`` declares each fixed node's parameters (the keys an
#: override or a gains-file section may set; the controller's depend on its law, the
#: estimators' come from the registry).
NODE_PACKAGES = {'plant': 'aiauv_sim', 'mocap': 'aiauv_sim', 'allocator': 'aiauv_allocation',
                 'safety_supervisor': 'aiauv_allocation',
                 'trajectory': 'aiauv_control'}
#: The EKF's measurement-noise keys, named as the mocap's noise keys they must equal.
EKF_NOISE_KEYS = ('position_noise_std', 'orientation_noise_std')
#: Relative tolerance between an explicit EKF measurement noise and the mocap's [-]: 10 %
#: changes the gate's normalised innovation by ~20 %, far from the 2x that rejected a quarter
#: of the good poses in the lab variant before the link.
EKF_NOISE_REL_TOL = 0.1


def gains_nodes() -> Tuple[str, ...]:
    """Nodes a gains file may hold sections for (as the cores name them): the controller and
    the estimators."""
    return tuple(f'{NAMESPACE}/{n}' for n in ('gsta_controller',) + node_names())


class ScenarioError(ValueError):
    """A malformed scenario; the message names the key."""


class PairError(ScenarioError):
    """A law with an estimator that does not give what it reads; the message names both."""


@dataclass
class InitialState:
    """Initial plant state: base pose in ``world`` and joint angles."""

    position: np.ndarray      # (3,) [m]
    rpy: np.ndarray           # (3,) [rad]
    joint_angles: np.ndarray  # (n-1,) [rad]

    @property
    def quat_xyzw(self) -> np.ndarray:
        return euler_to_quat(self.rpy)


@dataclass
class Scenario:
    """A validated scenario (see the module docstring for the file layout)."""

    name: str
    path: Optional[Path]
    shape: str
    law: str
    estimator: str
    duration: float
    seed: int
    control_period: float
    vehicle_file: str
    gains_file: Optional[Path]
    reference: ReferenceSchedule
    initial_state: InitialState
    plant_perturbation: Dict[str, float]
    overrides: Dict[str, Dict[str, Any]]
    transient_s: float = 20.0
    description: str = ''
    paper_frame: Dict[str, float] = field(default_factory=dict)
    raw: Dict[str, Any] = field(default_factory=dict)
    #: plant parameter ``thruster_faults`` entries and whether the allocator knows (None: no key)
    thruster_faults: List[str] = field(default_factory=list)
    faults_detected: Optional[bool] = None
    #: the supervisor's ``safety_events`` entries, '<t> <kind>' (from ``events``)
    safety_events: List[str] = field(default_factory=list)

    def gains(self) -> Dict[str, Dict[str, Any]]:
        """What the gains file gives the controller and each estimator node (rcl matching;
        none, or no gains file: {})."""
        sections = read_sections(self.gains_file) if self.gains_file is not None else []
        return {fqn.rsplit('/', 1)[1]: {k: v for name, vals in sections if match_section(name, fqn)
                          for k, v in vals.items()} for fqn in gains_nodes()}

    def node_parameters(self, node: str) -> Dict[str, Any]:
        """Parameters this scenario sets for ``node`` (on top of the node's config YAML).

        gsta_controller and an estimator's node: law, control_period and vehicle_file (where
        the node has them), the gains file's section, overrides; plant: control_period,
        initial_position / initial_rpy / initial_joint_angles, the perturbation (added_mass_scale,
        drag_scale), overrides; trajectory: scenario_file, overrides; mocap: control_period,
        overrides; others: overrides.
        """
        if node not in nodes():
            raise ScenarioError(f'node_parameters: unknown node {node!r}; one of {nodes()}')
        out: Dict[str, Any] = {}
        if node == 'gsta_controller' or node in node_names():
            keys = _node_keys(node, self.law)
            own = (('law', self.law), ('control_period', self.control_period),
                   ('vehicle_file', self.vehicle_file))
            out.update({k: v for k, v in own if k in keys})
            out.update(self.gains()[node])
        elif node == 'plant':
            s = self.initial_state
            out.update(control_period=self.control_period,
                       initial_position=[float(v) for v in s.position],
                       initial_rpy=[float(v) for v in s.rpy],
                       initial_joint_angles=[float(v) for v in s.joint_angles])
            out.update(self.plant_perturbation)
            if self.thruster_faults:
                out['thruster_faults'] = list(self.thruster_faults)
        elif node == 'allocator' and self.faults_detected is not None:
            out['use_thruster_health'] = self.faults_detected
        elif node == 'safety_supervisor':
            out.update(self._supervisor_parameters())
        elif node == 'trajectory':
            if self.path is not None:
                out['scenario_file'] = str(self.path)
        elif node == 'mocap':
            out['control_period'] = self.control_period
        out.update(self.overrides.get(node, {}))
        return out

    def _supervisor_parameters(self) -> Dict[str, Any]:
        """The safety supervisor's: a simulation is armed from tick 0, its scheduled events,
        the plant's limits as its own."""
        out: Dict[str, Any] = dict(control_period=self.control_period, armed_at_start=True,
                                   safety_events=list(self.safety_events))
        plant = self.overrides.get('plant', {})
        for ours, theirs in (('max_thrust', 'max_thrust'),
                             ('max_thrust_rate', 'thruster_rate_limit')):
            if theirs in plant:
                out[ours] = float(plant[theirs])
        return out

    def controller_params(self) -> ControllerParams:
        """The controller core's parameters (gsta_controller.yaml + gains + overrides)."""
        ov = {'law': self.law, 'control_period': self.control_period,
              'vehicle_file': self.vehicle_file, **self.overrides.get('gsta_controller', {})}
        try:
            return load_controller_params(overrides=ov, gains_file=self.gains_file)
        except ValueError as exc:
            raise ScenarioError(f'{self.path}: {exc}') from exc

    def trajectory(self) -> Trajectory:
        """The reference core, filter time constants from trajectory.yaml + overrides."""
        try:
            p = load_trajectory_params(overrides=self.overrides.get('trajectory', {}))
        except ValueError as exc:
            raise ScenarioError(f'{self.path}: {exc}') from exc
        return Trajectory(self.reference, p)


# --------------------------------------------------------------------------------------------
# validation helpers
# --------------------------------------------------------------------------------------------
def check_number(v: Any, where: str, positive: bool = False, nonneg: bool = False,
                 error: Type[Exception] = ScenarioError) -> float:
    """``v`` as a finite float (``positive``: > 0, ``nonneg``: >= 0); else ``error`` naming
    ``where``."""
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise error(f'{where}: expected a number, got {v!r}')
    if positive and v <= 0:
        raise error(f'{where}: must be > 0, got {v!r}')
    if nonneg and v < 0:
        raise error(f'{where}: must be >= 0, got {v!r}')
    return float(v)


def _nums(v: Any, where: str, n: Optional[int] = None) -> np.ndarray:
    if not isinstance(v, (list, tuple)):
        raise ScenarioError(f'{where}: expected a list of numbers, got {v!r}')
    a = np.array([check_number(x, f'{where}[{i}]') for i, x in enumerate(v)], dtype=float)
    if n is not None and a.size != n:
        raise ScenarioError(f'{where}: expected {n} values, got {a.size}')
    return a


def check_int(v: Any, where: str, minimum: int, error: Type[Exception] = ScenarioError) -> int:
    """``v`` as an integer >= ``minimum``; else ``error`` naming ``where``."""
    if isinstance(v, bool) or not isinstance(v, int):
        raise error(f'{where}: expected an integer, got {v!r}')
    if v < minimum:
        raise error(f'{where}: must be >= {minimum}, got {v}')
    return v


def find_file(value: Any, dirs: Sequence[Path], where: str, what: str = 'file',
              error: Type[Exception] = ScenarioError) -> Path:
    """The file ``value`` names in the first of ``dirs`` that has it (an absolute name: itself),
    resolved; else ``error`` naming ``where``."""
    if not isinstance(value, str) or not value:
        raise error(f'{where}: expected a {what} name, got {value!r}')
    found = [d / value for d in dirs if (d / value).is_file()]
    if not found:
        raise error(f'{where}: {what} {value!r} not found in {", ".join(map(str, dirs))}')
    return found[0].resolve()


def check_mapping(v: Any, where: str, allowed: Optional[tuple] = None, required: tuple = (),
                  error: Type[Exception] = ScenarioError) -> Dict:
    """``v`` as a mapping (None: empty) with only ``allowed`` keys and every ``required`` one;
    else ``error`` naming the key."""
    if v is None:
        v = {}
    if not isinstance(v, dict):
        raise error(f'{where}: expected a mapping, got {v!r}')
    if allowed is not None:
        for k in v:
            if k not in allowed:
                raise error(f'{where}.{k}: unknown key (allowed: {", ".join(allowed)})')
    for k in required:
        if k not in v:
            raise error(f'{where}.{k}: missing')
    return v


def _choice(v: Any, where: str, choices: tuple) -> str:
    if v not in choices:
        raise ScenarioError(f'{where}: expected one of {choices}, got {v!r}')
    return v


_POSE_KEYS = ('x', 'y', 'z', 'roll_deg', 'pitch_deg', 'yaw_deg')


def _pose_values(d: Dict, where: str) -> Dict[int, float]:
    out: Dict[int, float] = {}
    for i, key in enumerate(_POSE_KEYS):
        if key in d:
            v = check_number(d[key], f'{where}.{key}')
            out[i] = math.radians(v) if key.endswith('_deg') else v
    return out


def _deep_merge(base: Dict, over: Dict) -> Dict:
    """``over`` merged into ``base`` key by key; a ``null`` of ``over`` below the top level
    removes the base's key (an override given back to the node's own default)."""
    out = copy.deepcopy(base)
    for k, v in over.items():
        out[k] = _deep_merge_nested(out.get(k), v) if isinstance(v, dict) else copy.deepcopy(v)
    return out


def _deep_merge_nested(base: Any, over: Dict) -> Dict:
    out = copy.deepcopy(base) if isinstance(base, dict) else {}
    for k, v in over.items():
        if v is None:
            out.pop(k, None)
        elif isinstance(v, dict):
            out[k] = _deep_merge_nested(out.get(k), v)
        else:
            out[k] = copy.deepcopy(v)
    return out


_TOP = ('name', 'description', 'shape', 'law', 'estimator', 'duration', 'seed',
        'control_period', 'vehicle_file', 'gains_file', 'paper_frame', 'metrics', 'reference',
        'initial_state', 'plant_perturbation', 'thruster_faults', 'events', 'overrides')


def shipped_dir() -> Path:
    """``aiauv_control/config/scenarios`` (installed share dir, else the source tree)."""
    return package_config('aiauv_control', 'scenarios/c_shape_gsta.yaml').parent


def read_document(path: Path, key: str, error: Type[Exception], what: str, holder: str
                  ) -> Dict[str, Any]:
    """The mapping under the one top-level ``key`` of the YAML file ``path`` (a scenario's
    ``scenario:``, a sweep spec's ``sweep:``); ``error`` naming the file otherwise."""
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise error(f'{path}: cannot read {what}: {exc}') from exc
    if not isinstance(data, dict) or not isinstance(data.get(key), dict):
        raise error(f'{path}: {key}: missing (top-level key `{key}:` expected' + (
            f', found {", ".join(map(repr, data))})' if isinstance(data, dict) and data else ')'))
    for k in data:
        if k != key:
            raise error(f'{path}: top-level key {k!r}: unknown ({holder} holds only `{key}:`)')
    return data[key]


def _read_chain(path: Path, chain: Tuple[Path, ...] = ()
                ) -> Tuple[Dict[str, Any], List[Tuple[Path, Dict[str, Any]]]]:
    """The ``scenario`` mapping of ``path`` merged over its ``extends`` chain (bases first, in
    their order), and ``[(file, its own mapping), ...]`` of the chain, ``path`` first, then the
    bases the later win over (to name an error's file)."""
    own = read_document(path, 'scenario', ScenarioError, 'scenario', 'a scenario file')
    s = dict(own)
    bases = s.pop('extends', None)
    if bases is None:
        return s, [(path, own)]
    if isinstance(bases, str):
        bases = [bases]
    if not isinstance(bases, list) or not bases or not all(
            isinstance(b, str) and b for b in bases):
        raise ScenarioError(f'{path}: scenario.extends: expected a file name or a list of '
                            f'them, got {bases!r}')
    chain += (path.resolve(),)
    merged: Dict[str, Any] = {}
    files: List[Tuple[Path, Dict[str, Any]]] = []
    for base in bases:
        found = [d / base for d in (path.parent, shipped_dir()) if (d / base).is_file()]
        if not found:
            raise ScenarioError(f'{path}: scenario.extends: file {base!r} not found')
        if found[0].resolve() in chain:
            names = ' -> '.join(f.name for f in chain + (found[0].resolve(),))
            raise ScenarioError(f'{path}: scenario.extends: cycle {names}')
        m, f = _read_chain(found[0], chain)
        merged = _deep_merge(merged, m)
        files = f + files
    s = _deep_merge(merged, s)
    # layout order, so that a resolved file reads like a hand-written one
    return (dict(sorted(s.items(), key=lambda kv: _TOP.index(kv[0]) if kv[0] in _TOP else 99)),
            [(path, own)] + files)


_KEY_PATH = re.compile(r'scenario((?:\.[^.\[\]:\s]+|\[\d+\])*)(?=:|\s|$)')


def _has(d: Any, tokens: List[str]) -> bool:
    for t in tokens:
        if isinstance(d, dict) and t in d:
            d = d[t]
        elif isinstance(d, list) and t.isdigit() and int(t) < len(d):
            d = d[int(t)]
        else:
            return False
    return True


def _error_file(path: Path, chain: List[Tuple[Path, Dict[str, Any]]],
                overrides: Optional[Dict[str, Any]], msg: str) -> Optional[str]:
    """The file an error of :func:`load_scenario` comes from, for a message that names only a
    key (``scenario.metrics.transient: unknown key``): the most derived file of the ``extends``
    chain that has that key, else ``path``. None if the message already names a file."""
    m = _KEY_PATH.match(msg)
    if m is None or any(msg.startswith(f'{g}:') for f, _ in chain for g in (f, f.resolve())):
        return None
    tokens = [a or b for a, b in re.findall(r'\.([^.\[\]:\s]+)|\[(\d+)\]', m.group(1))]
    if overrides and _has(overrides, tokens):
        return f'{path} (as overridden: {", ".join(sorted(overrides))})'
    for f, own in chain:
        if _has(own, tokens):
            return str(path) if f == path else f'{f} (a base of {path}, by extends)'
    return str(path)


@functools.lru_cache(maxsize=None)
def _node_keys(node: str, law: str) -> Tuple[str, ...]:
    """The parameters node ``node`` declares when the run's law is ``law`` (its
    ``config/<node>.yaml``; the controller's with the law's own; an estimator's from its
    registry entry), and rclpy's own."""
    if node == 'gsta_controller':
        keys: Tuple[str, ...] = tuple(controller_specs(law)[0])
    elif node in node_names():
        cls = next(c for c in map(estimator_class, estimator_names()) if c.node == node)
        keys = tuple(load_params(cls))
    else:
        f = package_config(NODE_PACKAGES[node], f'{node}.yaml')
        keys = tuple(node_values(f, f'{NAMESPACE}/{node}'))
    return keys + ROS_BUILTIN


def _check_node_keys(node: str, values: Dict[str, Any], where: str, law: str) -> None:
    """An override key that ``node`` does not declare is an error naming node and key (rcl
    passes it on; the node would refuse it at start-up, after the run had begun)."""
    known = _node_keys(node, law)
    for k in values:
        if k not in known:
            raise ScenarioError(f'{where}.{k}: unknown parameter of node {node} (known: '
                                f'{", ".join(sorted(known))})')


def _check_gains_keys(gains_file: Path, where: str, law: str) -> None:
    """Every key of a gains-file section is a parameter of each node the section matches."""
    for name, values in read_sections(gains_file):
        for fqn in gains_nodes():
            node = fqn.rsplit('/', 1)[1]
            known = _node_keys(node, law)
            for k in values if match_section(name, fqn) else ():
                if k not in known:
                    raise ScenarioError(
                        f'{where}: {gains_file}: section {name!r}: unknown parameter {k!r} of '
                        f'node {node} (known: {", ".join(sorted(known))})')


def _vehicle(vehicle_file: Any, where: str):
    """``(vehicle_file, its spec)`` (the default vehicle for an empty name)."""
    if not isinstance(vehicle_file, str):
        raise ScenarioError(f'{where}: expected a file name, got {vehicle_file!r}')
    try:
        return vehicle_file, load_vehicle(vehicle_file or None)
    except (OSError, ValueError) as exc:
        raise ScenarioError(f'{where}: {exc}') from exc


def _gains(value: Any, scen_dir: Path, where: str, law: str) -> Path:
    """The gains file (absolute, else beside the scenario, its parent, or aiauv_control/config),
    resolved, its node sections and their keys checked (for ``law``)."""
    gains_file = find_file(value, (scen_dir, scen_dir.parent, shipped_dir().parent), where)
    try:   # a misspelt section would otherwise leave its node on the defaults, silently
        check_sections(gains_file, gains_nodes())
    except ValueError as exc:
        raise ScenarioError(f'{where}: {exc}') from exc
    _check_gains_keys(gains_file, where, law)
    return gains_file


def _reference_schedule(value: Any, nj: int, where: str) -> ReferenceSchedule:
    """``reference``: the initial pose, its changes, the joint angles, the moving head."""
    R = check_mapping(value, where, ('initial', 'changes', 'joint_angles_deg', 'moving_head'),
             required=('initial', 'joint_angles_deg'))
    ini = check_mapping(R['initial'], f'{where}.initial', _POSE_KEYS, required=_POSE_KEYS)
    initial_pose = np.array(list(_pose_values(ini, f'{where}.initial').values()))  # all six
    changes = _reference_changes(R.get('changes') or [], f'{where}.changes')
    q_shape = np.radians(_nums(R['joint_angles_deg'], f'{where}.joint_angles_deg', nj))
    head = (_moving_head(R['moving_head'], nj, f'{where}.moving_head')
            if R.get('moving_head') is not None else None)
    return ReferenceSchedule(initial_pose=initial_pose, changes=changes,
                             joint_angles=q_shape, moving_head=head)


def _reference_changes(ch_list: Any, where: str) -> List:
    """``reference.changes``: ``[(t, {pose index: value})]``."""
    changes: List = []
    if not isinstance(ch_list, list):
        raise ScenarioError(f'{where}: expected a list')
    for k, ch in enumerate(ch_list):
        w = f'{where}[{k}]'
        ch = check_mapping(ch, w, ('t',) + _POSE_KEYS, required=('t',))
        t = check_number(ch['t'], f'{w}.t', nonneg=True)
        vals = _pose_values(ch, w)
        if not vals:
            raise ScenarioError(f'{w}: names no setpoint (one of {", ".join(_POSE_KEYS)})')
        changes.append((t, vals))
    return changes


def _moving_head(value: Any, nj: int, w: str) -> MovingHead:
    """``reference.moving_head``: joints 1..nj, start, period, the setpoints [deg]."""
    mh = check_mapping(value, w, ('joints', 'start', 'period', 'setpoints_deg'),
              required=('joints', 'start', 'period', 'setpoints_deg'))
    joints = mh['joints']
    if not isinstance(joints, list) or not joints or any(
            isinstance(j, bool) or not isinstance(j, int) or not 1 <= j <= nj for j in joints):
        raise ScenarioError(f'{w}.joints: expected joint numbers 1..{nj}, got {joints!r}')
    sps = mh['setpoints_deg']
    if not isinstance(sps, list) or not sps:
        raise ScenarioError(f'{w}.setpoints_deg: expected a list of setpoints')
    sp = np.radians(np.array([_nums(r, f'{w}.setpoints_deg[{i}]', len(joints))
                              for i, r in enumerate(sps)]))
    return MovingHead(joints=[j - 1 for j in joints],
                      start=check_number(mh['start'], f'{w}.start', nonneg=True),
                      period=check_number(mh['period'], f'{w}.period', positive=True), setpoints=sp)


def _initial_state(value: Any, schedule: ReferenceSchedule, nj: int, where: str
                   ) -> InitialState:
    """``initial_state``; a key it leaves out is the reference's initial value."""
    ist = check_mapping(value, where, ('position', 'rpy_deg', 'joint_angles_deg'))
    initial_pose, q_shape = schedule.initial_pose, schedule.joint_angles
    return InitialState(
        position=(_nums(ist['position'], f'{where}.position', 3)
                  if 'position' in ist else initial_pose[0:3].copy()),
        rpy=(np.radians(_nums(ist['rpy_deg'], f'{where}.rpy_deg', 3))
             if 'rpy_deg' in ist else initial_pose[3:6].copy()),
        joint_angles=(np.radians(_nums(ist['joint_angles_deg'],
                                       f'{where}.joint_angles_deg', nj))
                      if 'joint_angles_deg' in ist else q_shape.copy()))


def _node_overrides(value: Any, where: str, law: str) -> Dict[str, Dict[str, Any]]:
    """``overrides``: per node, ROS parameter values, each a parameter the node declares (the
    controller's: with ``law``)."""
    ov = check_mapping(value, where, nodes())
    overrides_n = {}
    for node, vals in ov.items():
        vals = check_mapping(vals, f'{where}.{node}')
        for k, v in vals.items():
            if not isinstance(k, str) or not _is_param_value(v):
                raise ScenarioError(f'{where}.{node}.{k}: expected a ROS parameter value '
                                    f'(number, bool, string or list of one type), got {v!r}')
        _check_node_keys(node, vals, f'{where}.{node}', law)
        overrides_n[node] = dict(vals)
    return overrides_n


def load_scenario(path: Union[str, Path, None] = None,
                  overrides: Optional[Dict[str, Any]] = None, base_ok: bool = False
                  ) -> Scenario:
    """Load and validate a scenario file.

    Parameters
    ----------
    path : path-like, optional
        Scenario YAML (default: the paper's Sec. V case ``scenarios/c_shape_gsta.yaml``).
    overrides : dict, optional
        Keys of the ``scenario`` mapping that win over the file (deep-merged), e.g.
        ``{'duration': 60.0, 'seed': 3, 'estimator': 'ekf'}`` from command-line flags.
    base_ok : bool
        Accept a base file (``_*.yaml``; :func:`case` completes one into a case).

    Raises
    ------
    ScenarioError
        Naming the file and the key (a key unknown at any level, also in a base file, beside
        ``scenario:``, of a node's overrides or a gains-file section); a law with an estimator
        that does not give what it reads (:class:`PairError`; law ``gsta_hosmo`` needs
        ``hosmo``).
    """
    path = Path(path) if path is not None else shipped_dir() / 'c_shape_gsta.yaml'
    if path.name.startswith('_') and not base_ok:
        raise ScenarioError(f'{path}: a base scenario (name starts with _), not a runnable case')
    s, chain = _read_chain(path)
    try:
        return _validated(path, _deep_merge(s, overrides) if overrides else s)
    except ScenarioError as exc:     # name the file the key is in (a PairError stays one)
        where = _error_file(path, chain, overrides, str(exc))
        if where is None:
            raise
        raise type(exc)(f'{where}: {exc}') from exc


def _validated(path: Path, s: Dict[str, Any]) -> Scenario:
    """:func:`load_scenario` of the merged mapping ``s`` of ``path``."""
    W = 'scenario'
    check_mapping(s, W, _TOP, required=('shape', 'law', 'estimator', 'duration', 'reference'))
    shape = _choice(s['shape'], f'{W}.shape', SHAPES)
    law = _choice(s['law'], f'{W}.law', law_names())
    estimator = _choice(s['estimator'], f'{W}.estimator', estimator_names())
    try:
        check_pair(law, estimator)
    except RegistryError as exc:
        raise PairError(f'{W}.estimator: {exc}') from None
    duration = check_number(s['duration'], f'{W}.duration', positive=True)
    seed = check_int(s.get('seed', 0), f'{W}.seed', 0)
    dt = check_number(s.get('control_period', 0.01), f'{W}.control_period', positive=True)
    vehicle_file, spec = _vehicle(s.get('vehicle_file', '') or '', f'{W}.vehicle_file')
    nj = spec.n_joints
    scen_dir = path.resolve().parent
    # the scenario's gains file, else the law's for the shape (none: the law's own defaults)
    gains = s.get('gains_file') or law_class(law).gains.get(shape)
    gains_file = _gains(gains, scen_dir, f'{W}.gains_file', law) if gains else None

    pf = check_mapping(s.get('paper_frame'), f'{W}.paper_frame', ('d0',))
    paper_frame = {k: check_number(v, f'{W}.paper_frame.{k}') for k, v in pf.items()}

    schedule = _reference_schedule(s['reference'], nj, f'{W}.reference')
    init = _initial_state(s.get('initial_state'), schedule, nj, f'{W}.initial_state')

    pp = check_mapping(s.get('plant_perturbation'), f'{W}.plant_perturbation',
              ('added_mass_scale', 'drag_scale'))
    perturbation = {k: check_number(pp.get(k, 1.0), f'{W}.plant_perturbation.{k}', positive=True)
                    for k in ('added_mass_scale', 'drag_scale')}
    met = check_mapping(s.get('metrics'), f'{W}.metrics', ('transient_s',))
    transient = check_number(met.get('transient_s', 20.0), f'{W}.metrics.transient_s', nonneg=True)
    faults, detected = _thruster_faults(s.get('thruster_faults'), spec, f'{W}.thruster_faults')
    safety_events = _safety_events(s.get('events'), f'{W}.events')
    overrides_n = _node_overrides(s.get('overrides'), f'{W}.overrides', law)
    _link_ekf_noise(overrides_n, s, f'{W}.overrides')
    name = s.get('name', path.stem)
    if not isinstance(name, str):
        raise ScenarioError(f'{W}.name: expected a string')
    scen = Scenario(name=name, path=path.resolve(), shape=shape, law=law,
                    estimator=estimator, duration=duration, seed=seed, control_period=dt,
                    vehicle_file=vehicle_file, gains_file=gains_file, reference=schedule,
                    initial_state=init, plant_perturbation=perturbation,
                    overrides=overrides_n, transient_s=transient,
                    description=str(s.get('description', '')), paper_frame=paper_frame,
                    raw=copy.deepcopy(s), thruster_faults=faults, faults_detected=detected,
                    safety_events=safety_events)
    # the controller's and the filter's parameters must resolve too (names the key if not)
    cp = scen.controller_params()
    try:
        cp.validate(spec.nv)       # the gain lengths, now that the vehicle is known
    except ValueError as exc:
        raise ScenarioError(f'{path}: {exc}') from exc
    scen.trajectory()
    return scen


#: The kinds of a scenario's ``events: [{t, safety}]`` (the supervisor's).
SAFETY_EVENTS = EVENT_KINDS


def _safety_events(v: Any, where: str) -> List[str]:
    """``events`` -> the supervisor's ``safety_events`` entries ``'<t> <kind>'``."""
    if v is None:
        return []
    if not isinstance(v, list):
        raise ScenarioError(f'{where}: expected a list of {{t, safety}}')
    out = []
    for k, ev in enumerate(v):
        w = f'{where}[{k}]'
        d = check_mapping(ev, w, ('t', 'safety'), required=('t', 'safety'))
        t = check_number(d['t'], f'{w}.t', nonneg=True)
        out.append(f"{t!r} {_choice(d['safety'], f'{w}.safety', SAFETY_EVENTS)}")
    return out


def _thruster_faults(v: Any, spec, where: str) -> Tuple[List[str], Optional[bool]]:
    """``thruster_faults`` -> (the plant's ``thruster_faults`` entries, detected or None)."""
    if v is None:
        return [], None
    d = check_mapping(v, where, ('detected', 'events'))
    detected = d.get('detected', True)
    if not isinstance(detected, bool):
        raise ScenarioError(f'{where}.detected: expected true or false, got {detected!r}')
    events = d.get('events') or []
    if not isinstance(events, list):
        raise ScenarioError(f'{where}.events: expected a list')
    names, out = spec.thruster_names, []
    for k, ev in enumerate(events):
        w = f'{where}.events[{k}]'
        ev = check_mapping(ev, w, ('thruster', 't', 'kind', 'value'),
                           required=('thruster', 't', 'kind'))
        th = ev['thruster']
        if isinstance(th, int) and not isinstance(th, bool) and 1 <= th <= len(names):
            th = names[th - 1]
        if th not in names:
            raise ScenarioError(f'{w}.thruster: expected one of {names} or 1..{len(names)}, '
                                f'got {ev["thruster"]!r}')
        kind = _choice(ev['kind'], f'{w}.kind', tuple(FAULT_KINDS))
        if bool(FAULT_KINDS[kind]) != ('value' in ev):
            raise ScenarioError(f'{w}.value: ' + (f'{kind} needs a value ({FAULT_KINDS[kind]})'
                                                  if FAULT_KINDS[kind] else f'{kind} takes none'))
        try:
            out.append(ThrusterFault(names.index(th),
                                     check_number(ev['t'], f'{w}.t', nonneg=True), kind,
                                     check_number(ev.get('value', 0.0), f'{w}.value')
                                     ).entry(names))
            parse_faults(out, names, min(t.max_thrust for t in spec.thrusters))
        except ValueError as exc:
            if isinstance(exc, ScenarioError):
                raise
            raise ScenarioError(f'{w}: {exc}') from None
    return out, detected


def _link_ekf_noise(overrides: Dict[str, Dict[str, Any]], s: Dict[str, Any], where: str) -> None:
    """Set (or check) the EKF's measurement noise from the mocap's (module docstring).

    Written into ``overrides`` and the merged mapping ``s``, so that the resolved scenario
    states the noise the filter ran with.
    """
    try:
        mocap = load(package_config('aiauv_sim', 'mocap.yaml'), f'{NAMESPACE}/mocap',
                     overrides.get('mocap', {}), kinds=KINDS)
    except (OSError, ValueError) as exc:
        raise ScenarioError(f'{where}.mocap: {exc}') from exc
    ekf = overrides.get('ekf', {})
    for key in EKF_NOISE_KEYS:
        sensor = float(mocap[key])
        if sensor <= 0.0:
            continue
        if key in ekf:
            v = check_number(ekf[key], f'{where}.ekf.{key}')
            if abs(v - sensor) > EKF_NOISE_REL_TOL * sensor:
                raise ScenarioError(
                    f'{where}.ekf.{key}: {v:g} disagrees with the mocap\'s {key} {sensor:g} '
                    f'by more than {100 * EKF_NOISE_REL_TOL:g} % (the EKF would gate good poses '
                    'out, or trust noise); remove it (it then follows the mocap) or match it')
            continue
        overrides.setdefault('ekf', ekf)[key] = sensor
        s['overrides'] = {**(s.get('overrides') or {}), 'ekf': dict(ekf)}


def _is_param_value(v: Any) -> bool:
    if isinstance(v, (bool, int, float, str)):
        return True
    if isinstance(v, list) and v:
        kinds = {bool if isinstance(x, bool) else
                 (float if isinstance(x, (int, float)) else type(x)) for x in v}
        return len(kinds) == 1 and kinds <= {bool, float, str}
    return False


def case(shape: str, law: str, estimator: Optional[str] = None,
         overrides: Optional[Dict[str, Any]] = None) -> Scenario:
    """The paper's Sec. V case of ``shape`` with ``law`` (and ``estimator``; default: the
    scenario's, else the law's default), e.g. ``case('i_shape', 'gsta')``.

    Its scenario is the shipped ``scenarios/<shape>_<law>.yaml`` where the case has one (the
    paper's cases that need their own reference or name), else the shape's base with the law,
    its default estimator and its registry gains for the shape, named ``<shape>_<law>``.
    ``overrides`` as :func:`load_scenario`.

    Raises
    ------
    ScenarioError
        Unknown shape / law / estimator, or a pair the registry refuses (naming both).
    """
    _choice(shape, 'shape', tuple(SHAPES))
    _choice(law, 'law', law_names())
    ov: Dict[str, Any] = {}
    path = shipped_dir() / f'{shape}_{law}.yaml'
    if not path.is_file():
        base, what = SHAPES[shape]
        path = shipped_dir() / base
        ov.update(name=f'{shape}_{law}', description=f'{what}, law {law}, Sec. V', law=law,
                  estimator=law_class(law).default_estimator)
    if estimator is not None:
        _choice(estimator, 'estimator', estimator_names())
        ov['estimator'] = estimator
    return load_scenario(path, _deep_merge(ov, overrides or {}), base_ok=True)


def shipped_scenarios() -> List[Path]:
    """Every runnable scenario in ``aiauv_control/config/scenarios`` (not the ``_*`` bases)."""
    return sorted(f for f in shipped_dir().glob('*.yaml') if not f.name.startswith('_'))
