"""The one-process closed loop: every shipped scenario builds and runs, runs are repeatable,
the seed matters where there is noise, and the loop keeps the paper's thrust limit."""
import numpy as np
import pytest

from aiauv_control.scenario import load_scenario, shipped_scenarios
from aiauv_control.tools.run.closed_loop import ClosedLoop, summarize


@pytest.mark.parametrize('path', shipped_scenarios(), ids=lambda p: p.stem)
def test_every_shipped_scenario_builds_and_runs(path):
    """All node parameters a scenario sets are valid for the cores (a typo fails here, not
    900 s into a sweep), and a short run stays finite and within +-50 N."""
    sc = load_scenario(path, {'duration': 0.3})
    res = ClosedLoop(sc).run()
    assert len(res.t) == 31
    for a in (res.position, res.quat, res.thrust, res.command, res.tau):
        assert np.all(np.isfinite(a[:-1]))
    assert np.abs(res.command[:-1]).max() <= 50.0 + 1e-9


def test_repeatable_and_seeded():
    path = [p for p in shipped_scenarios() if p.stem == 'lab_c_shape_gsta_ekf'][0]
    a = ClosedLoop(load_scenario(path, {'duration': 1.0, 'seed': 3})).run()
    b = ClosedLoop(load_scenario(path, {'duration': 1.0, 'seed': 3})).run()
    c = ClosedLoop(load_scenario(path, {'duration': 1.0, 'seed': 4})).run()
    assert np.array_equal(a.position, b.position) and np.array_equal(a.command, b.command)
    assert not np.array_equal(a.est_position[5:], c.est_position[5:])   # mocap noise differs


def test_summary_metrics_are_the_reports():
    sc = load_scenario([p for p in shipped_scenarios() if p.stem == 'c_shape_gsta'][0],
                       {'duration': 2.0})
    res = ClosedLoop(sc).run()
    s = summarize(res, transient_s=0.5)
    assert set(s['position_error_m']) == {'x', 'y', 'z'}
    assert s['thrust']['peak_N'] == pytest.approx(np.abs(res.thrust).max())
