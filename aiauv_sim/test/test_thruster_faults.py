"""Thruster faults in the running plant: each kind does to the produced thrust what its name
says, from the first tick at or after its time, and the plant's health says so."""
import math

import numpy as np
import pytest

from aiauv_description.vehicle import load_vehicle
from aiauv_sim.actuators import parse_faults
from aiauv_sim.plant import Plant, load_plant_params

SPEC = load_vehicle()
TICK = 0.01


def _pair(faults, **over):
    """A faulty and a healthy plant, same parameters (rate limit off: a linear chain with its
    lag and delay, so a loss must scale the thrust exactly)."""
    over = {'thruster_rate_limit': math.inf, **over}
    out = []
    for f in (faults, []):
        pl = Plant(SPEC, load_plant_params(overrides=dict(over, thruster_faults=f)))
        pl.reset([0.0, 0.0, -3.0], [0.0, 0.0, 0.0, 1.0], np.zeros(pl.nj))
        out.append(pl)
    return out


def _run(plants, n_ticks, command):
    """Thrust and effectiveness of each plant at ticks 0..n_ticks (same commands)."""
    hist = [([p.state().thrust], [p.state().effectiveness]) for p in plants]
    for k in range(n_ticks):
        for p, (th, ef) in zip(plants, hist):
            p.advance(command(k), np.zeros(p.nj), None, TICK)
            th.append(p.state().thrust)
            ef.append(p.state().effectiveness)
    return [(np.array(th), np.array(ef)) for th, ef in hist]


def test_each_fault_kind_from_its_tick_on():
    # fault times between ticks act from the next tick: 0.203 s -> tick 21 (0.21 s)
    faults = ['thruster_2 0.203 stuck_zero', 'thruster_3 0.2 loss 0.4',
              'thruster_5 0.2 reversed', 'thruster_6 0.2 stuck_at -7.5']
    faulty, healthy = _pair(faults)
    rng = np.random.default_rng(3)
    cmds = rng.uniform(-30.0, 30.0, (60, SPEC.n_thrusters))     # a new command every tick
    (th, ef), (th0, _) = _run((faulty, healthy), 60, lambda k: cmds[k])
    on, on2 = 20, 21                 # tick index of 0.2 s and of the first tick >= 0.203 s
    assert np.sqrt(np.mean(th0[on:] ** 2, axis=0)).min() > 1.0   # the healthy ones do work
    np.testing.assert_array_equal(th[:on], th0[:on])         # nothing before the faults
    np.testing.assert_array_equal(th[:on2, 1], th0[:on2, 1])
    assert np.all(th[on2:, 1] == 0.0)                         # stuck at zero
    np.testing.assert_allclose(th[on:, 2], 0.6 * th0[on:, 2], rtol=0, atol=1e-12)  # 40 % lost
    np.testing.assert_allclose(th[on:, 4], -th0[on:, 4], rtol=0, atol=1e-12)       # reversed
    assert np.all(th[on:, 5] == -7.5)                                              # held
    for i in (0, 3, 6):                                       # the others are untouched
        np.testing.assert_array_equal(th[:, i], th0[:, i])
    # the health the plant reports in its state, tick by tick
    assert np.all(ef[:on] == 1.0)
    np.testing.assert_array_equal(ef[-1], [1.0, 0.0, 0.6, 1.0, -1.0, 0.0, 1.0])
    assert np.all(ef[on:on2, 1] == 1.0) and np.all(ef[on2:, 1] == 0.0)


def test_health_statuses_name_the_faults():
    faulty, _ = _pair(['thruster_4 0.02 stuck_zero', 'thruster_7 0.0 loss 0.25'])
    health = faulty.faults.health(SPEC.thruster_names)
    assert [h[2] for h in health] == ['ok'] * 6 + ['loss']          # at t = 0: the loss only
    changes = faulty.faults.changes
    for _ in range(2):
        faulty.advance(np.zeros(SPEC.n_thrusters), np.zeros(faulty.nj), None, TICK)
    assert faulty.faults.changes == changes + 1                     # one change at 0.02 s
    health = faulty.faults.health(SPEC.thruster_names)
    level, name, message, values = health[3]
    assert (level, name, message) == (2, 'thruster_4', 'stuck_zero')
    assert dict(values)['effectiveness'] == '0.0' and float(dict(values)['since']) == 0.02
    assert health[6][0] == 1 and float(dict(health[6][3])['effectiveness']) == 0.75
    assert all(h[0] == 0 and h[2] == 'ok' for i, h in enumerate(health) if i not in (3, 6))


def test_stuck_zero_with_the_lab_chain_stops_at_once():
    """With lag, delay and rate limit (the defaults) the thrust is zero at the fault's tick and
    stays zero while the command goes on."""
    faulty, healthy = _pair(['thruster_1 0.1 stuck_zero'], thruster_rate_limit=1000.0)
    (th, _), (th0, _) = _run((faulty, healthy), 30, lambda k: np.full(SPEC.n_thrusters, 20.0))
    assert th0[10, 0] > 5.0 and np.all(th[10:, 0] == 0.0) and th[9, 0] == th0[9, 0]


@pytest.mark.parametrize('entry, words', [
    ('thruster_9 1.0 stuck_zero', 'thruster_9'),
    ('thruster_1 1.0 stuck', 'stuck'),
    ('thruster_1 1.0 loss', 'takes a value'),
    ('thruster_1 1.0 reversed 2', 'takes no value'),
    ('thruster_1 1.0 loss 1.5', 'fraction'),
    ('thruster_1 -1 stuck_zero', '>= 0'),
    ('thruster_1 1.0 stuck_at 80', 'beyond the limit'),
])
def test_malformed_fault_entries_are_named(entry, words):
    with pytest.raises(ValueError, match=words) as exc:
        parse_faults([entry], SPEC.thruster_names, 50.0)
    assert entry in str(exc.value)


def test_two_faults_of_one_thruster_are_refused():
    with pytest.raises(ValueError, match='one per thruster'):
        parse_faults(['thruster_2 1 stuck_zero', 'thruster_2 5 reversed'], SPEC.thruster_names)
