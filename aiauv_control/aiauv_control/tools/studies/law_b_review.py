"""``scripts/study_law_b.sh --review``: the assumptions under law B's departure, varied further.

The departure kept for law B (docs/departures.md, "Table II's HOSMO gains") rests on the joint
servo, on L and the HOSMO gain set, and on ideal sensors and thrusters. This study varies each
in one-process runs of the scenarios' own cores (:class:`ProbedLoop`, a
:class:`~aiauv_control.tools.run.closed_loop.ClosedLoop` that also records the observer's
disturbance estimate x̂3, its input term and the controller's sliding variable σ). Its blocks
(each row is one run; ``--quick`` runs shorter and fewer, ``--full`` adds the 900 s
confirmation):

``servo``
    law A, law B with Table II as printed (``table2_*`` scenarios) and law B with the shipped
    default, on the three shapes, with each reading of the joint servo: torque P
    (``joint_kd: 0``), the torque PD (500 N m/rad, 50 N m s/rad; the plant's default until
    2026-12-24) and the position-controlled module (``joint_model: position``, the plant's
    default since, ω = 4.47 rad/s, ζ = 0.56). The blocks that do not vary the servo run on
    :data:`SHIPPED_SERVO`.
``L``
    law B on the C- and the I-shape, L ∈ :data:`L_GRID` for the printed gain set
    (6 L^(1/3), 11 L^(1/2), 6 L) and the homogeneous set (Levant's 2 L^(1/3), 2.12 L^(2/3),
    1.1 L: already in ``aiauv_observers.hosmo.GAIN_SETS``), and the *degrees* variant of each
    (:func:`degrees_scaling`), under the Sec. V conditions and the robustness environments of
    :data:`ENVS` (the lab's noise, latency and thrusters; a 0.1 m/s current; added mass and
    drag ×1.3 and ×0.7), with the torque-PD servo and with the position servo.
``floor``
    σ's steady floor against the control period h ∈ {0.01, 0.005, 0.0025} s (controller and
    observer; the plant's RK4 step held at 0.0005 s so that only h changes) and against the
    plant's step at h = 0.01 s (0.002, 0.001, 0.0005 s), law A and law B, C-shape.
``observer_step``
    Table II as printed (C- and I-shape) with the HOSMO stepped by 10 Euler sub-steps per h,
    or by the Taylor (Livne-Levant) step, against the shipped single Euler step.
``thrusters``
    the Table II cases (law B as printed) and the shipped law-B cases with the lab's thruster
    chain (0.1 s lag, 1000 N/s rate limit, 0.1 s transport delay) and ideal sensors.
``confirm`` (``--full``)
    the setting the rule chooses over the ``L`` block, 900 s on the three Table II cases.

Metrics (:func:`measure`), after the scenario's transient (20 s): commanded thrust RMS over
every thruster and tick [N]; the saturated fraction = **the share of control ticks with any
thruster at the limit** (the one definition used here and in the claims table); swings through
±5 N per thruster and second (the worst thruster); tracking RMS per DOF (mm, deg of R_dᵀR);
the disturbance estimate's relative error per base row (:func:`disturbance_error`); σ's steady
RMS before the first reference change; the pitch error before and after a pitch change has had
time (:func:`pitch_follow`); the base error in windows locked to the head's steps against
windows between them (:func:`head_locked`).

The rule (:func:`choose`, the same as ``law_b.py``'s, over this grid): among law-B settings
that, in **every** shape of the block and every environment, meet the thrust property
(< 10 N RMS, < 0.5 swings/s) and track every actuated DOF no worse than law A (or below
0.1 mm / 0.02°), the fewest printed settings changed (gain set, L, degrees, servo), ties by
the worst thrust RMS; also over every environment but the lab, and under Sec. V only (in
the lab, law A reads the mocap through the EKF, law B through the HOSMO). The L lower bound
from robustness: the lowest L of the passing run (from the largest L down) at which law B
still tracks no worse than law A under the current and ±30 % added mass and drag
(:data:`ROBUST_ENVS`); beside it, whether x̂3 explains the disturbance
(:func:`x3_explained`) where it was measured. ``--confirm`` continues the rule at 900 s on
the three Table II cases: its candidates (every environment, else every one but the lab) in
order until one holds there.

Writes ``DIR/review.md``, ``DIR/review.json`` and ``DIR/runs/<id>.json`` (resumable: a run
whose file is there with the same duration is read, not run). Exit 0 done, 2 bad arguments.
"""
from __future__ import annotations

import argparse
import functools
import json
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from aiauv_control.scenario import case, load_scenario, shipped_dir
from aiauv_control.tools.common import fail, stamped_dir
from aiauv_control.tools.report.metrics import attitude_error_rpy, band_crossings, rpy_from_quat
from aiauv_control.tools.run.closed_loop import ClosedLoop, RunResult
from aiauv_control.tools.studies.law_b import ACTUATED, BAND_N, DOFS, peak_frequency
from aiauv_control.tools.studies.law_b import judge as law_b_judge

SHAPES3 = ('c_shape', 'c_shape_moving_head', 'i_shape')
ACT = ACTUATED
#: [x1 unit / s^3] the L grid of Eq. (28)
L_GRID = (0.1, 0.03, 0.01, 3e-3, 1e-3, 3e-4, 1e-4)
DEG = 180.0 / math.pi            # [deg/rad] the scale c of the degrees hypothesis
ATT_ROWS = slice(3, 6)           # roll, pitch, yaw rows of x1 (HOSMO) and of sigma (law B)
#: Joint servo readings -> plant overrides (aiauv_sim/config/plant.yaml)
SERVOS = {'P': {'joint_model': 'torque_pd', 'joint_kd': 0.0},
          'PD': {'joint_model': 'torque_pd'},
          'position': {'joint_model': 'position'}}
#: The plant's default reading (plant.yaml): the blocks that do not vary the servo run on it.
SHIPPED_SERVO = 'position'
#: The lab's thruster chain (plant.yaml defaults for lag and rate limit; the lab case's delay)
LAB_THRUSTERS = {'thruster_time_constant': 0.1, 'thruster_rate_limit': 1000.0,
                 'thruster_delay': 0.1}
