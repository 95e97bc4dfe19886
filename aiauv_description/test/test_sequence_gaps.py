"""Sequence gaps per publisher stream (recording.sequence.SequenceGaps), no ROS."""
import numpy as np

from aiauv_description.recording.sequence import SequenceGaps

MS = 1_000_000


def _feed(tracker, samples):
    return sum(tracker.observe('/t', seq, ns) for seq, ns in samples)


def test_one_publisher_counts_exactly_the_lost_samples():
    seqs = [s for s in range(1, 1001) if s not in (100, 101, 102, 500)]
    assert _feed(SequenceGaps(), [(s, s * 10 * MS) for s in seqs]) == 4


def test_interleaved_publishers_and_a_late_one_far_ahead_are_no_gaps():
    # a pipeline publisher from seq 1 at 100 Hz, a foreign one already at 3.5 million at 50 Hz
    rng = np.random.default_rng(0)
    a = [(s, s * 10 * MS) for s in range(1, 2001)]
    b = [(3_500_000 + s, s * 20 * MS + 3 * MS) for s in range(1, 1001)]
    merged = sorted(a + b, key=lambda x: x[1] + int(rng.integers(0, 2 * MS)))
    g = SequenceGaps()
    assert _feed(g, merged) == 0
    assert g.streams_seen['/t'] == 2


def test_a_restarted_publisher_starts_a_stream_and_losses_stay_on_their_publisher():
    old = [(s, s * 10 * MS) for s in range(1, 501)]
    new = [(s, (600 + s) * 10 * MS) for s in range(1, 301) if s != 150]   # one lost
    assert _feed(SequenceGaps(), old + new) == 1
