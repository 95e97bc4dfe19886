"""``scripts/two_hosts.sh``: the real-time pipeline split across two computers over DDS.

The two computers are two network namespaces of this machine joined by one veth pair, so the
nodes talk RTPS over UDP across a real (virtual) link that can be cut:

* the **lab computer**: the mocap model, the trajectory and a recorder (``lab.mcap``);
* the **vehicle computer**: the plant, the estimator, the controller, the allocation, the
  safety supervisor and a recorder (``run.mcap``).

The case is the lab C-shape of ``hil.sh`` (``lab_c_shape_gsta_ekf.yaml``: law A, EKF, the lab
camera, the thruster delay), in real time, with one move of the reference at 20 s
(``two_hosts.yaml``, ``reference_changes``: the case itself holds still until 100 s).
Discovery (``--discovery``) by multicast (routed onto the veth alone), by a Fast DDS discovery
server on the lab computer (``fastdds discovery``, every node a super client) or by static
peers (``ROS_STATIC_PEERS``, no multicast route at all). Every node loads
``aiauv_description/config/fastdds/udp_only.xml``: UDPv4 alone, no shared memory (the
namespaces share ``/dev/shm``; here a private one is mounted).

The whole run is one process tree in a user, network, PID and mount namespace of its own
(``unshare -rnpm --fork``): this module re-executes itself there as PID 1. The vehicle's
network namespace is held by a sleeping ``unshare -n`` child, joined with ``nsenter``. When
PID 1 exits (normally, on Ctrl-C/SIGTERM, or on failure) the kernel kills every process left in
the PID namespace, and the namespaces and the veth pair go with them; the run checks anyway and
writes what it found (``leftover``) to the figures.

``--cut T0:SECONDS`` takes the link down at T0 wall seconds after the plant's first tick
(real time: about T0 simulated seconds) for SECONDS. The figures (printed, and
``DIR/two_hosts.json``): pose → command latency (p50/p99), discovery time, and for a cut the
supervisor's zero thrust, the recovery, the lab side's gap and the vehicle recorder's losses.

Exit codes: 0 success; 1 a node failed, the namespaces could not be made, or the run did not
recover; 2 bad arguments; 130 interrupted.
"""
from __future__ import annotations

import argparse
import ctypes
import datetime
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np
import yaml

from aiauv_control.scenario import ScenarioError, load_scenario, shipped_dir
from aiauv_control.tools.common import fail, stamped_dir
from aiauv_control.tools.run import link_analysis as LA
from aiauv_control.tools.run.pipeline import (
    NAMESPACE,
    Pipeline,
    node_parameters,
    pipeline_nodes,
    prepare_output,
)
from aiauv_control.tools.run.processes import node_command
from aiauv_description.vehicle import package_config

PROG = 'two_hosts'
MODULE = 'aiauv_control.tools.run.two_hosts'
#: Set in the re-executed process: it runs inside the namespaces.
INSIDE_ENV = 'AIAUV_TWO_HOSTS_INSIDE'
DISCOVERY = ('multicast', 'server', 'static')
LAB_RECORDER = 'lab_recorder'
#: The lab recorder's node namespace (it records the /aiauv topics all the same).
LAB_NAMESPACE = '/lab'
RECORDER_MODULE = 'aiauv_description.recording.recorder_node'
#: The run's ROS domain: the namespaces are private, so any id is free; 0 is what a real
#: network's computers use unless told otherwise (the ports of docs/lab_guide.md).
DOMAIN = 0


def load_config() -> Dict[str, Any]:
    """``aiauv_control/config/two_hosts.yaml``'s ``two_hosts`` section."""
    return yaml.safe_load(package_config('aiauv_control', 'two_hosts.yaml').read_text()
                          )['two_hosts']


def parse_cut(text: Optional[str]) -> Optional[Tuple[float, float]]:
    """``'T0:SECONDS'`` -> ``(T0, SECONDS)``; raises ValueError on anything else."""
    if text is None:
        return None
    t0, sep, dur = text.partition(':')
    try:
        cut = float(t0), float(dur)
    except ValueError:
        cut = None
    if not sep or cut is None or not (cut[0] >= 0 and cut[1] > 0):
        raise ValueError(f'--cut {text!r}: expected T0:SECONDS, T0 >= 0, SECONDS > 0')
    return cut