#: Environments: (plant overrides, mocap overrides)
ENVS: Dict[str, Tuple[Dict[str, Any], Dict[str, Any]]] = {
    'sec_v': ({}, {}),
    # lab_c_shape_gsta_ekf.yaml's imperfections: thrusters, mocap noise, latency, outliers (law A
    # then uses that case's EKF, see scenario())
    'lab': (dict(LAB_THRUSTERS), {'latency': 0.01, 'position_noise_std': 0.001,
                                  'orientation_noise_std': 0.0035,
                                  'outlier_probability': 0.002}),
    # [m/s] 0.1 m/s at 45 deg in the horizontal plane: the robustness sweep's largest current
    'current': ({'current_world': [0.0707, 0.0707, 0.0]}, {}),
    'model+30': ({'added_mass_scale': 1.3, 'drag_scale': 1.3}, {}),
    'model-30': ({'added_mass_scale': 0.7, 'drag_scale': 0.7}, {}),
}
#: The robustness environments of the L lower bound (the lab's noise bounds L from above)
ROBUST_ENVS = ('current', 'model+30', 'model-30')
#: Disturbance estimate "explains" the disturbance: RMS(x̂3 - x3) / RMS(x3) below this (5 s
#: means, base rows): the estimate removes at least 1 - 0.5^2 = 75 % of the slow disturbance's
#: power.
X3_REL_MAX = 0.5
#: [s] moving mean of x̂3 and x3 before the comparison: the slow part (below ~0.2 Hz), where a
#: current, drag and added-mass error act; the closed loop's own 0.6-3 Hz oscillations, which
#: x̂3 follows with a lag of 0.1-0.8 s (L = 0.1), average out. 1 s means are kept too.
SMOOTH_S = 5.0
SMOOTH_SHORT_S = 1.0
#: [m/s^2 | rad/s^2] an estimate error below this counts as explained whatever the ratio: on
#: the 86 kg vehicle 1e-3 m/s^2 is ~0.09 N, a hundredth of the GSTA's quiet thrust RMS (~1 N),
#: where the ratio of two near-zero numbers means nothing (the rows the servo holds still).
X3_ABS_FLOOR = 1e-3
SIGMA_WINDOW = (60.0, 100.0)     # [s] the hold before the first reference change (at 100 s)
#: theta's windows are locked to the reference's own move, not to the change's time: the
#: trajectory's filter spreads a setpoint change over tens of seconds, so "the first seconds"
#: after the change see a reference that has hardly moved (the old 5 s window gave law A
#: 0.0025 deg against 1.15 deg later: a small early error, not a good late one).
PITCH_MOVE_DONE = 0.1            # the reference's move is done once within 10 % of its size
PITCH_MIN_MOVE_DEG = 0.5         # [deg] a change that moves pitch less is not a pitch change
PITCH_EARLY_S = 5.0              # [s] after the move is done: the transient still in the window
PITCH_LATE = (20.0, 100.0)       # [s] after the move is done: "once the allocation has time"
HEAD_WINDOW_S = 10.0             # [s] after a head step: the window locked to it
FLOOR_H = (0.01, 0.005, 0.0025)  # [s] control periods of the floor block
FLOOR_DT = (0.002, 0.001, 0.0005)  # [s] plant RK4 steps of the floor block
FINE_DT = 0.0005                 # [s] plant step while h varies


@dataclass(frozen=True)
class Run:
    """One run of the review (law A: ``gains`` None)."""

    block: str
    shape: str
    gains: Optional[str] = 'default'     # law B: 'table2' (as printed) | 'default' (shipped)
    hosmo: Optional[Tuple[str, float]] = None   # (gain set, L) overriding the gains file
    degrees: bool = False                # the degrees hypothesis (attitude rows in degrees)
    servo: str = SHIPPED_SERVO           # key of SERVOS
    env: str = 'sec_v'                   # key of ENVS
    thrusters: str = 'ideal'             # 'ideal' | 'lab' (LAB_THRUSTERS)
    period: float = 0.01                 # [s] control + observer period h
    plant_dt: float = 0.002              # [s] plant RK4 step
    duration: float = 200.0              # [s]
    #: the HOSMO's own step: '' (one explicit Euler step per h, the shipped), 'substeps10'
    #: (10 Euler sub-steps per h, the measurement held) or 'taylor' (Livne-Levant)
    observer_step: str = ''

    @property
    def law(self) -> str:
        return 'gsta' if self.gains is None else 'gsta_hosmo'

    @property
    def id(self) -> str:
        # a shipped-gains run names the gains it resolves to, so that a run made before the
        # shipped gains changed is never read back as one of today's
        hs = self.hosmo or (shipped_hosmo(self.shape) if self.gains == 'default' else None)
        h = '' if hs is None else f'-{hs[0]}-L{hs[1]:g}'
        return (f"{self.block}-{self.shape}-{self.gains or 'gsta'}{h}"
                f"{'-deg' if self.degrees else ''}-{self.servo}-{self.env}-{self.thrusters}"
                f"-h{self.period:g}-dt{self.plant_dt:g}-{self.duration:g}s"
                f"{'-' + self.observer_step if self.observer_step else ''}")

    def changes(self) -> List[str]:
        """Printed settings changed (Table II: paper gains, L 0.1, radians, the servo read as
        the plant's torque PD); the period, environment and thrusters never count."""
        g, L = self.hosmo or (('paper', 0.1) if self.gains == 'table2'
                              else shipped_hosmo(self.shape))
        out = [f'gains {g}'] if g != 'paper' else []
        out += [f'L {L:g}'] if L != 0.1 else []
        out += ['degrees'] if self.degrees else []
        out += [f'servo {self.servo}'] if self.servo != 'PD' else []
        return out


@functools.lru_cache(maxsize=None)
def shipped_hosmo(shape: str) -> Tuple[str, float]:
    """(gain set, L) of the shipped law-B case of ``shape``, as its files resolve them."""
    from aiauv_observers.hosmo import load_hosmo_params
    hp = load_hosmo_params(overrides=case(shape, 'gsta_hosmo').node_parameters('hosmo'))
    return hp.gains, float(hp.L[0])


def degrees_scaling(c: float = DEG) -> Dict[str, Tuple[float, float, float]]:
    """Gain factors of the degrees hypothesis on the attitude rows, in radians.

    An observer (Eq. 28) run on x1' = c x1 (degrees) with gains k1, k2, k3 is, written in
    radians, the same observer with ``k1 c^(-1/3), k2 c^(-2/3), k3 c^(-1)`` (its correction
    terms are |e|^(2/3), |e|^(1/3), |e|^0); the GSTA (Eqs. 20-21) on σ' = c σ with output
    u' = c u is the GSTA with ``k1 c^(-1/2), k2 c^(-1), beta c^(1/2)`` (the |σ|^(1/2) and the
    sign terms scale, the linear ones do not). With the homogeneous set the observer's factors
    equal L -> L / c; with the printed set they do not (k2 would need c^(-1/2)).
    """
    return {'hosmo': (c ** (-1.0 / 3.0), c ** (-2.0 / 3.0), 1.0 / c),
            'gsta': (c ** -0.5, 1.0 / c, c ** 0.5)}


