"""PiecewisePolynomial: evaluation, derivatives, clamping, time scaling and validation."""
# Tolerances: two evaluations of one polynomial (Horner, stacked power vectors, the derivative's
# own coefficients) agree to ~10 eps of the terms they sum, O(1) on these unit-scale segments:
# 1e-12. Global against local coefficients (a change of origin that sums terms up to 1e3 times
# the result) and a time scaling (divides by scale^d up to d = 7): 1e-10 relative, 1e-9 to 1e-10
# absolute. Largest error seen over CPU kernels: 4e-3 of these.
import math

import numpy as np
import numpy.polynomial.polynomial as polynomial
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quad_model.polynomial import PiecewisePolynomial, derivative_factors


def taylor_shift(coefficients: np.ndarray, shift: float) -> np.ndarray:
    """Coefficients (lowest first) of p(tau + shift) for p given by `coefficients`."""
    order = coefficients.size - 1
    shifted = np.zeros(order + 1)
    for k, c in enumerate(coefficients):
        for j in range(k + 1):
            shifted[j] += c * math.comb(k, j) * shift ** (k - j)
    return shifted


def split_global_polynomial(global_coefficients: np.ndarray, durations) -> PiecewisePolynomial:
    """One global polynomial per axis cut into segments: a piecewise polynomial with known values
    everywhere (its segments are Taylor shifts of the global one)."""
    starts = np.concatenate([[0.0], np.cumsum(durations)[:-1]])
    segments = [[taylor_shift(axis, start) for axis in global_coefficients] for start in starts]
    return PiecewisePolynomial(durations, np.array(segments))


def random_trajectory(seed: int, num_segments: int = 4, num_axes: int = 3, order: int = 7):
    rng = np.random.default_rng(seed)
    durations = rng.uniform(0.3, 2.0, num_segments)
    return PiecewisePolynomial(durations, rng.normal(size=(num_segments, num_axes, order + 1)))


def test_derivative_factors_are_falling_factorials():
    np.testing.assert_array_equal(derivative_factors(7, 0), np.ones(8))
    np.testing.assert_array_equal(derivative_factors(7, 4), [0, 0, 0, 0, 24, 120, 360, 840])
    np.testing.assert_array_equal(derivative_factors(3, 5), np.zeros(4))


@settings(max_examples=25, derandomize=True, deadline=None)
@given(st.integers(0, 2**31 - 1), st.integers(0, 6))
def test_analytic_derivatives_match_finite_differences(seed, derivative):
    trajectory = random_trajectory(seed)
    rng = np.random.default_rng(seed + 1)
    # Stay away from the joins: the finite difference must not straddle two segments.
    segment = rng.integers(trajectory.num_segments, size=20)
    fraction = rng.uniform(0.1, 0.9, 20)
    t = trajectory.breakpoints[segment] + fraction * trajectory.segment_durations[segment]
    h = 1e-5
    numeric = (trajectory.evaluate(t + h, derivative) - trajectory.evaluate(t - h, derivative)) / (
        2 * h)
    analytic = trajectory.evaluate(t, derivative + 1)
    scale = 1.0 + np.abs(analytic).max()
    np.testing.assert_allclose(numeric, analytic, atol=1e-5 * scale)


def test_evaluate_matches_a_global_polynomial_across_segments():
    rng = np.random.default_rng(3)
    global_coefficients = rng.normal(size=(2, 8))
    trajectory = split_global_polynomial(global_coefficients, [0.5, 1.25, 0.75])
    t = np.linspace(0.0, trajectory.duration, 101)
    for derivative in range(8):
        expected = np.stack([polynomial.polyval(t, polynomial.polyder(axis, derivative))
                             for axis in global_coefficients], axis=-1)
        np.testing.assert_allclose(trajectory.evaluate(t, derivative), expected,
                                   rtol=1e-10, atol=1e-9)


def test_evaluate_shapes_follow_t():
    trajectory = random_trajectory(0, num_axes=4)
    assert trajectory.evaluate(0.3).shape == (4,)
    assert trajectory.evaluate(np.zeros((2, 5))).shape == (2, 5, 4)
    assert trajectory.evaluate([0.1, 0.2], derivative=9).shape == (2, 4)
    np.testing.assert_array_equal(trajectory.evaluate([0.1, 0.2], derivative=9), 0.0)