def _run(argv: Sequence[str]) -> None:
    p = subprocess.run(list(argv), capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f'{" ".join(argv)}: {p.stderr.strip() or p.returncode}')


def _net_ns(pid: str) -> str:
    return os.readlink(f'/proc/{pid}/ns/net')


class Namespaces:
    """The vehicle's network namespace and the veth pair to it (from inside the lab's).

    Parameters
    ----------
    cfg
        :func:`load_config`'s mapping (addresses, link names).
    multicast
        Route 224.0.0.0/4 onto the veth on both sides (multicast discovery); otherwise no
        multicast route at all: the participants then join the discovery group on loopback
        alone and hear no announcement from across the link, whose discovery is unicast.
    """

    def __init__(self, cfg: Dict[str, Any], multicast: bool):
        self.cfg, self.multicast = cfg, multicast
        self.holder: Optional[subprocess.Popen] = None

    @property
    def prefix(self) -> List[str]:
        """argv prefix that runs a command in the vehicle's namespace."""
        return ['nsenter', '-t', str(self.holder.pid), '-n']

    def up(self) -> None:
        c = self.cfg
        _run(['ip', 'link', 'set', 'lo', 'up'])
        self.holder = subprocess.Popen(['unshare', '-n', 'sleep', 'infinity'],
                                       start_new_session=True)
        own, deadline = _net_ns('self'), time.monotonic() + 5.0
        while _net_ns(str(self.holder.pid)) == own:   # until unshare has made it
            if self.holder.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError('unshare -n: the vehicle namespace was not made')
            time.sleep(0.01)
        lab, veh, plen = c['lab_link'], c['vehicle_link'], c['prefix_length']
        _run(['ip', 'link', 'add', lab, 'type', 'veth', 'peer', 'name', veh, 'netns',
              str(self.holder.pid)])
        _run(['ip', 'addr', 'add', f"{c['lab_address']}/{plen}", 'dev', lab])
        _run(['ip', 'link', 'set', lab, 'up'])
        for cmd in (['link', 'set', 'lo', 'up'],
                    ['addr', 'add', f"{c['vehicle_address']}/{plen}", 'dev', veh],
                    ['link', 'set', veh, 'up']):
            _run(self.prefix + ['ip'] + cmd)
        self._routes()

    def _routes(self) -> None:
        if self.multicast:
            _run(['ip', 'route', 'replace', '224.0.0.0/4', 'dev', self.cfg['lab_link']])
            _run(self.prefix + ['ip', 'route', 'replace', '224.0.0.0/4', 'dev',
                                self.cfg['vehicle_link']])

    def link(self, up: bool) -> None:
        """Take the link down (both ends lose the carrier) or up again (routes restored)."""
        _run(['ip', 'link', 'set', self.cfg['lab_link'], 'up' if up else 'down'])
        if up:
            self._routes()    # the kernel dropped the multicast route with the link

    def ids(self) -> Dict[str, str]:
        return {'lab': _net_ns('self'),
                'vehicle': _net_ns(str(self.holder.pid)) if self.holder else ''}

    def down(self) -> None:
        """Delete the veth pair and end the holder (its namespace goes with it)."""
        subprocess.run(['ip', 'link', 'del', self.cfg['lab_link']], capture_output=True)
        if self.holder is not None and self.holder.poll() is None:
            self.holder.kill()
            self.holder.wait()


