"""The Sec. VI lab variant's estimator matches its sensor: the scenario loader gives the EKF the
mocap's measurement noise (or checks an explicit one against it), and in a one-process lab run
the EKF rejects no more poses than the mocap's injected outliers + 1 % (with the EKF's own
defaults, half the lab's noise, it rejected a quarter of them). The outlier share reaches the
run's summary and the report of its recording alike."""
import json

import pytest
import yaml

from aiauv_control.scenario import (
    EKF_NOISE_REL_TOL,
    ScenarioError,
    load_scenario,
    shipped_scenarios,
)
from aiauv_control.tools.report.recording import make_report
from aiauv_control.tools.run.closed_loop import ClosedLoop, ekf_outlier_share
from aiauv_control.tools.run.simulate import run_one
from aiauv_description.vehicle import package_config
from aiauv_observers.ekf import load_ekf_params
from aiauv_sim.mocap import load_mocap_params

LAB = package_config('aiauv_control', 'scenarios/lab_c_shape_gsta_ekf.yaml')
MARGIN = 0.01      # [-] rejected share may exceed the injected outlier rate by this


def _variant(tmp_path, mocap=None, ekf=None, extends='lab_c_shape_gsta_ekf.yaml'):
    ov = {k: v for k, v in (('mocap', mocap), ('ekf', ekf)) if v}
    f = tmp_path / 'variant.yaml'
    f.write_text(yaml.safe_dump({'scenario': {'extends': extends, 'name': 'variant',
                                              'overrides': ov}}))
    return f


def _noise(sc, node):
    p = (load_mocap_params(None, sc.node_parameters('mocap')) if node == 'mocap'
         else load_ekf_params(overrides=sc.node_parameters('ekf')))
    return p.position_noise_std, p.orientation_noise_std


def test_the_lab_ekf_gets_the_mocaps_noise():
    sc = load_scenario(LAB)
    assert _noise(sc, 'ekf') == _noise(sc, 'mocap') == (0.001, 0.0035)
    # stated in the resolved scenario, so DIR/scenario.yaml says what the filter ran with
    assert sc.raw['overrides']['ekf'] == {'position_noise_std': 0.001,
                                          'orientation_noise_std': 0.0035}


def test_the_link_follows_a_changed_mocap_noise(tmp_path):
    sc = load_scenario(_variant(tmp_path, mocap={'position_noise_std': 0.002}))
    assert _noise(sc, 'ekf') == (0.002, 0.0035)


def test_an_explicit_ekf_noise_must_agree_with_the_mocaps(tmp_path):
    ok = 0.001 * (1 + 0.5 * EKF_NOISE_REL_TOL)
    sc = load_scenario(_variant(tmp_path, ekf={'position_noise_std': ok}))
    assert _noise(sc, 'ekf')[0] == ok                    # within the tolerance: kept as set
    with pytest.raises(ScenarioError, match=r'overrides\.ekf\.position_noise_std: 0\.0005 '
                       r"disagrees with the mocap's position_noise_std 0\.001"):
        load_scenario(_variant(tmp_path, ekf={'position_noise_std': 0.0005}))
    with pytest.raises(ScenarioError, match='orientation_noise_std'):
        load_scenario(_variant(tmp_path, ekf={'orientation_noise_std': 0.001745}))


def test_a_noise_free_mocap_leaves_the_ekf_its_own_noise():
    """Sec. V cases: exact poses; the filter's R must stay > 0, so ekf.yaml's values stay."""
    for path in shipped_scenarios():
        sc = load_scenario(path, {'estimator': 'ekf'} if 'hosmo' not in path.stem else None)
        if _noise(sc, 'mocap') == (0.0, 0.0):
            assert 'ekf' not in sc.overrides, path.stem
            assert _noise(sc, 'ekf') == (0.0005, 0.001745)


def test_the_outlier_share_is_in_the_summary_and_the_report(tmp_path):
    s = run_one(load_scenario(LAB, {'duration': 3.0}), tmp_path, quiet=True)
    eo = s['ekf_outliers']
    assert eo['poses'] == 300           # 301 ticks, the first without a frame (latency)
    rep = make_report(str(tmp_path / 'run.mcap'), str(tmp_path / 'report'))
    assert rep['ekf_outliers'] == eo
    assert json.loads((tmp_path / 'report' / 'metrics.json').read_text())['ekf_outliers'] == eo
    assert 'mocap poses rejected as outliers' in (tmp_path / 'report' / 'report.md').read_text()
    # a run without the EKF says so
    s = run_one(load_scenario(package_config('aiauv_control', 'scenarios/c_shape_gsta.yaml'),
                              {'duration': 0.2}), tmp_path / 'gt', quiet=True)
    assert s['ekf_outliers'] is None


@pytest.mark.slow
def test_a_lab_run_rejects_no_more_than_the_injected_outliers_plus_1_percent():
    """40 s of the lab variant: matched noise within the outlier rate + 1 %; the mismatch the
    loader now refuses (the EKF on ekf.yaml's 0.5 mm / 0.1 deg against 1 mm / 0.2 deg),
    forced past it here, rejects more than 10 % (26 % in 60 s before the link)."""
    sc = load_scenario(LAB, {'duration': 40.0})
    p_out = load_mocap_params(None, sc.node_parameters('mocap')).outlier_probability
    loop = ClosedLoop(sc)
    res = loop.run()
    share = ekf_outlier_share(res.ekf_counters)['share']
    assert share <= p_out + MARGIN, share
    sc.overrides['ekf'] = {'position_noise_std': 0.0005, 'orientation_noise_std': 0.001745}
    mismatched = ekf_outlier_share(ClosedLoop(sc).run().ekf_counters)['share']
    assert mismatched > 0.1, mismatched
