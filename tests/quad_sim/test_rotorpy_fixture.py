"""quad_sim's equations of motion equal rotorpy's Multirotor (rotor drag, induced inflow, frame
drag, motor lag, clipping, wind) on 200 seeded states, commands and winds, stored by
tools/make_rotorpy_fixture.py in rotorpy's interpreter (rotorpy is no dependency: the test reads
the stored numbers; benchmarks/robustness.py re-checks them live). Measured, relative to each
quantity's largest entry: 1.3e-11 for the body rates (rotorpy writes 1/sqrt(2) as
0.70710678118 in its rotor positions), 5e-14 for the rest; the bound 1e-9 is the issue's."""
import numpy as np

from tests.fixtures.rotorpy_cases import relative_errors, stored

STORED = stored()


def test_the_fixture_covers_clipping_frame_drag_and_wind():
    cases = STORED['cases']
    assert len(cases) == 200 and STORED['rotorpy_version'] == '3.0.0'
    clipped = sum(not all(0.0 <= c <= 2500.0 for c in case['command']) for case in cases)
    assert 20 <= clipped <= 100
    assert sum(bool(case['frame_drag']) for case in cases) >= 60
    assert min(np.linalg.norm(case['wind']) for case in cases) > 0.0


def test_the_state_derivative_is_rotorpys():
    errors = relative_errors(STORED['cases'])
    assert errors.max() < 1e-9, f'case {np.unravel_index(errors.argmax(), errors.shape)}'
