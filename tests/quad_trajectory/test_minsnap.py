"""Minimum-snap solver: constraints, optimality (C6 at the joins), cost, gradient, OSQP vs direct,
conditioning with very different segment durations, and errors."""
import math

import numpy as np
import numpy.polynomial.polynomial as polynomial
import pytest
import scipy.integrate
from hypothesis import given, settings
from hypothesis import strategies as st

from quad_trajectory.minsnap import (DIRECT, HERMITE_INVERSE, OSQP, MinSnapError, MinSnapProblem,
                                     min_snap_cost, snap_cost_by_quadrature, solve_min_snap)
from tests.numerics import EPS, assert_within

SEEDS = st.integers(0, 2**31 - 1)
PROPERTY = settings(max_examples=20, derandomize=True, deadline=None)


def random_problem(seed: int, free_end: bool = False, moving_start: bool = False,
                   time_range=(0.3, 4.0), num_axes: int = 3):
    rng = np.random.default_rng(seed)
    num_segments = int(rng.integers(1, 9))
    waypoints = rng.uniform(-3.0, 3.0, (num_segments + 1, num_axes))
    start = rng.normal(size=(3, num_axes)) if moving_start else None
    times = rng.uniform(*time_range, num_segments)
    return MinSnapProblem(waypoints, start, free_end), times


def one_sided_derivatives(trajectory, derivative: int):
    """(left limits at the interior joins, right limits there), from the segment polynomials."""
    joins = range(trajectory.num_segments - 1)

    def value(segment, tau):
        return polynomial.polyval(tau, polynomial.polyder(trajectory.coefficients[segment].T,
                                                          derivative))

    left = np.array([value(i, trajectory.segment_durations[i]) for i in joins])
    right = np.array([value(i + 1, 0.0) for i in joins])
    return left.reshape(-1, trajectory.num_axes), right.reshape(-1, trajectory.num_axes)


def normalised_end_values(trajectory) -> np.ndarray:
    """(num_segments, num_axes, 8) every segment's end values in normalised time: displacement
    0, v T, a T^2, j T^3 at its start, then displacement, v T, a T^2, j T^3 at its end."""
    durations = trajectory.segment_durations
    out = np.empty((trajectory.num_segments, trajectory.num_axes, 8))
    for i, duration in enumerate(durations):
        axes = trajectory.coefficients[i].T
        for d in range(4):
            derivative = polynomial.polyder(axes, d) if d else axes
            out[i, :, d] = polynomial.polyval(0.0, derivative) * duration ** d
            out[i, :, 4 + d] = polynomial.polyval(duration, derivative) * duration ** d
        out[i, :, 4] -= out[i, :, 0]
        out[i, :, 0] = 0.0
    return out


# The rounding of a trajectory's values. A segment's d-th derivative at tau sums the terms
# perm(k, d) c_k tau^(k-d), whose normalised coefficients are A^-1 u (u: the normalised end values;
# 8-term dot products, 8 eps), scaled by T^-k (2 eps) and summed by Horner (2 x 8 eps): it is
# carried to 26 eps S_d, where S_d = sum_k perm(k, d) (|A^-1| |u|)_k / T^d is the size of those
# terms. The jumps of derivatives 1..3 at a join are that rounding (both sides share the knot
# values); those of 4..6 are the gradient of the cost at the solved knot values, the residual of a
# backward-stable Cholesky solve, of the same size and not amplified by the condition number
# (which reaches 5e9 for 0.05 s beside 20 s segments). A waypoint is met exactly at the start and
# the interior knots (the constant coefficient is the waypoint) and to 26 eps S_0 at the end.
# TERM_ROUNDING = 32 eps. Seen over 340 problems (the random and extreme ones below), four OpenBLAS
# kernels, generic numba code and 1 and 2 BLAS threads: at most 1 eps S_d.
TERM_ROUNDING = 32 * EPS


def term_scale(trajectory, derivative: int) -> np.ndarray:
    """(num_segments, num_axes) S_d: the size of the terms summed into each segment's
    derivative-th derivative."""
    spread = np.einsum('kl,ial->iak', np.abs(HERMITE_INVERSE),
                       np.abs(normalised_end_values(trajectory)))
    factors = np.array([math.perm(k, derivative) for k in range(8)], dtype=float)
    return (spread * factors).sum(axis=2) / trajectory.segment_durations[:, None] ** derivative


