"""Extended Kalman filter on the kinematic model, from mocap poses (paper Sec. VI-B), no rclpy.

The paper's lab estimated the base velocities for law A with "an extended Kalman filter based
on the kinematic model" fed by Qualisys poses; the paper gives no design, so this is ours:

State (nominal): position ``p`` in ``world`` [m], attitude quaternion ``p_q`` (x, y, z, w,
body -> world), body linear velocity ``v`` [m/s] and angular velocity ``w`` [rad/s] in
``base_link`` (the paper's ``zeta[0:6]``). Attitude is a quaternion with a 3-dof error state
(a "multiplicative" EKF): the filter's 12-dim error state is ``dx = [dp, dtheta, dv, dw]``
with the true attitude ``p_q ⊗ Exp(dtheta)`` (``dtheta`` in ``base_link``). No Euler angles,
so nothing is singular at any attitude (the paper's 10 deg pitch, or 90 deg).

Process model (constant velocity, random-walk acceleration, Eqs. (5)-(6) kinematics):
``p_dot = R(p_q) v``, ``p_q_dot = J_k,oq(p_q) w`` (Eq. 6), ``v_dot = a_v``, ``w_dot = a_w``
with ``a_v``, ``a_w`` white in ``base_link``, spectral densities ``linear_accel_psd``
[m^2/s^3] and ``angular_accel_psd`` [rad^2/s^3]. Discretised over an interval ``dt``:
``p_q <- p_q ⊗ Exp(w dt)``, ``p <- p + R(p_q ⊗ Exp(w dt/2)) v dt`` (mid-point), and the
error-state transition ``F`` / noise ``Q`` below (first order in ``dt`` for ``F``; ``Q`` the
exact white-noise-acceleration blocks ``q dt^3/3, q dt^2/2, q dt``).

Measurement: mocap position and attitude, residual ``[p_m - p, Log(p_q^* ⊗ p_m)]`` (shortest
rotation), ``H = [I 0 0 0; 0 I 0 0]``, noise ``diag(sigma_p^2 I, sigma_theta^2 I)`` (the
mocap model's body-frame attitude noise).

Timing (latency): a mocap pose is stamped with its measurement time ``t_m <= t_k``. The filter
keeps its state at the time of the last processed measurement; a new pose is predicted to
``t_m``, gated and fused; the tick's output is the filter projected from there to ``t_k``
(state and covariance), without changing the filter. So latency costs prediction, not bias,
and a tick without new data ("no new data": dropout, off-rate tick, repeated stamp) outputs a
longer projection whose covariance grows.

Gating: the innovation's Mahalanobis distance squared ``y^T S^{-1} y`` above
``chi2.ppf(gate_probability, 6)`` rejects the pose (an outlier) and counts it. After
``max_consecutive_rejections`` rejections in a row the filter re-initialises on the pose
(the vehicle really is elsewhere, e.g. after a long dropout) and counts a reset.

filterpy's :class:`~filterpy.kalman.ExtendedKalmanFilter` holds the error-state covariance and
does the Joseph-form update; the nominal state, the predict (``P = F P F^T + Q``, as filterpy's
``predict`` computes it, shared with the output's projection), the injection of ``dx`` and
the error-state reset are done here. That is the reference; with
``compiled`` (the default) the same equations run as two C kernels
(:mod:`aiauv_observers.ekf_compiled`, tested against it to 1e-10), falling back to the
reference with one warning when no C compiler exists.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any, Dict, Optional, Tuple

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter
from scipy.stats import chi2

from aiauv_description.ros.params import build, require
from aiauv_description.rotations import quat_conj, quat_mul, quat_normalize, quat_to_rot, skew

from .ekf_compiled import ekf_kernels
from .estimator_io import EstimatorOutput, fresh_pose, load_params, no_estimate

_H = np.hstack([np.eye(6), np.zeros((6, 6))])
_I3 = np.eye(3)          # per-tick code uses these constants instead of np.eye(3) (same values)
_Z3 = np.zeros((3, 3))
_I3.flags.writeable = _Z3.flags.writeable = False


def quat_exp(phi: np.ndarray) -> np.ndarray:
    """Unit quaternion (x, y, z, w) of the rotation vector ``phi`` [rad]."""
    phi = np.asarray(phi, dtype=float).reshape(3)
    a = math.sqrt(phi.dot(phi))          # = np.linalg.norm(phi), bit for bit
    if a < 1e-9:
        return quat_normalize(np.array([0.5 * phi[0], 0.5 * phi[1], 0.5 * phi[2], 1.0]))
    s = math.sin(0.5 * a) / a
    return np.array([phi[0] * s, phi[1] * s, phi[2] * s, math.cos(0.5 * a)])


def quat_log(p: np.ndarray) -> np.ndarray:
    """Rotation vector [rad] of a unit quaternion, the shortest one (|angle| <= pi)."""
    p = np.asarray(p, dtype=float)
    if p[3] < 0.0:
        p = -p
    v = p[:3]
    vn = math.sqrt(v.dot(v))             # = np.linalg.norm(p[:3]), bit for bit
    if vn < 1e-12:
        return 2.0 * p[:3]
    return 2.0 * math.atan2(vn, p[3]) * p[:3] / vn


@dataclass
class EkfParams:
    """The core's keys of ``config/ekf.yaml`` (values, units and reasons are there)."""

    position_noise_std: float            # [m] mocap position noise (per axis)
    orientation_noise_std: float         # [rad] mocap attitude noise (per body axis)
    linear_accel_psd: float              # [m^2/s^3] random-walk body acceleration
    angular_accel_psd: float             # [rad^2/s^3] random-walk body angular acceleration
    initial_velocity_std: float          # [m/s] at the first pose
    initial_angular_velocity_std: float  # [rad/s] at the first pose
    gate_probability: float              # [-] chi-square gate, 6 dof
    max_consecutive_rejections: int      # [-] then re-initialise on the pose
    compiled: bool                       # the C kernels (falls back to the reference)

    def validate(self) -> None:
        """Ranges the file cannot state; ParameterError naming the key."""
        positive = (lambda v: 0.0 < v < math.inf, 'must be > 0 and finite')
        require(vars(self), {
            **{k: positive for k in ('position_noise_std', 'orientation_noise_std',
                                     'linear_accel_psd', 'angular_accel_psd',
                                     'initial_velocity_std', 'initial_angular_velocity_std')},
            'gate_probability': (lambda v: 0.0 < v < 1.0, 'must be in (0, 1)'),
            'max_consecutive_rejections': (lambda v: v >= 1, 'must be >= 1'),
        })


