"""Minimum-snap piecewise polynomials through fixed waypoints for given segment durations (pure
core).

The problem (Mellinger & Kumar 2011; Richter, Bry & Roy 2013), per axis independently: segment i
is a 7th-order polynomial over [0, T_i]; minimise the integral of squared snap subject to the
waypoint positions at every knot, continuity of velocity, acceleration and jerk at every interior
knot and end conditions (start velocity, acceleration and jerk given, zero by default; the end ones
zero or free). The seed's literal QP (continuity of velocity and acceleration only) is degenerate:
a C2 cubic spline has zero snap. With jerk continuity too the optimum is unique, and it is C6 at
the interior knots (the stationarity conditions of the free derivatives are the continuity of snap,
crackle and pop), so it is the C6 problem of the literature. Imposing C6 as constraints instead
would leave exactly one feasible point (8n equations for 8n coefficients): nothing to optimise.
The emerging C4..C6 continuity is the tests' certificate of optimality.

Two solvers of the same problem:

- DIRECT (default): Richter's unconstrained form. A 7th-order polynomial is fixed by its position,
  velocity, acceleration and jerk at both ends (a Hermite basis), so the unknowns are the knot
  derivatives; the cost is a sum of 8x8 quadratic forms over consecutive knots, a banded SPD
  system (bandwidth 7) solved by a banded Cholesky in O(n).
- OSQP: the seed's QP over the polynomial coefficients with equality constraints, sparse. About
  20x slower (measured in benchmarks/trajectory.py); a reference. ADMM may fail to converge when
  segment durations differ by 400x; it then raises MinSnapError rather than return a poor answer.

Conditioning: every segment is written in normalised time s = tau / T_i in [0, 1], so the fixed
8x8 matrices are exact rationals of size O(1) and the durations enter only as powers of T_i; the
banded system is equilibrated by its diagonal (Jacobi: condition number ~1e3 with 0.05 s and
20 s segments, 3e13 without); positions enter relative to each segment's start and costs are
computed from the snap coefficients, which avoids cancelling large terms. Segments of 0.05 s and
20 s in one problem keep the knot derivatives to ~1e-12 of their scale
(tests/quad_trajectory/test_minsnap.py).

The optimal cost J(T) has an exact gradient: the knot derivatives are the unknowns and the
constraints do not depend on T, so by the envelope theorem dJ/dT_i is the partial derivative of
segment i's quadratic form at the optimal knot derivatives.
"""
from __future__ import annotations

import dataclasses
import fractions
import functools
import math

import numpy as np
import osqp
import scipy.linalg.lapack
import scipy.sparse as sparse

from quad_model.polynomial import PiecewisePolynomial, derivative_factors

ORDER = 7
NUM_COEFFICIENTS = ORDER + 1
# Derivatives 0..3 (position to jerk) are the knot unknowns of the Hermite basis.
KNOT_DERIVATIVES = 4
SNAP = 4

DIRECT = 'direct'
OSQP = 'osqp'
METHODS = (DIRECT, OSQP)


class MinSnapError(ValueError):
    """The minimum-snap problem is malformed or could not be solved."""


