"""What the laws and the controller exchange each tick: plain numpy dataclasses.

The ``gsta_controller`` node fills the inputs from ``aiauv_description.messages.objects``'s parsers,
the one-process run from the cores; :class:`ControlOutput` is what a law returns (Sec. III).
Below both laws (``law_a``, ``law_b``) and the controller, so that none imports another for
its types. No rclpy here (pure core).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, Optional, Tuple

import numpy as np


@dataclass
class ControlOutput:
    """One tick of a law.

    Attributes
    ----------
    tau_base : (6,) ndarray
        Desired base wrench ``[F; M]`` in ``base_link`` [N, N m] (to allocation).
    flags : tuple of str
        Events of this tick: ``'antiwindup'`` (an integrator row was held), ``'euler_singular'``
        (law B near theta = +-90 deg), ``'attitude_flip'`` (law A near a 180 deg error),
        ``'held'``, ``'timeout'``, ``'no_data'``, ``'non_finite'``.
    diagnostics : dict of str -> ndarray
        The law's own named values of this tick (published on its ``diagnostics_topic``,
        checked finite by the guard).
    w : (nv,) ndarray or None
        Law B: ``w`` of Eq. (34) (corrected), ``J M^{-1} tau`` asked of the observer's model
        [m/s^2, rad/s^2]; with ``joint_model='base_rows'`` its joint rows ``w_q`` enter the
        HOSMO's input term of the next step (Eq. 35). None: any other law, or a zero wrench.
    """

    tau_base: np.ndarray
    flags: Tuple[str, ...] = ()
    diagnostics: Dict[str, np.ndarray] = field(default_factory=dict)
    w: Optional[np.ndarray] = None


class GstaOutput(ControlOutput):
    """A GSTA law's tick: the diagnostics ``sigma`` (Eq. 18 / Eq. 32), ``z`` (the integrator
    state used in this tick's ``u_gsta``) and ``u_gsta`` (Eq. 20; joint rows not applied)."""

    def __init__(self, tau_base: np.ndarray, sigma: np.ndarray, z: np.ndarray,
                 u_gsta: np.ndarray, flags: Tuple[str, ...] = (), w: Optional[np.ndarray] = None):
        super().__init__(tau_base, flags, {'sigma': sigma, 'z': z, 'u_gsta': u_gsta}, w)

    @property
    def sigma(self) -> np.ndarray:
        return self.diagnostics['sigma']

    @property
    def z(self) -> np.ndarray:
        return self.diagnostics['z']

    @property
    def u_gsta(self) -> np.ndarray:
        return self.diagnostics['u_gsta']


@dataclass
class Estimate:
    """Base state estimate (``estimate/odom``): ``odometry_to_arrays`` order."""

    t: float
    position: np.ndarray      # (3,) [m] world
    quat_xyzw: np.ndarray     # (4,)
    v_body: np.ndarray        # (3,) [m/s] base_link
    w_body: np.ndarray        # (3,) [rad/s] base_link


@dataclass
class BaseReference:
    """Desired base motion (``reference``): ``base_reference_to_arrays`` order."""

    t: float
    position: np.ndarray      # (3,) [m] world
    quat_xyzw: np.ndarray     # (4,)
    zeta_d: np.ndarray        # (6,) [v_d; w_d] in the desired body frame [m/s, rad/s]
    zeta_d_dot: np.ndarray    # (6,) its time derivative [m/s^2, rad/s^2]


@dataclass
class JointReference:
    """Joint reference (``joint_reference``)."""

    t: float
    q_d: np.ndarray           # (n-1,) [rad]
    q_d_dot: np.ndarray       # (n-1,) [rad/s]
    q_d_ddot: np.ndarray      # (n-1,) [rad/s^2]


@dataclass
class JointMeasurement:
    """Measured joints (``joint_states``); ``tau`` None when the vehicle does not report it."""

    t: float
    q: np.ndarray             # (n-1,) [rad]
    q_dot: Optional[np.ndarray]   # (n-1,) [rad/s]
    tau: Optional[np.ndarray] = None  # (n-1,) [N m]


@dataclass
class HosmoState:
    """Observer values of Eq. (28) used by the step k -> k+1 (``estimate/hosmo``)."""

    t: float
    x1_hat: np.ndarray        # (nv,) [eta1, eta2 (Euler), q]
    x2_hat: np.ndarray        # (nv,)
    x3_hat: np.ndarray        # (nv,)
    z1: np.ndarray            # (nv,)
    z2: np.ndarray            # (nv,)
