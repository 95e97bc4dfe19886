"""The ROS pipeline in lockstep gives the same result as the one-process run (to 1e-9).

Each case runs ``scripts/run_pipeline.sh`` (eight real node processes, the recorder among them;
or, with ``--compose``, the same nodes hosted in node containers) and ``scripts/simulate.sh`` on
the same scenario and seed for a few seconds of simulated time, then compares the two recordings
message by message on every contract topic both write: same count per topic, same log times
(the tick), and every number equal to 1e-9. The runs of all cases start together, two at a time
(conftest ``script_runs``): lockstep results do not depend on timing.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from aiauv_control.laws import accepts, law_class, law_names
from aiauv_description.messages.topics import TABLE, produced
from aiauv_description.recording import read_topics
from aiauv_observers.estimators import estimator_class, estimator_names

pytestmark = pytest.mark.ros


# (law, estimator, seconds, variant, compose): every law of the registry with every estimator it
# accepts. HOSMO and EKF exercise the mocap (noise, latency, no-data ticks) and the
# previous-tick inputs (wrench to the HOSMO, allocation error to the controller). The fault
# and the e-stop cases below (variant: a scenario of VARIANTS); the composed case: the HOSMO
# chain (every kind of input) in the default grouping, every node in one container.
# The baseline laws (pd, sta, adaptive_sta, ismc: law A's inputs, so its estimator pairs are
# covered by law A's cases) run with ground truth only, 2 s each.
BASELINE_LAWS = ('pd', 'sta', 'adaptive_sta', 'ismc')
CASES = [(law, est, 3.0 if (law, est) == ('gsta', 'ground_truth') else 2.0, None, None)
         for law in law_names() for est in estimator_names() if accepts(law, est)
         and (law not in BASELINE_LAWS or est == 'ground_truth')] + \
    [('gsta', 'ground_truth', 2.0, 'faults', None), ('gsta', 'ground_truth', 2.0, 'safety', None),
     ('gsta_hosmo', 'hosmo', 2.0, None, 'all')]

# The fault case: the plant applies each fault at the same tick in both runs, reports it in
# thrusters/state (effectiveness) and thrusters/health, and the allocator re-solves with it from
# the state of the same tick; a stuck value and a reversal also exercise the bias and the sign.
FAULTS = '''scenario:
  extends: c_shape_gsta.yaml
  name: equivalence_faults
  thruster_faults:
    events:
      - {thruster: 3, t: 0.5, kind: stuck_zero}
      - {thruster: thruster_6, t: 0.505, kind: loss, value: 0.4}
      - {thruster: 1, t: 1.0, kind: stuck_at, value: 2.5}
      - {thruster: 7, t: 1.5, kind: reversed}
'''
# The e-stop case: the supervisor applies the scenario's scheduled e-stop and re-arming at the
# same tick in both runs (its parameter safety_events, applied at the first tick t_k >= t).
ESTOP_AT, ARM_AT = 0.5, 1.2
SAFETY = f'''scenario:
  extends: c_shape_gsta.yaml
  name: equivalence_safety
  events:
    - {{t: {ESTOP_AT}, safety: estop}}
    - {{t: {ARM_AT}, safety: arm}}
'''
VARIANTS = {'faults': FAULTS, 'safety': SAFETY}

#: Every topic of the critical path (the topic table's contract topics with one producer).
TOPICS = [t for t in TABLE if t.qos == 'contract' and t.producer != 'any']


def _numbers(obj, out: list) -> list:
    """Every number of a decoded message, in field order (strings compared separately)."""
    if isinstance(obj, (bool, int, float)):
        out.append(float(obj))
    elif isinstance(obj, str):
        out.append(obj)
    elif isinstance(obj, (list, tuple)):
        for x in obj:
            _numbers(x, out)
    elif hasattr(obj, '__slots__') or hasattr(obj, '__dict__'):
        names = getattr(obj, '__slots__', None) or sorted(vars(obj))
        for n in names:
            _numbers(getattr(obj, n), out)
    else:
        try:
            for x in obj:
                _numbers(x, out)
        except TypeError:
            out.append(repr(obj))
    return out


def _args(law, estimator, duration, variant, files):
    args = ['--law', law, '--estimator', estimator, '--duration', str(duration), '--seed', '7']
    return args + (['--scenario', str(files[variant])] if variant else [])


#: The case whose one-process run also draws the scene (``--visualize``, which changes no
#: contract topic): test_visualizer_recording reads these two runs too.
SCENE_CASE = CASES[0]


#: Names each baseline law's control/law_state must hold (docs/interfaces.md).
DIAGNOSTICS = {
    'pd': ('e_position_0', 'e_attitude_2', 'integral_5'),
    'adaptive_sta': ('sigma_0', 'z_0', 'u_sta_0', 'alpha_0', 'beta_5'),
    'ismc': ('s_0', 's_5', 'e_velocity_0', 'e_position_0', 'e_attitude_0'),
}


@pytest.fixture(scope='module')
def runs(script_runs, tmp_path_factory):
    """Every case's two runs, started at once (two at a time, ``script_runs``)."""
    d = tmp_path_factory.mktemp('equivalence')
    files = {k: d / f'{k}.yaml' for k in VARIANTS}
    for k, f in files.items():
        f.write_text(VARIANTS[k])
    started = {}
    for case in CASES:
        law, estimator, duration, variant, compose = case
        args = _args(law, estimator, duration, variant, files)
        started[case] = (
            ('run_pipeline.sh', args + (['--compose'] if compose else [])),
            ('simulate.sh', args + (['--visualize'] if case == SCENE_CASE else [])))
        for script, a in started[case]:
            script_runs.start(script, a)
    return started