@dataclasses.dataclass(frozen=True, eq=False)
class MinSnapProblem:
    """Waypoints and end conditions of one minimum-snap problem.

    waypoints          (num_waypoints >= 2, num_axes), SI units (m; rad for a yaw axis)
    start_derivatives  (3, num_axes) velocity, acceleration and jerk at t = 0 (default zeros:
                       start at rest); for replanning from a moving state
    free_end           True: velocity, acceleration and jerk at the end are free (optimised);
                       False: zero (stop at the last waypoint)
    """

    waypoints: np.ndarray
    start_derivatives: np.ndarray | None = None
    free_end: bool = False

    def __post_init__(self):
        waypoints = np.array(self.waypoints, dtype=np.float64)
        if waypoints.ndim != 2 or waypoints.shape[0] < 2 or waypoints.shape[1] < 1:
            raise MinSnapError('waypoints must have shape (>= 2, num_axes), '
                               f'got {waypoints.shape}')
        if not np.all(np.isfinite(waypoints)):
            raise MinSnapError('waypoints must be finite')
        if self.start_derivatives is None:
            start = np.zeros((KNOT_DERIVATIVES - 1, waypoints.shape[1]))
        else:
            start = np.array(self.start_derivatives, dtype=np.float64)
        if start.shape != (KNOT_DERIVATIVES - 1, waypoints.shape[1]):
            raise MinSnapError(f'start_derivatives must have shape (3, {waypoints.shape[1]}) '
                               f'(velocity, acceleration, jerk), got {start.shape}')
        if not np.all(np.isfinite(start)):
            raise MinSnapError('start_derivatives must be finite')
        for array in (waypoints, start):
            array.setflags(write=False)
        object.__setattr__(self, 'waypoints', waypoints)
        object.__setattr__(self, 'start_derivatives', start)

    @property
    def num_segments(self) -> int:
        return self.waypoints.shape[0] - 1

    @property
    def num_axes(self) -> int:
        return self.waypoints.shape[1]

    @functools.cached_property
    def fixed_knot_values(self) -> np.ndarray:
        """(num_waypoints, 4, num_axes) knot positions and derivatives with the fixed entries
        (positions, start state, a stopped end) set and the free ones zero."""
        values = np.zeros((self.num_segments + 1, KNOT_DERIVATIVES, self.num_axes))
        values[:, 0] = self.waypoints
        values[0, 1:] = self.start_derivatives
        values.setflags(write=False)
        return values

    @functools.cached_property
    def fixed_end_values(self) -> np.ndarray:
        """fixed_knot_values per segment (n, 8, num_axes), see _segment_end_values."""
        values = _segment_end_values(self.fixed_knot_values)
        values.setflags(write=False)
        return values

    def check_times(self, segment_durations) -> np.ndarray:
        """`segment_durations` as a float array of shape (num_segments,), all finite and > 0."""
        times = np.asarray(segment_durations, dtype=np.float64)
        if times.shape != (self.num_segments,):
            raise MinSnapError(f'{self.num_segments} segments need {self.num_segments} segment '
                               f'times, got shape {times.shape}')
        if not (np.all(np.isfinite(times)) and np.all(times > 0)):
            raise MinSnapError('every segment duration must be finite and > 0')
        return times


@dataclasses.dataclass(frozen=True, eq=False)
class MinSnapSolution:
    """The optimal trajectory for one set of segment durations.

    trajectory  the piecewise polynomial (num_axes axes, order 7)
    costs       (num_axes,) integral of squared snap per axis [unit^2/s^7]
    """

    trajectory: PiecewisePolynomial
    costs: np.ndarray


# ---------------------------------------------------------------------------------------------
# The fixed 8x8 matrices of one segment in normalised time s in [0, 1].

def _hermite_matrix() -> list[list[int]]:
    """A with A @ c = [p(0), p'(0), p''(0), p'''(0), p(1), p'(1), p''(1), p'''(1)] in s."""
    matrix = [[0] * NUM_COEFFICIENTS for _ in range(NUM_COEFFICIENTS)]
    for d in range(KNOT_DERIVATIVES):
        matrix[d][d] = math.factorial(d)
        for k in range(d, NUM_COEFFICIENTS):
            matrix[KNOT_DERIVATIVES + d][k] = math.perm(k, d)
    return matrix


def _snap_cost_matrix() -> list[list[fractions.Fraction]]:
    """Q with c^T Q c = integral over s in [0, 1] of (d^4 p / ds^4)^2."""
    def entry(k: int, j: int) -> fractions.Fraction:
        if k < SNAP or j < SNAP:
            return fractions.Fraction(0)
        return fractions.Fraction(math.perm(k, SNAP) * math.perm(j, SNAP), k + j - 2 * SNAP + 1)

    return [[entry(k, j) for j in range(NUM_COEFFICIENTS)] for k in range(NUM_COEFFICIENTS)]


def _exact_inverse(matrix) -> list[list[fractions.Fraction]]:
    """Inverse of a rational matrix by Gauss-Jordan elimination in exact arithmetic."""
    size = len(matrix)
    identity = [[fractions.Fraction(int(i == j)) for j in range(size)] for i in range(size)]
    rows = [[fractions.Fraction(v) for v in row] + identity[i] for i, row in enumerate(matrix)]
    for column in range(size):
        pivot = next(r for r in range(column, size) if rows[r][column] != 0)
        rows[column], rows[pivot] = rows[pivot], rows[column]
        rows[column] = [v / rows[column][column] for v in rows[column]]
        for r in range(size):
            if r != column and rows[r][column] != 0:
                factor = rows[r][column]
                rows[r] = [a - factor * b for a, b in zip(rows[r], rows[column])]
    return [row[size:] for row in rows]