class TwoHostsPipeline(Pipeline):
    """The real-time pipeline with its nodes on two computers (see the module docstring)."""

    def __init__(self, sc, out: Path, cfg: Dict[str, Any], net: Namespaces, discovery: str,
                 cut: Optional[Tuple[float, float]] = None, one_namespace: bool = False,
                 **kw):
        super().__init__(sc, 'realtime', out, visualizer=False, domain=DOMAIN, **kw)
        self.cfg, self.net, self.discovery, self.cut = cfg, net, discovery, cut
        self.one_namespace = one_namespace
        self.lab_nodes = set(cfg['lab_nodes'])
        #: wall clock [s, epoch]: first node started, tick 0, link down, link up
        self.events: Dict[str, float] = {}

    def side(self, node: str) -> str:
        return 'lab' if self.one_namespace or node in self.lab_nodes else 'vehicle'

    def nodes(self) -> List[str]:
        return [LAB_RECORDER] + pipeline_nodes(self.sc, visualizer=False)

    def parameters(self, node: str, scenario_file: Path) -> Dict[str, Any]:
        if node == LAB_RECORDER:
            p = node_parameters(self.sc, 'recorder', 'realtime', self.out, scenario_file)
            return {**p, 'output': str(self.out / 'lab.mcap')}
        return super().parameters(node, scenario_file)

    def module(self, node: str) -> str:
        return RECORDER_MODULE if node == LAB_RECORDER else super().module(node)

    def _command(self, node: str, params_file: Path) -> List[str]:
        if node == LAB_RECORDER:     # /lab/recorder: the recorder's own config section
            argv = node_command(self.python, RECORDER_MODULE, [params_file], LAB_NAMESPACE,
                                use_sim_time=False)
        else:
            argv = super()._command(node, params_file)
        c = self.cfg
        lab = self.side(node) == 'lab'
        peer = c['vehicle_address'] if lab else c['lab_address']
        env = ['env', f'ROS_STATIC_PEERS={peer}'] if self.discovery == 'static' else []
        return env + argv if lab else self.net.prefix + env + argv

    def environment(self) -> Dict[str, str]:
        env = super().environment()
        c = self.cfg
        # SUBNET: LOCALHOST (bootstrap's) keeps every participant on loopback, and rmw_fastrtps
        # then also replaces the profile's transports, shared memory included
        env.update(ROS_AUTOMATIC_DISCOVERY_RANGE='SUBNET', FASTRTPS_DEFAULT_PROFILES_FILE=str(
            package_config('aiauv_description', 'fastdds/udp_only.xml')))
        for k in ('ROS_STATIC_PEERS', 'ROS_DISCOVERY_SERVER', 'ROS_SUPER_CLIENT',
                  'FASTDDS_BUILTIN_TRANSPORTS'):
            env.pop(k, None)
        if self.discovery == 'server':
            env['ROS_DISCOVERY_SERVER'] = f"{c['lab_address']}:{c['discovery_server_port']}"
            # a plain client learns only the endpoints of its own topics; the plant's ready
            # barrier and the recorders need the whole graph
            env['ROS_SUPER_CLIENT'] = 'TRUE'
        return env

    def banner(self) -> str:
        where = 'one namespace' if self.one_namespace else \
            f"lab {self.cfg['lab_address']} | vehicle {self.cfg['vehicle_address']}"
        cut = f', link cut at {self.cut[0]:g} s for {self.cut[1]:g} s' if self.cut else ''
        return (super().banner().replace('pipeline:', f'{PROG}:', 1)
                + f' ({where}, UDP only, discovery {self.discovery}{cut})')

    def _start_nodes(self, files: Dict[str, Path]) -> None:
        self.events['start'] = time.time()
        if self.discovery == 'server':      # on the lab computer, before any client
            fastdds = shutil.which('fastdds', path=str(Path(self.python).parent)) or 'fastdds'
            self.group.start('discovery_server', [
                fastdds, 'discovery', '-i', '0', '-l', self.cfg['lab_address'], '-p',
                str(self.cfg['discovery_server_port'])])
        super()._start_nodes(files)
        (self.out / 'hosts.yaml').write_text(
            '# node -> the computer (network namespace) it ran on\n'
            + yaml.safe_dump({n: self.side(n) for n in self.nodes()}, sort_keys=False))

    def _show_progress(self, plant, seen: int) -> int:
        # called every 0.2 s of the watch loop: the place to follow tick 0 and drive the cut
        if 'tick0' not in self.events:
            t = tick0_time(plant.log_path)
            if t is not None:
                self.events['tick0'] = t
        elif self.cut and 'down' not in self.events and \
                time.time() >= self.events['tick0'] + self.cut[0]:
            self.net.link(up=False)
            self.events['down'] = time.time()
            self._print(f'{PROG}: link down at {self.events["down"] - self.events["tick0"]:.1f}'
                        ' s')
        elif self.cut and 'up' not in self.events and 'down' in self.events and \
                time.time() >= self.events['down'] + self.cut[1]:
            self.net.link(up=True)
            self.events['up'] = time.time()
            self._print(f'{PROG}: link up at {self.events["up"] - self.events["tick0"]:.1f} s')
        if 'tick0' not in self.events and \
                time.time() - self.events['start'] > self.cfg['startup_timeout']:
            self._print(f'{PROG}: the plant did not start within {self.cfg["startup_timeout"]:g}'
                        f' s (discovery {self.discovery}); last lines of its log:\n'
                        f'{plant.tail()}')
            self._stop = True
        return super()._show_progress(plant, seen)


