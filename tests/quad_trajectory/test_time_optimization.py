"""Initial segment durations and their optimisation at fixed total time."""
import dataclasses
import math

import numpy as np
import pytest
import scipy.optimize
from hypothesis import given, settings
from hypothesis import strategies as st

from quad_trajectory.allocation import (durations_from_limits, proportional_durations,
                                        segment_lengths, trapezoid_time)
from quad_trajectory.config import FINITE_DIFFERENCE, TrajectoryConfig
from quad_trajectory.minsnap import MinSnapProblem, min_snap_cost
from quad_trajectory.time_optimization import (CONVERGED, MAX_ITERATIONS, NOTHING_TO_OPTIMISE,
                                               TIME_BUDGET, _Objective, optimize_segment_durations,
                                               project_onto_times, seed_directions)
from tests.numerics import EPS

SEEDS = st.integers(0, 2**31 - 1)
PROPERTY = settings(max_examples=15, derandomize=True, deadline=None)
# No wall-time limit in the tests: results must not depend on the machine's load.
SETTINGS = TrajectoryConfig(time_budget_s=1e9, max_iterations=500).time_optimization()


def random_path(seed: int, num_waypoints=None):
    rng = np.random.default_rng(seed)
    count = num_waypoints or int(rng.integers(3, 8))
    steps = rng.normal(size=(count - 1, 3))
    steps *= rng.uniform(0.3, 2.0, count - 1)[:, None] / np.linalg.norm(steps, axis=1)[:, None]
    return np.vstack([np.zeros(3), np.cumsum(steps, axis=0)])


def position_cost(problem, times) -> float:
    return float(min_snap_cost(problem, times)[0][:3].sum())


def test_segment_lengths_use_positions_only():
    waypoints = [[0.0, 0.0, 0.0, 0.0], [3.0, 4.0, 0.0, 2.0], [3.0, 4.0, 1.0, 5.0]]
    np.testing.assert_allclose(segment_lengths(waypoints), [5.0, 1.0])


def test_proportional_times_sum_to_the_total():
    waypoints = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 3.0, 0.0]]
    np.testing.assert_allclose(proportional_durations(waypoints, 8.0), [2.0, 6.0])
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ValueError, match='total time'):
            proportional_durations(waypoints, bad)
    with pytest.raises(ValueError, match='length'):
        proportional_durations([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]], 1.0)


def test_trapezoid_time():
    # Cruise reached: 10 m at 2 m/s with 1 m/s^2: 2 s up, 3 m cruise... 5 + 2 = 7 s.
    assert trapezoid_time(10.0, 2.0, 1.0) == pytest.approx(7.0)
    # Never reaches cruise: triangle, 2 sqrt(L / a).
    assert trapezoid_time(1.0, 2.0, 1.0) == pytest.approx(2.0)
    # Continuous at the switch L = v^2 / a.
    assert trapezoid_time(4.0, 2.0, 1.0) == pytest.approx(4.0)
    times = durations_from_limits([[0.0, 0.0, 0.0], [6.0, 0.0, 0.0], [6.0, 4.0, 0.0]], 2.0, 1.0)
    assert times.sum() == pytest.approx(7.0)
    np.testing.assert_allclose(times / times.sum(), [0.6, 0.4])


@PROPERTY
@given(SEEDS)
def test_projection_is_onto_the_constraint_set(seed):
    rng = np.random.default_rng(seed)
    size = int(rng.integers(2, 9))
    values = rng.normal(size=size) * 3.0
    total, minimum = float(rng.uniform(size * 0.1, size * 2.0)), 0.1
    projected = project_onto_times(values, total, minimum)
    assert projected.sum() == pytest.approx(total)
    assert projected.min() >= minimum - 1e-12
    np.testing.assert_allclose(project_onto_times(projected, total, minimum), projected,
                               atol=1e-12)
    # It is the nearest point of the set: the KKT point max(v - lambda, minimum) with the
    # multiplier found by bisection (an independent algorithm, to the last bit of lambda).
    # Both are that formula at a multiplier known to a few ulps of |v| + total: 8 eps of it.
    reference = projection_by_bisection(values, total, minimum)
    np.testing.assert_allclose(projected, reference, rtol=0,
                               atol=8 * EPS * (np.abs(values).max() + total))


