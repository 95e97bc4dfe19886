"""Law B (GSTA + HOSMO, Sec. III-B) in the one-process closed loop: its thrust is smooth.

The paper's Figs. 4/5 (b, d, f) show law B's thrust well under the 50 N limit after the
transient and without chatter. The property that failed before the cure: with the paper's
HOSMO gains at L = 0.1 the observer and the controller, which cancels the observer's
``x3_hat + z2`` (Eq. 34), formed a ~3 Hz limit cycle through the compliant joint servos the
``rigid`` model leaves out, and the commanded thrusts swung between the +-50 N limits for the
whole run (thrust RMS 36 N, 3-10 full-band sign changes per thruster per second) while the base
still tracked to a millimetre. The shipped law-B scenarios use
Levant's homogeneous gains with L = 0.01 (gains/*.yaml say why).

Bounds (ideal thrusters, exact mocap, C-shape and I-shape, reference constant over 20-60 s):

* thrust RMS after the 20 s transient < 10 N: twice law A's peak (<= 5 N, the same scenario),
  well under the chattering 36 N; measured ~1 N.
* sign changes through a +-5 N band (10 % of the limit) < 0.5 per thruster per second: the
  reference is constant over the window, so a smooth thrust crosses the band a few times at
  most; the limit cycle swung through it 3-10 times per second. What stays inside the band:
  the GSTA's own two-tick dither of explicit Euler at h = 0.01 s (|sigma_hat| ~ 3e-5,
  u_gsta +-0.0065 m/s^2, times M(q): about +-1.5 N) and a slow (~0.7 Hz) +-3.5 N ripple of
  the yaw thruster that the reduced HOSMO gains leave.
* tracking still at millimetres / tenths of a degree (RMS < 5 mm, < 0.5 deg) on the actuated
  DOF: the cure must not buy smoothness with tracking.
"""
import numpy as np
import pytest

from aiauv_control.scenario import load_scenario, scenario_for
from aiauv_control.tools.closed_loop import ClosedLoop, summarize
from aiauv_control.tools.metrics import band_crossings

pytestmark = pytest.mark.slow

TRANSIENT_S = 20.0
RMS_MAX_N = 10.0
CROSSINGS_MAX_PER_S = 0.5
BAND_N = 5.0


def test_band_crossings_counts_full_swings_only():
    t = np.arange(0.0, 1.0, 0.01)
    square = np.where(np.sin(2 * np.pi * 5 * t) >= 0, 50.0, -50.0)      # 5 Hz: 9 swings
    dither = 4.0 * (-1.0) ** np.arange(t.size)                           # inside the band
    f = np.stack([square, dither, 0.5 + dither], axis=1)
    assert band_crossings(f, BAND_N).tolist() == [9, 0, 0]


@pytest.mark.parametrize('shape,dof', [('c_shape', (0, 1, 2, 3, 4, 5)),
                                       ('i_shape', (0, 1, 2, 4, 5))])   # I-shape: roll unactuated
def test_law_b_thrust_smooth_after_transient(shape, dof):
    sc = load_scenario(scenario_for(shape, 'gsta_hosmo'), {'duration': 60.0})
    res = ClosedLoop(sc).run()
    keep = res.t >= TRANSIENT_S
    f = res.command[keep]
    rms = float(np.sqrt(np.mean(f ** 2)))
    per_s = band_crossings(f, BAND_N) / (res.t[keep][-1] - res.t[keep][0])
    assert rms < RMS_MAX_N, f'{shape}: thrust RMS {rms:.1f} N'
    assert per_s.max() < CROSSINGS_MAX_PER_S, f'{shape}: band crossings per s {per_s}'
    s = summarize(res, TRANSIENT_S)
    err = [s['position_error_m'][k]['rms'] for k in 'xyz'] + \
        [np.radians(s['attitude_error_deg'][k]['rms']) for k in ('roll', 'pitch', 'yaw')]
    for i in dof:
        lim = 5e-3 if i < 3 else np.radians(0.5)
        assert err[i] < lim, f'{shape}: DOF {i} RMS error {err[i]:.2e}'