def first_log_time(log: Path) -> Optional[float]:
    """The wall time [s, epoch] of a node's first ROS log line."""
    try:
        m = re.search(r'^\[[A-Z]+\] \[(\d+\.\d+)\]', log.read_text(errors='replace'), re.M)
    except OSError:
        return None
    return float(m.group(1)) if m else None


def plant_value(key: str) -> float:
    """A plant parameter's default (its config YAML)."""
    cfg = yaml.safe_load(package_config('aiauv_sim', 'plant.yaml').read_text())
    return float(cfg['/**/plant']['ros__parameters'][key])


def tick0_time(plant_log: Path) -> Optional[float]:
    """The wall time [s, epoch] of the plant's tick 0, from its log line's ROS time stamp."""
    try:
        text = plant_log.read_text(errors='replace')
    except OSError:
        return None
    m = re.search(r'\[(\d+\.\d+)\] \[[^\]]*\]: plant: ready barrier passed', text)
    return float(m.group(1)) if m else None


# --- the figures --------------------------------------------------------------------------------

def _times(msgs) -> Tuple[np.ndarray, np.ndarray]:
    """(stamp [s], arrival [s, epoch]) of recorded messages."""
    return (np.array([m.publish_time_ns for m in msgs], dtype=float) * 1e-9,
            np.array([m.log_time_ns for m in msgs], dtype=float) * 1e-9)


#: node -> the topic whose count its ``published`` counter is (one message a tick)
PUBLISHERS = {'plant': f'{NAMESPACE}/ground_truth/odom', 'mocap': f'{NAMESPACE}/mocap/pose',
              'trajectory': f'{NAMESPACE}/reference'}


def supervisor_value(sc_params: Dict[str, Any], key: str) -> float:
    """A safety supervisor parameter of the run: the scenario's, else its config YAML's."""
    if key in sc_params:
        return float(sc_params[key])
    cfg = yaml.safe_load(package_config('aiauv_allocation', 'safety_supervisor.yaml')
                         .read_text())
    return float(cfg['/**/safety_supervisor']['ros__parameters'][key])