def projection_by_bisection(values, total, minimum):
    """argmin |x - values| over sum(x) = total, x >= minimum: x = max(values - lambda, minimum),
    sum(x) falling in lambda, bisected until the interval stops shrinking."""
    low, high = values.min() - total, values.max() - minimum
    while True:
        middle = 0.5 * (low + high)
        if not low < middle < high:
            return np.maximum(values - middle, minimum)
        if np.maximum(values - middle, minimum).sum() > total:
            low = middle
        else:
            high = middle


def test_seed_directions_keep_the_sum():
    directions = seed_directions(4)
    # A sum of 4 terms of sizes 1 and 1/3: (m - 1) eps of the sum of their sizes.
    np.testing.assert_allclose(directions.sum(axis=1), 0.0, atol=3 * EPS * 2.0)
    np.testing.assert_allclose(np.diag(directions), 1.0)
    assert directions[0, 1] == pytest.approx(-1.0 / 3.0)


@PROPERTY
@given(SEEDS)
def test_finite_difference_gradient_matches_the_projected_analytic_one(seed):
    problem = MinSnapProblem(random_path(seed))
    times = np.random.default_rng(seed).uniform(0.5, 2.0, problem.num_segments)
    analytic = _Objective(problem, SETTINGS).cost_and_gradient(times)[1]
    fd_settings = dataclasses.replace(SETTINGS, gradient=FINITE_DIFFERENCE)
    numeric = _Objective(problem, fd_settings).cost_and_gradient(times)[1]
    projected = analytic - analytic.mean()
    np.testing.assert_allclose(numeric, projected, rtol=1e-5, atol=1e-6 * np.abs(projected).max())
    # The seed's directional derivatives are m/(m-1) times the projected gradient.
    m = problem.num_segments
    np.testing.assert_allclose(seed_directions(m) @ analytic, projected * m / (m - 1),
                               rtol=1e-12, atol=1e-12 * np.abs(projected).max())


@PROPERTY
@given(SEEDS)
def test_optimisation_never_increases_the_cost_and_keeps_the_total(seed):
    problem = MinSnapProblem(random_path(seed))
    rng = np.random.default_rng(seed)
    initial = rng.uniform(0.3, 3.0, problem.num_segments)
    result = optimize_segment_durations(problem, initial, SETTINGS)
    assert result.segment_durations.sum() == pytest.approx(initial.sum(), rel=1e-12)
    lowest = min(SETTINGS.min_segment_duration_s, initial.min())
    assert result.segment_durations.min() >= lowest - 1e-12
    assert result.initial_cost == pytest.approx(position_cost(problem, initial), rel=1e-12)
    assert result.cost == pytest.approx(position_cost(problem, result.segment_durations),
                                        rel=1e-12)
    assert result.cost <= result.initial_cost
    assert result.stop_reason == CONVERGED


def scipy_optimum(problem, initial, minimum):
    result = scipy.optimize.minimize(
        lambda t: position_cost(problem, t), initial, method='SLSQP',
        constraints=[{'type': 'eq', 'fun': lambda t: t.sum() - initial.sum()}],
        bounds=[(minimum, None)] * initial.size, options={'ftol': 1e-12, 'maxiter': 1000})
    assert result.success
    return result.x, result.fun


