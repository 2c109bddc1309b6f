"""The controller's outputs on 200 seeded states (both vehicle presets, both laws, a quarter of
them saturating) are pinned against a stored fixture made before the package restructuring: a
refactor or a new, switched-off term must not move a single command. Both implementations of the
law are held to it: the compiled one (SE3Controller's default) and the Python reference.
Identical to the last bit on this machine; 1e-12 relative leaves room only for another
platform's libm."""
import json

import numpy as np
import pytest

from quad_model.vehicle import load_vehicle
from tests.fixtures.controller_cases import OUTPUTS, cases, output_of
from tests.quad_control.references import crazyflie_vehicle_and_gains

STORED = json.loads(OUTPUTS.read_text())
MAX_ROTOR_SPEED = {'meam620': load_vehicle('meam620').rotor_speed_max,
                   'crazyflie': crazyflie_vehicle_and_gains()[0].rotor_speed_max}


def _flat(case: dict) -> list:
    """Every number of a case, in a fixed order."""
    values = [case[key] for key in ('position', 'velocity', 'orientation', 'angular_velocity')]
    reference = case['reference']
    return list(np.hstack(values + [np.hstack([reference[key] for key in sorted(reference)])]))


def test_the_fixture_holds_the_seeded_cases_and_exercises_the_limits():
    regenerated = cases()
    assert [(r['vehicle'], r['law']) for r in STORED] == [(c['vehicle'], c['law'])
                                                          for c in regenerated]
    # The quaternion is normalised with np.linalg.norm, whose BLAS kernel may round the last
    # bit differently on another CPU: 1e-15 relative is a few ulps (the commands are computed
    # from the stored inputs, so they are not affected).
    np.testing.assert_allclose([_flat(r) for r in STORED], [_flat(c) for c in regenerated],
                               rtol=1e-15, atol=0)
    saturated = sum(record['output']['saturated'] for record in STORED)
    limited = sum(record['output']['force_limited'] for record in STORED)
    assert 20 <= saturated <= 180 and 10 <= limited <= 180


@pytest.mark.parametrize('compiled', [True, False], ids=['compiled', 'python'])
@pytest.mark.parametrize('index', range(len(STORED)))
def test_the_command_is_the_stored_one(index, compiled):
    record = STORED[index]
    expected, actual = record['output'], output_of(record, compiled)
    flags = ('saturated', 'force_limited')
    assert [actual[k] for k in flags] == [expected[k] for k in flags]
    np.testing.assert_allclose(actual['thrust'], expected['thrust'], rtol=1e-12, atol=0)
    np.testing.assert_allclose(actual['moments'], expected['moments'], rtol=1e-12, atol=1e-18)
    # The mixer works on the squared speeds w^2, so their rounding is ~1e-12 of the squared
    # limit; at a rotor's lower limit (0) the square root magnifies that (w^2 = 1e-9 rad^2/s^2
    # is w = 3e-5 rad/s): compare the squares.
    speed_squared = MAX_ROTOR_SPEED[record['vehicle']] ** 2
    np.testing.assert_allclose(np.square(actual['rotor_speeds']),
                               np.square(expected['rotor_speeds']), rtol=1e-12,
                               atol=1e-12 * speed_squared)