def figures(out: Path, events: Dict[str, float], cfg: Dict[str, Any],
            cut: Optional[Tuple[float, float]], sc_params: Optional[Dict[str, Any]] = None
            ) -> Dict[str, Any]:
    """The run's figures from its two recordings (see the module docstring);
    ``sc_params``: the scenario's safety supervisor parameters."""
    sc_params = sc_params or {}
    from aiauv_control.tools.report import metrics as M
    from aiauv_control.tools.report import series
    from aiauv_description.recording import read_topics
    ns = NAMESPACE
    t_gt, t_cmd, t_pose = (f'{ns}/ground_truth/odom', f'{ns}/thrusters/command',
                           f'{ns}/mocap/pose')
    veh = read_topics(out / 'run.mcap', raw=True)
    gs, ga = _times(veh.get(t_gt, []))
    _, ca = _times(veh.get(t_cmd, []))
    res: Dict[str, Any] = {'recorded_vehicle': {k: len(v) for k, v in sorted(veh.items())}}
    start, tick0 = events.get('start'), events.get('tick0')
    down, up = events.get('down'), events.get('up')
    poses = veh.get(t_pose, [])
    first_pose = min(m.log_time_ns for m in poses) * 1e-9 if poses else None
    plant_up = first_log_time(out / 'logs' / 'plant.log')
    settle = plant_value('ready_settle')
    res['discovery'] = {
        # the plant starts last; from its first log line (its endpoints made) to every pair
        # matched: the barrier passes ready_settle s after that (plant.yaml)
        'plant_up_to_matched_s': round(tick0 - settle - plant_up, 3)
        if tick0 and plant_up else None,
        'to_ready_barrier_s': round(tick0 - start, 3) if start and tick0 else None,
        'to_first_pose_on_vehicle_s': round(first_pose - start, 3)
        if start and first_pose else None}
    ps, pa = _times(poses)
    # from 2 s after tick 0 (start-up transients aside) to the cut, else to the end
    window = (tick0 + 2.0 if tick0 else -np.inf, down if down else np.inf)
    res['latency_ms'] = {k: v.as_dict() for k, v in
                         LA.latency(ps, pa, ca, gs, ga, window).items()}
    lab = read_topics(out / 'lab.mcap', raw=True) if (out / 'lab.mcap').exists() else {}
    # one way over the link, both recorders' arrivals on the one wall clock of this machine
    lab_gt, lab_pose = _times(lab.get(t_gt, [])), _times(lab.get(t_pose, []))
    res['one_way_ms'] = {
        'vehicle_to_lab': LA.one_way(gs, ga, *lab_gt, window).as_dict(),
        'lab_to_vehicle': LA.one_way(*lab_pose, ps, pa, window).as_dict()}
    if up is not None:     # the backlog the link delivers when it returns included
        res['latency_after_cut_ms'] = {k: v.as_dict() for k, v in
                                       LA.latency(ps, pa, ca, gs, ga, (up, np.inf)).items()}
    from aiauv_control.tools.report.recording import node_counters
    counters = node_counters(out / 'run.mcap')
    sup = counters.get(f'{ns}/safety_supervisor', {})
    rec = counters.get(f'{ns}/recorder', {})
    res['counters'] = counters
    res['vehicle_recorder'] = {k: rec.get(k) for k in ('received', 'written', 'lost_events',
                                                       'sequence_gaps')}
    # each node's last count (reported once a simulated second, so at most a second short of
    # its true total): a recording with fewer messages than that lost some
    published = {topic: counters.get(f'{ns}/{node}', {}).get('published', 0)
                 for node, topic in PUBLISHERS.items()}
    res['vehicle_recorder']['lost_vs_published'] = LA.lost_messages(
        published, {t: len(veh.get(t, [])) for t in published})
    res['supervisor'] = {k: sup.get(k) for k in ('stale_pose', 'stale_command',
                                                 'watchdog_zero')}
    if down is None or up is None:
        return res
    zero = LA.first_zero_thrust(*_thrust(veh.get(t_cmd, [])), down)
    tg, pg, qg = series.odom(veh.get(t_gt, []))
    tr, pr, qr = series.reference(veh.get(f'{ns}/reference', []))
    _, ig, ir = series.align(tg, tr)
    arrival = dict(zip((np.array([m.publish_time_ns for m in veh.get(t_gt, [])])).tolist(),
                       ga.tolist()))
    tw = np.array([arrival.get(int(t), np.nan) for t in tg[ig]])
    pe = np.linalg.norm(pg[ig] - pr[ir], axis=1)
    ae = np.linalg.norm(np.degrees(M.attitude_error_rpy(qr[ir], qg[ig])), axis=1)
    rec_t = LA.recovery_time(tw, pe, ae, up, cfg['position_tolerance'],
                             cfg['attitude_tolerance_deg'])
    vehicle_topics = [t_gt, t_cmd, f'{ns}/joint_states', '/clock', f'{ns}/estimate/odom']
    lab_times = np.concatenate([_times(lab.get(t, []))[1] for t in vehicle_topics])
    g0, g1 = LA.longest_gap(lab_times, down - 1.0, up + 10.0)
    pose_timeout = supervisor_value(sc_params, 'pose_timeout')
    res['cut'] = {
        'down_after_tick0_s': round(down - tick0, 3), 'seconds': round(up - down, 3),
        'zero_thrust_after_down_s': round(zero - down, 3) if zero is not None else None,
        'pose_timeout_s': pose_timeout,
        'zero_thrust_within_pose_timeout': zero is not None and zero - down <= pose_timeout,
        'recovered_after_up_s': round(rec_t - up, 3) if rec_t is not None else None,
        # the largest errors of the states the vehicle was in while the link was down, and
        # from its return on [m], [deg]
        'max_error_during': _max_errors(tw, pe, ae, down, up),
        'max_error_after': _max_errors(tw, pe, ae, up, np.inf),
        'tolerance': {'position_m': cfg['position_tolerance'],
                      'attitude_deg': cfg['attitude_tolerance_deg']},
        'lab_gap': {'from_s': round(g0 - tick0, 3), 'to_s': round(g1 - tick0, 3),
                    'seconds': round(g1 - g0, 3),
                    'note': 'interval with no vehicle-side message on lab.mcap, s after tick 0'},
        'recorded_lab': {k: len(v) for k, v in sorted(lab.items())}}
    return res


