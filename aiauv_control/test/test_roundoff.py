"""The round-off study (tools/studies/roundoff.py): its hook perturbs only the thrust command."""
import numpy as np
import pytest

from aiauv_control.scenario import case
from aiauv_control.tools.studies.roundoff import perturbed_run


@pytest.fixture(scope='module')
def scenario():
    return case('c_shape', 'gsta_hosmo',
                overrides={'duration': 3.0, 'metrics': {'transient_s': 0.5}})


def test_zero_perturbation_is_the_shipped_run(scenario):
    """eps = 0 through the hook gives the unhooked run's figures exactly (the hook adds
    nothing else to the loop)."""
    a = perturbed_run(scenario, None, 0.0)
    b = perturbed_run(scenario, 7, 0.0)
    assert a['position_error_m'] == b['position_error_m']
    assert a['thrust'] == b['thrust']


def test_perturbation_reaches_the_plant_at_its_size(scenario):
    """eps = 1e-14 changes the run, but only by round-off at first: after 3 s the position
    error RMS differs, and by less than 1e-6 relative (no gross change)."""
    a = perturbed_run(scenario, None, 1e-14)
    b = perturbed_run(scenario, 1, 1e-14)
    ra = np.array([a['position_error_m'][k]['rms'] for k in 'xyz'])
    rb = np.array([b['position_error_m'][k]['rms'] for k in 'xyz'])
    assert np.any(ra != rb)
    np.testing.assert_allclose(rb, ra, rtol=1e-6)
