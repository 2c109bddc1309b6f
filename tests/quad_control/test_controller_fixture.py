"""The controller's outputs on 200 seeded states (both vehicle presets, both laws, a quarter of
them saturating) are pinned against a stored fixture made before the package restructuring: a
refactor or a new, switched-off term must not move a single command. Identical to the last bit
on this machine; 1e-12 relative leaves room only for another platform's libm."""
import json

import numpy as np
import pytest

from tests.fixtures.controller_cases import OUTPUTS, cases, output_of

STORED = json.loads(OUTPUTS.read_text())


def test_the_fixture_holds_the_seeded_cases_and_exercises_the_limits():
    assert [{k: v for k, v in record.items() if k != 'output'} for record in STORED] == cases()
    saturated = sum(record['output']['saturated'] for record in STORED)
    limited = sum(record['output']['force_limited'] for record in STORED)
    assert 20 <= saturated <= 180 and 10 <= limited <= 180


@pytest.mark.parametrize('index', range(len(STORED)))
def test_the_command_is_the_stored_one(index):
    record = STORED[index]
    expected, actual = record['output'], output_of(record)
    flags = ('saturated', 'force_limited')
    assert [actual[k] for k in flags] == [expected[k] for k in flags]
    np.testing.assert_allclose(actual['thrust'], expected['thrust'], rtol=1e-12, atol=0)
    np.testing.assert_allclose(actual['moments'], expected['moments'], rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(actual['rotor_speeds'], expected['rotor_speeds'], rtol=1e-12,
                               atol=0)
