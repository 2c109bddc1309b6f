"""Segment-time optimisation at fixed total time (pure core; the seed's section 3.3, done right).

Minimise J(T) = sum over the position axes of the optimal min-snap cost for segment durations T,
subject to sum(T) = total (fixed) and T_i >= T_min. The seed's constrained gradient descent moves
along the directions g_i (1 at i, -1/(m-1) elsewhere), which keep the sum fixed; the directional
derivatives grad J . g_i equal m/(m-1) times the projected gradient P grad J (P removes the
mean), so the descent direction is the projected gradient. Here each trial point is the
projection of T - alpha * grad onto {sum T = total, T >= T_min} (the bound constraints stay
satisfied without clipping), alpha starts from the Barzilai-Borwein step of the last two
iterates and is halved until the Armijo condition along the projection arc holds.

Gradients: ANALYTIC is the exact dJ/dT from the direct solver (minsnap.optimal_cost); the
FINITE_DIFFERENCE option is the seed's, central differences of J along each g_i.
"""
from __future__ import annotations

import dataclasses
import time

import numpy as np

from quad_trajectory.config import ANALYTIC, FINITE_DIFFERENCE, TimeOptimizationSettings
from quad_trajectory.minsnap import MinSnapProblem, optimal_cost

POSITION_AXES = 3

CONVERGED = 'step_tolerance'
MAX_ITERATIONS = 'max_iterations'
TIME_BUDGET = 'time_budget'
NO_DECREASE = 'no_decrease'
NOTHING_TO_OPTIMISE = 'single_segment'


@dataclasses.dataclass(frozen=True)
class TimeOptimizationResult:
    """Outcome of optimize_segment_durations.

    segment_durations  [s] (n,) the best times found (sum = the initial total)
    initial_cost   J at the initial times [m^2/s^7], sum over x, y, z
    cost           J at segment_durations (never above initial_cost)
    iterations     accepted descent steps
    evaluations    min-snap solves (cost, with or without gradient)
    wall_time_s    [s]
    stop_reason    CONVERGED, MAX_ITERATIONS, TIME_BUDGET, NO_DECREASE or NOTHING_TO_OPTIMISE
    """

    segment_durations: np.ndarray
    initial_cost: float
    cost: float
    iterations: int
    evaluations: int
    wall_time_s: float
    stop_reason: str


def project_onto_times(values: np.ndarray, total: float, minimum: float) -> np.ndarray:
    """Euclidean projection of `values` onto {T : sum(T) = total, T_i >= minimum}.

    The shifted simplex projection (sort-based, O(m log m)); total >= m * minimum required."""
    shifted = values - minimum
    budget = total - minimum * values.size
    ordered = np.sort(shifted)[::-1]
    partial = np.cumsum(ordered) - budget
    ranks = np.arange(1, values.size + 1)
    last = np.flatnonzero(ordered - partial / ranks > 0)[-1]
    threshold = partial[last] / (last + 1)
    return np.maximum(shifted - threshold, 0.0) + minimum


def seed_directions(num_segments: int) -> np.ndarray:
    """(m, m) row i is the seed's g_i: 1 at i and -1/(m-1) elsewhere (sum zero)."""
    directions = np.full((num_segments, num_segments), -1.0 / (num_segments - 1))
    np.fill_diagonal(directions, 1.0)
    return directions


class _Objective:
    """J and a gradient whose projection onto sum-zero is exact (ANALYTIC) or approximate."""

    def __init__(self, problem: MinSnapProblem, settings: TimeOptimizationSettings):
        self.problem = problem
        self.settings = settings
        self.axes = slice(0, min(POSITION_AXES, problem.num_axes))
        self.evaluations = 0
        self.directions = (seed_directions(problem.num_segments)
                           if problem.num_segments > 1 else None)

    def cost(self, times: np.ndarray) -> float:
        self.evaluations += 1
        return float(optimal_cost(self.problem, times)[0][self.axes].sum())

    def trial(self, times: np.ndarray) -> tuple[float, np.ndarray | None]:
        """J at a line-search trial point, with the analytic gradient (nearly free: the same
        solve) or None (finite differences are computed only for the accepted point)."""
        if self.settings.gradient == ANALYTIC:
            return self.cost_and_gradient(times)
        return self.cost(times), None

    def cost_and_gradient(self, times: np.ndarray) -> tuple[float, np.ndarray]:
        if self.settings.gradient == ANALYTIC:
            self.evaluations += 1
            costs, gradient = optimal_cost(self.problem, times, gradient=True)
            return float(costs[self.axes].sum()), gradient[self.axes].sum(axis=0)
        if self.settings.gradient == FINITE_DIFFERENCE:
            return self.cost(times), self.finite_difference_gradient(times)
        raise ValueError(f'unknown gradient {self.settings.gradient!r}')

    def finite_difference_gradient(self, times: np.ndarray) -> np.ndarray:
        """(m-1)/m times the central-difference directional derivatives along the g_i: the
        projected gradient, which is all the projection step uses (P(x + c 1) = P(x))."""
        m = times.size
        step = self.settings.finite_difference_step * times.min()
        derivatives = np.array([
            (self.cost(times + step * g) - self.cost(times - step * g)) / (2.0 * step)
            for g in self.directions])
        return derivatives * (m - 1) / m