def waypoint_tolerance(trajectory) -> np.ndarray:
    """(num_waypoints, num_axes) bound on |trajectory(knot) - waypoint|, see TERM_ROUNDING."""
    tolerance = np.zeros((trajectory.num_segments + 1, trajectory.num_axes))
    tolerance[-1] = TERM_ROUNDING * term_scale(trajectory, 0)[-1]
    return tolerance


def assert_waypoints_met(trajectory, waypoints):
    error = np.abs(trajectory.evaluate(trajectory.breakpoints) - waypoints)
    assert_within(error, waypoint_tolerance(trajectory), 'waypoints against their rounding')


def assert_continuous(trajectory, derivatives):
    """Left and right limits agree at every join within the rounding of the two segments meeting
    there (a 0.05 s segment's terms dwarf a 20 s one's by 1e8), see TERM_ROUNDING."""
    for d in derivatives:
        left, right = one_sided_derivatives(trajectory, d)
        scale = term_scale(trajectory, d)
        assert_within(np.abs(left - right), TERM_ROUNDING * np.maximum(scale[:-1], scale[1:]),
                      f'derivative {d}: the jumps at the joins')


def assert_end_values(trajectory, at_end: bool, derivatives, expected):
    """The derivatives at the start or the end equal `expected` (len(derivatives), num_axes)
    within their rounding (TERM_ROUNDING)."""
    values = end_derivatives(trajectory, at_end)
    segment = -1 if at_end else 0
    for row, d in enumerate(derivatives):
        assert_within(np.abs(values[d] - expected[row]),
                      TERM_ROUNDING * term_scale(trajectory, d)[segment],
                      f'derivative {d} at the {"end" if at_end else "start"}')


def end_derivatives(trajectory, at_end: bool) -> np.ndarray:
    t = trajectory.duration if at_end else 0.0
    return trajectory.evaluate_derivatives(t, 6)


@PROPERTY
@given(SEEDS, st.booleans(), st.booleans())
def test_waypoints_are_hit_and_derivatives_1_to_6_are_continuous(seed, free_end, moving_start):
    problem, times = random_problem(seed, free_end, moving_start)
    trajectory = solve_min_snap(problem, times).trajectory
    assert_waypoints_met(trajectory, problem.waypoints)
    # 1..3 are constraints; 4..6 are the optimality conditions of the free knot derivatives.
    assert_continuous(trajectory, range(1, 7))


@PROPERTY
@given(SEEDS, st.booleans())
def test_end_conditions_hold(seed, moving_start):
    problem, times = random_problem(seed, moving_start=moving_start)
    trajectory = solve_min_snap(problem, times).trajectory
    assert_end_values(trajectory, False, range(1, 4), problem.start_derivatives)
    assert_end_values(trajectory, True, range(1, 4), np.zeros((3, problem.num_axes)))


@PROPERTY
@given(SEEDS)
def test_a_free_end_has_the_natural_boundary_conditions(seed):
    # With velocity, acceleration and jerk free at the end, optimality makes snap, crackle and
    # pop vanish there (the boundary terms of the first variation).
    problem, times = random_problem(seed, free_end=True)
    trajectory = solve_min_snap(problem, times).trajectory
    # Zero within the rounding of the solve's residual (TERM_ROUNDING).
    assert_end_values(trajectory, True, range(4, 7), np.zeros((3, problem.num_axes)))
    free_cost = solve_min_snap(problem, times).costs.sum()
    stopped = MinSnapProblem(problem.waypoints, problem.start_derivatives, free_end=False)
    # A relaxation's optimum is never higher; 1e-12 allows the costs' own rounding (sums of
    # squares of the snap coefficients, a few hundred eps relative).
    assert free_cost <= solve_min_snap(stopped, times).costs.sum() * (1 + 1e-12)


