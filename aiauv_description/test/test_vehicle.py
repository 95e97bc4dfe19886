"""Vehicle file → spec: Table I data, derived values, validation that names the key."""

import numpy as np
import pytest
import yaml

from aiauv_description.vehicle import (
    VehicleFileError,
    default_vehicle_file,
    load_vehicle,
    package_config,
)

TABLE_I_LENGTH = [0.62, 0.10, 0.59, 0.10, 0.80, 0.10, 0.59, 0.10, 0.37]
TABLE_I_VOLUME = [0.0158, 0.0025, 0.0150, 0.0025, 0.0204, 0.0025, 0.0150, 0.0025, 0.0094]


def _raw():
    return yaml.safe_load(default_vehicle_file().read_text())


def test_table_one_and_counts():
    v = load_vehicle()
    assert (v.n_links, v.n_joints, v.n_thrusters) == (9, 8, 7)
    assert [lk.length for lk in v.links] == TABLE_I_LENGTH
    assert [lk.volume for lk in v.links] == TABLE_I_VOLUME
    # Table I thrusters per link: 3 -> Z, Y; 5 -> X, X, Z; 7 -> Y, Z.
    per_link = {}
    for th in v.thrusters:
        per_link.setdefault(th.link + 1, []).append('xyz'[int(np.argmax(th.direction))])
    assert per_link == {3: ['z', 'y'], 5: ['x', 'x', 'z'], 7: ['y', 'z']}
    assert [j.axis for j in v.joints] == ['z', 'y'] * 4


def test_neutral_buoyancy_and_cylinder_geometry():
    v = load_vehicle()
    # Assumption 1: displaced mass equals mass, link by link.
    for lk in v.links:
        assert lk.mass == pytest.approx(v.rho * lk.volume)
        assert np.pi * lk.radius ** 2 * lk.length == pytest.approx(lk.volume)
    assert v.total_mass == pytest.approx(v.rho * sum(TABLE_I_VOLUME))


def test_slender_cylinder_added_mass():
    v = load_vehicle()
    for lk in v.links:
        strip = v.rho * np.pi * lk.radius ** 2 * lk.length  # rho pi r^2 per unit length, whole link
        MA = lk.added_mass
        assert MA[1, 1] == pytest.approx(strip) and MA[2, 2] == pytest.approx(strip)
        assert MA[4, 4] == pytest.approx(strip * lk.length ** 2 / 12)
        assert MA[3, 3] == 0.0
        assert 0 < MA[0, 0] < 0.2 * strip            # axial added mass is small
        assert np.allclose(MA, MA.T)


def test_small_vehicle_loads():
    v = load_vehicle(package_config('aiauv_description', 'small_5link.yaml'))
    assert (v.n_links, v.n_joints, v.n_thrusters, v.nv) == (5, 4, 3, 10)


@pytest.mark.parametrize('mutate, key', [
    (lambda d: d['links'].__setitem__('volume', d['links']['volume'][:-1]), 'vehicle.links.volume'),
    (lambda d: d['links'].__setitem__('length', [0.5] * 8 + ['a']), 'vehicle.links.length'),
    (lambda d: d['joints'].__setitem__('axis', ['z', 'q'] * 4), 'vehicle.joints.axis'),
    (lambda d: d['thrusters'].__setitem__('link', [3, 3, 5, 5, 5, 7, 12]),
     'vehicle.thrusters.link'),
    (lambda d: d['thrusters'].__setitem__('position_x', [0.15, 0.44, 0.40, 0.40, 0.9, 0.15, 0.44]),
     'vehicle.thrusters.position_x'),
    (lambda d: d.pop('hydrodynamics'), 'vehicle.hydrodynamics'),
    (lambda d: d.__setitem__('water_density', -1.0), 'vehicle.water_density'),
])
def test_malformed_file_names_the_key(mutate, key):
    raw = _raw()
    veh = raw['/**']['ros__parameters']['vehicle']
    mutate(veh)
    with pytest.raises(VehicleFileError, match=key.replace('.', r'\.')):
        load_vehicle(data=raw)


def test_scaled_copy_leaves_nominal_untouched():
    v = load_vehicle()
    w = v.scaled(added_mass=1.2, drag=1.2)
    assert w.links[4].added_mass[1, 1] == pytest.approx(1.2 * v.links[4].added_mass[1, 1])
    assert w.links[4].drag_quadratic[1] == pytest.approx(1.2 * v.links[4].drag_quadratic[1])
    assert w.links[4].mass == v.links[4].mass