def _exact_product(a, b) -> list[list[fractions.Fraction]]:
    return [[sum(x * y for x, y in zip(row, column)) for column in zip(*b)] for row in a]


def _as_array(matrix) -> np.ndarray:
    array = np.array([[float(v) for v in row] for row in matrix])
    array.setflags(write=False)
    return array


# Computed in rationals and rounded once: A's condition number is 5e4, a floating-point inverse
# would lose four digits.
_EXACT_HERMITE_INVERSE = _exact_inverse(_hermite_matrix())
_EXACT_SNAP_COST = _snap_cost_matrix()
HERMITE_INVERSE = _as_array(_EXACT_HERMITE_INVERSE)
SNAP_COST = _as_array(_EXACT_SNAP_COST)
# Cost of a segment as a quadratic form of its normalised end derivatives: A^-T Q A^-1.
KNOT_COST = _as_array(_exact_product(
    _exact_product(list(map(list, zip(*_EXACT_HERMITE_INVERSE))), _EXACT_SNAP_COST),
    _EXACT_HERMITE_INVERSE))
# A physical derivative of order d is (normalised one) / T^d, and d tau = T ds, so the physical
# cost matrix is T^(e_k + e_l - 7) * KNOT_COST with e = derivative order of each end value.
_END_ORDERS = np.tile(np.arange(KNOT_DERIVATIVES), 2)
TIME_EXPONENTS = (_END_ORDERS[:, None] + _END_ORDERS[None, :] - (2 * SNAP - 1)).astype(float)
TIME_EXPONENTS.setflags(write=False)
# Rows of A^-1 giving the normalised coefficients 4..7, and Q restricted to them.
_SNAP_ROWS = HERMITE_INVERSE[SNAP:]
_SNAP_BLOCK = SNAP_COST[SNAP:, SNAP:]


def segment_cost_matrices(segment_durations: np.ndarray) -> np.ndarray:
    """(n, 8, 8) physical cost matrices of the segments over [knot i, knot i + 1] derivatives."""
    return segment_durations[:, None, None] ** TIME_EXPONENTS * KNOT_COST


# ---------------------------------------------------------------------------------------------
# DIRECT: banded solve for the free knot derivatives.

BANDWIDTH = 2 * KNOT_DERIVATIVES - 1
_BANDED_CHOLESKY_SOLVE = scipy.linalg.lapack.dpbsv


@dataclasses.dataclass(frozen=True)
class _Layout:
    """Index arrays of the banded system for one (num_segments, free_end), cached."""

    band_index: np.ndarray   # flat index into the (BANDWIDTH + 1, N) band of each (i, k, l)
    upper_k: np.ndarray      # the k <= l entries of an 8x8 segment matrix
    upper_l: np.ndarray
    fixed: np.ndarray        # knot-variable indices fixed by the problem (positions, ends)
    free: np.ndarray
    fixed_band_entries: np.ndarray  # flat band indices of the rows/columns of fixed variables
    band_rows: np.ndarray    # (BANDWIDTH + 1, N) row of the matrix entry each band slot holds