def _thrust(msgs) -> Tuple[np.ndarray, np.ndarray]:
    """(arrival [s, epoch], thrust per thruster [N]) of the thrust commands that parse."""
    from aiauv_description.messages import fields
    rows = []
    for m in msgs:
        try:
            rows.append((m.log_time_ns * 1e-9, fields.joint_state_fields(m.msg)[4]))
        except Exception:  # noqa: BLE001 - a malformed command: not one the plant took either
            continue
    n = max((len(r[1]) for r in rows), default=0)
    rows = [r for r in rows if len(r[1]) == n]
    return (np.array([r[0] for r in rows], float),
            np.array([r[1] for r in rows], float).reshape(len(rows), n))


def _max_errors(t: np.ndarray, pe: np.ndarray, ae: np.ndarray, lo: float, hi: float
                ) -> Dict[str, Optional[float]]:
    k = (t >= lo) & (t < hi)
    return {'position_m': round(float(pe[k].max()), 4) if k.any() else None,
            'attitude_deg': round(float(ae[k].max()), 3) if k.any() else None}


def print_figures(fig: Dict[str, Any]) -> None:
    d, lat = fig['discovery'], fig['latency_ms']['total']
    print(f"{PROG}: discovery {fig['mode']}: every pair matched {d['plant_up_to_matched_s']} s "
          f"after the plant (the last node) was up; ready barrier after "
          f"{d['to_ready_barrier_s']} s, "
          f"first pose on the vehicle after {d['to_first_pose_on_vehicle_s']} s", flush=True)
    print(f"{PROG}: pose -> command latency p50 {lat['p50_ms']} ms, p99 {lat['p99_ms']} ms "
          f"({lat['n']} poses, {fig['layout']}; of which pose to the vehicle p50 "
          f"{fig['latency_ms']['pose']['p50_ms']} ms)", flush=True)
    c = fig.get('cut')
    if c:
        g = c['lab_gap']
        print(f"{PROG}: link cut {c['seconds']} s: thrust zero {c['zero_thrust_after_down_s']} "
              f"s after the cut (pose timeout {c['pose_timeout_s']} s); back within "
              f"{c['tolerance']['position_m'] * 100:g} cm / {c['tolerance']['attitude_deg']:g} "
              f"deg {c['recovered_after_up_s']} s after the link returned; lab gap "
              f"{g['from_s']}..{g['to_s']} s ({g['seconds']} s)", flush=True)
    ow = fig['one_way_ms']
    print(f"{PROG}: one way p50/p99: vehicle -> lab {ow['vehicle_to_lab']['p50_ms']}/"
          f"{ow['vehicle_to_lab']['p99_ms']} ms, lab -> vehicle {ow['lab_to_vehicle']['p50_ms']}/"
          f"{ow['lab_to_vehicle']['p99_ms']} ms", flush=True)
    r = fig['vehicle_recorder']
    print(f"{PROG}: vehicle recorder received {r['received']}, wrote {r['written']}, lost "
          f"{r['lost_events']}, sequence gaps {r['sequence_gaps']}; leftover "
          f"{fig['leftover']}", flush=True)


# --- the two processes: outside and inside the namespaces --------------------------------------