def load_ekf_params(overrides: Optional[Dict[str, Any]] = None) -> EkfParams:
    """EKF parameters from ``config/ekf.yaml`` + ``overrides`` (any key of the node's file;
    the node's own keys are checked and left to the node).

    Raises
    ------
    ParameterError
        Unknown key, wrong type or out of range; the message names the key.
    """
    from .cores import EkfEstimator  # the registry's entry names the file (and imports this)
    p = build(EkfParams, load_params(EkfEstimator, overrides))
    p.validate()
    return p


@dataclass
class EkfOutput(EstimatorOutput):
    """One tick's estimate (``estimate/odom``): the :class:`EstimatorOutput` of the state
    projected to the tick time (no estimate before the first pose), and the gating.

    Attributes
    ----------
    P_pose : (6, 6) ndarray
        Covariance of ``[position (world), rotation about the world axes]`` (nav_msgs order).
    P_twist : (6, 6) ndarray
        Covariance of ``[v_body, w_body]`` (``base_link``).
    accepted, rejected : bool
        A new pose was fused / was gated out this tick (both False: no new data).
    nis : float
        Innovation Mahalanobis distance squared of this tick's pose (NaN if none).
    reset : bool
        The filter re-initialised on this tick's pose (first pose, or after too many
        consecutive rejections).
    """

    accepted: bool = False
    rejected: bool = False
    nis: float = float('nan')
    reset: bool = False


