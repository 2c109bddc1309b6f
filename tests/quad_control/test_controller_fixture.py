"""The controller's outputs on 200 seeded states (both vehicle presets, both laws, a quarter of
them saturating) are pinned against a stored fixture made before the package restructuring: a
refactor or a new, switched-off term must not move a command beyond its rounding. Both
implementations of the law are held to it: the compiled one (SE3Controller's default) and the
Python reference.

The tolerances are forward-error bounds, not one machine's bits. Each output is a chain of a few
hundred float64 operations (rotations, cross products, the 4x4 mixer) whose terms never exceed the
vehicle's working scale: the largest collective thrust, the largest moment the rotors can make,
the largest squared rotor speed. Another CPU, BLAS kernel or libm rounds each operation
differently by at most an ulp, so an output moves by at most a few hundred eps times its scale;
WORKING_ROUNDING = 1000 eps covers that. Seen over four OpenBLAS kernels, generic numba code and 1
and 2 BLAS threads (tools/tolerance_margins.py): at most 4 eps of the scale (squared rotor speeds,
Sandybridge kernel), a margin of 270; the fixture written on another CPU is met to 5.4 eps.

Rotor speeds are compared squared. The mixer computes w^2, and a rotor held at its lower limit of
0 rad/s comes out as sqrt of a rounding residual (3e-5 rad/s from 1e-9 rad^2/s^2 on one CPU, 0 on
another): in w^2 that is the same value to rounding, in w it is not. Which limits the law hit
(force limit, mixer saturation) is compared exactly: it is the law's meaning at the boundary.
"""
import numpy as np
import pytest

from quad_model.vehicle import load_vehicle
from tests.fixtures.controller_cases import cases, output_of, stored_records
from tests.numerics import EPS

STORED = stored_records()
WORKING_ROUNDING = 1000 * EPS


def working_scales(vehicle_name: str) -> dict:
    """The largest magnitude each output's terms reach on the vehicle: thrust [N], moments
    [N m], squared rotor speeds [rad^2/s^2]."""
    vehicle = load_vehicle(vehicle_name)
    squared_max = vehicle.rotor_speed_max ** 2
    moments = np.abs(vehicle.mixer[1:]).sum(axis=1).max() * squared_max
    return dict(thrust=vehicle.max_thrust, moments=moments, rotor_speeds_squared=squared_max)


def test_the_fixture_holds_the_seeded_cases_and_exercises_the_limits():
    assert [{k: v for k, v in record.items() if k != 'output'} for record in STORED] == cases()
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
    scale = working_scales(record['vehicle'])
    np.testing.assert_allclose(actual['thrust'], expected['thrust'], rtol=0,
                               atol=WORKING_ROUNDING * scale['thrust'])
    np.testing.assert_allclose(actual['moments'], expected['moments'], rtol=0,
                               atol=WORKING_ROUNDING * scale['moments'])
    np.testing.assert_allclose(np.square(actual['rotor_speeds']),
                               np.square(expected['rotor_speeds']), rtol=0,
                               atol=WORKING_ROUNDING * scale['rotor_speeds_squared'])
