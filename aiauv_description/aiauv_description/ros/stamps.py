"""Real-time stamp rules of the node base (pure, no rclpy): what a stamp may be in real time.

In lockstep the n-th message of an input belongs to tick n, whatever its stamp (the stamps of a
tick are compared instead). In real time a node takes the newest valid value of each input, so
a message stamped in the past (a replay, a stale second computer) or far in the future (another
clock, a corrupted header) would move the node's clock or hold off the true stream.
:class:`StampGuard` refuses, per input:

* a stamp before the last one accepted on that input (equal is fine: the mocap repeats its
  last pose with its old stamp while it has no new frame, a held output keeps its stamp);
* a stamp more than :data:`STAMP_AHEAD_S` ahead of the input's time now, estimated as wall
  time minus the smallest (reception - stamp) offset accepted so far: in real time the
  simulated time never runs faster than the wall clock (an overrun of the plant only slows it),
  so a true stamp is never ahead of that estimate;
* for a sporadic (unpaired) input such as the setpoint: a stamp other than 0 (unstamped, e.g.
  given by hand) outside [t_k - :data:`UNPAIRED_MAX_AGE_S`, t_k + :data:`STAMP_AHEAD_S`] of
  the node's tick, or before the last one accepted.
"""
from __future__ import annotations

from typing import Dict, Optional, Tuple

#: How far [s] an input's stamp may lie ahead of its estimated time now: scheduling jitter (a
#: tick is 0.01 s) and a hand-fed test's or tool's stamps a little ahead; far-future stamps are
#: what it stops. A foreign stamp within it is taken, and then holds off the true stream (as
#: "going back") for at most this long.
STAMP_AHEAD_S = 2.0
#: The oldest stamp [s] before the node's tick a sporadic input may carry (a late command is
#: still taken; a replay of an old one is not).
UNPAIRED_MAX_AGE_S = 1.0


class StampGuard:
    """Per-input real-time stamp checks (module docstring); times in integer ns."""

    def __init__(self) -> None:
        self._last: Dict[str, Tuple[int, int]] = {}   # key -> (last stamp, min rx - stamp)

    def check(self, key: str, stamp_ns: int, rx_ns: int) -> Optional[str]:
        """Accept (None, and remember) or refuse (the reason) a stamp of a paired input
        received at monotonic time ``rx_ns``."""
        last = self._last.get(key)
        if last is None:
            self._last[key] = (stamp_ns, rx_ns - stamp_ns)
            return None
        if stamp_ns < last[0]:
            return f'before the last accepted {last[0] * 1e-9:.3f} s'
        now = rx_ns - last[1]                     # the input's time now, at the latest
        if stamp_ns > now + STAMP_AHEAD_S * 1e9:
            return f'ahead of its time now, {now * 1e-9:.3f} s'
        self._last[key] = (stamp_ns, min(last[1], rx_ns - stamp_ns))
        return None

    def check_unpaired(self, key: str, stamp_ns: int, t_k: float) -> Optional[str]:
        """Accept (None) or refuse (the reason) a sporadic input's stamp at the tick ``t_k``
        [s]."""
        if stamp_ns == 0:
            return None
        t = stamp_ns * 1e-9
        if t < t_k - UNPAIRED_MAX_AGE_S or t > t_k + STAMP_AHEAD_S \
                or stamp_ns < self._last.get(key, (0, 0))[0]:
            return f'out of [{t_k - UNPAIRED_MAX_AGE_S:.3f}, {t_k + STAMP_AHEAD_S:.3f}] s ' \
                   'or before the last accepted'
        self._last[key] = (stamp_ns, 0)
        return None