@pytest.mark.parametrize('seed', [0, 1, 2])
def test_optimum_matches_an_independent_optimiser(seed):
    problem = MinSnapProblem(random_path(seed, num_waypoints=5))
    initial = proportional_durations(problem.waypoints, 6.0)
    tight = dataclasses.replace(SETTINGS, step_tolerance_s=1e-7)
    result = optimize_segment_durations(problem, initial, tight)
    times, cost = scipy_optimum(problem, initial, tight.min_segment_duration_s)
    # Each optimiser stops by its own rule (steps below 1e-7 s here, SLSQP's ftol 1e-12), which
    # another CPU's rounding may meet one iteration sooner or later: the times agree to the
    # distance those rules leave from the optimum (~1e-3 relative), the cost, flat there, to its
    # square (1e-6).
    assert result.cost == pytest.approx(cost, rel=1e-6)
    np.testing.assert_allclose(result.segment_durations, times, rtol=1e-3)
    assert result.cost < 0.99 * result.initial_cost


def test_both_gradients_reach_the_same_times():
    problem = MinSnapProblem(random_path(5, num_waypoints=6))
    initial = proportional_durations(problem.waypoints, 7.0)
    analytic = optimize_segment_durations(problem, initial, SETTINGS)
    numeric = optimize_segment_durations(problem, initial, dataclasses.replace(
        SETTINGS, gradient=FINITE_DIFFERENCE))
    # Both stop at steps below step_tolerance_s (1e-4 s): see test_optimum_matches_an_... above.
    np.testing.assert_allclose(numeric.segment_durations, analytic.segment_durations, rtol=1e-3)
    assert numeric.cost == pytest.approx(analytic.cost, rel=1e-6)
    assert numeric.evaluations > analytic.evaluations


def test_a_symmetric_problem_gives_symmetric_times():
    # Reversed in time, this path is its own mirror image (y -> 1 - y): the optimal times
    # read the same backwards, even from a lopsided start.
    problem = MinSnapProblem([[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [1.5, 0.5, 1.0],
                              [1.0, 1.0, 1.0], [0.0, 1.0, 1.0]])
    initial = np.array([2.5, 0.5, 1.0, 1.5])
    result = optimize_segment_durations(problem, initial,
                                        dataclasses.replace(SETTINGS, step_tolerance_s=1e-8))
    np.testing.assert_allclose(result.segment_durations, result.segment_durations[::-1], rtol=1e-5)
    assert result.segment_durations.sum() == pytest.approx(initial.sum())


def test_the_minimum_segment_time_binds():
    # A 2 cm hop between two 2 m legs wants almost no time; the bound holds it at T_min.
    problem = MinSnapProblem([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 0.02, 0.0],
                              [4.0, 0.02, 0.0]])
    bounded = dataclasses.replace(SETTINGS, min_segment_duration_s=0.5)
    result = optimize_segment_durations(problem, [2.0, 1.0, 2.0], bounded)
    assert result.segment_durations[1] == pytest.approx(0.5, abs=1e-9)
    times, cost = scipy_optimum(problem, np.array([2.0, 1.0, 2.0]), 0.5)
    assert result.cost == pytest.approx(cost, rel=1e-5)


def test_budget_and_iteration_limits_stop_early_with_the_initial_times_kept():
    problem = MinSnapProblem(random_path(3, num_waypoints=5))
    initial = proportional_durations(problem.waypoints, 5.0)
    result = optimize_segment_durations(problem, initial,
                                        dataclasses.replace(SETTINGS, time_budget_s=1e-12))
    assert (result.stop_reason, result.iterations) == (TIME_BUDGET, 0)
    np.testing.assert_array_equal(result.segment_durations, initial)
    result = optimize_segment_durations(problem, initial,
                                        dataclasses.replace(SETTINGS, max_iterations=2))
    assert (result.stop_reason, result.iterations) == (MAX_ITERATIONS, 2)
    assert result.cost < result.initial_cost


def test_a_single_segment_has_nothing_to_optimise():
    problem = MinSnapProblem([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    result = optimize_segment_durations(problem, [2.0], SETTINGS)
    assert result.stop_reason == NOTHING_TO_OPTIMISE
    assert result.cost == result.initial_cost
    np.testing.assert_array_equal(result.segment_durations, [2.0])