class Ekf:
    """Multiplicative EKF on the kinematic model (see the module docstring).

    Parameters
    ----------
    params : EkfParams, optional
        Default: ``config/ekf.yaml`` (:func:`load_ekf_params`).

    Per tick call :meth:`step`; ``self.counters`` counts ``accepted``, ``rejected``
    (gated out), ``resets`` (re-initialisations after too many rejections in a row).
    """

    def __init__(self, params: Optional[EkfParams] = None):
        pr = self.params = params or load_ekf_params()
        pr.validate()
        self.R_meas = np.diag([pr.position_noise_std ** 2] * 3
                              + [pr.orientation_noise_std ** 2] * 3)
        self.gate = float(chi2.ppf(pr.gate_probability, 6))
        self.kf = ExtendedKalmanFilter(dim_x=12, dim_z=6)
        self.t_f: Optional[float] = None        # time of the filter state [s]
        self.last_stamp: Optional[float] = None
        # _initialise sets the nominal state p, q, v, w and consecutive_rejections
        self.counters = {'accepted': 0, 'rejected': 0, 'resets': 0}
        self.kernels = self._build_kernels() if pr.compiled else None

    def _build_kernels(self):
        try:
            k = ekf_kernels()
        except (RuntimeError, OSError, ImportError) as exc:
            warnings.warn(f'aiauv_observers.ekf: compiled kernels unavailable ({exc}); '
                          'using the numpy + filterpy reference', RuntimeWarning, stacklevel=3)
            return None
        k.set_parameters(np.diag(self.R_meas), self.params.linear_accel_psd,
                         self.params.angular_accel_psd)
        return k

    # --- model ---------------------------------------------------------------------------
    def _propagate(self, p, q, v, w, dt: float):
        """Nominal state after ``dt`` [s] (constant body velocities)."""
        q_mid = quat_mul(q, quat_exp(0.5 * dt * w))
        p_new = p + quat_to_rot(q_mid) @ v * dt
        q_new = quat_normalize(quat_mul(q, quat_exp(dt * w)))
        return p_new, q_new, v.copy(), w.copy()

    def transition(self, q: np.ndarray, v: np.ndarray, w: np.ndarray,
                   dt: float) -> Tuple[np.ndarray, np.ndarray]:
        """Error-state ``F`` and ``Q`` over ``dt`` at the nominal state (first order in F)."""
        R = quat_to_rot(q)
        F = np.block([[_I3, -R @ skew(v) * dt, R * dt, _Z3],
                      [_Z3, _I3 - skew(w) * dt, _Z3, _I3 * dt],
                      [_Z3, _Z3, _I3, _Z3], [_Z3, _Z3, _Z3, _I3]])
        qa, qw = self.params.linear_accel_psd, self.params.angular_accel_psd
        d3, d2 = dt ** 3 / 3.0, dt ** 2 / 2.0
        Q = np.block([[qa * d3 * _I3, _Z3, qa * d2 * R, _Z3],
                      [_Z3, qw * d3 * _I3, _Z3, qw * d2 * _I3],
                      [qa * d2 * R.T, _Z3, qa * dt * _I3, _Z3],
                      [_Z3, qw * d2 * _I3, _Z3, qw * dt * _I3]])
        return F, Q

    def _projected(self, dt: float):
        """``(p, q, v, w, P)`` of the filter predicted over ``dt`` [s] (itself if ``dt <= 0``)."""
        if dt <= 0.0:
            return self.p, self.q, self.v, self.w, self.kf.P
        F, Q = self.transition(self.q, self.v, self.w, dt)
        return (*self._propagate(self.p, self.q, self.v, self.w, dt), F @ self.kf.P @ F.T + Q)

    def _initialise(self, t: float, position: np.ndarray, quat: np.ndarray) -> None:
        pr = self.params
        self.p = np.array(position, dtype=float)
        self.q = quat_normalize(np.asarray(quat, dtype=float))
        self.v = np.zeros(3)
        self.w = np.zeros(3)
        self.kf.P = np.diag([pr.position_noise_std ** 2] * 3 + [pr.orientation_noise_std ** 2] * 3
                            + [pr.initial_velocity_std ** 2] * 3
                            + [pr.initial_angular_velocity_std ** 2] * 3)
        self.t_f = t
        self.consecutive_rejections = 0
        if self.kernels is not None:
            self.kernels.X[0:13] = np.concatenate([self.p, self.q, np.zeros(6)])
            self.kernels.P[:] = self.kf.P

    # --- per tick -------------------------------------------------------------------------
    def step(self, t_k: float, measurement: Optional[Tuple[float, np.ndarray, np.ndarray]]
             ) -> EkfOutput:
        """One control tick.

        Parameters
        ----------
        t_k : float
            Tick time [s].
        measurement : (stamp, position, quat_xyzw) or None
            The tick's mocap pose; ``None`` or a stamp not newer than the last one seen is
            "no new data". Non-finite values are treated as no data (the node rejects and
            counts them before).
        """
        accepted = rejected = reset = False
        nis = float('nan')
        pose = fresh_pose(measurement, self.last_stamp)
        if pose is not None:
            self.last_stamp = pose[0]
            if self.t_f is None:
                self._initialise(*pose)
                accepted = reset = True
            else:
                nis = self._fuse(*pose)
                accepted = nis <= self.gate
                rejected = not accepted
                self.consecutive_rejections = 0 if accepted else self.consecutive_rejections + 1
                self.counters['rejected'] += rejected
                if self.consecutive_rejections >= self.params.max_consecutive_rejections:
                    self._initialise(*pose)
                    self.counters['resets'] += 1
                    reset = True
            self.counters['accepted'] += accepted
        gating = dict(accepted=accepted, rejected=rejected, nis=nis, reset=reset)
        if self.t_f is None:
            return no_estimate(EkfOutput, P_pose=np.zeros((6, 6)), P_twist=np.zeros((6, 6)),
                               **gating)
        return self._output(t_k, gating)

    def _fuse(self, stamp: float, pos: np.ndarray, quat: np.ndarray) -> float:
        """Predict to the pose's stamp, gate, update if inside the gate; ``y^T S^-1 y``."""
        t = max(stamp, self.t_f)
        k = self.kernels
        if k is not None:
            nis = k.fuse(t - self.t_f, pos, quat)
            k.X[:] = k.X_upd if nis <= self.gate else k.X_pred
            self.t_f = t
            return nis
        self.p, self.q, self.v, self.w, self.kf.P = self._projected(t - self.t_f)
        self.t_f = t
        # the innovation [p_m - p, Log(p_q^* ⊗ p_m)] against the predicted state
        y = np.concatenate([pos - self.p, quat_log(quat_mul(quat_conj(self.q),
                                                            quat_normalize(quat)))])
        S = _H @ self.kf.P @ _H.T + self.R_meas
        nis = float(y @ np.linalg.solve(S, y))
        if nis <= self.gate:
            self._update(y)
        return nis

    def _update(self, y: np.ndarray) -> None:
        self.kf.x = np.zeros((12, 1))       # the error state about the nominal state: dx = 0
        self.kf.update(y.reshape(6, 1), HJacobian=lambda x: _H, Hx=lambda x: _H @ x,
                       R=self.R_meas)
        dx = self.kf.x.reshape(12)
        self.p = self.p + dx[0:3]
        self.q = quat_normalize(quat_mul(self.q, quat_exp(dx[3:6])))
        self.v = self.v + dx[6:9]
        self.w = self.w + dx[9:12]
        G = np.eye(12)                       # error-state reset: dtheta measured from the new q
        G[3:6, 3:6] -= 0.5 * skew(dx[3:6])
        self.kf.P = G @ self.kf.P @ G.T

    def _output(self, t_k: float, gating: Dict[str, Any]) -> EkfOutput:
        dt = max(0.0, t_k - self.t_f)
        k = self.kernels
        if k is not None:
            k.output(dt)
            x = k.state
            return EkfOutput(True, x[0:3].copy(), x[3:7].copy(), x[7:10].copy(),
                             x[10:13].copy(), k.P_pose.copy(), k.P_twist.copy(), **gating)
        p, q, v, w, P = self._projected(dt)
        P = 0.5 * (P + P.T)
        Tm = np.eye(6)
        Tm[3:6, 3:6] = quat_to_rot(q)        # body-frame attitude error -> world axes
        P_pose = Tm @ P[0:6, 0:6] @ Tm.T
        return EkfOutput(True, p.copy(), q.copy(), v.copy(), w.copy(), P_pose,
                         P[6:12, 6:12].copy(), **gating)

    def covariance_at(self, t_k: float) -> np.ndarray:
        """The full 12x12 error-state covariance projected to ``t_k`` (tests, NEES)."""
        k = self.kernels
        q, v, w, P = (self.q, self.v, self.w, self.kf.P) if k is None else \
            (k.X[3:7], k.X[7:10], k.X[10:13], k.P)
        F, Q = self.transition(q, v, w, max(0.0, t_k - self.t_f))
        return F @ P @ F.T + Q