@pytest.mark.parametrize('law, estimator, duration, variant, compose', CASES)
def test_pipeline_equals_one_process(runs, script_runs, law, estimator, duration, variant,
                                     compose):
    pipeline, simulate = (script_runs.result(*r)
                          for r in runs[(law, estimator, duration, variant, compose)])
    faults = variant == 'faults'
    if compose:    # the nodes really shared one process (the default grouping)
        hosted = yaml.safe_load((pipeline / 'processes.yaml').read_text())
        assert list(hosted) == ['compose_all'] and len(hosted['compose_all']) == 9, hosted
    est, law_cls = estimator_class(estimator), law_class(law)
    topics = [t.absolute() for t in TOPICS]
    absent = {t.absolute() for t in TOPICS if not produced(t, est.publishes)
              or (t.key in ('sliding_surface', 'law_state') and t.key != law_cls.diagnostics_topic)}
    a = read_topics(pipeline / 'run.mcap', topics)
    b = read_topics(simulate / 'run.mcap', topics)
    n_ticks = int(round(duration / 0.01))
    assert len(a['/aiauv/ground_truth/odom']) == n_ticks + 1
    compared = 0
    for topic in topics:
        ra, rb = a.get(topic, []), b.get(topic, [])
        if topic in absent:       # not published in this run (law or estimator)
            assert not ra and not rb, topic
            continue
        assert len(ra) == len(rb) > 0, f'{topic}: {len(ra)} vs {len(rb)} messages'
        for k, (ma, mb) in enumerate(zip(ra, rb)):
            assert ma.log_time_ns == mb.log_time_ns, f'{topic}[{k}]: log time'
            na, nb = _numbers(ma.msg, []), _numbers(mb.msg, [])
            assert len(na) == len(nb), f'{topic}[{k}]: layout differs'
            for x, y in zip(na, nb):
                if isinstance(x, str) or isinstance(y, str):
                    assert x == y, f'{topic}[{k}]: {x!r} != {y!r}'
                else:
                    assert math.isclose(x, y, rel_tol=1e-9, abs_tol=1e-9), \
                        f'{topic}[{k}]: {x!r} != {y!r}'
            compared += 1
    # Each law's diagnostics are recorded, a message a tick, with what the contract names.
    diag = a[f'/aiauv/control/{law_cls.diagnostics_topic}']
    assert len(diag) == n_ticks + 1
    names = set(diag[-1].msg.name)
    assert {n for n in DIAGNOSTICS.get(law, ()) if n not in names} == set(), names
    # The run did something: the reference moves the vehicle's thrusters.
    f = np.array([m.msg.effort for m in a['/aiauv/thrusters/command']])
    assert np.abs(f).max() > 0.0
    assert compared > 10 * n_ticks
    # Health: once at tick 0, then at each tick a fault started (0.505 s acts at 0.51 s).
    health = [mm.log_time_ns for mm in a['/aiauv/thrusters/health']]
    assert health == ([0, 500_000_000, 510_000_000, 1_000_000_000, 1_500_000_000] if faults
                      else [0])
    if faults:   # the failed thruster got nothing from the allocator after its fault
        late = [mm.msg.effort[2] for mm in a['/aiauv/thrusters/command'][51:]]
        assert late and all(v == 0.0 for v in late)
    if variant == 'safety':      # in both runs (equal above)
        _check_estop(a, n_ticks)
        _check_estop(b, n_ticks)
    else:        # transparent: armed at every tick, the command is the allocator's demand
        assert all(mm.msg.data for mm in a['/aiauv/safety/armed'])
        for ma, mb in zip(a['/aiauv/thrusters/command'], a['/aiauv/thrusters/demand']):
            assert list(ma.msg.effort) == list(mb.msg.effort)


