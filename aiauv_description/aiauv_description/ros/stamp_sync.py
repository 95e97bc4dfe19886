"""Pairing of keep-last inputs by header stamp (pure, no rclpy): the node base's "by stamp"
inputs (:meth:`aiauv_description.ros.node.TickNode.add_inputs`), for nodes off the critical
path that may skip ticks (the visualizer)."""
from __future__ import annotations

from typing import Any, Callable, Dict, Optional, Sequence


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