@PROPERTY
@given(SEEDS, st.booleans())
def test_analytic_cost_equals_quadrature_of_snap_squared(seed, free_end):
    problem, times = random_problem(seed, free_end)
    solution = solve_min_snap(problem, times)
    np.testing.assert_allclose(snap_cost_by_quadrature(solution.trajectory), solution.costs,
                               rtol=1e-9)


def test_cost_equals_adaptive_quadrature():
    # Independent of the Gauss-Legendre helper: scipy's adaptive quadrature, segment by segment.
    problem, times = random_problem(7)
    solution = solve_min_snap(problem, times)
    trajectory = solution.trajectory
    breakpoints = trajectory.breakpoints
    for axis in range(problem.num_axes):
        total = sum(scipy.integrate.quad(
            lambda t: trajectory.evaluate(t, 4)[axis] ** 2, breakpoints[i], breakpoints[i + 1],
            epsabs=0, epsrel=1e-12)[0] for i in range(trajectory.num_segments))
        assert total == pytest.approx(solution.costs[axis], rel=1e-9)


def test_single_rest_to_rest_segment_is_the_known_septic():
    # p(s) = L (35 s^4 - 84 s^5 + 70 s^6 - 20 s^7), cost 100800 L^2 / T^7.
    length, duration = 2.0, 1.5
    solution = solve_min_snap(MinSnapProblem([[0.0], [length]]), [duration])
    unit = np.array([0, 0, 0, 0, 35, -84, 70, -20]) * length
    np.testing.assert_allclose(solution.trajectory.coefficients[0, 0],
                               unit / duration ** np.arange(8), rtol=1e-12, atol=1e-12)
    assert solution.costs[0] == pytest.approx(100800 * length ** 2 / duration ** 7, rel=1e-12)


@PROPERTY
@given(SEEDS, st.booleans(), st.booleans())
def test_osqp_and_direct_solve_agree(seed, free_end, moving_start):
    problem, times = random_problem(seed, free_end, moving_start)
    direct = solve_min_snap(problem, times, DIRECT)
    qp = solve_min_snap(problem, times, OSQP)
    np.testing.assert_allclose(qp.costs, direct.costs, rtol=1e-6, atol=1e-9)
    t = np.linspace(0.0, direct.trajectory.duration, 200)
    scale = np.abs(problem.waypoints).max()
    np.testing.assert_allclose(qp.trajectory.evaluate(t), direct.trajectory.evaluate(t),
                               atol=1e-5 * scale)


@PROPERTY
@given(SEEDS, st.booleans())
def test_analytic_gradient_matches_finite_differences(seed, moving_start):
    problem, times = random_problem(seed, moving_start=moving_start)
    costs, gradient = min_snap_cost(problem, times, gradient=True)
    assert gradient.shape == (problem.num_axes, problem.num_segments)
    for i in range(problem.num_segments):
        step = 1e-5 * times[i]
        plus, minus = times.copy(), times.copy()
        plus[i] += step
        minus[i] -= step
        numeric = (min_snap_cost(problem, plus)[0] - min_snap_cost(problem, minus)[0]) / (2 * step)
        np.testing.assert_allclose(gradient[:, i], numeric, rtol=1e-5,
                                   atol=1e-7 * np.abs(gradient).max())


@PROPERTY
@given(SEEDS)
def test_gradient_obeys_the_homogeneity_of_the_rest_to_rest_cost(seed):
    # J(a T) = a^-7 J(T) from rest to rest, so by Euler's theorem sum_i T_i dJ/dT_i = -7 J.
    problem, times = random_problem(seed)
    costs, gradient = min_snap_cost(problem, times, gradient=True)
    np.testing.assert_allclose(gradient @ times, -7.0 * costs, rtol=1e-9)


def test_cost_matches_the_solution():
    problem, times = random_problem(3, free_end=True, moving_start=True)
    np.testing.assert_allclose(min_snap_cost(problem, times)[0],
                               solve_min_snap(problem, times).costs, rtol=1e-12)


EXTREME_TIMES = [[0.05, 20.0, 1.0], [20.0, 0.05, 20.0], [0.05, 0.05, 20.0, 20.0],
                 [20.0, 1.0, 0.05]]


