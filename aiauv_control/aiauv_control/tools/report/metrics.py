"""Tracking metrics from arrays (pure numpy; no ROS, no project imports).

One function, :func:`tracking_metrics`, serves the one-process run's ``summary.json`` and
the report of a recording (``scripts/report.sh``), so both state the same numbers.

Conventions (docs/interfaces.md, "Conventions"):

- position error ``p - p_d`` in ``world`` [m];
- attitude error = roll, pitch, yaw of the error rotation ``R_dᵀ R`` with
  ``R = Rz(ψ) Ry(θ) Rx(φ)`` [deg in the results]. It is zero iff the attitudes agree and,
  unlike differences of Euler angles, it does not jump at ±180° of yaw;
- quaternions in ROS order (x, y, z, w);
- RMS and max (of the absolute value) after a transient (default 20 s, the paper's
  plots settle within it; ``metrics.transient_s`` of a scenario overrides it);
- reference changes (Fig. 1's 100, 300, 450, 600 s): the error's max in a window after each
  change (its transient, Sec. V-D's "transient deviation in psi after 100 s") and its RMS
  outside every window ("steady"), so a transient can be compared with the steady error.

:func:`demand_metrics` judges the desired wrench against ``T(q)`` (given as arrays): what an
allocation without the 50 N limit would ask of the thrusters, and which part of the wrench no
thrust can produce.
"""
from __future__ import annotations

import math
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

POSITION_NAMES = ('x', 'y', 'z')
ATTITUDE_NAMES = ('roll', 'pitch', 'yaw')
WRENCH_NAMES = ('fx', 'fy', 'fz', 'tx', 'ty', 'tz')

#: Default transient [s] excluded from RMS/max.
DEFAULT_TRANSIENT_S = 20.0
#: The paper's thruster limit [N] (Sec. V), used for the saturation fraction.
DEFAULT_THRUST_LIMIT_N = 50.0
#: Window after a reference change in which its transient is measured [s]: the reference
#: filter (trajectory.yaml, time constants 5 s, third order) completes a step in ~30 s; 50 s
#: leaves the controller 20 s more. Cut at the next change.
DEFAULT_WINDOW_S = 50.0
#: The allocator's relative singular-value cut-off (allocator.yaml ``rank_rel_tol``).
DEFAULT_RANK_REL_TOL = 0.02
#: [Hz] the chattering measure's corner: thrust power above it counts as chatter. The
#: manoeuvres' thrust lives below 0.1 Hz (the reference filter's 5 s time constants), the
#: thrusters' 0.1 s lag cuts at 1.6 Hz, and the chatter seen here is above it (the torque-PD
#: servo's 1.5-3 Hz limit cycle, the HOSMO's tick-rate alternation at 50 Hz).
CHATTER_CORNER_HZ = 1.0


def _array(name: str, value: Any, cols: Optional[int], n: Optional[int] = None) -> np.ndarray:
    """Validate an input array: finite, 2-D with ``cols`` columns (1-D if cols is None)."""
    a = np.asarray(value, dtype=float)
    if cols is None:
        if a.ndim != 1:
            raise ValueError(f'{name}: expected a 1-D array, got shape {a.shape}')
    elif a.ndim != 2 or (cols > 0 and a.shape[1] != cols):
        raise ValueError(f'{name}: expected shape (N, {cols if cols > 0 else "m"}), '
                         f'got {a.shape}')
    if n is not None and a.shape[0] != n:
        raise ValueError(f'{name}: expected {n} rows (one per time sample), got {a.shape[0]}')
    if not np.all(np.isfinite(a)):
        raise ValueError(f'{name}: contains NaN or inf')
    return a


def quat_to_rot(q_xyzw: np.ndarray) -> np.ndarray:
    """Unit quaternions (N, 4) in ROS order (x, y, z, w) → rotation matrices (N, 3, 3).

    Quaternions are normalised first; a zero quaternion is an error.
    """
    q = np.atleast_2d(np.asarray(q_xyzw, dtype=float))
    norm = np.linalg.norm(q, axis=1)
    if np.any(norm < 1e-12):
        raise ValueError('quaternion of zero norm')
    x, y, z, w = (q / norm[:, None]).T
    return np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w),
                     2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
                     2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
                    axis=1).reshape(-1, 3, 3)


