"""Law B (GSTA + HOSMO, Sec. III-B) in the one-process closed loop: its thrust is smooth, in
station keeping and through the first manoeuvre.

The paper's Figs. 4/5 (b, d, f) show law B's thrust well under the 50 N limit after the
transient and without chatter. The property that fails with Table II as printed: with the
paper's HOSMO gains at L = 0.1 the observer and the controller, which cancels the observer's
``x3_hat + z2`` (Eq. 34), chatter: at the tick rate with the position-controlled joints (the
plant's default), as a 1.5-3 Hz limit cycle between the +-50 N limits with the torque-PD servo,
while the base still tracks to a millimetre. The shipped law-B scenarios keep the printed gain
set with L = 3e-4 (the choice of ``scripts/study_law_b.sh --review``; gains/*.yaml say why);
the paper's configuration is shipped as ``table2_*_gsta_hosmo.yaml`` and fails the property
(last test).

Each shipped default law-B case (C-shape, C-shape with moving head, I-shape; ideal thrusters,
exact mocap) runs once for ``DURATION_S`` = 160 s, which covers 80 s of station keeping after
the 20 s transient, the first reference change at 100 s (x +1 m, y -0.5 m, yaw -30 deg; the
moving head's law B also z -0.3 m, and its head steps every 50 s from 50 s on) and 60 s after
it, in which the filtered reference (third order, 5 s time constants) completes the step and
settles. Every bound is taken over the whole window [20 s, 160 s]:

* thrust RMS < 10 N: twice law A's peak (<= 5 N, the same scenarios), well under the 34-43 N
  of Table II's limit cycle with the torque-PD servo (with the position servo Table II fails
  the swing bound instead, at 6 N RMS); measured 0.75-1.17 N (2026-12-24).
* full swings through a +-5 N band (10 % of the limit) < 0.5 per thruster per second, i.e.
  < 70 in the 140 s. A smooth thrust follows the reference filter's acceleration profile: a
  thruster's force rises, reverses once when the acceleration changes sign and returns, so a
  manoeuvre costs it a few crossings at most, and none if its force stays under 5 N (measured:
  peaks 4.0-5.3 N, 0 crossings on every thruster of the three shapes). Table II's chatter
  swings through the band 57-100 times per second on four thrusters (the torque-PD servo's
  limit cycle 3-15 times). What stays inside the band: the GSTA's own two-tick dither of
  explicit Euler at h = 0.01 s (about +-1.5 N).
* tracking still at millimetres / tenths of a degree (RMS < 5 mm, < 0.5 deg, manoeuvre
  included) on the actuated DOF (the I-shape's roll is not: T(q) has rank 5): the departure
  must not buy smoothness with tracking; measured <= 0.015 mm, <= 0.005 deg.
"""
from dataclasses import dataclass
from pathlib import Path
from typing import List, Tuple

import numpy as np
import pytest

from aiauv_control.scenario import load_scenario, shipped_dir
from aiauv_control.tools.report.metrics import band_crossings
from aiauv_control.tools.run.closed_loop import ClosedLoop, summarize

TRANSIENT_S = 20.0
#: >= 150 s: the first reference change (100 s) and 60 s after it.
DURATION_S = 160.0
REF_CHANGE_S = 100.0
RMS_MAX_N = 10.0
CROSSINGS_MAX_PER_S = 0.5
BAND_N = 5.0
POS_RMS_MAX_M = 5e-3
ATT_RMS_MAX_RAD = np.radians(0.5)
#: Shape -> the DOF held to the tracking bound (x, y, z, roll, pitch, yaw; I-shape: no roll).
TRACKED_DOF = {'c_shape': (0, 1, 2, 3, 4, 5), 'c_shape_moving_head': (0, 1, 2, 3, 4, 5),
               'i_shape': (0, 1, 2, 4, 5)}


@dataclass
class Measured:
    """The property's figures over ``[TRANSIENT_S, DURATION_S]`` of one run."""

    name: str
    window: Tuple[float, float]   # [s]
    rms_n: float                  # commanded thrust RMS over every thruster [N]
    swings_per_s: np.ndarray      # (m,) full +-BAND_N swings per thruster per second
    tracking: List[float]         # RMS error per DOF: x, y, z [m], roll, pitch, yaw [rad]
    reference_step_m: float       # |p_d(end) - p_d(just before the change)| [m]


