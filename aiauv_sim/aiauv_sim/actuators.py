"""Actuators of the plant: the thrusters (delay, rate limit, lag, saturation) and the joint servos.

Thrusters (paper Sec. V-D: +-50 N; Sec. VI: "delays in the thrusters" caused oscillations in
the tank) are advanced once per integration step ``dt`` and held constant within it (zero-order
hold): the thruster states do not depend on the vehicle state, so the whole sequence of a
control period is computed here, in numpy, and handed to either integrator (reference or
compiled) as an input. Chain, per thruster:

    command -> transport delay (whole steps) -> rate limit -> first-order lag -> saturation

* delay: ``n_d = round(delay / dt)`` steps, a FIFO that starts filled with zeros;
* rate limit: ``r_{k+1} = r_k + clip(u_{k-n_d} - r_k, -rho dt, rho dt)``;
* lag (exact discretisation of ``T f' = r - f``):
  ``f_{k+1} = f_k + (1 - exp(-dt/T)) (r_{k+1} - f_k)``;
* saturation of the lag state itself, ``|f| <= f_max`` (a saturated motor has no wind-up).

The thrust ``f_{k+1}`` computed at the start of step k is the one that acts during that step,
so with no delay and no lag a command acts from the first step on.

Joint servos (Eelume's internal joint controllers, Sec. V-A, VI-A): a PD position loop
``tau = clip(K_p (q_d - q) + K_d (qdot_d - qdot), -tau_max, tau_max)``, evaluated inside the
right-hand side (it is stiff), with the reference held over the control period.
"""
from __future__ import annotations

import math
from typing import Optional

import numpy as np


class ThrusterBank:
    """Thruster dynamics of ``m`` thrusters at the integration step ``dt``.

    Parameters
    ----------
    m : int
        Number of thrusters.
    dt : float
        Integration step [s].
    time_constant : float
        First-order lag ``T`` [s] (0 = none).
    rate_limit : float
        Maximum rate of change ``rho`` [N/s] (``inf`` = none).
    delay : float
        Transport delay [s], rounded to whole steps.
    max_thrust : float
        Saturation ``f_max`` [N].
    """

    def __init__(self, m: int, dt: float, time_constant: float, rate_limit: float,
                 delay: float, max_thrust: float):
        if dt <= 0 or time_constant < 0 or rate_limit <= 0 or delay < 0 or max_thrust <= 0:
            raise ValueError('ThrusterBank: dt, rate_limit, max_thrust must be > 0; '
                             'time_constant and delay >= 0')
        self.m = int(m)
        self.dt = float(dt)
        self.alpha = 1.0 if time_constant == 0 else -math.expm1(-dt / time_constant)
        self.max_step = rate_limit * dt          # [N] per step (inf = off)
        self.n_delay = int(round(delay / dt))
        self.max_thrust = float(max_thrust)
        self.reset()

    def reset(self) -> None:
        """Zero thrust, zero rate-limiter state, delay line full of zero commands."""
        self.fifo = np.zeros((self.n_delay, self.m))   # oldest first
        self.r = np.zeros(self.m)                       # rate limiter output [N]
        self.f = np.zeros(self.m)                       # produced thrust [N]

    def delayed(self, f_cmd: np.ndarray, n_steps: int) -> np.ndarray:
        """Push ``f_cmd`` (held ``n_steps`` steps) into the delay line; return what leaves it.

        Returns
        -------
        (n_steps, m) ndarray
            The delayed command of each step [N] (row k = step k), the input of the rate limiter.
        """
        nd = self.n_delay
        if nd == 0:
            return np.broadcast_to(f_cmd, (n_steps, self.m))
        u = np.empty((nd + n_steps, self.m))
        u[:nd] = self.fifo
        u[nd:] = f_cmd
        self.fifo = u[n_steps:].copy()
        return u[:n_steps]

    def respond(self, delayed: np.ndarray) -> np.ndarray:
        """Rate limit, lag and saturation over the delayed commands of ``len(delayed)`` steps.

        Returns
        -------
        (n_steps, m) ndarray
            Thrust [N] acting during each step.
        """
        n_steps = delayed.shape[0]
        out = np.empty((n_steps, self.m))
        r, f = self.r, self.f
        fm, a, du = self.max_thrust, self.alpha, self.max_step
        for k in range(n_steps):
            r = r + np.minimum(np.maximum(delayed[k] - r, -du), du)
            f = np.minimum(np.maximum(f + a * (r - f), -fm), fm)
            out[k] = f
        self.r, self.f = r, f
        return out

    def sequence(self, f_cmd: np.ndarray, n_steps: int) -> np.ndarray:
        """Advance ``n_steps`` steps with ``f_cmd`` held; return the thrust of each step.

        Parameters
        ----------
        f_cmd : (m,) ndarray
            Commanded thrust [N] (finite; validated by the caller).
        n_steps : int

        Returns
        -------
        (n_steps, m) ndarray
            Thrust [N] acting during each step (row k is step k).
        """
        return self.respond(self.delayed(f_cmd, n_steps))


def joint_servo_torque(q: np.ndarray, q_dot: np.ndarray, q_d: np.ndarray,
                       q_d_dot: Optional[np.ndarray], kp: float, kd: float,
                       limit: float) -> np.ndarray:
    """Eelume's internal joint position servo (Sec. V-A): clipped PD on ``q_d - q`` [N m].

    Parameters
    ----------
    q, q_dot : (n-1,) ndarray
        Joint angles [rad] and rates [rad/s].
    q_d, q_d_dot : (n-1,) ndarray
        Joint reference [rad], [rad/s] (``q_d_dot`` None = 0).
    kp : float
        Stiffness [N m/rad].
    kd : float
        Damping [N m s/rad].
    limit : float
        Torque limit [N m].
    """
    qdd = 0.0 if q_d_dot is None else q_d_dot
    return np.clip(kp * (q_d - q) + kd * (qdd - q_dot), -limit, limit)
