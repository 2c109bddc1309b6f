"""SeparationModel: the downwash ellipsoid's normalised distance and the closest pair."""
# Tolerances: a normalised distance is a norm of three quotients, a few ulp of its value of
# size 1: rel 1e-12 leaves room for any BLAS-free rounding order.
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quad_config.fields import ConfigError
from quad_model.separation import SeparationModel

MODEL = SeparationModel()


def test_the_defaults_are_the_crazyswarm_downwash_ellipsoid():
    np.testing.assert_array_equal(MODEL.radii, [0.12, 0.12, 0.3])


def test_a_centre_on_the_ellipsoid_is_at_normalised_distance_one_on_each_axis():
    offsets = np.diag(MODEL.radii)
    np.testing.assert_allclose(MODEL.normalised_distance(offsets), 1.0, rtol=1e-12)
    # Below a vehicle, 0.2 m is inside (downwash) though 0.2 m beside it is outside.
    assert MODEL.normalised_distance([0, 0, 0.2]) < 1 < MODEL.normalised_distance([0.2, 0, 0])


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-2, 2), min_size=6, max_size=6))
def test_the_distance_is_symmetric_and_scales_with_the_offset(values):
    p, q = np.array(values[:3]), np.array(values[3:])
    d = MODEL.normalised_distance(q - p)
    assert d == pytest.approx(MODEL.normalised_distance(p - q), rel=1e-12, abs=0)
    assert MODEL.normalised_distance(2 * (q - p)) == pytest.approx(2 * d, rel=1e-12, abs=1e-300)


def test_the_closest_pair_is_found_against_every_pair_written_out():
    positions = np.random.default_rng(3).uniform(-1, 1, (7, 3))
    pairs = [(i, j, MODEL.normalised_distance(positions[j] - positions[i]))
             for i in range(7) for j in range(i + 1, 7)]
    expected = min(pairs, key=lambda pair: pair[2])
    i, j, distance = MODEL.closest_pair(positions)
    assert (i, j) == expected[:2] and distance == pytest.approx(expected[2], rel=1e-12)


def test_bad_radii_and_too_few_positions_are_refused_by_name():
    with pytest.raises(ConfigError, match='radius_z'):
        SeparationModel(radius_z=0.0)
    with pytest.raises(ConfigError, match='radius_xy'):
        SeparationModel.from_mapping({'radius_xy': -1.0})
    with pytest.raises(ConfigError, match='unknown'):
        SeparationModel.from_mapping({'radius': 1.0})
    with pytest.raises(ValueError, match='two positions'):
        MODEL.closest_pair([[0, 0, 0]])