# --------------------------------------------------------------------------------------------
# scenario and loop
# --------------------------------------------------------------------------------------------
def _plain_overrides(run: Run) -> Dict[str, Any]:
    plant: Dict[str, Any] = dict(SERVOS[run.servo])
    env_plant, env_mocap = ENVS[run.env]
    plant.update(env_plant)
    if run.thrusters == 'lab':
        plant.update(LAB_THRUSTERS)
    mocap = dict(env_mocap)
    if run.period != 0.01 or run.plant_dt != 0.002:
        plant['dt'] = run.plant_dt
        plant['batch_steps'] = int(round(run.period / run.plant_dt))
        mocap['rate'] = 1.0 / run.period           # a pose every tick, as at 0.01 s
    ov: Dict[str, Any] = {'plant': plant}
    if mocap:
        ov['mocap'] = mocap
    if run.hosmo is not None:
        ov['hosmo'] = {'gains': run.hosmo[0], 'L': [float(run.hosmo[1])]}
    if run.observer_step:
        ov.setdefault('hosmo', {}).update(
            {'substeps': 10} if run.observer_step == 'substeps10' else {'discretization': 'taylor'})
    return {'duration': float(run.duration), 'control_period': float(run.period),
            'overrides': ov}


def scenario(run: Run):
    """The run's scenario: the shipped case (or Table II's) with the run's overrides; the
    degrees hypothesis's controller gains per row (:func:`degrees_scaling`)."""
    ov = _plain_overrides(run)

    def load(o):
        if run.gains == 'table2':
            return load_scenario(shipped_dir() / f'table2_{run.shape}_gsta_hosmo.yaml', o)
        # law A in the lab reads the mocap through the EKF (the lab case's estimator), as law B
        # reads it through the HOSMO: the comparator sees the same noise
        est = 'ekf' if run.law == 'gsta' and run.env == 'lab' else None
        return case(run.shape, run.law, est, overrides=o)
    sc = load(ov)
    if run.degrees:
        lp = sc.controller_params().law_params
        n = 6 + len(sc.reference.joint_angles)                   # states: base + joints
        g = {k: np.array(np.broadcast_to(np.atleast_1d(np.asarray(lp[k], float)), (n,)))
             for k in ('k1', 'k2', 'beta')}
        f1, f2, fb = degrees_scaling()['gsta']
        g['k1'][ATT_ROWS] *= f1
        g['k2'][ATT_ROWS] *= f2
        g['beta'][ATT_ROWS] *= fb
        ov['overrides']['gsta_controller'] = {k: [float(x) for x in v] for k, v in g.items()}
        sc = load(ov)
    return sc


class ProbedLoop(ClosedLoop):
    """The closed loop that also keeps, per tick, the HOSMO's x̂3 and input term (base rows)
    and the controller's σ (base rows); ``degrees`` rescales the HOSMO's attitude gains.

    ``u_in`` has one row per step k -> k+1 from the first estimate on, NaN where the observer
    did not step (the lab's: no fresh pose that tick), so it stays aligned with the ticks."""

    def __init__(self, sc, degrees: bool = False):
        super().__init__(sc)
        self.x3_hat: List[np.ndarray] = []
        self.u_in: List[np.ndarray] = []
        self.sigma: List[np.ndarray] = []
        self._stepped: Optional[np.ndarray] = None     # the input term of this tick's step
        obs = getattr(getattr(self.est, 'hosmo', None), 'obs', None)
        self.obs = obs
        if obs is not None:
            if degrees:
                f = degrees_scaling()['hosmo']
                for k, fk in zip(('k1', 'k2', 'k3'), f):
                    getattr(obs, k)[ATT_ROWS] *= fk
            advance = obs.advance

            def probed_advance(input_term):      # the input term of each step k -> k+1
                self._stepped = np.array(input_term[:6], float)
                advance(input_term)
            obs.advance = probed_advance

    def _estimate(self, link, t_k, gt, meas, joints):
        self._stepped = None
        out = super()._estimate(link, t_k, gt, meas, joints)
        if self.obs is not None:
            if self._stepped is not None:
                self.u_in.append(self._stepped)
            elif self.x3_hat:                    # a tick without a step, after the first
                self.u_in.append(np.full(6, np.nan))
            self.x3_hat.append(self.obs.x3_hat[:6].copy())
        return out

    def _control(self, *args, **kwargs):
        step, est = super()._control(*args, **kwargs)
        self.sigma.append(np.array(step.output.sigma[:6], float))
        return step, est


# --------------------------------------------------------------------------------------------
# measures (pure: arrays in, numbers out)
# --------------------------------------------------------------------------------------------
def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if x.size else float('nan')


