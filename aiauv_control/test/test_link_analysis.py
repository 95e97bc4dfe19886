"""The two-computer figures' core (aiauv_control.tools.run.link_analysis), on made-up arrays
whose answers are known: latency, one way, the gap of a cut, zero thrust, recovery, losses."""
from __future__ import annotations

import numpy as np
import pytest

from aiauv_control.tools.run import link_analysis as LA


def _plant(n: int = 1000, wall0: float = 1000.0):
    """States at 100 Hz: stamp k/100 s, arrival wall0 + stamp (+0.2 ms beside the plant)."""
    stamp = np.arange(n) * 0.01
    return stamp, wall0 + stamp + 2e-4


def test_latency_splits_pose_and_vehicle_legs():
    ss, sa = _plant()
    ps = ss[100:900]                      # poses measured at these times ...
    pa = sa[100:900] + 0.0105             # ... arrive 10.5 ms later (camera + link)
    ca = pa + 0.0015                      # a command 1.5 ms after each pose
    lat = LA.latency(ps, pa, ca, ss, sa)
    assert lat['total'].p50 == pytest.approx(0.012, abs=1e-6)
    assert lat['pose'].p99 == pytest.approx(0.0105, abs=1e-6)
    assert lat['vehicle'].p50 == pytest.approx(0.0015, abs=1e-6)
    assert lat['total'].n == 800
    # a window leaves out what arrived outside it; a pose with no later command is dropped
    assert LA.latency(ps, pa, ca, ss, sa, (pa[0], pa[100]))['total'].n == 100
    assert LA.latency(ps, pa, ca[:-1], ss, sa)['total'].n == 799


def test_latency_outside_the_plant_span_is_not_guessed():
    ss, sa = _plant(100)
    lat = LA.latency(np.array([5.0]), np.array([2000.0]), np.array([2001.0]), ss, sa)
    assert lat['total'].n == 0 and np.isnan(lat['total'].p50)


def test_one_way_matches_by_stamp():
    s = np.arange(10) * 0.01
    here = 100.0 + s
    there = here + 3e-4
    ow = LA.one_way(s, here, s[::-1], there[::-1])    # order does not matter, stamps do
    assert ow.p50 == pytest.approx(3e-4) and ow.n == 10
    assert LA.one_way(s, here, s + 5.0, there).n == 0   # no stamp in common


def test_longest_gap_finds_the_cut():
    t = np.concatenate([np.arange(0, 8, 0.01), np.arange(13.1, 20, 0.01)])
    g0, g1 = LA.longest_gap(t, 5.0, 18.0)
    assert g0 == pytest.approx(7.99) and g1 == pytest.approx(13.1)
    assert LA.longest_gap(np.array([]), 1.0, 3.0) == (1.0, 3.0)


def test_first_zero_thrust_after_the_cut():
    a = np.arange(0, 10, 0.01)
    f = np.ones((a.size, 7))
    f[(a >= 2.1) & (a < 2.5)] = 0.0       # zero before the cut: not this cut's
    f[a >= 5.3] = 0.0
    assert LA.first_zero_thrust(a, f, 5.0) == pytest.approx(5.3)
    assert LA.first_zero_thrust(a, np.ones((a.size, 7)), 5.0) is None
    assert LA.first_zero_thrust(np.zeros(0), np.zeros((0, 0)), 5.0) is None


def test_recovery_time_is_when_it_stays_within():
    t = np.arange(0, 20, 0.1)
    pe = np.where((t > 8) & (t < 14), 0.2, 0.01)
    pe[t > 14.5] = 0.01
    pe[(t > 15.0) & (t < 15.5)] = 0.06    # one more excursion: recovered only after it
    ae = np.zeros_like(t)
    assert LA.recovery_time(t, pe, ae, 13.0, 0.05, 3.0) == pytest.approx(15.5)
    ae[-1] = 4.0                          # out of tolerance at the end: not recovered
    assert LA.recovery_time(t, pe, ae, 13.0, 0.05, 3.0) is None


def test_lost_messages():
    assert LA.lost_messages({'a': 10, 'b': 5}, {'a': 10, 'b': 3}) == {'a': 0, 'b': 2}
    assert LA.lost_messages({'a': 4}, {'a': 6}) == {'a': 0}
