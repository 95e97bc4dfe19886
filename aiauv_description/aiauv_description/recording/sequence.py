"""Publication-sequence gaps per publisher, without publisher ids (pure, no rclpy).

DDS numbers every writer's samples 1, 2, 3, ...; a gap in one writer's numbers is a lost
sample. rclpy 7.1's ``MessageInfo`` carries the publication sequence number and the source
timestamp but not the publisher's GID, so a topic with two publishers (a restarted node whose
old endpoint is still in the graph, another process on the domain) interleaves two unrelated
sequences, and counting gaps per topic turned each switch into a "gap" of the other writer's
whole history (3.5 million in one flood). :class:`SequenceGaps` keeps one stream per
publisher instead, telling the streams apart by their numbers and times: a sample continues
the stream whose last number is its nearest predecessor, if the jump is plausible for that
stream's rate over the source time elapsed (``slack`` times the samples that rate gives,
plus ``min_gap``); otherwise it starts a stream of its own. A lost sample is then counted on
its own publisher, and a new publisher never counts as a gap.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, List, Optional


@dataclass
class _Stream:
    first_seq: int
    first_ns: int
    last_seq: int
    last_ns: int

    def rate(self) -> Optional[float]:
        """Samples per ns so far (None until two samples over a positive time span)."""
        span = self.last_ns - self.first_ns
        return (self.last_seq - self.first_seq) / span if span > 0 else None


class SequenceGaps:
    """Lost samples per topic, counted per publisher stream (module docstring).

    Parameters
    ----------
    max_streams : int
        Streams kept per topic (the least recently continued one is forgotten beyond it).
    slack : float
        A gap is plausible up to ``slack`` x (the stream's rate x the time since its last
        sample) + ``min_gap`` samples.
    min_gap : int
        Samples a stream may skip however little time passed (bursts, clock jitter).
    """

    def __init__(self, max_streams: int = 16, slack: float = 3.0, min_gap: int = 50):
        self.max_streams, self.slack, self.min_gap = max_streams, slack, min_gap
        self._streams: Dict[str, List[_Stream]] = {}
        self.streams_seen: Dict[str, int] = {}

    def observe(self, topic: str, seq: int, source_ns: int) -> int:
        """Record sample ``seq`` (its source timestamp ``source_ns``) of ``topic``; returns the
        samples it shows lost on its publisher (0 for an in-order sample or a new publisher)."""
        streams = self._streams.setdefault(topic, [])
        best = None
        for s in reversed(streams):       # ties: the most recently continued stream
            if s.last_seq < seq and (best is None or s.last_seq > best.last_seq):
                best = s
        if best is not None:
            gap = seq - best.last_seq - 1
            rate = best.rate()
            dt = max(0, source_ns - best.last_ns)
            plausible = gap <= self.min_gap + (self.slack * rate * dt if rate else 0.0)
            if plausible:
                best.last_seq, best.last_ns = seq, source_ns
                streams.remove(best)
                streams.append(best)           # most recently continued last
                return gap
        streams.append(_Stream(seq, source_ns, seq, source_ns))
        self.streams_seen[topic] = self.streams_seen.get(topic, 0) + 1
        if len(streams) > self.max_streams:
            streams.pop(0)
        return 0