def check_accurate_solution(problem, times):
    solution = solve_min_snap(problem, times)
    trajectory = solution.trajectory
    assert_waypoints_met(trajectory, problem.waypoints)
    assert_continuous(trajectory, range(1, 7))
    # The cost of a nearly cubic 0.05 s segment is a residual of its coefficients' rounding.
    np.testing.assert_allclose(snap_cost_by_quadrature(trajectory), solution.costs, rtol=1e-7)
    return solution


@pytest.mark.parametrize('times', EXTREME_TIMES)
@pytest.mark.parametrize('free_end', [False, True])
def test_segments_of_0_05_s_and_20_s_at_about_1_m_per_s_solve_accurately(times, free_end):
    rng = np.random.default_rng(len(times))
    steps = rng.normal(size=(len(times), 3))
    steps *= (np.asarray(times) / np.linalg.norm(steps, axis=1))[:, None]
    waypoints = np.vstack([np.zeros(3), np.cumsum(steps, axis=0)])
    check_accurate_solution(MinSnapProblem(waypoints, free_end=free_end), times)


@pytest.mark.parametrize('times', EXTREME_TIMES)
def test_segments_of_0_05_s_and_20_s_with_arbitrary_waypoints_solve_accurately(times):
    # A metre in 0.05 s forces accelerations of 1e4 m/s^2 that the 20 s neighbours must absorb:
    # absurd flying, still a well-posed problem that must be solved correctly.
    rng = np.random.default_rng(len(times))
    check_accurate_solution(MinSnapProblem(rng.uniform(-2.0, 2.0, (len(times) + 1, 3))), times)


def test_osqp_either_agrees_or_raises_on_extreme_times():
    # ADMM may not converge when segment durations differ by 400x; it must then say so.
    rng = np.random.default_rng(1)
    problem = MinSnapProblem(rng.uniform(-2.0, 2.0, (4, 2)))
    times = [20.0, 0.05, 20.0]
    direct = solve_min_snap(problem, times)
    try:
        qp = solve_min_snap(problem, times, OSQP)
    except MinSnapError as error:
        assert 'OSQP' in str(error)
    else:
        np.testing.assert_allclose(qp.costs, direct.costs, rtol=1e-5)


def test_yaw_axis_and_one_axis_problems():
    problem = MinSnapProblem([[0.0, 0.0, 1.0, 0.0], [1.0, 0.0, 1.0, math.pi / 2],
                              [1.0, 1.0, 1.5, math.pi]])
    solution = solve_min_snap(problem, [1.0, 1.0])
    assert solution.trajectory.num_axes == 4 and solution.costs.shape == (4,)
    one = solve_min_snap(MinSnapProblem([[0.0], [1.0], [0.0]]), [1.0, 1.0])
    # Symmetric out-and-back: velocity zero at the turn.
    assert one.trajectory.evaluate(1.0, 1)[0] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize('waypoints, message', [
    ([[0.0, 0.0, 0.0]], 'shape'),
    ([0.0, 1.0], 'shape'),
    ([[0.0, 0.0, 0.0], [1.0, math.nan, 0.0]], 'finite'),
    ([[0.0, 0.0, 0.0], [1.0, math.inf, 0.0]], 'finite'),
])
def test_bad_waypoints_are_rejected(waypoints, message):
    with pytest.raises(MinSnapError, match=message):
        MinSnapProblem(waypoints)


def test_bad_start_derivatives_and_times_are_rejected():
    waypoints = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]
    with pytest.raises(MinSnapError, match='start_derivatives'):
        MinSnapProblem(waypoints, start_derivatives=np.zeros((2, 3)))
    with pytest.raises(MinSnapError, match='finite'):
        MinSnapProblem(waypoints, start_derivatives=np.full((3, 3), math.nan))
    problem = MinSnapProblem(waypoints)
    for times in ([1.0], [1.0, 0.0], [1.0, -2.0], [1.0, math.nan]):
        with pytest.raises(MinSnapError):
            solve_min_snap(problem, times)
    with pytest.raises(MinSnapError, match='unknown'):
        solve_min_snap(problem, [1.0, 1.0], method='cvxopt')
