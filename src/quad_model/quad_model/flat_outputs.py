"""The controller's reference: the flat outputs (position, yaw and their derivatives) at one time.

`FlatOutputs.hover` builds a constant reference; `TrajectoryEvaluator` samples a
quad_trajectory PiecewisePolynomial (axes x, y, z, yaw) once per control step with one small
matrix product, precomputed per segment (the generic `evaluate_derivatives` rebuilds its
derivative factors on every call, ~10x slower).
"""
from __future__ import annotations

import bisect
import dataclasses
import math

import numpy as np

from quad_model.polynomial import PiecewisePolynomial, derivative_factors

Vector3 = tuple[float, float, float]

# Derivatives of the trajectory the controller uses: position .. snap.
NUM_DERIVATIVES = 5
_ZERO = (0.0, 0.0, 0.0)


def _vector3(name: str, value) -> Vector3:
    # Unrolled: this runs five times per control step.
    try:
        x, y, z = value
        vector = (float(x), float(y), float(z))
    except (TypeError, ValueError):
        vector = None
    if vector is None or not (math.isfinite(vector[0]) and math.isfinite(vector[1])
                              and math.isfinite(vector[2])):
        raise ValueError(f'FlatOutputs.{name} must be 3 finite numbers, got {value!r}')
    return vector


@dataclasses.dataclass(frozen=True)
class FlatOutputs:
    """Desired position and yaw with their derivatives, world frame `map` (ENU).

    position [m], velocity [m/s], acceleration [m/s^2], jerk [m/s^3], snap [m/s^4]: 3-tuples of
    floats; yaw [rad], yaw_rate [rad/s], yaw_acceleration [rad/s^2]. Any 3-element sequence is
    accepted and stored as a tuple (the controller's arithmetic is on tuples, see vector3.py).
    """

    position: Vector3
    velocity: Vector3 = _ZERO
    acceleration: Vector3 = _ZERO
    jerk: Vector3 = _ZERO
    snap: Vector3 = _ZERO
    yaw: float = 0.0
    yaw_rate: float = 0.0
    yaw_acceleration: float = 0.0

    def __post_init__(self):
        for name in ('position', 'velocity', 'acceleration', 'jerk', 'snap'):
            object.__setattr__(self, name, _vector3(name, getattr(self, name)))
        for name in ('yaw', 'yaw_rate', 'yaw_acceleration'):
            value = float(getattr(self, name))
            if not math.isfinite(value):
                raise ValueError(f'FlatOutputs.{name} must be finite, got {value!r}')
            object.__setattr__(self, name, value)

    @classmethod
    def _trusted(cls, position, velocity, acceleration, jerk, snap, yaw, yaw_rate,
                 yaw_acceleration) -> FlatOutputs:
        """Build without validation from values known to be finite floats (a validated
        polynomial's, evaluated inside its time span): the per-step path, ~5 us faster."""
        self = object.__new__(cls)
        self.__dict__.update(position=tuple(position), velocity=tuple(velocity),
                             acceleration=tuple(acceleration), jerk=tuple(jerk),
                             snap=tuple(snap), yaw=yaw, yaw_rate=yaw_rate,
                             yaw_acceleration=yaw_acceleration)
        return self

    @classmethod
    def hover(cls, position, yaw: float = 0.0) -> FlatOutputs:
        """Hold `position` [m] at heading `yaw` [rad]: every derivative zero."""
        return cls(position=position, yaw=yaw)

    @classmethod
    def from_polynomial(cls, trajectory: PiecewisePolynomial, t: float) -> FlatOutputs:
        """The reference of a trajectory with axes x, y, z[, yaw] at time t [s] from its start
        (at rest at the start/end point outside [0, duration], see TrajectoryEvaluator.at)."""
        return TrajectoryEvaluator(trajectory).at(t)


class TrajectoryEvaluator:
    """Fast repeated evaluation of a PiecewisePolynomial as FlatOutputs.

    Per segment, a (5 * 4, order + 1) matrix maps the powers of tau to the derivatives 0..4 of
    the axes x, y, z, yaw; a trajectory without a yaw axis has yaw 0.
    """

    def __init__(self, trajectory: PiecewisePolynomial):
        if trajectory.num_axes < 3:
            raise ValueError('a reference trajectory needs at least the axes x, y and z')
        self.trajectory = trajectory
        order = trajectory.order
        axes = min(trajectory.num_axes, 4)
        matrices = np.zeros((trajectory.num_segments, NUM_DERIVATIVES, 4, order + 1))
        for d in range(min(NUM_DERIVATIVES - 1, order) + 1):
            factors = derivative_factors(order, d)
            # Coefficient k of the d-th derivative multiplies tau^(k - d).
            matrices[:, d, :axes, :order + 1 - d] = (
                trajectory.coefficients[:, :axes, d:] * factors[d:])
        self._matrices = matrices.reshape(trajectory.num_segments, NUM_DERIVATIVES * 4, order + 1)
        self._exponents = np.arange(order + 1, dtype=np.float64)
        self._breakpoints = trajectory.breakpoints.tolist()
        self._last_segment = trajectory.num_segments - 1
        self.duration = trajectory.duration
        self._start_hover = self._hover_at(0.0)
        self._end_hover = self._hover_at(self.duration)

    def segment_of(self, t: float) -> int:
        """Index of the segment holding t (t at a breakpoint belongs to the later segment)."""
        index = bisect.bisect_right(self._breakpoints, t) - 1
        return min(max(index, 0), self._last_segment)

    def at(self, t: float) -> FlatOutputs:
        """The reference at time t [s] from the trajectory's start.

        Outside [0, duration] the reference is at rest at the start or end point: every
        derivative zero. (PiecewisePolynomial.evaluate clamps t and so keeps the end's nonzero
        derivatives, e.g. the snap that min-snap leaves free, which a controller must not feed
        forward while holding.)
        """
        t = float(t)
        if t < 0.0:
            return self._start_hover
        if t > self.duration:
            return self._end_hover
        index = self.segment_of(t)
        tau = t - self._breakpoints[index]
        values = (self._matrices[index] @ (tau ** self._exponents)).tolist()
        return FlatOutputs._trusted(values[0:3], values[4:7], values[8:11], values[12:15],
                                    values[16:19], values[3], values[7], values[11])

    def tables(self) -> tuple:
        """What `at` computes from, for a compiled copy of it (quad_bringup.compiled_loop):
        (matrices (segments, 20, order + 1), breakpoints [s] (segments + 1,), the start and
        end hover values (20,)). `at(t)` inside the span is matrices[segment] @ tau^(0..order)
        for tau = t - breakpoints[segment]: value 4 d + a is derivative d of axis a (x, y, z,
        yaw)."""
        hovers = []
        for hover in (self._start_hover, self._end_hover):
            values = np.zeros(NUM_DERIVATIVES * 4)
            values[0:3], values[3] = hover.position, hover.yaw
            hovers.append(values)
        return self._matrices, np.array(self._breakpoints), hovers[0], hovers[1]

    def end(self) -> FlatOutputs:
        """Hover at the trajectory's final position and yaw (what is held after its end)."""
        return self._end_hover

    def _hover_at(self, t: float) -> FlatOutputs:
        values = self.trajectory.evaluate(t)
        return FlatOutputs.hover(values[:3], float(values[3]) if values.size > 3 else 0.0)