def optimize_segment_durations(problem: MinSnapProblem, initial_times,
                               settings: TimeOptimizationSettings) -> TimeOptimizationResult:
    """Segment times minimising the snap cost of `problem` at the total of `initial_times`.

    If an initial time is already below settings.min_segment_duration_s, that smaller value is the
    bound (the optimiser never makes the start infeasible)."""
    started = time.perf_counter()
    times = problem.check_times(initial_times).copy()
    objective = _Objective(problem, settings)
    total = float(times.sum())
    minimum = min(settings.min_segment_duration_s, float(times.min()))
    if times.size < 2:
        cost = objective.cost(times)
        return TimeOptimizationResult(times, cost, cost, 0, objective.evaluations,
                                      time.perf_counter() - started, NOTHING_TO_OPTIMISE)
    cost, gradient = objective.cost_and_gradient(times)
    initial_cost = cost
    step = _first_step(times, gradient, settings)
    previous = None
    iterations, reason = 0, MAX_ITERATIONS
    while iterations < settings.max_iterations:
        if time.perf_counter() - started > settings.time_budget_s:
            reason = TIME_BUDGET
            break
        if previous is not None:
            step = _spectral_step(times - previous[0], gradient - previous[1], step)
        accepted = _line_search(objective, times, cost, gradient, step, total, minimum, settings)
        if accepted is None:
            reason = NO_DECREASE
            break
        new_times, step, cost, new_gradient = accepted
        moved = float(np.abs(new_times - times).max())
        previous = (times, gradient)
        times = new_times
        gradient = (objective.finite_difference_gradient(times) if new_gradient is None
                    else new_gradient)
        iterations += 1
        if moved < settings.step_tolerance_s:
            reason = CONVERGED
            break
    return TimeOptimizationResult(times, initial_cost, cost, iterations, objective.evaluations,
                                  time.perf_counter() - started, reason)


def _projected(gradient: np.ndarray) -> np.ndarray:
    return gradient - gradient.mean()


def _first_step(times: np.ndarray, gradient: np.ndarray,
                settings: TimeOptimizationSettings) -> float:
    """Step length whose move along the projected gradient changes the times by at most
    initial_step_fraction of the mean segment duration (the gradient's scale is arbitrary: J grows
    like T^-7)."""
    largest = float(np.abs(_projected(gradient)).max())
    if largest == 0.0:
        return 1.0
    return settings.initial_step_fraction * float(times.mean()) / largest


def _spectral_step(moved: np.ndarray, change: np.ndarray, fallback: float) -> float:
    """Barzilai-Borwein step s.s / s.y on the projected gradients; the last step if the
    curvature estimate is not positive."""
    curvature = float(moved @ _projected(change))
    if curvature <= 0.0:
        return fallback
    return float(moved @ moved) / curvature


def _line_search(objective: _Objective, times: np.ndarray, cost: float, gradient: np.ndarray,
                 step: float, total: float, minimum: float, settings: TimeOptimizationSettings):
    """(new times, step, cost, gradient or None) satisfying Armijo along the projection arc,
    or None when no step decreases the cost."""
    for _ in range(settings.max_backtracks + 1):
        trial = project_onto_times(times - step * gradient, total, minimum)
        moved = trial - times
        decrease = float(gradient @ moved)
        if decrease >= 0.0:
            return None  # at a stationary point of the constrained problem
        trial_cost, trial_gradient = objective.trial(trial)
        if trial_cost <= cost + settings.sufficient_decrease * decrease:
            return trial, step, trial_cost, trial_gradient
        step *= settings.backtracking_factor
    return None