def _check_estop(rec, n_ticks: int) -> None:
    """Scheduled e-stop at ESTOP_AT, re-arming at ARM_AT (both runs: they are equal above):
    thrust exactly zero and safety/armed false from the e-stop's tick to the tick before the
    re-arming, thrust back after it; the state reports both transitions."""
    k0, k1 = round(ESTOP_AT / 0.01), round(ARM_AT / 0.01)
    cmd = np.array([mm.msg.effort for mm in rec['/aiauv/thrusters/command']])
    demand = np.array([mm.msg.effort for mm in rec['/aiauv/thrusters/demand']])
    armed = np.array([mm.msg.data for mm in rec['/aiauv/safety/armed']])
    assert len(cmd) == len(armed) == n_ticks + 1
    assert np.all(cmd[k0:k1] == 0.0) and np.abs(demand[k0]).max() > 0.0
    assert not armed[k0:k1].any() and armed[:k0].all() and armed[k1:].all()
    assert np.abs(cmd[:k0]).max() > 0.0 and np.abs(cmd[k1:]).max() > 0.0
    # bumpless arming: the controller reads safety/armed of tick k-1, so it idles (zero wrench)
    # from the tick after the e-stop to the re-arming tick; at the next the reference restarts
    # at the measured pose (ground truth here)
    tau = np.array([[mm.msg.wrench.force.x, mm.msg.wrench.force.y, mm.msg.wrench.force.z]
                    for mm in rec['/aiauv/control/wrench']])
    assert np.all(tau[k0 + 1:k1 + 1] == 0.0) and np.abs(tau[k0 + 2:]).max() > 0.0
    ref = rec['/aiauv/reference'][k1 + 1].msg.points[0].transforms[0].translation
    gt = rec['/aiauv/ground_truth/odom'][k1 + 1].msg.pose.pose.position
    assert np.allclose([ref.x, ref.y, ref.z], [gt.x, gt.y, gt.z], atol=1e-9)
    states = {mm.log_time_ns: mm.msg.status[0].message for mm in rec['/aiauv/safety/state']}
    assert states[k0 * 10_000_000] == 'stopped: e-stop', states
    assert states[k1 * 10_000_000] == 'armed', states
