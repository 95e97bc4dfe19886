"""Real-time stamp rules (ros.stamps.StampGuard), no ROS: a true stream slower than the wall
clock always passes; a stamp going back, far ahead, or an old sporadic one is refused."""
from aiauv_description.ros.stamps import STAMP_AHEAD_S, StampGuard

S = 1_000_000_000


def test_a_true_stream_with_latency_jitter_and_stalls_passes():
    g = StampGuard()
    rx = 5 * S
    for k in range(2000):           # 100 Hz simulated, received 0-7 ms late, a 1.5 s stall
        rx += 10_000_000 + (1_500_000_000 if k == 700 else 0)  # an overrun: sim falls behind
        stamp = k * 10_000_000
        assert g.check('odom', stamp, rx + (k * 7919) % 7_000_000) is None, k
        assert g.check('odom', stamp, rx + 8_000_000) is None   # a repeat of the same stamp


def test_past_and_far_future_stamps_are_refused_and_change_nothing():
    g = StampGuard()
    assert g.check('cmd', 10 * S, 100 * S) is None
    assert 'before' in g.check('cmd', 7 * S, 100 * S + 10_000_000)
    ahead = 10 * S + int((STAMP_AHEAD_S + 0.5) * S)
    assert 'ahead' in g.check('cmd', ahead, 100 * S + 20_000_000)
    assert 'ahead' in g.check('cmd', 10**5 * S, 100 * S + 30_000_000)
    assert g.check('cmd', 10 * S + 40_000_000, 100 * S + 40_000_000) is None  # stream goes on


def test_a_late_repeat_of_an_old_stamp_does_not_hold_off_the_stream():
    g = StampGuard()
    assert g.check('wrench', 12 * S, 50 * S) is None
    assert g.check('wrench', 12 * S, 53 * S) is None      # a held output, 3 s later
    assert g.check('wrench', 15 * S, 53 * S + 10_000_000) is None


def test_sporadic_input_stamp_near_the_tick_or_unstamped():
    g = StampGuard()
    assert g.check_unpaired('setpoint', 0, 30.0) is None
    assert g.check_unpaired('setpoint', int(29.5 * S), 30.0) is None
    assert g.check_unpaired('setpoint', 27 * S, 30.0) is not None      # a replay
    assert g.check_unpaired('setpoint', 40 * S, 30.0) is not None      # far ahead
    assert g.check_unpaired('setpoint', int(29.4 * S), 30.0) is not None  # before the last
