"""StampSync: keep-last inputs paired by header stamp. A stamp completes once every input has
delivered it; older stamps that can no longer complete, and the oldest beyond the depth, are
dropped and counted; unaccepted stamps are never kept."""
from aiauv_description.ros.stamp_sync import StampSync


def _sync(depth=3, accept=None):
    out = []
    return StampSync(['a', 'b'], lambda ns, got: out.append((ns, dict(got))), depth, accept), out


def test_pairs_by_stamp_whatever_the_arrival_order():
    s, out = _sync()
    s.push('a', 'a1', 1)
    s.push('a', 'a2', 2)
    s.push('b', 'b1', 1)
    s.push('b', 'b2', 2)
    assert out == [(1, {'a': 'a1', 'b': 'b1'}), (2, {'a': 'a2', 'b': 'b2'})]
    assert (s.ticks, s.skipped) == (2, 0)


def test_a_stamp_overtaken_by_a_complete_one_is_dropped():
    s, out = _sync()
    s.push('a', 'a1', 1)          # b's message of stamp 1 was overwritten (keep-last)
    s.push('a', 'a2', 2)
    s.push('b', 'b2', 2)
    assert [ns for ns, _ in out] == [2] and s.skipped == 1
    s.push('b', 'b1', 1)          # cannot happen in order; even so never paired with a1
    assert [ns for ns, _ in out] == [2]


def test_pending_stamps_are_bounded_and_unaccepted_ones_ignored():
    s, out = _sync(depth=2, accept=lambda ns: ns % 2 == 0)
    for ns in range(10):
        s.push('a', f'a{ns}', ns)
    assert s.skipped == 5 - 2 and not out          # stamps 0, 2, 4 dropped; 6, 8 kept
    s.push('b', 'b8', 8)
    s.push('b', 'b7', 7)                           # not accepted: ignored
    assert out == [(8, {'a': 'a8', 'b': 'b8'})] and s.skipped == 4   # 6 overtaken