@functools.lru_cache(maxsize=64)
def _layout(num_segments: int, free_end: bool) -> _Layout:
    size = KNOT_DERIVATIVES * (num_segments + 1)
    upper_k, upper_l = np.triu_indices(NUM_COEFFICIENTS)
    # Segment i couples the knot variables 4i .. 4i + 7; entry (r, c), r <= c, of the symmetric
    # matrix lives at band[BANDWIDTH + r - c, c] (LAPACK upper band storage).
    offsets = KNOT_DERIVATIVES * np.arange(num_segments)[:, None]
    rows = BANDWIDTH + upper_k - upper_l
    columns = offsets + upper_l
    band_index = (rows * size + columns).ravel()
    is_fixed = np.zeros((num_segments + 1, KNOT_DERIVATIVES), dtype=bool)
    is_fixed[:, 0] = True          # every position
    is_fixed[0, :] = True          # start velocity, acceleration, jerk given
    if not free_end:
        is_fixed[-1, :] = True
    is_fixed = is_fixed.ravel()
    fixed = np.flatnonzero(is_fixed)
    free = np.flatnonzero(~is_fixed)
    # Every band entry in the row or the column of a fixed variable is replaced by the identity.
    shift = np.arange(BANDWIDTH + 1)
    column_entries = (shift[:, None] * size + fixed[None, :])
    row_columns = fixed[None, :] + shift[:, None]
    row_entries = (BANDWIDTH - shift[:, None]) * size + row_columns
    row_entries = row_entries[row_columns < size]
    fixed_band_entries = np.unique(np.concatenate([column_entries.ravel(), row_entries]))
    # band[q, c] holds entry (c - BANDWIDTH + q, c); the unused top-left corner maps to row 0.
    band_rows = np.maximum(np.arange(size)[None, :] - BANDWIDTH + shift[:, None], 0)
    for array in (band_index, upper_k, upper_l, fixed, free, fixed_band_entries, band_rows):
        array.setflags(write=False)
    return _Layout(band_index, upper_k, upper_l, fixed, free, fixed_band_entries, band_rows)


def _segment_end_values(knots: np.ndarray) -> np.ndarray:
    """(n, 8, num_axes) derivatives 0..3 at the start then the end of every segment, positions
    relative to the segment's start. The cost matrices annihilate a common offset, but with
    absolute positions their quadratic forms would cancel large terms (waypoints metres from the
    origin, a segment centimetres long)."""
    values = np.concatenate([knots[:-1], knots[1:]], axis=1)
    values[:, KNOT_DERIVATIVES] -= values[:, 0]
    values[:, 0] = 0.0
    return values


def _solve_knot_values(problem: MinSnapProblem, matrices: np.ndarray) -> np.ndarray:
    """(num_waypoints, 4, num_axes) optimal knot derivatives for the segment cost matrices."""
    n = problem.num_segments
    layout = _layout(n, problem.free_end)
    size = KNOT_DERIVATIVES * (n + 1)
    flat = problem.fixed_knot_values.reshape(size, problem.num_axes)
    if layout.free.size == 0:
        return problem.fixed_knot_values.copy()
    band = np.bincount(layout.band_index, matrices[:, layout.upper_k, layout.upper_l].ravel(),
                       minlength=(BANDWIDTH + 1) * size)
    # Right-hand side: minus the coupling of the fixed values into every row.
    coupling = np.matmul(matrices, problem.fixed_end_values)
    rhs = np.zeros_like(flat)
    rhs[:-KNOT_DERIVATIVES] -= coupling[:, :KNOT_DERIVATIVES].reshape(-1, problem.num_axes)
    rhs[KNOT_DERIVATIVES:] -= coupling[:, KNOT_DERIVATIVES:].reshape(-1, problem.num_axes)
    # Fixed variables: identity rows and columns, their value on the right-hand side.
    band[layout.fixed_band_entries] = 0.0
    band = band.reshape(BANDWIDTH + 1, size)
    band[BANDWIDTH, layout.fixed] = 1.0
    rhs[layout.fixed] = flat[layout.fixed]
    # Jacobi equilibration: the diagonal spans T^-5 .. T^-1 over knots with very different T.
    diagonal = band[BANDWIDTH]
    if not diagonal.min() > 0.0:  # also catches NaN
        raise MinSnapError('the minimum-snap system is not positive definite '
                           '(segment durations too extreme?)')
    scale = 1.0 / np.sqrt(diagonal)
    band *= scale[layout.band_rows] * scale
    # LAPACK's banded Cholesky directly: scipy's solveh_banded wrapper costs more than the solve
    # for the handful of segments of a typical path (the time optimiser calls this hundreds of
    # times).
    _, scaled, info = _BANDED_CHOLESKY_SOLVE(band, rhs * scale[:, None], lower=0,
                                             overwrite_ab=1, overwrite_b=1)
    if info != 0 or not np.isfinite(scaled).all():
        raise MinSnapError(f'the minimum-snap system could not be factorised (LAPACK info '
                           f'{info}): segment durations too extreme?')
    solution = scaled * scale[:, None]
    solution[layout.fixed] = flat[layout.fixed]  # exact, not round-tripped through the scaling
    return solution.reshape(n + 1, KNOT_DERIVATIVES, problem.num_axes)