def leftovers() -> Dict[str, List[str]]:
    """What is left in this PID and network namespace (PID 1's view): processes other than
    this one (zombies aside: this process reaps them on exit) and links other than lo."""
    procs = []
    for p in Path('/proc').iterdir():
        if not p.name.isdigit() or int(p.name) == os.getpid():
            continue
        try:
            stat = (p / 'stat').read_text()
            if stat.rpartition(')')[2].split()[0] != 'Z':
                procs.append(f"{p.name} {(p / 'cmdline').read_bytes()[:80]!r}")
        except OSError:
            continue
    links = subprocess.run(['ip', '-o', 'link', 'show'], capture_output=True, text=True).stdout
    names = [ln.split(':')[1].strip().split('@')[0] for ln in links.splitlines() if ':' in ln]
    return {'processes': procs, 'links': [n for n in names if n != 'lo']}


def inside(ns: argparse.Namespace) -> int:
    """PID 1 of the run's namespaces: make the link, run, measure, clean up."""
    cfg = load_config()
    cut = parse_cut(ns.cut)
    out = Path(ns.out)
    try:
        # a /dev/shm of the run's own: nobody outside sees its segments, and the count at the
        # end says whether any node used shared memory at all (the profile forbids it)
        _run(['mount', '-t', 'tmpfs', '-o', 'size=64m', 'tmpfs', '/dev/shm'])
        over: Dict[str, Any] = {'duration': ns.duration}
        if cfg['reference_changes']:
            over['reference'] = {'changes': cfg['reference_changes']}
        sc = load_scenario(shipped_dir() / cfg['scenario'], over)
    except (RuntimeError, ScenarioError) as exc:
        return fail(PROG, str(exc), 1)
    net = Namespaces(cfg, multicast=ns.discovery == 'multicast')
    code, ids = 1, {}
    pipe = TwoHostsPipeline(sc, out, cfg, net, ns.discovery, cut, ns.one_namespace)
    try:
        net.up()
        ids = net.ids()
        code = pipe.run()
    except RuntimeError as exc:
        print(f'{PROG}: {exc}', file=sys.stderr, flush=True)
    finally:
        net.down()
    left = leftovers()
    fig: Dict[str, Any] = {'date': datetime.datetime.now(datetime.timezone.utc).isoformat(
        timespec='seconds'), 'mode': ns.discovery, 'scenario': cfg['scenario'],
        'layout': 'one namespace' if ns.one_namespace else 'two namespaces',
        'duration_s': ns.duration, 'exit_code': code, 'namespaces': ids,
        'events': {k: round(v, 3) for k, v in pipe.events.items()},
        'leftover': left,
        'shm_segments': sorted(p.name for p in Path('/dev/shm').iterdir()
                               if p.name.startswith(('fastrtps', 'fast_datasharing')))}
    if (out / 'run.mcap').exists():
        try:
            fig.update(figures(out, pipe.events, cfg, cut,
                               sc.node_parameters('safety_supervisor')))
        except Exception as exc:  # noqa: BLE001 - the figures must not hide the run's outcome
            fig['figures_error'] = repr(exc)
            code = code or 1
    (out / 'two_hosts.json').write_text(json.dumps(fig, indent=1))
    if 'discovery' in fig:
        print_figures(fig)
    print(f'{PROG}: figures {out / "two_hosts.json"}', flush=True)
    if left['processes'] or left['links']:     # the kernel ends them with PID 1, but say so
        print(f'{PROG}: left behind after the stop: {left}', file=sys.stderr, flush=True)
        code = code or 1
    c = fig.get('cut')
    if code == 0 and c is not None and c.get('recovered_after_up_s') is None:
        print(f'{PROG}: the base did not come back within tolerance after the cut', flush=True)
        code = 1
    if code == 0 and ns.report:
        from aiauv_control.tools.run.pipeline import report_after
        code = report_after(out, code)
    return code


def _set_pdeathsig() -> None:
    # the namespaces' unshare dies with this launcher (and its --kill-child takes PID 1 along)
    ctypes.CDLL('libc.so.6', use_errno=True).prctl(1, signal.SIGKILL)   # PR_SET_PDEATHSIG


