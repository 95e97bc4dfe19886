"""The benchmark's contract: its last line (the figure is measured by scripts/bench_plant.sh)."""
import re

import numpy as np

from aiauv_sim import bench


def test_bench_last_line_and_motion(capsys):
    assert bench.main(['--duration', '2']) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert re.fullmatch(r'plant: 2 s simulated in \d+\.\d s, real-time factor \d+x', lines[-1])
    _, st, _ = bench.run(2.0, verbose=False)
    assert np.linalg.norm(st.v_body) > 0.01 and st.t == 2.0     # the inputs move the vehicle
