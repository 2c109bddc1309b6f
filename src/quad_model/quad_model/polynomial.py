"""Piecewise polynomials in time: the trajectory type shared by the trajectory server, the
controller and the tools.

Coefficient convention (the one quad_msgs/PolynomialTrajectory carries): segment i covers
[t_i, t_i + segment_durations[i]], and within it, with tau = t - t_i in seconds,

    axis_a(tau) = sum_k coefficients[i, a, k] * tau^k      (lowest order first).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

AXES_XYZ_YAW = ('x', 'y', 'z', 'yaw')


def derivative_factors(order: int, derivative: int) -> np.ndarray:
    """Factors k!/(k-d)! turning coefficient k of a polynomial into that of its d-th derivative.

    Entry k is the factor of coefficient k (0 for k < d): the d-th derivative's coefficient of
    tau^(k-d) is factors[k] * c_k.
    """
    k = np.arange(order + 1)
    factors = np.zeros(order + 1)
    valid = k >= derivative
    factors[valid] = [math.perm(int(j), derivative) for j in k[valid]]
    return factors


@dataclasses.dataclass(frozen=True, eq=False)
class PiecewisePolynomial:
    """A piecewise polynomial trajectory of several axes (typically x, y, z, yaw).

    segment_durations  [s] shape (num_segments,), every entry > 0
    coefficients       shape (num_segments, num_axes, order + 1), lowest order first, SI units
                       (coefficient k of a position axis is in m/s^k)
    """

    segment_durations: np.ndarray
    coefficients: np.ndarray

    def __post_init__(self):
        durations = np.array(self.segment_durations, dtype=np.float64)
        coefficients = np.array(self.coefficients, dtype=np.float64)
        if durations.ndim != 1 or durations.size == 0:
            raise ValueError('segment_durations must be a non-empty 1-D array')
        if coefficients.ndim != 3 or coefficients.shape[0] != durations.size:
            raise ValueError(f'coefficients must have shape (num_segments={durations.size}, '
                             f'num_axes, order + 1), got {coefficients.shape}')
        if not np.all(np.isfinite(durations)) or np.any(durations <= 0):
            raise ValueError('every segment duration must be finite and > 0')
        if not np.all(np.isfinite(coefficients)):
            raise ValueError('coefficients must be finite')
        durations.setflags(write=False)
        coefficients.setflags(write=False)
        object.__setattr__(self, 'segment_durations', durations)
        object.__setattr__(self, 'coefficients', coefficients)
        starts = np.concatenate([[0.0], np.cumsum(durations)])
        starts.setflags(write=False)
        object.__setattr__(self, '_breakpoints', starts)

    @property
    def num_segments(self) -> int:
        return self.segment_durations.size

    @property
    def num_axes(self) -> int:
        return self.coefficients.shape[1]

    @property
    def order(self) -> int:
        return self.coefficients.shape[2] - 1

    @property
    def duration(self) -> float:
        """[s] total duration, the sum of the segment durations."""
        return float(self._breakpoints[-1])

    @property
    def breakpoints(self) -> np.ndarray:
        """[s] segment start times and the end time, shape (num_segments + 1,)."""
        return self._breakpoints

    def segment_index(self, t) -> np.ndarray:
        """Index of the segment containing each t (clamped to the first and last segment)."""
        index = np.searchsorted(self._breakpoints, t, side='right') - 1
        return np.clip(index, 0, self.num_segments - 1)

    def evaluate(self, t, derivative: int = 0) -> np.ndarray:
        """The `derivative`-th time derivative at time(s) t [s], shape t.shape + (num_axes,).

        t is clamped into [0, duration]: before the start the trajectory is its start point,
        after the end its end point (with the derivatives there).
        """
        if derivative < 0:
            raise ValueError('derivative must be >= 0')
        times = np.clip(np.asarray(t, dtype=np.float64), 0.0, self.duration)
        index = self.segment_index(times)
        tau = times - self._breakpoints[index]
        if derivative > self.order:
            return np.zeros(times.shape + (self.num_axes,))
        coefficients = self.coefficients[index] * derivative_factors(self.order, derivative)
        result = np.zeros(times.shape + (self.num_axes,))
        tau = tau[..., np.newaxis]
        for k in range(self.order, derivative - 1, -1):  # Horner's scheme in tau
            result = result * tau + coefficients[..., k]
        return result

    def evaluate_derivatives(self, t: float, max_derivative: int) -> np.ndarray:
        """Derivatives 0..max_derivative at one time t [s], shape (max_derivative + 1, num_axes).

        The controller's per-step call: one segment lookup and one power vector for all orders.
        """
        time = min(max(float(t), 0.0), self.duration)
        index = int(self.segment_index(time))
        tau = time - self._breakpoints[index]
        coefficients = self.coefficients[index]
        order = self.order
        result = np.zeros((max_derivative + 1, self.num_axes))
        powers = tau ** np.arange(order + 1)
        for d in range(min(max_derivative, order) + 1):
            factors = derivative_factors(order, d)
            result[d] = coefficients[:, d:] @ (factors[d:] * powers[:order + 1 - d])
        return result

    def derivative(self, derivative: int = 1) -> PiecewisePolynomial:
        """The `derivative`-th time derivative as a piecewise polynomial of the same order."""
        if derivative < 0:
            raise ValueError('derivative must be >= 0')
        factors = derivative_factors(self.order, derivative)
        shifted = np.zeros_like(self.coefficients)
        if derivative <= self.order:
            shifted[..., :self.order + 1 - derivative] = (self.coefficients * factors)[
                ..., derivative:]
        return PiecewisePolynomial(self.segment_durations, shifted)

    def sample(self, time_step: float, derivative: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """(times, values) on a uniform grid of spacing `time_step` [s], both ends included."""
        if not time_step > 0:
            raise ValueError('time_step must be > 0')
        count = max(int(math.ceil(self.duration / time_step)), 1)
        times = np.linspace(0.0, self.duration, count + 1)
        return times, self.evaluate(times, derivative)

    def time_scaled(self, scale: float) -> PiecewisePolynomial:
        """The same path traversed `scale` times slower: durations times scale, velocities
        divided by scale, accelerations by scale^2 (coefficient k divided by scale^k)."""
        if not (math.isfinite(scale) and scale > 0):
            raise ValueError('scale must be finite and > 0')
        powers = float(scale) ** -np.arange(self.order + 1)
        return PiecewisePolynomial(self.segment_durations * scale, self.coefficients * powers)
