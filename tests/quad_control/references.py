"""Reference trajectories of the closed-loop tests (the issue's flights), built without the
trajectory server so that the controller is tested on its own."""
import math

import numpy as np

from quad_control.attitude import desired_attitude
from quad_control.flat_outputs import FlatOutputs
from quad_control.vector3 import quaternion_from_rotation
from quad_sim.params import CrazyflieParams
from quad_sim.state import VehicleState
from quad_trajectory.polynomial import PiecewisePolynomial, derivative_factors

ORDER = 7
# The flight: (0,0,0) -> (2.5,0,0) -> (2.5,5,0) -> (0,5,0) in 8 s. Segment times: the
# allocation that minimises the total snap for 8 s (found once by Nelder-Mead over this solver:
# 2.626, 2.748, 2.626 s). Times proportional to the lengths (2, 4, 2 s) would overshoot the
# middle corner by 4.9 m and double the cost.
SQUARE_WAYPOINTS = ((0.0, 0.0, 0.0), (2.5, 0.0, 0.0), (2.5, 5.0, 0.0), (0.0, 5.0, 0.0))
SQUARE_DURATIONS = (2.625, 2.75, 2.625)


def _rows(tau: float, max_derivative: int) -> np.ndarray:
    """Row d: the d-th derivative of sum_k c_k tau^k as a linear function of c."""
    rows = np.zeros((max_derivative + 1, ORDER + 1))
    for d in range(max_derivative + 1):
        factors = derivative_factors(ORDER, d)
        rows[d, d:] = factors[d:] * tau ** np.arange(ORDER + 1 - d)
    return rows


def min_snap_through(waypoints, durations) -> PiecewisePolynomial:
    """7th-order polynomials through `waypoints`, at rest (velocity, acceleration, jerk zero) at
    both ends and C^6 at the interior waypoints: for fixed segment times this is exactly the
    minimum-snap trajectory (its optimality conditions make the derivatives 1..6 continuous),
    and the constraints determine it uniquely."""
    waypoints = np.asarray(waypoints, dtype=float)
    n = len(durations)
    size = n * (ORDER + 1)
    matrix, rhs = np.zeros((size, size)), np.zeros((size, waypoints.shape[1]))
    row = 0

    def constrain(segment, rows, values):
        nonlocal row
        for r, value in zip(rows, values):
            matrix[row, segment * (ORDER + 1):(segment + 1) * (ORDER + 1)] = r
            rhs[row] = value
            row += 1

    for i, duration in enumerate(durations):
        constrain(i, _rows(0.0, 0)[:1], [waypoints[i]])
        constrain(i, _rows(duration, 0)[:1], [waypoints[i + 1]])
    zeros = np.zeros(waypoints.shape[1])
    constrain(0, _rows(0.0, 3)[1:], [zeros] * 3)
    constrain(n - 1, _rows(durations[-1], 3)[1:], [zeros] * 3)
    for i in range(n - 1):
        left, right = _rows(durations[i], 6)[1:], _rows(0.0, 6)[1:]
        for d in range(6):
            matrix[row, i * (ORDER + 1):(i + 1) * (ORDER + 1)] = left[d]
            matrix[row, (i + 1) * (ORDER + 1):(i + 2) * (ORDER + 1)] = -right[d]
            row += 1
    assert row == size
    coefficients = np.linalg.solve(matrix, rhs).reshape(n, ORDER + 1, -1)
    axes = np.transpose(coefficients, (0, 2, 1))
    yaw = np.zeros((n, 1, ORDER + 1))
    return PiecewisePolynomial(np.asarray(durations, float), np.concatenate([axes, yaw], axis=1))


def square_trajectory() -> PiecewisePolynomial:
    return min_snap_through(SQUARE_WAYPOINTS, SQUARE_DURATIONS)


class Helix:
    """Climbing helix of `radius` [m] at `rate` [rad/s] about (0, 0), climbing `climb` [m/s],
    with the heading turning at `yaw_rate` [rad/s]: analytic flat outputs."""

    def __init__(self, radius=1.0, rate=1.5, climb=0.2, yaw_rate=0.5):
        self.radius, self.rate, self.climb, self.yaw_rate = radius, rate, climb, yaw_rate

    def at(self, t: float) -> FlatOutputs:
        r, w = self.radius, self.rate
        c, s = math.cos(w * t), math.sin(w * t)
        return FlatOutputs(
            position=(r * c, r * s, self.climb * t), velocity=(-r * w * s, r * w * c, self.climb),
            acceleration=(-r * w ** 2 * c, -r * w ** 2 * s, 0.0),
            jerk=(r * w ** 3 * s, -r * w ** 3 * c, 0.0),
            snap=(r * w ** 4 * c, r * w ** 4 * s, 0.0),
            yaw=self.yaw_rate * t, yaw_rate=self.yaw_rate)


def state_on(reference: FlatOutputs, params: CrazyflieParams) -> VehicleState:
    """The vehicle state exactly on a flat reference: position, velocity, the attitude of the
    required thrust and the body rates of its feed-forward."""
    force = tuple(a + g for a, g in zip(reference.acceleration, (0.0, 0.0, params.gravity)))
    identity = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    desired = desired_attitude(force, reference.jerk, reference.snap, reference.yaw,
                               reference.yaw_rate, reference.yaw_acceleration, identity,
                               1e-3, 1e-3)
    # Rotor speeds at hover so that a motor-lag model starts near the needed thrust.
    return VehicleState(position=reference.position, velocity=reference.velocity,
                        orientation=quaternion_from_rotation(desired.rotation),
                        angular_velocity=desired.angular_velocity,
                        rotor_speeds=[params.hover_rotor_speed] * 4)


__all__ = ['Helix', 'SQUARE_DURATIONS', 'SQUARE_WAYPOINTS', 'min_snap_through',
           'square_trajectory', 'state_on']
