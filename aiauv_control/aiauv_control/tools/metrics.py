"""Tracking metrics from arrays (pure numpy; no ROS, no project imports).

One function, :func:`tracking_metrics`, serves the one-process run's ``summary.json`` and
the report of a recording (``scripts/report.sh``), so both state the same numbers.

Conventions (INTERFACES.md, "Conventions"):

- position error ``p - p_d`` in ``world`` [m];
- attitude error = roll, pitch, yaw of the error rotation ``R_dᵀ R`` with
  ``R = Rz(ψ) Ry(θ) Rx(φ)`` [deg in the results]. It is zero iff the attitudes agree and,
  unlike differences of Euler angles, it does not jump at ±180° of yaw;
- quaternions in ROS order (x, y, z, w);
- RMS and max (of the absolute value) after a transient (default 20 s, the paper's
  plots settle within it; ``metrics.transient_s`` of a scenario overrides it).
"""
from __future__ import annotations

import math
from typing import Any, Dict, Optional, Sequence

import numpy as np

POSITION_NAMES = ('x', 'y', 'z')
ATTITUDE_NAMES = ('roll', 'pitch', 'yaw')
WRENCH_NAMES = ('fx', 'fy', 'fz', 'tx', 'ty', 'tz')

#: Default transient [s] excluded from RMS/max.
DEFAULT_TRANSIENT_S = 20.0
#: The paper's thruster limit [N] (Sec. V), used for the saturation fraction.
DEFAULT_THRUST_LIMIT_N = 50.0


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
    R = np.empty((q.shape[0], 3, 3))
    R[:, 0, 0] = 1 - 2 * (y * y + z * z)
    R[:, 0, 1] = 2 * (x * y - z * w)
    R[:, 0, 2] = 2 * (x * z + y * w)
    R[:, 1, 0] = 2 * (x * y + z * w)
    R[:, 1, 1] = 1 - 2 * (x * x + z * z)
    R[:, 1, 2] = 2 * (y * z - x * w)
    R[:, 2, 0] = 2 * (x * z - y * w)
    R[:, 2, 1] = 2 * (y * z + x * w)
    R[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return R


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
    R = quat_to_rot(q_xyzw)
    R_d = quat_to_rot(q_d_xyzw)
    return rpy_from_rot(np.einsum('nji,njk->nik', R_d, R))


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


def tracking_metrics(t: Sequence[float], p_world: Any, q_xyzw: Any, p_d_world: Any,
                     q_d_xyzw: Any, transient_s: float = DEFAULT_TRANSIENT_S,
                     thrust: Any = None, t_thrust: Optional[Sequence[float]] = None,
                     alloc_error: Any = None, t_alloc: Optional[Sequence[float]] = None,
                     thrust_limit_n: float = DEFAULT_THRUST_LIMIT_N,
                     thruster_names: Optional[Sequence[str]] = None) -> Dict[str, Any]:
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

    Returns
    -------
    dict
        JSON-serialisable: ``transient_s``, ``t_start``, ``t_end``, ``samples`` (after the
        transient), ``position_error_m`` and ``attitude_error_deg`` (per DOF
        ``{'rms', 'max'}``), and if given ``thrust`` (``peak_N`` over the whole run,
        ``peak_after_transient_N``, ``per_thruster_peak_N``, ``saturated_fraction``) and
        ``allocation_error`` (per component ``{'rms', 'max'}``, N or N·m, after the
        transient). Values are None where no sample is left after the transient.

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
    out: Dict[str, Any] = {
        'transient_s': float(transient_s),
        't_start': t0,
        't_end': float(t[-1]) if n else 0.0,
        'samples': int(np.count_nonzero(keep)),
        'position_error_m': {k: rms_max(e_p[keep, i]) for i, k in enumerate(POSITION_NAMES)},
        'attitude_error_deg': {k: rms_max(e_att[keep, i]) for i, k in enumerate(ATTITUDE_NAMES)},
    }
    if thrust is not None:
        tt = t if t_thrust is None else _array('t_thrust', t_thrust, None)
        f = _array('thrust', thrust, 0, tt.shape[0])
        names = list(thruster_names) if thruster_names else [
            f'thruster_{i + 1}' for i in range(f.shape[1])]
        if len(names) != f.shape[1]:
            raise ValueError(f'thruster_names: {len(names)} names for {f.shape[1]} thrusters')
        k = (tt - t0) >= transient_s - 1e-9
        absf = np.abs(f)
        out['thrust'] = {
            'limit_N': float(thrust_limit_n),
            'peak_N': float(absf.max()) if absf.size else None,
            'peak_after_transient_N': float(absf[k].max()) if absf[k].size else None,
            'per_thruster_peak_N': {nm: float(absf[:, i].max()) if f.shape[0] else None
                                    for i, nm in enumerate(names)},
            # at the limit within 1e-6 relative: saturation, not rounding
            'saturated_fraction': float(np.mean(absf >= thrust_limit_n * (1 - 1e-6)))
            if absf.size else None,
        }
    if alloc_error is not None:
        ta = t if t_alloc is None else _array('t_alloc', t_alloc, None)
        e = _array('alloc_error', alloc_error, 6, ta.shape[0])
        k = (ta - t0) >= transient_s - 1e-9
        out['allocation_error'] = {nm: rms_max(e[k, i]) for i, nm in enumerate(WRENCH_NAMES)}
    return out


def estimation_metrics(t: Sequence[float], p_true: Any, q_true: Any, p_est: Any, q_est: Any,
                       transient_s: float = 0.0) -> Dict[str, Any]:
    """Estimator error (estimate vs ground truth), same statistics as
    :func:`tracking_metrics`: position [m] in ``world``, attitude [deg] of ``R_trueᵀ R_est``."""
    m = tracking_metrics(t, p_est, q_est, p_true, q_true, transient_s=transient_s)
    return {k: m[k] for k in ('transient_s', 't_start', 't_end', 'samples',
                              'position_error_m', 'attitude_error_deg')}