def test_time_is_clamped_into_the_trajectory():
    trajectory = random_trajectory(1)
    np.testing.assert_array_equal(trajectory.evaluate(-5.0), trajectory.evaluate(0.0))
    end = trajectory.duration
    np.testing.assert_array_equal(trajectory.evaluate(end + 3.0, 2), trajectory.evaluate(end, 2))
    np.testing.assert_array_equal(trajectory.evaluate_derivatives(end + 1.0, 3),
                                  trajectory.evaluate_derivatives(end, 3))


@pytest.mark.parametrize('t', [0.0, 0.4, 1.0, 2.7, 100.0])
def test_evaluate_derivatives_matches_evaluate(t):
    trajectory = random_trajectory(2, num_axes=4)
    stacked = trajectory.evaluate_derivatives(t, 9)
    assert stacked.shape == (10, 4)
    for derivative in range(10):
        np.testing.assert_allclose(stacked[derivative], trajectory.evaluate(t, derivative),
                                   rtol=1e-12, atol=1e-12)


def test_derivative_trajectory_matches_evaluate():
    trajectory = random_trajectory(4)
    t = np.linspace(0.0, trajectory.duration, 57)
    for derivative in (0, 1, 4, 7, 8):
        np.testing.assert_allclose(trajectory.derivative(derivative).evaluate(t),
                                   trajectory.evaluate(t, derivative), rtol=1e-12, atol=1e-12)
    with pytest.raises(ValueError):
        trajectory.derivative(-1)


def test_time_scaled_slows_down_without_changing_the_path():
    trajectory = random_trajectory(5)
    scale = 1.7
    slow = trajectory.time_scaled(scale)
    assert slow.duration == pytest.approx(scale * trajectory.duration)
    t = np.linspace(0.0, trajectory.duration, 33)
    for derivative in range(5):
        np.testing.assert_allclose(slow.evaluate(scale * t, derivative),
                                   trajectory.evaluate(t, derivative) / scale ** derivative,
                                   rtol=1e-10, atol=1e-10)
    for bad in (0.0, -1.0, math.inf, math.nan):
        with pytest.raises(ValueError):
            trajectory.time_scaled(bad)


def test_sample_includes_both_ends_and_respects_the_step():
    trajectory = random_trajectory(6)
    times, values = trajectory.sample(0.07)
    assert times[0] == 0.0 and times[-1] == pytest.approx(trajectory.duration)
    assert np.diff(times).max() <= 0.07 + 1e-12
    assert values.shape == (times.size, 3)
    with pytest.raises(ValueError):
        trajectory.sample(0.0)


def test_breakpoints_and_segment_index():
    trajectory = PiecewisePolynomial([1.0, 2.0, 0.5], np.zeros((3, 1, 8)))
    np.testing.assert_allclose(trajectory.breakpoints, [0.0, 1.0, 3.0, 3.5])
    np.testing.assert_array_equal(trajectory.segment_index([-1.0, 0.0, 0.99, 1.0, 3.5, 9.0]),
                                  [0, 0, 0, 1, 2, 2])
    assert (trajectory.num_segments, trajectory.num_axes, trajectory.order) == (3, 1, 7)


@pytest.mark.parametrize('durations, coefficients', [
    ([], np.zeros((0, 3, 8))),
    ([1.0, 0.0], np.zeros((2, 3, 8))),
    ([1.0, -1.0], np.zeros((2, 3, 8))),
    ([1.0, math.nan], np.zeros((2, 3, 8))),
    ([1.0], np.zeros((2, 3, 8))),
    ([1.0], np.zeros((1, 8))),
    ([1.0], np.full((1, 3, 8), math.inf)),
])
def test_invalid_trajectories_are_rejected(durations, coefficients):
    with pytest.raises(ValueError):
        PiecewisePolynomial(durations, coefficients)


def test_arrays_are_read_only_copies():
    durations = np.array([1.0, 2.0])
    trajectory = PiecewisePolynomial(durations, np.zeros((2, 3, 8)))
    durations[0] = 5.0
    assert trajectory.segment_durations[0] == 1.0
    with pytest.raises(ValueError):
        trajectory.coefficients[0, 0, 0] = 1.0