def rpy_from_rot(R: np.ndarray) -> np.ndarray:
    """Rotation matrices (N, 3, 3) → roll φ, pitch θ, yaw ψ (N, 3) [rad] with
    ``R = Rz(ψ) Ry(θ) Rx(φ)`` (singular at θ = ±π/2, where roll and yaw mix)."""
    R = np.asarray(R, dtype=float).reshape(-1, 3, 3)
    roll = np.arctan2(R[:, 2, 1], R[:, 2, 2])
    pitch = -np.arcsin(np.clip(R[:, 2, 0], -1.0, 1.0))
    yaw = np.arctan2(R[:, 1, 0], R[:, 0, 0])
    return np.stack([roll, pitch, yaw], axis=1)


def rpy_from_quat(q_xyzw: np.ndarray) -> np.ndarray:
    """Quaternions (N, 4), ROS order → roll, pitch, yaw (N, 3) [rad]."""
    return rpy_from_rot(quat_to_rot(q_xyzw))


def attitude_error_rpy(q_xyzw: np.ndarray, q_d_xyzw: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw (N, 3) [rad] of the error rotation ``R_dᵀ R`` (contract)."""
    return rpy_from_rot(np.einsum('nji,njk->nik', quat_to_rot(q_d_xyzw), quat_to_rot(q_xyzw)))


def rms_max(x: np.ndarray) -> Dict[str, Optional[float]]:
    """RMS and max |x| of a 1-D array (None, i.e. JSON null, when empty)."""
    if x.size == 0:
        return {'rms': None, 'max': None}
    return {'rms': float(np.sqrt(np.mean(x * x))), 'max': float(np.max(np.abs(x)))}


def band_crossings(f: Any, band: float) -> np.ndarray:
    """Full swings per column: passages from above ``+band`` to below ``-band`` or back.

    Hysteresis: samples inside ``[-band, band]`` do not count, so a dither within the band
    gives 0 and a square wave of ``n`` half-periods gives ``n - 1``.

    Parameters
    ----------
    f : (N, m) array
        Samples per column (e.g. commanded thrust per thruster [N]).
    band : float
        Half-width of the band (same unit as ``f``).

    Returns
    -------
    (m,) ndarray of int
    """
    f = np.asarray(f, dtype=float)
    out = np.zeros(f.shape[1], dtype=int)
    for j in range(f.shape[1]):
        side = np.sign(np.where(np.abs(f[:, j]) > band, f[:, j], 0.0))
        side = side[side != 0.0]
        out[j] = int(np.count_nonzero(np.diff(side) != 0.0))
    return out


def _energy(t: Any, f: Any) -> Optional[float]:
    """``int sum_i f_i^2 dt`` [N^2 s] of samples ``f`` (N, m) held over the ticks ``t``
    (each sample for the median step: the zero-order hold of the control period)."""
    if t.shape[0] < 2:
        return None
    return float(np.sum(f ** 2) * np.median(np.diff(t)))


def chattering(t: Any, f: Any, corner_hz: float = CHATTER_CORNER_HZ) -> Dict[str, Any]:
    """Two chattering measures of thrust signals sampled at the ticks ``t``.

    * total variation per second, TV = sum_k |f_k+1 - f_k| / (t_end - t_start) [N/s], per
      thruster (the mean and the worst): the distance the command travels, which a smooth
      manoeuvre keeps near 4 A f for an amplitude A at frequency f, while chatter makes it
      grow with its frequency;
    * the share of each thruster's power (mean removed) above ``corner_hz``, pooled over the
      thrusters: the averaged-power view of chattering (cf. Pérez-Ventura and Fridman,
      arXiv:1705.09711, 2017), 0 for a smooth manoeuvre, near 1 for a limit cycle or a
      tick-rate alternation. It is relative: in station keeping, where the thrust is a few
      hundredths of a newton, the GSTA's own two-tick dither makes it near 1 too, so it is
      read beside the total variation and the RMS (measured, C-shape, 60 s: law A 0.19 N/s,
      the shipped law B 174 N/s, Table II as printed 1047 N/s, all three near 1).

    Parameters
    ----------
    t : (N,) array
        Sample times [s], increasing; the spectrum uses their median step.
    f : (N, m) array
        Thrust [N].
    corner_hz : float
        The corner frequency [Hz].

    Returns
    -------
    dict
        ``total_variation_N_per_s`` (mean over thrusters), ``total_variation_max_N_per_s``,
        ``hf_power_share`` (None when the signal has no AC power or fewer than 8 samples),
        ``corner_hz``.
    """
    t = np.asarray(t, float)
    out: Dict[str, Any] = {'corner_hz': float(corner_hz), 'total_variation_N_per_s': None,
                           'total_variation_max_N_per_s': None, 'hf_power_share': None}
    if t.shape[0] < 8 or not t[-1] > t[0]:
        return out
    f = np.asarray(f, float).reshape(t.shape[0], -1)
    tv = np.abs(np.diff(f, axis=0)).sum(axis=0) / (t[-1] - t[0])
    out['total_variation_N_per_s'] = float(tv.mean())
    out['total_variation_max_N_per_s'] = float(tv.max())
    ac = f - f.mean(axis=0)
    n = t.shape[0]
    power = np.abs(np.fft.rfft(ac, axis=0)) ** 2
    # one-sided spectrum: every bin but DC and (n even) Nyquist stands for two (Parseval)
    power[1:(n + 1) // 2] *= 2.0
    freq = np.fft.rfftfreq(n, float(np.median(np.diff(t))))
    total = float(power[1:].sum())                   # the DC bin is zero after the mean
    if total > 0.0:
        out['hf_power_share'] = float(power[freq > corner_hz].sum() / total)
    return out


def change_windows(change_times: Sequence[float], window_s: float = DEFAULT_WINDOW_S
                   ) -> List[Tuple[float, float]]:
    """``[(t_c, t_stop)]``: the window after each reference change, ``window_s`` long or up to
    the next change, whichever is first (times in the time base of the changes) [s]."""
    tc = sorted(float(c) for c in change_times)
    return [(c, min(c + window_s, tc[i + 1]) if i + 1 < len(tc) else c + window_s)
            for i, c in enumerate(tc)]


def _error_stats(mask: np.ndarray, e_p: np.ndarray, e_att: np.ndarray) -> Dict[str, Any]:
    return {'samples': int(np.count_nonzero(mask)),
            'position_error_m': {k: rms_max(e_p[mask, i]) for i, k in enumerate(POSITION_NAMES)},
            'attitude_error_deg': {k: rms_max(e_att[mask, i])
                                   for i, k in enumerate(ATTITUDE_NAMES)}}


def tracking_metrics(t: Sequence[float], p_world: Any, q_xyzw: Any, p_d_world: Any,
                     q_d_xyzw: Any, transient_s: float = DEFAULT_TRANSIENT_S,
                     thrust: Any = None, t_thrust: Optional[Sequence[float]] = None,
                     alloc_error: Any = None, t_alloc: Optional[Sequence[float]] = None,
                     thrust_limit_n: float = DEFAULT_THRUST_LIMIT_N,
                     thruster_names: Optional[Sequence[str]] = None,
                     change_times: Sequence[float] = (),
                     window_s: float = DEFAULT_WINDOW_S) -> Dict[str, Any]:
    """Per-DOF tracking errors, thrust and allocation-error statistics.

    Parameters
    ----------
    t : (N,) array
        Time [s] of the pose samples (the ticks).
    p_world, p_d_world : (N, 3) arrays
        True and reference base position in ``world`` [m].
    q_xyzw, q_d_xyzw : (N, 4) arrays
        True and reference base attitude, quaternions (x, y, z, w).
    transient_s : float
        Samples with ``t - t[0] < transient_s`` are left out of RMS and max [s].
    thrust : (M, m) array, optional
        Thrust produced per thruster [N]; ``t_thrust`` its times (default ``t``).
    alloc_error : (K, 6) array, optional
        Desired minus achievable base wrench (fx, fy, fz [N], tx, ty, tz [N·m]);
        ``t_alloc`` its times (default ``t``).
    thrust_limit_n : float
        Thruster limit [N] for the saturation fraction (the paper's 50 N).
    thruster_names : sequence of str, optional
        Names for the per-thruster peaks (default ``thruster_1`` ...).
    change_times : sequence of float
        Times of the reference changes, in the time base of ``t`` [s] (the scenario's
        schedule); each gets a window (:func:`change_windows`).
    window_s : float
        Length of the window after a change [s].

    Returns
    -------
    dict
        JSON-serialisable: ``transient_s``, ``t_start``, ``t_end``, ``samples`` (after the
        transient), ``position_error_m`` and ``attitude_error_deg`` (per DOF
        ``{'rms', 'max'}``), ``windows`` (per reference change: ``t_change``, ``t_stop``,
        ``complete`` (the run reaches ``t_stop``), ``samples`` and the errors' RMS/max in
        ``[t_change, t_stop)``), ``steady`` (the errors after the transient outside every
        window), and if given ``thrust`` (``peak_N`` over the whole run,
        ``peak_after_transient_N``, ``per_thruster_peak_N``, ``rms_N`` (all thrusters, after
        the transient), ``saturated_fraction`` (share of thruster samples at the limit) and
        ``saturated_tick_fraction`` (share of ticks with any thruster at the limit), both over
        the whole run, and the chattering measures of :func:`chattering` after the transient)
        and ``allocation_error`` (per component ``{'rms', 'max'}``, N or N·m,
        after the transient). Values are None where no sample is left.

    Raises
    ------
    ValueError
        On NaN/inf, wrong shapes or mismatched lengths (naming the argument).
    """
    t = _array('t', t, None)
    n = t.shape[0]
    p = _array('p_world', p_world, 3, n)
    p_d = _array('p_d_world', p_d_world, 3, n)
    q = _array('q_xyzw', q_xyzw, 4, n)
    q_d = _array('q_d_xyzw', q_d_xyzw, 4, n)
    if not (transient_s >= 0.0 and math.isfinite(transient_s)):
        raise ValueError(f'transient_s: expected a finite value >= 0, got {transient_s}')
    t0 = float(t[0]) if n else 0.0
    keep = (t - t0) >= transient_s - 1e-9
    e_p = p - p_d
    e_att = np.degrees(attitude_error_rpy(q, q_d)) if n else np.zeros((0, 3))
    t_end = float(t[-1]) if n else 0.0
    out: Dict[str, Any] = {
        'transient_s': float(transient_s),
        't_start': t0,
        't_end': t_end,
        **_error_stats(keep, e_p, e_att),
    }
    windows, steady = [], keep.copy()
    for tc, ts in change_windows(change_times, window_s):
        w = (t >= tc - 1e-9) & (t < ts - 1e-9)
        steady &= ~w
        # a tick's tolerance: the last tick of a 150 s run is t = 150.0
        windows.append({'t_change': tc, 't_stop': ts, 'complete': bool(t_end >= ts - 1e-6),
                        **_error_stats(w, e_p, e_att)})
    out.update(windows=windows, steady=_error_stats(steady, e_p, e_att))
    if thrust is not None:
        tt = t if t_thrust is None else _array('t_thrust', t_thrust, None)
        f = _array('thrust', thrust, 0, tt.shape[0])
        names = list(thruster_names) if thruster_names else [
            f'thruster_{i + 1}' for i in range(f.shape[1])]
        if len(names) != f.shape[1]:
            raise ValueError(f'thruster_names: {len(names)} names for {f.shape[1]} thrusters')
        k = (tt - t0) >= transient_s - 1e-9
        absf = np.abs(f)
        at_limit = absf >= thrust_limit_n * (1 - 1e-6)
        out['thrust'] = {
            'limit_N': float(thrust_limit_n),
            'peak_N': float(absf.max()) if absf.size else None,
            'peak_after_transient_N': float(absf[k].max()) if absf[k].size else None,
            'per_thruster_peak_N': {nm: float(absf[:, i].max()) if f.shape[0] else None
                                    for i, nm in enumerate(names)},
            'rms_N': float(np.sqrt(np.mean(f[k] ** 2))) if f[k].size else None,
            # thrust energy int sum_i f_i^2 dt [N^2 s] after the transient: the control effort
            # of the comparisons (a proxy of the electrical energy, which grows with f^1.5-2)
            'energy_N2s': _energy(tt[k], f[k]),
            # at the limit within 1e-6 relative: saturation, not rounding
            'saturated_fraction': float(np.mean(at_limit)) if absf.size else None,
            'saturated_tick_fraction': float(np.mean(at_limit.any(axis=1)))
            if absf.size else None,
            # chattering after the transient (chattering(): total variation, power share)
            **{k: v for k, v in chattering(tt[k], f[k]).items()},
        }
    if alloc_error is not None:
        ta = t if t_alloc is None else _array('t_alloc', t_alloc, None)
        e = _array('alloc_error', alloc_error, 6, ta.shape[0])
        k = (ta - t0) >= transient_s - 1e-9
        out['allocation_error'] = {nm: rms_max(e[k, i]) for i, nm in enumerate(WRENCH_NAMES)}
    return out


def truncated_pinv_thrust(T: Any, tau: Any, rank_rel_tol: float = DEFAULT_RANK_REL_TOL,
                          wrench_weights: Optional[Sequence[float]] = None,
                          thruster_weights: Optional[Sequence[float]] = None
                          ) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The thrust an allocation without limits asks, for every sample at once.

    ``f = W_f^{-1/2} (W T W_f^{-1/2})^+ W tau`` with singular values below ``rank_rel_tol``
    times the largest dropped: the allocator's ``pinv_rank`` solution before it is clipped
    (aiauv_allocation/allocation.py; its ``qp`` returns the same whenever it is within the
    limits). The relative cut-off matters in the I-shape: its roll singular value is
    1e-16..1e-3 of the largest, and numpy's default cut-off would turn a roll demand into
    thousands of newtons of meaningless thrust (the paper's Sec. VI-C failure).

    Parameters
    ----------
    T : (N, 6, m) array
        ``T(q)`` of Eq. (2) per sample [N, N m per N].
    tau : (N, 6) array
        Desired base wrench [N, N m].

    Returns
    -------
    f : (N, m) ndarray
        Unconstrained thrust [N].
    rank : (N,) ndarray of int
        Numerical rank of ``W T W_f^{-1/2}``.
    unreachable : (N, 6) ndarray
        ``tau - T f``: the part of the wrench outside what the thrusters can produce (the
        unactuated directions) [N, N m].
    """
    T = np.asarray(T, dtype=float)
    tau = _array('tau', tau, 6)
    if T.ndim != 3 or T.shape[0] != tau.shape[0] or T.shape[1] != 6:
        raise ValueError(f'T: expected shape ({tau.shape[0]}, 6, m), got {T.shape}')
    m = T.shape[2]
    w = np.ones(6) if wrench_weights is None else np.asarray(wrench_weights, float).reshape(6)
    wf = np.broadcast_to(np.ones(1) if thruster_weights is None
                         else np.asarray(thruster_weights, float).reshape(-1), (m,))
    wf_isqrt = 1.0 / np.sqrt(wf)
    A = w[None, :, None] * T * wf_isqrt[None, None, :]
    U, s, Vt = np.linalg.svd(A, full_matrices=False)
    smax = np.where(s[:, :1] > 0.0, s[:, :1], 1.0)
    keep = s > rank_rel_tol * smax
    c = np.einsum('nji,nj->ni', U, w[None, :] * tau)          # U^T W tau
    inv_s = np.divide(1.0, s, out=np.zeros_like(s), where=keep)
    g = np.einsum('nij,ni->nj', Vt, c * inv_s)                # V_r diag(1/s_r) U_r^T W tau
    f = g * wf_isqrt[None, :]
    unreachable = tau - np.einsum('nij,nj->ni', T, f)
    return f, keep.sum(axis=1), unreachable


def demand_metrics(t: Sequence[float], tau: Any, T: Any,
                   transient_s: float = DEFAULT_TRANSIENT_S, t0: Optional[float] = None,
                   thrust_limit_n: float = DEFAULT_THRUST_LIMIT_N,
                   rank_rel_tol: float = DEFAULT_RANK_REL_TOL,
                   wrench_weights: Optional[Sequence[float]] = None,
                   thruster_weights: Optional[Sequence[float]] = None) -> Dict[str, Any]:
    """The desired wrench against ``T(q)``: what it asks of the thrusters without the limit.

    The thrust produced is clipped at the limit by construction, so it cannot show that the
    controller asked for more (Sec. V-D, "forces below 50 N"); the unconstrained thrust of
    :func:`truncated_pinv_thrust` can.

    Parameters
    ----------
    t : (N,) array
        Sample times [s] (the ticks of ``control/wrench``).
    tau : (N, 6) array
        Desired base wrench [N, N m] (``control/wrench``).
    T : (N, 6, m) array
        ``T(q)`` at each sample's joint angles.
    transient_s, t0 : float
        Samples with ``t - t0 < transient_s`` are left out of the RMS/max of the wrenches
        (``t0`` defaults to ``t[0]``); the peaks and fractions cover the whole run.
    thrust_limit_n : float
        The limit [N] the unconstrained thrust is compared with.
    rank_rel_tol, wrench_weights, thruster_weights
        The allocator's (allocator.yaml).

    Returns
    -------
    dict
        ``unconstrained_thrust``: ``peak_N``, ``peak_after_transient_N``,
        ``over_limit_tick_fraction`` (share of ticks with any ``|f_i|`` above the limit),
        ``limit_N``, ``rank_rel_tol``; ``thruster_rank``: ``min``, ``max`` of the numerical
        rank of ``T(q)``; ``desired_wrench`` and ``unreachable_wrench`` (per component
        ``{'rms', 'max'}`` after the transient, N or N m).
    """
    t = _array('t', t, None)
    f, rank, unreach = truncated_pinv_thrust(T, tau, rank_rel_tol, wrench_weights,
                                             thruster_weights)
    tau = np.asarray(tau, dtype=float)
    n = t.shape[0]
    if f.shape[0] != n:
        raise ValueError(f'tau: expected {n} rows (one per time sample), got {f.shape[0]}')
    base = (float(t[0]) if n else 0.0) if t0 is None else float(t0)
    k = (t - base) >= transient_s - 1e-9
    absf = np.abs(f)
    return {
        'unconstrained_thrust': {
            'limit_N': float(thrust_limit_n), 'rank_rel_tol': float(rank_rel_tol),
            'peak_N': float(absf.max()) if absf.size else None,
            'peak_after_transient_N': float(absf[k].max()) if absf[k].size else None,
            'over_limit_tick_fraction': float(np.mean((absf > thrust_limit_n).any(axis=1)))
            if absf.size else None,
        },
        'thruster_rank': {'min': int(rank.min()) if n else None,
                          'max': int(rank.max()) if n else None},
        'desired_wrench': {nm: rms_max(tau[k, i]) for i, nm in enumerate(WRENCH_NAMES)},
        'unreachable_wrench': {nm: rms_max(unreach[k, i]) for i, nm in enumerate(WRENCH_NAMES)},
    }


def estimation_metrics(t: Sequence[float], p_true: Any, q_true: Any, p_est: Any, q_est: Any,
                       transient_s: float = 0.0) -> Dict[str, Any]:
    """Estimator error (estimate vs ground truth), same statistics as
    :func:`tracking_metrics`: position [m] in ``world``, attitude [deg] of ``R_trueᵀ R_est``."""
    m = tracking_metrics(t, p_est, q_est, p_true, q_true, transient_s=transient_s)
    return {k: m[k] for k in ('transient_s', 't_start', 't_end', 'samples',
                              'position_error_m', 'attitude_error_deg')}