def moving_mean(x: np.ndarray, n: int) -> np.ndarray:
    """Centred moving mean of ``n`` samples along axis 0 (edges: shorter windows)."""
    if n <= 1:
        return x
    c = np.cumsum(np.vstack([np.zeros((1,) + x.shape[1:]), x]), axis=0)
    i = np.arange(x.shape[0])
    lo, hi = np.clip(i - n // 2, 0, x.shape[0]), np.clip(i - n // 2 + n, 0, x.shape[0])
    return (c[hi] - c[lo]) / (hi - lo).reshape((-1,) + (1,) * (x.ndim - 1))


def actual_disturbance(x1: np.ndarray, u_in: np.ndarray, dt: float) -> np.ndarray:
    """The plant's x3 = ẍ1 - u on the base rows (Eq. 28's model: ẋ2 = x3 + J M⁻¹ τ).

    ``x1`` (N, 6): the true base position [m] and Euler angles [rad], unwrapped; ``u_in``
    (N, 6): the input term of the step k -> k+1. ẍ1 by the central second difference at tick k,
    against the mean of the input terms of its two steps. Returns (N, 6), NaN at both ends.
    """
    out = np.full_like(x1, np.nan)
    out[1:-1] = (x1[2:] - 2 * x1[1:-1] + x1[:-2]) / dt ** 2 - 0.5 * (u_in[1:-1] + u_in[:-2])
    return out


def disturbance_error(x3_hat: np.ndarray, x3: np.ndarray, keep: np.ndarray,
                      n_smooth: int, absolute: bool = False) -> List[Any]:
    """Per base row: RMS(x̂3 - x3) / RMS(x3) of their ``n_smooth``-sample moving means over
    ``keep`` (1: the estimate is no better than zero; 0: exact); ``absolute``: the pair
    (RMS(x̂3 - x3), RMS(x3)) instead [m/s^2 | rad/s^2]."""
    ok = keep & np.isfinite(x3).all(axis=1)
    a, b = moving_mean(x3_hat[ok], n_smooth), moving_mean(x3[ok], n_smooth)
    pairs = [(_rms(a[:, i] - b[:, i]), _rms(b[:, i])) for i in range(6)]
    if absolute:
        return [[float(e), float(r)] for e, r in pairs]
    return [float(e / max(r, 1e-300)) for e, r in pairs]


def x3_explained(err: float, ref: float) -> bool:
    """The disturbance estimate explains a row: its error at most :data:`X3_REL_MAX` of the
    disturbance, or below :data:`X3_ABS_FLOOR` (a disturbance that small needs no estimate)."""
    return err <= max(X3_REL_MAX * ref, X3_ABS_FLOOR)


def pitch_follow(t: np.ndarray, e_pitch: np.ndarray, pitch_d: np.ndarray,
                 change_times: Sequence[float], end: float) -> List[Dict[str, float]]:
    """The pitch error while the reference moves against once the allocation has had time.

    For each pitch change at t_c (the interval cut at the next change and ``end``): the
    reference's move Δ = θ_d(end of interval) − θ_d(t_c); t_done = the first time the reference
    is within :data:`PITCH_MOVE_DONE` |Δ| of its end value. ``early`` = the pitch error RMS
    [deg] from t_c to t_done + :data:`PITCH_EARLY_S` (the reference's move and its transient);
    ``late`` = the RMS in t_done + :data:`PITCH_LATE`. A change moving θ_d by less than
    :data:`PITCH_MIN_MOVE_DEG`, or an interval too short for the late window, gives no entry.

    Parameters
    ----------
    t : (N,) array
        Time [s].
    e_pitch : (N,) array
        Pitch error [deg] (of R_dᵀR).
    pitch_d : (N,) array
        The reference's pitch [deg], unwrapped.
    change_times : sequence of float
        The schedule's pitch changes [s].
    end : float
        The run's end [s].

    Returns
    -------
    list of dict
        ``{t, t_done, move_deg, early_deg, late_deg}`` per judged change.
    """
    out = []
    ts = list(change_times) + [end]
    for tc, tn in zip(ts[:-1], ts[1:]):
        span = (t >= tc) & (t < tn)
        if not span.any():
            continue
        ref = pitch_d[span]
        move = float(ref[-1] - ref[0])
        if abs(move) < PITCH_MIN_MOVE_DEG:
            continue
        done = np.abs(ref - ref[-1]) <= PITCH_MOVE_DONE * abs(move)
        t_done = float(t[span][np.argmax(done)])
        early = span & (t < t_done + PITCH_EARLY_S)
        late = span & (t >= t_done + PITCH_LATE[0]) & (t < t_done + PITCH_LATE[1])
        if early.any() and late.any():
            out.append({'t': float(tc), 't_done': t_done, 'move_deg': move,
                        'early_deg': _rms(e_pitch[early]), 'late_deg': _rms(e_pitch[late])})
    return out


def head_locked(t: np.ndarray, e: np.ndarray, steps: Sequence[float],
                avoid: Sequence[float], end: float) -> Dict[str, Any]:
    """RMS of ``e`` (N, k) in the :data:`HEAD_WINDOW_S` after each head step not at a base
    reference change (``avoid``), and in the rest of the same head periods."""
    lock = np.zeros(t.size, bool)
    between = np.zeros(t.size, bool)
    ts = sorted(a for a in steps if a < end) + [end]      # a step at the run's end: no window
    for a, b in zip(ts[:-1], ts[1:]):
        if any(abs(a - c) < 1e-6 for c in avoid):
            continue
        lock |= (t >= a) & (t < a + HEAD_WINDOW_S)
        between |= (t >= a + HEAD_WINDOW_S) & (t < b)
    return {'locked': [_rms(e[lock, i]) for i in range(e.shape[1])],
            'between': [_rms(e[between, i]) for i in range(e.shape[1])],
            'n_windows': int(sum(1 for a in ts[:-1] if not any(abs(a - c) < 1e-6
                                                                for c in avoid)))}


def measure(res: RunResult, probe: ProbedLoop, sc, max_thrust: float) -> Dict[str, Any]:
    """The run's metrics (see the module docstring)."""
    t, dt = res.t, sc.control_period
    keep = t >= sc.transient_s - 1e-9
    f = res.command[keep]
    if not (np.isfinite(f).all() and np.isfinite(res.position).all()):
        raise FloatingPointError('non-finite thrust command or pose')
    tk = t[keep]
    e_p = 1e3 * (res.position - res.position_d)                      # [mm], world
    e_a = np.degrees(attitude_error_rpy(res.quat, res.quat_d))       # [deg]
    out: Dict[str, Any] = {
        'thrust_rms_N': _rms(f),
        'saturated_ticks': float(np.mean(np.any(np.abs(f) >= max_thrust * (1 - 1e-6), 1))),
        'swings_per_s': float((band_crossings(f, BAND_N) / float(tk[-1] - tk[0])).max()),
        'peak_hz': peak_frequency(f, dt),
        'rms': {**{d: _rms(e_p[keep, i]) for i, d in enumerate(DOFS[:3])},
                **{d: _rms(e_a[keep, i]) for i, d in enumerate(DOFS[3:])}}}
    if not all(math.isfinite(v) for v in out['rms'].values()):
        raise FloatingPointError('non-finite tracking error')
    sig = np.array(probe.sigma)
    win = (t >= SIGMA_WINDOW[0]) & (t < SIGMA_WINDOW[1])
    if win.any():
        out['sigma_floor'] = [_rms(sig[win, i]) for i in range(6)]
    if probe.obs is not None and len(probe.u_in) >= t.size - 1:
        u = np.vstack([np.array(probe.u_in), np.zeros((1, 6))])[:t.size]
        x1 = np.hstack([res.position, np.unwrap(rpy_from_quat(res.quat), axis=0)])
        x3 = actual_disturbance(x1, u, dt)
        xh = np.array(probe.x3_hat)[:t.size]
        n5 = max(1, int(round(SMOOTH_S / dt)))
        out['x3_rel_err'] = disturbance_error(xh, x3, keep, n5)
        out['x3_err_ref'] = disturbance_error(xh, x3, keep, n5, absolute=True)
        out['x3_rel_err_1s'] = disturbance_error(xh, x3, keep,
                                                 max(1, int(round(SMOOTH_SHORT_S / dt))))
        out['x3_rms'] = [_rms(x3[keep & np.isfinite(x3[:, i]), i]) for i in range(6)]
    changes = [c[0] for c in sc.reference.changes]
    pitch_changes = [c[0] for c in sc.reference.changes if 4 in c[1]]   # POSE_DOF 4 = pitch
    pitch_d = np.degrees(np.unwrap(rpy_from_quat(res.quat_d)[:, 1]))
    out['pitch_follow'] = pitch_follow(t, e_a[:, 1], pitch_d, pitch_changes, float(t[-1]))
    head = getattr(sc.reference, 'moving_head', None)
    if head is not None:
        n_steps = int((t[-1] - head.start) // head.period) + 1
        steps = [head.start + i * head.period for i in range(n_steps)]
        out['head_locked'] = head_locked(t, e_a[:, 1:], steps, changes, float(t[-1]))
    return out


def run_one(run: Run) -> Dict[str, Any]:
    """Run ``run``; its metrics, or ``diverged`` with the reason."""
    out: Dict[str, Any] = {'id': run.id, 'run': asdict(run), 'law': run.law}
    wall0 = time.monotonic()
    try:
        sc = scenario(run)
        loop = ProbedLoop(sc, run.degrees)
        res = loop.run()
        out.update(diverged=False, **measure(res, loop, sc, loop.plant.max_thrust))
    except Exception as exc:       # a diverged run is a row, not a crash of the study
        out.update(diverged=True, error=f'{type(exc).__name__}: {exc}')
    out['wall_s'] = round(time.monotonic() - wall0, 1)
    return out


# --------------------------------------------------------------------------------------------
# the grid
# --------------------------------------------------------------------------------------------
#: [s] every run but the floor's and the 900 s ones: the 100 s change and 50 s after it. The
#: quick form's runs are the default form's with the same ids, so the default form run into
#: the quick form's directory reuses them.
DURATION_S = 150.0
CONFIRM_TRIES = 3               # candidates --confirm runs at most (900 s, three cases each)
QUICK_L = (0.1, 0.01, 1e-3)      # the quick form's L (sec. V conditions)
QUICK_ENV_L = (0.01, 1e-3)       # the quick form's L in the robustness environments
#: Order of the blocks (the default form runs them in this order: a stopped run has the first)
BLOCKS = ('servo', 'floor', 'observer_step', 'thrusters', 'L', 'claims', 'confirm')


def grid(quick: bool, full: bool) -> List[Run]:
    """Every run of the review. ``quick`` (~15 min): the servo block, L in :data:`QUICK_L`
    (both sets, radians and degrees) under Sec. V, the homogeneous set at :data:`QUICK_ENV_L`
    in every environment (C-shape), the floor against h, the HOSMO's own step (C-shape) and
    the thrusters. Default: the whole L grid, both sets in every environment, both shapes,
    the torque-PD and the position servo, the floor against the plant's step, and the six
    cases with Table II at 900 s (``claims``: the schedule's pitch changes and head steps);
    ``full`` adds the degrees variant in every environment."""
    d = DURATION_S
    runs: List[Run] = []
    for shape in SHAPES3:                                  # servo block
        for servo in SERVOS:
            runs += [Run('servo', shape, g, servo=servo, duration=d)
                     for g in (None, 'table2', 'default')]
    for law in (None, 'default'):                          # sigma's floor
        runs += [Run('floor', 'c_shape', law, period=h, plant_dt=FINE_DT, duration=100.0)
                 for h in FLOOR_H]
        if not quick:
            runs += [Run('floor', 'c_shape', law, plant_dt=s, duration=100.0)
                     for s in FLOOR_DT if s != FINE_DT]
    for shape in (('c_shape',) if quick else ('c_shape', 'i_shape')):   # the HOSMO's step
        runs += [Run('observer_step', shape, 'table2', observer_step=o, duration=d)
                 for o in ('', 'substeps10', 'taylor')]
        runs.append(Run('observer_step', shape, None, duration=d))
    for shape in SHAPES3:                                  # real thrusters
        runs += [Run('thrusters', shape, g, thrusters='lab', duration=d)
                 for g in (None, 'table2', 'default')]
    runs += _l_block(quick, full, d)
    if not quick:                                          # the claims' 900 s schedule
        runs += [Run('claims', shape, g, duration=900.0) for shape in SHAPES3
                 for g in (None, 'table2', 'default')]
    return list(dict.fromkeys(runs))


def _l_block(quick: bool, full: bool, d: float) -> List[Run]:
    """The L block of :func:`grid` (law A per shape, servo and environment, as comparator)."""
    runs: List[Run] = []
    for shape in ('c_shape', 'i_shape'):
        for servo in (('PD',) if quick else ('PD', 'position')):
            for env in ENVS:
                if quick and env != 'sec_v' and shape != 'c_shape':
                    continue
                runs.append(Run('L', shape, None, servo=servo, env=env, duration=d))
                if env == 'sec_v':
                    sets = [(gs, deg, QUICK_L if quick else L_GRID)
                            for gs in ('paper', 'homogeneous') for deg in (False, True)]
                elif quick:
                    sets = [('homogeneous', False, QUICK_ENV_L)]
                else:
                    sets = [(gs, deg, L_GRID) for gs in ('paper', 'homogeneous')
                            for deg in ((False, True) if full else (False,))]
                runs += [Run('L', shape, 'default', (gs, L), deg, servo, env, duration=d)
                         for gs, deg, Ls in sets for L in Ls]
    return runs


def confirm_runs(setting: Dict[str, Any]) -> List[Run]:
    """The chosen setting (a :class:`Run`'s hosmo/degrees/servo) 900 s on the Table II cases,
    with law A and Table II as printed beside it."""
    out = []
    for shape in SHAPES3:
        out += [Run('confirm', shape, None, servo=setting['servo'], duration=900.0),
                Run('confirm', shape, 'table2', servo=setting['servo'], duration=900.0),
                Run('confirm', shape, 'default', tuple(setting['hosmo']), setting['degrees'],
                    setting['servo'], duration=900.0)]
    return out


# --------------------------------------------------------------------------------------------
# judging, the rule, the L bound
# --------------------------------------------------------------------------------------------
def _law_a(results: Dict[str, Dict], r: Dict) -> Optional[Dict]:
    run = Run(**{**r['run'], 'hosmo': None, 'degrees': False, 'gains': None,
                 'observer_step': ''})
    return results.get(run.id)


def judge(r: Dict[str, Any], law_a: Optional[Dict[str, Any]]) -> None:
    """``thrust_ok`` / ``tracking_ok`` (None: no law-A row) as ``law_b.judge``, and ``x3_ok``
    (None: no disturbance measured) of a law-B row."""
    shape = r['shape'] = r['run']['shape']
    law_b_judge(r, law_a)
    if r.get('diverged'):
        r['x3_ok'] = False
        return
    rows = [i for i, d in enumerate(DOFS) if d in ACT[shape]]
    er = r.get('x3_err_ref')
    if er is None:
        r['x3_worst'] = r['x3_ok'] = None
        return
    # the worst row counted: the largest ratio among the rows above the floor (0: none)
    big = [er[i][0] / er[i][1] for i in rows if er[i][0] > X3_ABS_FLOOR and er[i][1] > 0]
    r['x3_worst'] = max(big, default=0.0)
    r['x3_ok'] = all(x3_explained(*er[i]) for i in rows)


def setting_key(run: Dict[str, Any]) -> Tuple:
    """(gain set, L, degrees, servo) of a law-B row of the L block."""
    return (run['hosmo'][0], run['hosmo'][1], run['degrees'], run['servo'])


def _by_L(by: Dict[Tuple, List[Dict]]) -> Tuple[Dict[str, Any], ...]:
    """Per (gain set, degrees, servo) run in several environments, per L: x̂3 explains the
    disturbance outside the lab; the same in the lab; tracking no worse than law A in
    :data:`ROBUST_ENVS`."""
    bound: Dict[str, Any] = {}
    lab_x3: Dict[str, Any] = {}
    track: Dict[str, Any] = {}
    for (gs, L, deg, servo), rs in by.items():
        envs = {x['run']['env'] for x in rs}
        if len(envs) < 2:
            continue
        key = f"{gs}{' degrees' if deg else ''}, servo {servo}"
        # x̂3 against the plant's disturbance: outside the lab (its own line below: there the
        # observer also differentiates the pose noise)
        meas = [x for x in rs if x.get('x3_ok') is not None and x['run']['env'] != 'lab']
        bound.setdefault(key, {})[f'{L:g}'] = bool(meas) and all(x['x3_ok'] for x in meas)
        lab = [x for x in rs if x.get('x3_ok') is not None and x['run']['env'] == 'lab']
        if lab:
            lab_x3.setdefault(key, {})[f'{L:g}'] = all(x['x3_ok'] for x in lab)
        # tracking no worse than law A in the model-error and current environments
        rob = [x for x in rs if x['run']['env'] in ROBUST_ENVS]
        track.setdefault(key, {})[f'{L:g}'] = bool(rob) and all(x.get('tracking_ok')
                                                               for x in rob)
    return bound, lab_x3, track


def choose(results: Dict[str, Dict[str, Any]]) -> Dict[str, Any]:
    """The rule over the L block: settings meeting thrust and tracking in every shape and
    environment it ran in, fewest printed settings changed, then the worst thrust RMS.
    Also per environment set ('sec_v' only), and the L lower bound per gain set and servo."""
    by: Dict[Tuple, List[Dict]] = {}
    for r in results.values():
        if r['run']['block'] == 'L' and r['law'] == 'gsta_hosmo':
            by.setdefault(setting_key(r['run']), []).append(r)

    def ok(rs, thrust_only: Sequence[str]):
        return all(x.get('thrust_ok') and (x['run']['env'] in thrust_only or
                                           x.get('tracking_ok')) for x in rs)

    def pick(envs: Optional[Sequence[str]], thrust_only: Sequence[str] = ()):
        cands = []
        for k, rs in by.items():
            sel = [x for x in rs if envs is None or x['run']['env'] in envs]
            # run in every environment of the set (the degrees variants: Sec. V only)
            want = set(ENVS) if envs is None else set(envs)
            if sel and ok(sel, thrust_only) and {x['run']['env'] for x in sel} == want:
                run = Run(**{**sel[0]['run'], 'hosmo': tuple(sel[0]['run']['hosmo'])})
                cands.append((len(run.changes()), max(x['thrust_rms_N'] for x in sel), k,
                              run.changes(), len(sel)))
        if not cands:
            return None
        keys = ('n_changes', 'worst_thrust_N', 'setting', 'changes', 'n_runs')
        best = dict(zip(keys, min(cands)))
        best['ranked'] = [list(c[2]) for c in sorted(cands)]     # the rule's order
        return best
    bound, lab_x3, track = _by_L(by)
    lower = {k: min((float(L) for L, g in v.items() if g), default=None)
             for k, v in bound.items()}
    # the tank's variant: the thrust property in every environment, the lab included, and
    # tracking no worse than law A in every one but the lab (there law A reads the EKF and
    # law B the HOSMO on the same noise: a comparison of estimators more than of laws)
    return {'all_envs': pick(None), 'no_lab': pick(tuple(e for e in ENVS if e != 'lab')),
            'lab_thrust': pick(None, ('lab',)), 'sec_v': pick(('sec_v',)),
            'x3_ok_by_L': bound, 'L_lower_bound': lower, 'x3_ok_lab_by_L': lab_x3,
            'tracking_ok_by_L': track, 'L_lower_bound_tracking': {
                k: _lowest_contiguous(v) for k, v in track.items()}}


def _lowest_contiguous(ok_by_L: Dict[str, bool]) -> Optional[float]:
    """The lowest L of the run of ``True`` that starts at the largest passing L and goes down
    (None: none passes): below it the setting fails somewhere."""
    Ls = sorted(((float(L), g) for L, g in ok_by_L.items()), reverse=True)
    low = None
    for L, g in Ls:
        if g:
            low = L
        elif low is not None:
            break
    return low


def sigma_floor_slopes(results: Dict[str, Dict[str, Any]]) -> Dict[str, Any]:
    """The floor block: σ's steady RMS (the largest base row) per h and per plant step, and
    the log-log slope of the floor against h (least squares), per law."""
    out: Dict[str, Any] = {}
    for law in ('gsta', 'gsta_hosmo'):
        rows = [r for r in results.values() if r['run']['block'] == 'floor'
                and r['law'] == law and not r.get('diverged') and 'sigma_floor' in r]
        by_h = sorted((r['run']['period'], max(r['sigma_floor'])) for r in rows
                      if r['run']['plant_dt'] == FINE_DT)
        by_dt = sorted((r['run']['plant_dt'], max(r['sigma_floor'])) for r in rows
                       if r['run']['period'] == 0.01)
        slope = None
        if len(by_h) >= 2 and all(v > 0 for _, v in by_h):
            x, y = np.log([h for h, _ in by_h]), np.log([v for _, v in by_h])
            slope = float(np.polyfit(x, y, 1)[0])
        out[law] = {'by_h': by_h, 'by_dt': by_dt, 'slope_h': slope}
    return out


# --------------------------------------------------------------------------------------------
# tables
# --------------------------------------------------------------------------------------------
def _f(v: Any, digits: int = 3) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return '—'
    return f'{v:.{digits}g}'


def _m(v: Optional[bool]) -> str:
    return '—' if v is None else ('yes' if v else 'no')


def _label(run: Dict[str, Any]) -> str:
    if run['gains'] is None:
        return 'law A'
    if run['hosmo'] is None:
        return 'law B, Table II' if run['gains'] == 'table2' else 'law B, default'
    gs, L = run['hosmo']
    return f"law B, {gs} L {L:g}{' deg' if run['degrees'] else ''}"


HEAD = ('| block | shape | setting | servo | env | thrusters | thrust RMS [N] | sat. ticks | '
        'swings/s | peak f [Hz] | x [mm] | y [mm] | z [mm] | roll [°] | pitch [°] | yaw [°] | '
        'x̂3 err (worst) | thrust ok | tracking ≤ A |')


def table(results: Dict[str, Dict[str, Any]], block: str) -> str:
    rows = [HEAD, '|' + '|'.join(['---'] * (HEAD.count('|') - 1)) + '|']
    sel = [r for r in results.values() if r['run']['block'] == block]
    sel.sort(key=lambda r: (r['run']['shape'], r['run']['servo'], r['run']['env'],
                            r['run']['gains'] or '', str(r['run']['hosmo']), r['run']['degrees'],
                            r['run']['period'], r['run']['plant_dt']))
    for r in sel:
        u = r['run']
        lab = _label(u) + ('' if block != 'floor' else f", h {u['period']:g}, dt {u['plant_dt']:g}")
        lab += f", {u['observer_step']}" if u.get('observer_step') else ''
        pre = f"| {block} | {u['shape']} | {lab} | {u['servo']} | {u['env']} | {u['thrusters']} | "
        if r.get('diverged'):
            rows.append(pre + 'diverged: ' + r.get('error', '')[:50] + ' |' + ' |' * 12)
            continue
        rms = r['rms']
        rows.append(pre + ' | '.join(
            [_f(r['thrust_rms_N']), _f(r['saturated_ticks'], 2), _f(r['swings_per_s']),
             _f(r['peak_hz'], 2)] + [_f(rms[d]) for d in DOFS] +
            [_f(r.get('x3_worst'), 2), _m(r.get('thrust_ok')) if r['law'] != 'gsta' else '',
             _m(r.get('tracking_ok')) if r['law'] != 'gsta' else '']) + ' |')
    return '\n'.join(rows)


def l_summary(results: Dict[str, Dict[str, Any]]) -> str:
    """The L block at a glance: per (gain set, degrees, servo, environment) and L, the worst
    thrust RMS over the shapes [N] and three marks: T = thrust property met in every shape,
    A = tracking no worse than law A in every shape, X = x̂3 explains the disturbance in every
    shape (lower case: not met; '·': diverged somewhere)."""
    cells: Dict[Tuple, Dict[float, List[Dict]]] = {}
    for r in results.values():
        u = r['run']
        if u['block'] == 'L' and r['law'] == 'gsta_hosmo':
            cells.setdefault((u['hosmo'][0], u['degrees'], u['servo'], u['env']), {}) \
                .setdefault(u['hosmo'][1], []).append(r)
    Ls = sorted({L for v in cells.values() for L in v}, reverse=True)
    lines = ['| gain set | units | servo | env | ' + ' | '.join(f'L {L:g}' for L in Ls) + ' |',
             '|' + '---|' * (4 + len(Ls))]
    for (gs, deg, servo, env), by_L in sorted(cells.items()):
        row = []
        for L in Ls:
            rs = by_L.get(L)
            if not rs:
                row.append('')
                continue
            if any(x.get('diverged') for x in rs):
                row.append('·')
                continue
            marks = ''.join(c if all(x.get(k) for x in rs) else c.lower()
                            for c, k in (('T', 'thrust_ok'), ('A', 'tracking_ok'),
                                         ('X', 'x3_ok')))
            row.append(f"{max(x['thrust_rms_N'] for x in rs):.3g} {marks}")
        lines.append(f"| {gs} | {'deg' if deg else 'rad'} | {servo} | {env} | "
                     + ' | '.join(row) + ' |')
    return '\n'.join(lines)


def claims_section(results: Dict[str, Dict[str, Any]]) -> Tuple[List[Dict[str, str]], str]:
    """The three time-series claims of Sec. V-D judged on this review's runs (longest runs
    of the shipped cases: the ``claims`` block's 900 s rows if there, else the servo block's
    rows with the shipped servo, which are too short for the pitch changes)."""
    from aiauv_control.tools.studies import claims as C
    out = []
    fl = sigma_floor_slopes(results)
    for law, name in (('gsta', 'A'), ('gsta_hosmo', 'B')):
        base = [r for r in results.values() if r['law'] == law and not r.get('diverged')
                and r['run']['servo'] == SHIPPED_SERVO and r['run']['env'] == 'sec_v'
                and r['run']['thrusters'] == 'ideal' and r['run']['hosmo'] is None
                and r['run']['gains'] in (None, 'default')
                and r['run']['block'] in ('servo', 'claims')]
        longest: Dict[str, Dict] = {}
        for r in base:
            s = r['run']['shape']
            if s not in longest or r['run']['duration'] > longest[s]['run']['duration']:
                longest[s] = r
        rows = [{**r, 'shape': s} for s, r in sorted(longest.items())]
        out.append({**C.judge_theta_follow(rows, name), 'set': 'review'})
        out.append({**C.judge_head_step(longest.get('c_shape_moving_head'), name),
                    'set': 'review'})
        out.append({**C.judge_sigma_floor(fl[law]['by_h'], fl[law]['by_dt'], name),
                    'set': 'review'})
    lines = [f'{C.SATURATED_DEFINITION}.', '', '| claim | holds | measured |', '|---|---|---|']
    lines += [f"| {c['claim']} | {'**no**' if c['holds'] == 'no' else c['holds']} | "
              f"{c['measured']} |" for c in out]
    return out, '\n'.join(lines)


def rule_text(ch: Dict[str, Any]) -> str:
    lines = ['## The rule over the L block', '']
    if 'confirmed' in ch:
        c = ch['confirmed']
        lines += [('Confirmed at 900 s on the Table II cases (the rule continued: its candidates '
                   f'in order, at most {CONFIRM_TRIES}): ') + (
            'none.' if c is None else
            f"{c[0]} L {c[1]:g}{' degrees' if c[2] else ''}, servo {c[3]}."), '']
    if 'confirmed_lab' in ch:
        c = ch['confirmed_lab']
        lines += [('The tank\'s variant (thrust property in every environment, the lab '
                   'included; tracking no worse than law A in every one but the lab), confirmed '
                   'the same way: ') + (
            'none.' if c is None else
            f"{c[0]} L {c[1]:g}{' degrees' if c[2] else ''}, servo {c[3]}."), '']
    for k, what in (('all_envs', 'every environment'),
                    ('no_lab', 'every environment but the lab'),
                    ('lab_thrust', 'every environment, in the lab the thrust property alone'),
                    ('sec_v', 'Sec. V conditions only')):
        c = ch.get(k)
        if c is None:
            lines.append(f'- {what}: no setting qualifies in every shape.')
        else:
            gs, L, deg, servo = c['setting']
            lines.append(f"- {what}: {gs} L {L:g}{' degrees' if deg else ''}, servo {servo} "
                         f"— changes: {', '.join(c['changes']) or 'none'}; worst thrust RMS "
                         f"{c['worst_thrust_N']:.2f} N over {c['n_runs']} runs.")
    lines += ['', f"L lower bound from robustness (tracking no worse than law A in "
              f"{', '.join(ROBUST_ENVS)}, every shape; the lowest L of the passing run from "
              "the top):", '']
    for k, v in sorted(ch.get('L_lower_bound_tracking', {}).items()):
        oks = ', '.join(f"{L}: {'ok' if g else 'no'}" for L, g in
                        sorted(ch['tracking_ok_by_L'][k].items(), key=lambda x: -float(x[0])))
        lines.append(f'- {k}: {_f(v)} ({oks})')
    lines += ['', f'x̂3 explains the disturbance (relative error ≤ {X3_REL_MAX:g} or error ≤ '
              f'{X3_ABS_FLOOR:g} on every actuated base row, in every shape and environment '
              'but the lab):', '']
    for k, v in sorted(ch['L_lower_bound'].items()):
        oks = ', '.join(f"{L}: {'ok' if g else 'no'}" for L, g in
                        sorted(ch['x3_ok_by_L'][k].items(), key=lambda x: -float(x[0])))
        lines.append(f'- {k}: smallest L {_f(v)} ({oks})')
    if ch.get('x3_ok_lab_by_L'):
        lines += ['', 'The same in the lab (the observer on noisy, late poses):', '']
        for k, v in sorted(ch['x3_ok_lab_by_L'].items()):
            oks = ', '.join(f"{L}: {'ok' if g else 'no'}" for L, g in
                            sorted(v.items(), key=lambda x: -float(x[0])))
            lines.append(f'- {k}: {oks}')
    return '\n'.join(lines)


# --------------------------------------------------------------------------------------------
# command line
# --------------------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog='study_law_b.sh --review',
                                 description=__doc__.split('\n')[0])
    ap.add_argument('--review', action='store_true', help=argparse.SUPPRESS)
    ap.add_argument('--out', default=None, help='output directory (default '
                    'runs/study_law_b_review-<time>)')
    ap.add_argument('--quick', action='store_true', help='the quick form (~15 min, 1 worker)')
    ap.add_argument('--full', action='store_true', help='also the degrees variant in every '
                    'environment, and --confirm')
    ap.add_argument('--confirm', action='store_true', help='the setting the rule chooses (in '
                    'every environment, else in every one but the lab), 900 s on the three '
                    'Table II cases')
    ap.add_argument('--workers', type=int, default=1, help='parallel run processes')
    ap.add_argument('--only', default=None, help='comma-separated blocks to run (servo, L, '
                    'floor, thrusters)')
    return ap


def run_all(runs: Sequence[Run], workers: int, out: Path) -> Dict[str, Dict[str, Any]]:
    """Run ``runs`` (results also to ``out/runs/<id>.json``; a file already there is read)."""
    (out / 'runs').mkdir(parents=True, exist_ok=True)
    results: Dict[str, Dict[str, Any]] = {}
    todo = []
    for r in runs:
        f = out / 'runs' / f'{r.id}.json'
        if f.is_file():
            results[r.id] = json.loads(f.read_text())
        else:
            todo.append(r)
    todo.sort(key=lambda r: BLOCKS.index(r.block))      # stable: the grid's order within
    print(f'study_law_b --review: {len(todo)} runs to do, {len(results)} reused', flush=True)
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futs = {pool.submit(run_one, r): r for r in todo}
        for n, fut in enumerate(as_completed(futs), 1):
            run = futs[fut]
            try:
                res = fut.result()
            except Exception as exc:
                res = {'id': run.id, 'run': asdict(run), 'law': run.law, 'diverged': True,
                       'error': f'{type(exc).__name__}: {exc}', 'wall_s': float('nan')}
            results[res['id']] = res
            (out / 'runs' / f"{res['id']}.json").write_text(json.dumps(res, indent=1))
            what = 'diverged' if res.get('diverged') else f"{res['thrust_rms_N']:.2f} N"
            print(f"  [{n}/{len(todo)}] {res['id']}: {what} ({res['wall_s']} s)", flush=True)
    return results


def confirm(ranked: Sequence[Sequence[Any]], results: Dict[str, Dict[str, Any]],
            workers: int, out: Path, tries: int = CONFIRM_TRIES) -> Optional[List[Any]]:
    """The rule continued at 900 s: the candidates in the rule's order, each on the three
    Table II cases (:func:`confirm_runs`) until one meets the thrust property and tracks no
    worse than law A in all three; at most ``tries``. Returns that setting (None: none)."""
    for gs, L, deg, servo in list(ranked)[:tries]:
        runs = confirm_runs({'hosmo': (gs, L), 'degrees': deg, 'servo': servo})
        results.update(run_all(runs, workers, out))
        for r in results.values():
            if r['law'] == 'gsta_hosmo':
                judge(r, _law_a(results, r))
        law_b = [results[r.id] for r in runs if r.gains == 'default']
        if all(r.get('thrust_ok') and r.get('tracking_ok') for r in law_b):
            return [gs, L, deg, servo]
    return None


def main(argv: Optional[List[str]] = None) -> int:
    ns = build_parser().parse_args(argv)
    if ns.workers < 1:
        return fail('study_law_b', '--workers must be >= 1')
    out = Path(ns.out) if ns.out else stamped_dir('study_law_b_review')
    out.mkdir(parents=True, exist_ok=True)
    wall0 = time.monotonic()
    runs = grid(ns.quick, ns.full)
    if ns.only:
        keep = set(ns.only.split(','))
        runs = [r for r in runs if r.block in keep]
    results = run_all(runs, ns.workers, out)
    for r in results.values():
        if r['law'] == 'gsta_hosmo':
            judge(r, _law_a(results, r))
    ch = choose(results)
    chosen = ch.get('all_envs') or ch.get('no_lab')
    if (ns.full or ns.confirm) and chosen:
        ch['confirmed'] = confirm(chosen['ranked'], results, ns.workers, out)
    if (ns.full or ns.confirm) and ch.get('lab_thrust'):
        ch['confirmed_lab'] = confirm(ch['lab_thrust']['ranked'], results, ns.workers, out)
    claims, ctext = claims_section(results)
    wall = time.monotonic() - wall0
    blocks = [b for b in BLOCKS if any(r['run']['block'] == b for r in results.values())]
    text = (f"# Law B review: servo, L, gains, robustness, thrusters\n\n"
            f"{'quick' if ns.quick else 'full' if ns.full else 'default'} form, "
            f"{len(results)} runs, wall time {wall:.0f} s ({ns.workers} worker(s)). Metrics "
            f'after the 20 s transient; sat. ticks = share of control ticks with any thruster '
            f'at the limit; x̂3 err = RMS(x̂3 − x3)/RMS(x3) of {SMOOTH_S:g} s means, worst '
            f'actuated base row whose error is above {X3_ABS_FLOOR:g} m/s² | rad/s² (0: none).\n\n'
            + '\n\n'.join(f'## Block {b}\n\n{table(results, b)}' for b in blocks)
            + f'\n\n## The L block at a glance\n\n{l_summary(results)}\n\n'
            + l_summary.__doc__.split('\n\n')[0].replace('\n    ', ' ')
            + f'\n\n{rule_text(ch)}\n\n## Claims (Sec. V-D, time series)\n\n{ctext}\n')
    (out / 'review.md').write_text(text)
    (out / 'review.json').write_text(json.dumps(
        {'quick': ns.quick, 'full': ns.full, 'wall_s': round(wall, 1), 'choice': ch,
         'sigma_floor': sigma_floor_slopes(results), 'claims': claims,
         'results': list(results.values())}, indent=1, default=str))
    print(text)
    print(f'study_law_b --review: wall time {wall:.0f} s -> {out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