def _snap_coefficients(end_values: np.ndarray, segment_durations: np.ndarray):
    """Normalised-time coefficients 4..7 (the ones with snap) of every segment, (n, 4, num_axes),
    and the normalised end values u = (displacement, v T, a T^2, j T^3 at both ends)."""
    normalised = end_values * segment_durations[:, None, None] ** _END_ORDERS[None, :, None]
    return np.matmul(_SNAP_ROWS, normalised), normalised


def _costs(end_values: np.ndarray, segment_durations: np.ndarray) -> np.ndarray:
    """(num_axes,) sum over segments of T^-7 c^T Q c in normalised coefficients c.

    Not as d^T M d over the end values: when a segment is nearly a cubic (a short one between
    long ones) c is a tiny residual and d^T M d would cancel terms 1e10 times larger."""
    snap, _ = _snap_coefficients(end_values, segment_durations)
    quadratic = (snap * np.matmul(_SNAP_BLOCK, snap)).sum(axis=1)
    return segment_durations ** -(2 * SNAP - 1) @ quadratic


def _costs_and_gradient(end_values: np.ndarray, segment_durations: np.ndarray):
    """Costs (num_axes,) and their partial derivatives (num_axes, n) with respect to T_i at fixed
    physical end values: d/dT [T^-7 c^T Q c] with dc/dT = A^-1 (e * u) / T."""
    snap, normalised = _snap_coefficients(end_values, segment_durations)
    weights = segment_durations ** -(2 * SNAP - 1)
    weighted = np.matmul(_SNAP_BLOCK, snap)
    quadratic = (snap * weighted).sum(axis=1)
    rates = np.matmul(_SNAP_ROWS, normalised * _END_ORDERS[None, :, None])
    cross = (rates * weighted).sum(axis=1)
    gradient = (weights / segment_durations)[:, None] * (-(2 * SNAP - 1) * quadratic + 2.0 * cross)
    return weights @ quadratic, gradient.T


def _coefficients(knots: np.ndarray, end_values: np.ndarray, segment_durations: np.ndarray
                  ) -> np.ndarray:
    """(n, num_axes, 8) physical coefficients (lowest order first) from the end derivatives."""
    normalised = end_values * segment_durations[:, None, None] ** _END_ORDERS[None, :, None]
    unit = np.einsum('kl,ila->iak', HERMITE_INVERSE, normalised)
    physical = unit * segment_durations[:, None, None] ** -np.arange(NUM_COEFFICIENTS)
    physical[:, :, 0] = knots[:-1, 0]  # end_values hold positions relative to the start
    return physical