def outside(argv: List[str], ns: argparse.Namespace) -> int:
    """Check that namespaces can be made, then re-execute this module inside new ones."""
    for tool in ('unshare', 'nsenter', 'ip'):
        if shutil.which(tool) is None:
            return fail(PROG, f'{tool} not found: two_hosts.sh needs util-linux and iproute2', 1)
    probe = subprocess.run(['unshare', '-rn', 'ip', 'link', 'add', 'probe0', 'type', 'veth',
                            'peer', 'name', 'probe1'], capture_output=True, text=True)
    if probe.returncode != 0:
        return fail(PROG, 'cannot make a user and network namespace with a veth pair here '
                    f'(unshare -rn: {probe.stderr.strip() or probe.returncode}); two_hosts.sh '
                    'needs unprivileged user namespaces (user.max_user_namespaces > 0, and '
                    'kernel.apparmor_restrict_unprivileged_userns=0 where AppArmor restricts '
                    'them) and the veth driver', 1)
    env = dict(os.environ, **{INSIDE_ENV: '1'})
    child = subprocess.Popen(['unshare', '-rnpm', '--fork', '--mount-proc', '--kill-child',
                              sys.executable, '-m', MODULE, *argv], env=env,
                             preexec_fn=_set_pdeathsig)

    def forward(signum, _frame):
        # unshare --fork ignores SIGINT/SIGTERM: hand them to PID 1 of the namespaces, whose
        # pipeline stops every node (a terminal's Ctrl-C reaches it directly as well)
        try:
            kids = Path(f'/proc/{child.pid}/task/{child.pid}/children').read_text().split()
        except OSError:
            kids = []
        for k in kids:
            try:
                os.kill(int(k), signum)
            except ProcessLookupError:
                pass
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, forward)
    return child.wait()


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog='two_hosts.sh',
        description='The real-time pipeline split across two computers over DDS: two network '
        'namespaces of this machine (lab: mocap, trajectory, recorder; vehicle: plant, EKF, '
        'controller, allocation, supervisor, recorder) joined by a veth pair, UDP only. '
        'Prints and writes DIR/two_hosts.json: pose -> command latency, discovery time, and '
        "a link cut's zero thrust, recovery and gap (docs/lab_guide.md, \"Two computers\").")
    ap.add_argument('--duration', type=float, default=40.0,
                    help='real (and simulated) time [s] (default 40)')
    ap.add_argument('--cut', metavar='T0:SECONDS',
                    help='take the link down T0 wall seconds after the first tick, for SECONDS')
    ap.add_argument('--discovery', choices=DISCOVERY, default='multicast',
                    help='multicast (routed onto the veth alone; default), a Fast DDS discovery '
                         'server on the lab computer, or static peers (ROS_STATIC_PEERS, no '
                         'multicast route)')
    ap.add_argument('--one-namespace', action='store_true',
                    help='every node on the lab computer: the latency baseline of one computer')
    ap.add_argument('--report', action='store_true',
                    help="also write the vehicle recording's report.md (a minute or two)")
    ap.add_argument('--out', help='output directory (default runs/two_hosts-<time>)')
    return ap


def main(argv: Optional[List[str]] = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ns = build_parser().parse_args(argv)
    try:
        cut = parse_cut(ns.cut)
    except ValueError as exc:
        return fail(PROG, str(exc))
    if cut and ns.one_namespace:
        return fail(PROG, '--cut needs two namespaces (no link to cut with --one-namespace)')
    if cut and sum(cut) + 5.0 > ns.duration:
        return fail(PROG, f'--cut {ns.cut}: the run ({ns.duration:g} s) must go on at least 5 s'
                    ' after the link returns')
    if os.environ.get(INSIDE_ENV) == '1':
        return inside(ns)
    out = Path(ns.out) if ns.out else stamped_dir('two_hosts')
    try:
        prepare_output(out)
    except OSError as exc:
        return fail(PROG, str(exc))
    return outside(_strip_out(argv) + ['--out', str(out.resolve())], ns)


def _strip_out(argv: List[str]) -> List[str]:
    """argv without its ``--out DIR`` / ``--out=DIR`` (the resolved one is passed instead)."""
    out, skip = [], False
    for a in argv:
        if skip:
            skip = False
        elif a == '--out':
            skip = True
        elif not a.startswith('--out='):
            out.append(a)
    return out


if __name__ == '__main__':
    sys.exit(main())
