"""Input pairing of the node base (pure, no rclpy): lockstep's by count (:class:`TickSync`)
and, for the "by stamp" inputs (:meth:`aiauv_description.ros.node.TickNode.add_inputs`) of
nodes off the critical path that may skip ticks (the visualizer), keep-last inputs by header
stamp (:class:`StampSync`)."""
from __future__ import annotations

from collections import deque
from typing import Any, Callable, Dict, Optional, Sequence


class TickSync:
    """Lockstep input matching: the n-th message on each input topic belongs to tick n.

    Parameters
    ----------
    inputs : iterable of str
        Input keys.
    callback : callable(dict[str, msg]) -> None
        Called once per tick with one message per input, in tick order.
    prefill : dict[str, msg], optional
        Inputs that belong to the previous tick (the HOSMO's wrench of tick k-1): their
        message for tick 0.
    """

    def __init__(self, inputs: Sequence[str], callback: Callable[[Dict[str, Any]], None],
                 prefill: Optional[Dict[str, Any]] = None):
        self._queues = {k: deque() for k in inputs}
        self._callback = callback
        for k, msg in (prefill or {}).items():
            self._queues[k].append(msg)
        self.ticks = 0

    def push(self, key: str, msg: Any) -> None:
        """Queue ``msg`` on input ``key``; run the callback for every complete tick."""
        self._queues[key].append(msg)
        while all(self._queues.values()):
            batch = {k: q.popleft() for k, q in self._queues.items()}
            self.ticks += 1
            self._callback(batch)

    def pending(self) -> bool:
        """Is any input queued for the next tick (per message: no dict built)?"""
        return any(self._queues.values())

    def backlog(self) -> Dict[str, int]:
        """Queued messages per input."""
        return {k: len(q) for k, q in self._queues.items()}


class StampSync:
    """Pairing by header stamp, for inputs that may skip (keep-last): the messages of one
    stamp, one per input, make a tick.

    A tick completes when every input has delivered its stamp; every older stamp still
    incomplete then can no longer complete (each topic arrives in order, so its missing
    messages were overwritten) and is dropped, as is the oldest one when more than ``depth``
    stamps wait. ``skipped`` counts the dropped stamps.

    Parameters
    ----------
    inputs : iterable of str
        Input keys.
    callback : callable(int, dict[str, msg]) -> None
        Called with the stamp [ns] and one message per input.
    depth : int
        Incomplete stamps kept at most.
    accept : callable(int) -> bool, optional
        Stamps [ns] to pair at all (others are ignored on arrival: e.g. every N-th tick).
    """

    def __init__(self, inputs: Sequence[str], callback: Callable[[int, Dict[str, Any]], None],
                 depth: int, accept: Optional[Callable[[int], bool]] = None):
        self._n = len(tuple(inputs))
        self._callback, self._depth, self._accept = callback, int(depth), accept
        self._pending: Dict[int, Dict[str, Any]] = {}
        self.ticks = self.skipped = 0

    def push(self, key: str, msg: Any, stamp_ns: int) -> None:
        """Add ``msg`` of input ``key`` stamped ``stamp_ns``; run the callback if complete."""
        if self._accept is not None and not self._accept(stamp_ns):
            return
        got = self._pending.setdefault(stamp_ns, {})
        got[key] = msg
        if len(got) == self._n:
            del self._pending[stamp_ns]
            for old in [s for s in self._pending if s < stamp_ns]:
                del self._pending[old]
                self.skipped += 1
            self.ticks += 1
            self._callback(stamp_ns, got)
        elif len(self._pending) > self._depth:
            del self._pending[min(self._pending)]
            self.skipped += 1