def measure(path: Path) -> Measured:
    """Run ``path`` for ``DURATION_S`` in one process and measure the property."""
    sc = load_scenario(path, {'duration': DURATION_S})
    res = ClosedLoop(sc).run()
    keep = res.t >= TRANSIENT_S - 1e-9
    f = res.command[keep]
    t0, t1 = float(res.t[keep][0]), float(res.t[keep][-1])
    s = summarize(res, TRANSIENT_S)
    tracking = [s['position_error_m'][k]['rms'] for k in 'xyz'] + \
        [np.radians(s['attitude_error_deg'][k]['rms']) for k in ('roll', 'pitch', 'yaw')]
    before = int(np.searchsorted(res.t, REF_CHANGE_S - 1.0))
    step = float(np.linalg.norm(res.position_d[-1] - res.position_d[before]))
    return Measured(sc.name, (t0, t1), float(np.sqrt(np.mean(f ** 2))),
                    band_crossings(f, BAND_N) / (t1 - t0), tracking, step)


#: The paper's Table II law-B configuration (the last test).
TABLE2 = shipped_dir() / 'table2_c_shape_gsta_hosmo.yaml'


@pytest.fixture(scope='module')
def runs():
    """The four runs of this file (one per shape, Table II's), started at once in two worker
    processes (each run is one CPU-bound process; the machine has two cores). Spawned, not
    forked: this process may hold DDS threads of earlier node tests."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor
    pool = ProcessPoolExecutor(2, mp_context=multiprocessing.get_context('spawn'))
    futures = {shape: pool.submit(measure, shipped_dir() / f'{shape}_gsta_hosmo.yaml')
               for shape in sorted(TRACKED_DOF)}
    futures['table2'] = pool.submit(measure, TABLE2)
    yield futures
    pool.shutdown(wait=True, cancel_futures=True)


@pytest.fixture(scope='module', params=sorted(TRACKED_DOF))
def law_b(request, runs) -> Tuple[str, Measured]:
    """One run per shape of its shipped default law-B case, shared by the tests below."""
    return request.param, runs[request.param].result()


def test_band_crossings_counts_full_swings_only():
    t = np.arange(0.0, 1.0, 0.01)
    square = np.where(np.sin(2 * np.pi * 5 * t) >= 0, 50.0, -50.0)      # 5 Hz: 9 swings
    dither = 4.0 * (-1.0) ** np.arange(t.size)                           # inside the band
    f = np.stack([square, dither, 0.5 + dither], axis=1)
    assert band_crossings(f, BAND_N).tolist() == [9, 0, 0]


@pytest.mark.slow
def test_window_covers_the_100_s_reference_change(law_b):
    """The run reaches 150 s and its reference made the 100 s step (x +1 m, y -0.5 m)."""
    shape, m = law_b
    assert m.window[0] == pytest.approx(TRANSIENT_S) and m.window[1] >= 150.0
    assert m.reference_step_m > 1.0, f'{shape}: reference moved {m.reference_step_m:.2f} m'


@pytest.mark.slow
def test_law_b_thrust_rms(law_b):
    shape, m = law_b
    assert m.rms_n < RMS_MAX_N, f'{shape}: thrust RMS {m.rms_n:.1f} N'


@pytest.mark.slow
def test_law_b_thrust_does_not_swing_through_the_band(law_b):
    shape, m = law_b
    assert m.swings_per_s.max() < CROSSINGS_MAX_PER_S, (
        f'{shape}: +-{BAND_N:g} N swings per thruster and second {m.swings_per_s}')


@pytest.mark.slow
def test_law_b_tracks_through_the_manoeuvre(law_b):
    shape, m = law_b
    for i in TRACKED_DOF[shape]:
        lim = POS_RMS_MAX_M if i < 3 else ATT_RMS_MAX_RAD
        assert m.tracking[i] < lim, f'{shape}: DOF {i} RMS error {m.tracking[i]:.2e}'


@pytest.mark.slow
def test_table2_c_shape_does_not_meet_the_property(runs):
    """The documented finding: Table II's HOSMO (printed gains, L = 0.1) chatters here. With
    the position-controlled joints (the plant's default) the thrust stays off the 50 N limit
    (RMS about 6 N) but alternates tick by tick: four of the seven thrusters swing through
    +-5 N at up to every tick (57-100 per second against the bound's 0.5; the other three stay
    inside the band), while the base tracks to ~0.1 mm. (With the
    torque-PD servo it is a 1.5-3 Hz limit cycle at the limits instead: RMS 36 N, study_law_b.sh
    --review, block servo.)"""
    m = runs['table2'].result()
    assert not (m.rms_n < RMS_MAX_N and m.swings_per_s.max() < CROSSINGS_MAX_PER_S)
    assert (m.swings_per_s > 20 * CROSSINGS_MAX_PER_S).sum() >= 3, f'swings per s {m.swings_per_s}'
