"""The figures of a pipeline split across two computers (:mod:`.two_hosts`), from arrays.

Pure numpy, no rclpy, no recording: the caller extracts the times (wall clock, seconds, one
clock for all: both computers of ``two_hosts.sh`` are one machine) and this module measures

* :func:`latency`: pose → command, from the wall time of each pose's stamp (the plant's
  clock mapped onto the wall clock by :func:`wall_of`) to the arrival of the next thrust
  command on the vehicle;
* :func:`one_way`: one way over the link, a message's arrival on both computers;
* :func:`longest_gap`: the longest interval without a message (the lab side's gap while the
  link is down);
* :func:`first_zero_thrust`: when the thrust went to zero after the cut;
* :func:`recovery_time`: when the tracking error came back within tolerance to stay;
* :func:`lost_messages`: what a recorder missed of what its peers published.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Mapping, Optional, Tuple

import numpy as np


@dataclass(frozen=True)
class Percentiles:
    """p50 and p99 [s] of ``n`` samples (NaN when there are none)."""

    p50: float
    p99: float
    n: int

    def as_dict(self) -> Dict[str, float]:
        """Milliseconds, for the figures' JSON."""
        return {'p50_ms': round(self.p50 * 1e3, 3), 'p99_ms': round(self.p99 * 1e3, 3),
                'n': self.n}


def percentiles(samples: np.ndarray) -> Percentiles:
    """p50 and p99 of the finite samples."""
    x = np.asarray(samples, dtype=float)
    x = x[np.isfinite(x)]
    if not x.size:
        return Percentiles(float('nan'), float('nan'), 0)
    return Percentiles(float(np.percentile(x, 50)), float(np.percentile(x, 99)), int(x.size))


def wall_of(stamp: np.ndarray, state_stamp: np.ndarray, state_arrival: np.ndarray
            ) -> np.ndarray:
    """The wall time [s] at which the plant was at each simulated ``stamp`` [s]: interpolated
    between its states' stamps and their arrivals beside it; NaN outside their span."""
    order = np.argsort(state_stamp)
    ss = np.asarray(state_stamp, float)[order]
    sa = np.asarray(state_arrival, float)[order]
    s = np.asarray(stamp, float)
    if not ss.size:
        return np.full(s.shape, np.nan)
    w = np.interp(s, ss, sa)
    w[(s < ss[0]) | (s > ss[-1])] = np.nan
    return w


def latency(pose_stamp: np.ndarray, pose_arrival: np.ndarray, cmd_arrival: np.ndarray,
            state_stamp: np.ndarray, state_arrival: np.ndarray,
            window: Optional[Tuple[float, float]] = None) -> Dict[str, Percentiles]:
    """Pose → command latency, on the vehicle.

    Parameters
    ----------
    pose_stamp, pose_arrival
        Each mocap pose's stamp (its measurement time, simulated [s]) and its arrival on the
        vehicle (wall [s]).
    cmd_arrival
        Each thrust command's arrival on the vehicle (wall [s]).
    state_stamp, state_arrival
        The plant's states: stamp [s] and arrival beside the plant (wall [s]): the wall time
        at which the vehicle was at each simulated time (:func:`wall_of`).
    window
        Only poses that arrived in ``[start, end)`` (wall [s]), e.g. before a link cut.

    Returns
    -------
    dict
        ``total``: from the wall time of the pose's stamp to the arrival of the first thrust
        command after the pose (the command computed from it: the estimator and the controller
        run on each pose); ``pose``: to the pose's arrival (the camera's own latency, the
        lab's mocap and the link there and back); ``vehicle``: the pose's arrival to that
        command (estimator, controller, allocation, supervisor).
    """
    ps, pa = np.asarray(pose_stamp, float), np.asarray(pose_arrival, float)
    ca = np.sort(np.asarray(cmd_arrival, float))
    keep = np.ones(ps.shape, bool)
    if window is not None:
        keep &= (pa >= window[0]) & (pa < window[1])
    i = np.searchsorted(ca, pa, side='right')
    keep &= i < ca.size
    ps, pa, i = ps[keep], pa[keep], i[keep]
    w, c = wall_of(ps, state_stamp, state_arrival), ca[i]
    return {'total': percentiles(c - w), 'pose': percentiles(pa - w),
            'vehicle': percentiles(c - pa)}


def one_way(sent_stamp: np.ndarray, sent_arrival: np.ndarray, recv_stamp: np.ndarray,
            recv_arrival: np.ndarray, window: Optional[Tuple[float, float]] = None
            ) -> Percentiles:
    """One way over the link: the same messages (a topic's, matched by stamp) as they arrived
    at a recorder beside their publisher and at one on the other computer (wall [s]);
    ``window``: only those received in ``[start, end)``."""
    here = dict(zip(np.asarray(sent_stamp, float).tolist(), np.asarray(sent_arrival, float)))
    lo, hi = window if window is not None else (-np.inf, np.inf)
    d = [a - here[s] for s, a in zip(np.asarray(recv_stamp, float).tolist(), recv_arrival)
         if s in here and lo <= a < hi]
    return percentiles(np.array(d))


def longest_gap(times: np.ndarray, start: float, end: float) -> Tuple[float, float]:
    """The longest interval of ``[start, end]`` without any of ``times`` (its bounds, [s])."""
    t = np.sort(np.asarray(times, float))
    t = np.concatenate([[start], t[(t > start) & (t < end)], [end]])
    i = int(np.argmax(np.diff(t)))
    return float(t[i]), float(t[i + 1])


def first_zero_thrust(arrival: np.ndarray, thrust: np.ndarray, after: float,
                      tol: float = 1e-9) -> Optional[float]:
    """The arrival [s] of the first command at or after ``after`` whose every thruster is zero
    (within ``tol`` [N]); None when there is none."""
    a = np.asarray(arrival, float)
    if not a.size:
        return None
    f = np.asarray(thrust, float).reshape(a.size, -1)
    hit = np.flatnonzero((a >= after) & np.all(np.abs(f) <= tol, axis=1))
    return float(a[hit[np.argmin(a[hit])]]) if hit.size else None


def recovery_time(t: np.ndarray, position_error: np.ndarray, attitude_error: np.ndarray,
                  after: float, position_tol: float, attitude_tol: float) -> Optional[float]:
    """The first time at or after ``after`` from which on both errors stay within their
    tolerances to the last sample; None when they do not by then.

    Parameters
    ----------
    t
        Sample times [s], increasing.
    position_error, attitude_error
        Error norms per sample (any units, those of the tolerances).
    """
    t = np.asarray(t, float)
    ok = (np.asarray(position_error) <= position_tol) & (np.asarray(attitude_error)
                                                         <= attitude_tol)
    ok &= t >= after
    if not ok.size or not ok[-1]:
        return None
    bad = np.flatnonzero(~ok)
    first = int(bad[-1]) + 1 if bad.size else 0
    return float(max(t[first], after))


def lost_messages(published: Mapping[str, int], recorded: Mapping[str, int]
                  ) -> Dict[str, int]:
    """Per topic, how many of the messages its publisher counted the recorder lacks (0 when
    it has them all; topics without a publisher count are left out)."""
    return {k: max(0, int(n) - int(recorded.get(k, 0))) for k, n in published.items()}