def min_snap_cost(problem: MinSnapProblem, segment_durations,
                  gradient: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
    """Optimal cost per axis (num_axes,) and, if asked, its exact gradient (num_axes, n) with
    respect to the segment durations [unit^2/s^8] (DIRECT solver)."""
    return optimal_cost(problem, problem.check_times(segment_durations), gradient)


def optimal_cost(problem: MinSnapProblem, times: np.ndarray,
                 gradient: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
    """min_snap_cost without the argument checks, for the time optimiser's inner loop: `times`
    must be a float64 array (num_segments,) of finite values > 0."""
    end_values = _segment_end_values(_solve_knot_values(problem, segment_cost_matrices(times)))
    if not gradient:
        return _costs(end_values, times), None
    return _costs_and_gradient(end_values, times)


def _solve_direct(problem: MinSnapProblem, times: np.ndarray) -> MinSnapSolution:
    matrices = segment_cost_matrices(times)
    knots = _solve_knot_values(problem, matrices)
    end_values = _segment_end_values(knots)
    trajectory = PiecewisePolynomial(times, _coefficients(knots, end_values, times))
    return MinSnapSolution(trajectory, _costs(end_values, times))


# ---------------------------------------------------------------------------------------------
# OSQP: the seed's QP over the polynomial coefficients with equality constraints.

# Every constraint is an equality, so the active set that polishing needs is known from the start:
# ADMM has only to come near the optimum, and polishing (a KKT solve on the active set, which needs
# a small regularisation to succeed) then refines to ~1e-12. ADMM is therefore run to a moderate
# tolerance and a result is taken only when its polish succeeded. Run to 1e-6, ADMM stalled at
# 'solved inaccurate' after the full iteration budget on 19 of 900 random problems (the axes of
# 300 problems of 1 to 8 segments of 0.3 to 4 s), and which ones depended on the inputs' last bit
# (another CPU's rounding of the segment times); run to 1e-5, 1e-4 or 1e-3 it solved all 900
# within 175 iterations. 1e-4 keeps a factor 10 from both the stall and the loosest that converged.
OSQP_TOLERANCE = 1e-4
OSQP_MAX_ITERATIONS = 100_000
# OSQP's info.status_polish: 1 when the polished solution replaced the ADMM iterate.
OSQP_POLISH_SUCCEEDED = 1
OSQP_POLISH_REGULARISATION = 1e-10
OSQP_POLISH_REFINEMENT_ITERATIONS = 20
# Continuity at interior knots of velocity, acceleration and jerk; snap, crackle and pop come
# out continuous at the optimum (see the module docstring).
CONTINUITY_DERIVATIVES = np.arange(1, KNOT_DERIVATIVES)
# Variables y_i = c_i / T_i^3.5 (c_i: coefficients in normalised time) make every segment's cost
# the same y_i^T Q y_i instead of T_i^-7 c_i^T Q c_i, whose range (1e18 for 0.05 s and 20 s
# segments) stalls ADMM; the durations then sit in the constraint rows, which are equilibrated.
VARIABLE_TIME_EXPONENT = (2 * SNAP - 1) / 2


def _unit_derivative_rows(at_end: bool) -> np.ndarray:
    """(8, 8) row d: derivative d in s of the unit polynomial at s = 0 or s = 1."""
    rows = np.zeros((NUM_COEFFICIENTS, NUM_COEFFICIENTS))
    for d in range(NUM_COEFFICIENTS):
        factors = derivative_factors(ORDER, d)
        if at_end:
            rows[d] = factors
        else:
            rows[d, d] = factors[d]
    return rows


_AT_START = _unit_derivative_rows(False)
_AT_END = _unit_derivative_rows(True)


def _block_rows(segments: np.ndarray, vectors: np.ndarray):
    """COO parts of constraint rows, row k touching the coefficients of segments[k]."""
    rows = np.repeat(np.arange(segments.size), NUM_COEFFICIENTS)
    columns = (segments[:, None] * NUM_COEFFICIENTS + np.arange(NUM_COEFFICIENTS)).ravel()
    return rows, columns, vectors.ravel()


def _osqp_constraints(problem: MinSnapProblem, times: np.ndarray):
    """(A, b): A @ c = b over the normalised coefficients c (segment-major), b per axis."""
    n = problem.num_segments
    segments = np.arange(n)
    derivatives = np.arange(1, KNOT_DERIVATIVES)
    blocks = [  # (segments, coefficient vectors, right-hand sides (rows, num_axes))
        (segments, np.broadcast_to(_AT_START[0], (n, NUM_COEFFICIENTS)), problem.waypoints[:-1]),
        (segments, np.broadcast_to(_AT_END[0], (n, NUM_COEFFICIENTS)), problem.waypoints[1:]),
        (np.zeros(derivatives.size, dtype=int), _AT_START[derivatives],
         problem.start_derivatives * times[0] ** derivatives[:, None]),
    ]
    if not problem.free_end:
        blocks.append((np.full(derivatives.size, n - 1), _AT_END[derivatives],
                       np.zeros((derivatives.size, problem.num_axes))))
    parts, rhs, count = [], [], 0
    for block_segments, vectors, values in blocks:
        rows, columns, entries = _block_rows(block_segments, vectors)
        parts.append((rows + count, columns, entries))
        rhs.append(values)
        count += block_segments.size
    # Continuity: T_i^-d p_i^(d)(1) - T_(i+1)^-d p_(i+1)^(d)(0) = 0 for d = 1..3.
    left = np.repeat(segments[:-1], CONTINUITY_DERIVATIVES.size)
    orders = np.tile(CONTINUITY_DERIVATIVES, n - 1)
    for segment, unit_rows, sign in ((left, _AT_END, 1.0), (left + 1, _AT_START, -1.0)):
        vectors = sign * unit_rows[orders] * (times[segment] ** -orders.astype(float))[:, None]
        rows, columns, entries = _block_rows(segment, vectors)
        parts.append((rows + count, columns, entries))
    rhs.append(np.zeros((left.size, problem.num_axes)))
    count += left.size
    rows, columns, entries = (np.concatenate(part) for part in zip(*parts))
    matrix = sparse.csr_matrix((entries, (rows, columns)), shape=(count, n * NUM_COEFFICIENTS))
    return matrix, np.concatenate(rhs)


def _osqp_polished(info) -> bool:
    """ADMM stopped near the optimum and the KKT solve of the (all-equality) active set took
    over: then the solution is accurate whether ADMM reported 'solved' or 'solved inaccurate'."""
    near = info.status_val in (osqp.SolverStatus.OSQP_SOLVED,
                               osqp.SolverStatus.OSQP_SOLVED_INACCURATE)
    return near and info.status_polish == OSQP_POLISH_SUCCEEDED


def _solve_osqp(problem: MinSnapProblem, times: np.ndarray) -> MinSnapSolution:
    n = problem.num_segments
    variable_scale = np.repeat(times ** VARIABLE_TIME_EXPONENT, NUM_COEFFICIENTS)
    constraints, rhs = _osqp_constraints(problem, times)
    constraints = constraints @ sparse.diags(variable_scale)
    row_scale = 1.0 / abs(constraints).max(axis=1).toarray().ravel()
    constraints = (sparse.diags(row_scale) @ constraints).tocsc()
    constraints.eliminate_zeros()
    rhs = rhs * row_scale[:, None]
    # OSQP minimises 1/2 y^T P y and reads only the upper triangle of P.
    hessian = sparse.block_diag([sparse.triu(2.0 * SNAP_COST)] * n, format='csc')
    solver = osqp.OSQP()
    solver.setup(hessian, np.zeros(n * NUM_COEFFICIENTS), constraints, rhs[:, 0], rhs[:, 0],
                 eps_abs=OSQP_TOLERANCE, eps_rel=OSQP_TOLERANCE, max_iter=OSQP_MAX_ITERATIONS,
                 polishing=True, delta=OSQP_POLISH_REGULARISATION,
                 polish_refine_iter=OSQP_POLISH_REFINEMENT_ITERATIONS, verbose=False)
    unit = np.empty((n, problem.num_axes, NUM_COEFFICIENTS))
    costs = np.empty(problem.num_axes)
    for axis in range(problem.num_axes):
        solver.update(l=rhs[:, axis], u=rhs[:, axis])
        result = solver.solve(raise_error=False)
        if not _osqp_polished(result.info):
            raise MinSnapError(f'OSQP did not solve the minimum-snap QP: {result.info.status} '
                               f'after {result.info.iter} iterations, polish status '
                               f'{result.info.status_polish}')
        scaled = result.x.reshape(n, NUM_COEFFICIENTS)
        costs[axis] = np.einsum('ik,kl,il->', scaled, SNAP_COST, scaled)
        unit[:, axis] = scaled * variable_scale.reshape(n, NUM_COEFFICIENTS)
    physical = unit * times[:, None, None] ** -np.arange(NUM_COEFFICIENTS)
    return MinSnapSolution(PiecewisePolynomial(times, physical), costs)


def solve_min_snap(problem: MinSnapProblem, segment_durations, method: str = DIRECT
                   ) -> MinSnapSolution:
    """The minimum-snap trajectory of `problem` with the given segment durations [s]."""
    times = problem.check_times(segment_durations)
    if method == DIRECT:
        return _solve_direct(problem, times)
    if method == OSQP:
        return _solve_osqp(problem, times)
    raise MinSnapError(f'unknown min-snap method {method!r}; known: {", ".join(METHODS)}')


def snap_cost_by_quadrature(trajectory: PiecewisePolynomial, points_per_segment: int = 8
                            ) -> np.ndarray:
    """(num_axes,) integral of squared snap by Gauss-Legendre quadrature (exact for order 7:
    snap^2 has degree 6 per segment); an independent check of the analytic cost."""
    nodes, weights = np.polynomial.legendre.leggauss(points_per_segment)
    starts = trajectory.breakpoints[:-1]
    half = trajectory.segment_durations / 2
    times = starts[:, None] + half[:, None] * (nodes[None, :] + 1.0)
    # The nodes lie strictly inside each segment, never on a join.
    snap = trajectory.evaluate(times, SNAP)
    return np.einsum('i,j,ija->a', half, weights, snap ** 2)
