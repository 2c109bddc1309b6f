"""Dynamic feasibility of a trajectory for a vehicle, and the uniform time stretch that restores
it (pure core).

Limits checked on dense samples of the trajectory: speed, acceleration, collective thrust and the
speed of every rotor. Thrust and rotor speeds follow from differential flatness (Mellinger &
Kumar 2011; heading convention of Faessler et al. 2018): the thrust direction z_B is along
a + g e3, the body rates follow from the jerk and the yaw rate, the body angular acceleration
from the snap and the yaw acceleration, the moments from Euler's equation and the rotor speeds from
the vehicle's mixer. This is the feed-forward only; thrust_fraction and rotor_speed_fraction
leave the rest of the range to the feedback.

Scaling time by alpha >= 1 (PiecewisePolynomial.time_scaled) divides velocity by alpha,
acceleration by alpha^2, jerk by alpha^3 and snap by alpha^4 without changing the path, so
feasibility is restored by the smallest alpha found: closed form for speed and acceleration, a
bisection for thrust and rotor speeds (they tend to hover values as alpha grows).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from quad_model.polynomial import PiecewisePolynomial
from quad_model.vehicle import VehicleParams
from quad_trajectory.config import FeasibilityLimits
from quad_trajectory.errors import TrajectoryError, TrajectoryErrorCode

SPEED = 'speed'
ACCELERATION = 'acceleration'
THRUST = 'thrust'
ROTOR_SPEED = 'rotor_speed'
YAW_AXIS = 3


@dataclasses.dataclass(frozen=True)
class FlightSamples:
    """Time derivatives of the trajectory at the check samples, (k, 3) each [m/s^d], and yaw
    with its rate and acceleration (k,) [rad/s^d] (zeros without a yaw axis)."""

    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    snap: np.ndarray
    yaw: np.ndarray
    yaw_rate: np.ndarray
    yaw_acceleration: np.ndarray

    @classmethod
    def of(cls, trajectory: PiecewisePolynomial, samples_per_segment: int) -> FlightSamples:
        fractions = np.linspace(0.0, 1.0, samples_per_segment)
        times = (trajectory.breakpoints[:-1, None]
                 + fractions[None, :] * trajectory.segment_durations[:, None]).ravel()
        # Evaluate inside each segment: the end sample of a segment lies on the next one's start,
        # where the (continuous) values agree to rounding.
        derivatives = [trajectory.evaluate(times, d) for d in range(5)]
        if trajectory.num_axes > YAW_AXIS:
            yaw = [d[:, YAW_AXIS] for d in derivatives[:3]]
        else:
            yaw = [np.zeros(times.size)] * 3
        return cls(*(d[:, :3] for d in derivatives[1:]), *yaw)

    def time_scaled(self, scale: float) -> FlightSamples:
        """The samples of the trajectory stretched by `scale` (same path, slower)."""
        return FlightSamples(self.velocity / scale, self.acceleration / scale ** 2,
                             self.jerk / scale ** 3, self.snap / scale ** 4, self.yaw,
                             self.yaw_rate / scale, self.yaw_acceleration / scale ** 2)


@dataclasses.dataclass(frozen=True)
class FlatAttitude:
    """Attitude, body rates and body angular acceleration implied by the flat outputs.

    thrust_per_mass      (k,) [m/s^2] |a + g e3|
    rotation             (k, 3, 3) body (FLU) to world, columns x_B, y_B, z_B
    angular_velocity     (k, 3) [rad/s] in the body frame
    angular_acceleration (k, 3) [rad/s^2] in the body frame
    """

    thrust_per_mass: np.ndarray
    rotation: np.ndarray
    angular_velocity: np.ndarray
    angular_acceleration: np.ndarray


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum('ki,ki->k', a, b)


def flat_attitude(samples: FlightSamples, gravity: float) -> FlatAttitude:
    """The flatness map, vectorised. Heading convention of Faessler et al. (2018):
    x_B = y_C x z_B / |y_C x z_B| with y_C = (-sin yaw, cos yaw, 0), so x_B points along the yaw
    in the horizontal plane; the yaw rate about z_B and its derivative follow exactly from
    differentiating that construction (Mellinger's r = yaw_rate z_W . z_B is an approximation)."""
    force = samples.acceleration + np.array([0.0, 0.0, gravity])
    u = np.linalg.norm(force, axis=1)
    yaw = samples.yaw
    x_c = np.stack([np.cos(yaw), np.sin(yaw), np.zeros_like(yaw)], axis=1)
    y_c = np.stack([-np.sin(yaw), np.cos(yaw), np.zeros_like(yaw)], axis=1)
    with np.errstate(divide='ignore', invalid='ignore'):
        z_b = force / u[:, None]
        # a + g e3 = u z_B, so jerk = u' z_B + u z_B' and snap = u'' z_B + 2 u' z_B' + u z_B''.
        u_rate = _dot(z_b, samples.jerk)
        z_rate = (samples.jerk - u_rate[:, None] * z_b) / u[:, None]
        u_acceleration = _dot(z_b, samples.snap) + u * _dot(z_rate, z_rate)
        z_acceleration = (samples.snap - u_acceleration[:, None] * z_b
                          - 2.0 * u_rate[:, None] * z_rate) / u[:, None]
        # x_B = m / |m| with m = y_C x z_B, and its first two derivatives.
        y_c_rate = -samples.yaw_rate[:, None] * x_c
        y_c_acceleration = (-samples.yaw_acceleration[:, None] * x_c
                            - samples.yaw_rate[:, None] ** 2 * y_c)
        m = np.cross(y_c, z_b)
        m_rate = np.cross(y_c_rate, z_b) + np.cross(y_c, z_rate)
        m_acceleration = (np.cross(y_c_acceleration, z_b) + 2.0 * np.cross(y_c_rate, z_rate)
                          + np.cross(y_c, z_acceleration))
        length = np.linalg.norm(m, axis=1)
        x_b = m / length[:, None]
        y_b = np.cross(z_b, x_b)
        length_rate = _dot(m_rate, x_b)
        x_rate = (m_rate - length_rate[:, None] * x_b) / length[:, None]
        y_rate = np.cross(z_rate, x_b) + np.cross(z_b, x_rate)
    # Body rates: z_B' = omega x z_B gives p, q; x_B' = omega x x_B gives r = x_B' . y_B.
    p, q = -_dot(z_rate, y_b), _dot(z_rate, x_b)
    r = _dot(x_rate, y_b)
    r_rate = (_dot(m_acceleration, y_b) - 2.0 * length_rate * r) / length + _dot(x_rate, y_rate)
    omega = p[:, None] * x_b + q[:, None] * y_b + r[:, None] * z_b
    # z_B'' = alpha x z_B + omega x z_B'; alpha x z_B = -alpha_x y_B + alpha_y x_B.
    alpha_cross_z = z_acceleration - np.cross(omega, z_rate)
    rotation = np.stack([x_b, y_b, z_b], axis=2)
    angular_velocity = np.stack([p, q, r], axis=1)
    angular_acceleration = np.stack([-_dot(alpha_cross_z, y_b), _dot(alpha_cross_z, x_b),
                                     r_rate], axis=1)
    return FlatAttitude(u, rotation, angular_velocity, angular_acceleration)


def rotor_speeds_squared(samples: FlightSamples, vehicle: VehicleParams
                         ) -> tuple[np.ndarray, np.ndarray]:
    """(thrust [N] (k,), rotor speed squared [(rad/s)^2] (k, 4)) of the feed-forward: moments
    from Euler's equation tau = J alpha + omega x J omega, speeds from the mixer."""
    attitude = flat_attitude(samples, vehicle.gravity)
    thrust = vehicle.mass * attitude.thrust_per_mass
    inertia = vehicle.inertia
    omega = attitude.angular_velocity
    moments = attitude.angular_acceleration @ inertia.T + np.cross(omega, omega @ inertia.T)
    wrench = np.column_stack([thrust, moments])
    return thrust, wrench @ vehicle.mixer_inverse.T


@dataclasses.dataclass(frozen=True)
class Envelope:
    """Extremes over the samples; non-finite values (free fall: no thrust direction) count as
    violations through NaN."""

    max_speed_mps: float
    max_acceleration_mps2: float
    max_thrust_n: float
    max_rotor_speed_squared: float
    min_rotor_speed_squared: float

    @classmethod
    def of(cls, samples: FlightSamples, vehicle: VehicleParams) -> Envelope:
        thrust, squared = rotor_speeds_squared(samples, vehicle)
        finite = bool(np.all(np.isfinite(squared)))
        return cls(float(np.linalg.norm(samples.velocity, axis=1).max()),
                   float(np.linalg.norm(samples.acceleration, axis=1).max()),
                   float(thrust.max()),
                   float(squared.max()) if finite else math.nan,
                   float(squared.min()) if finite else math.nan)

    def violated(self, vehicle: VehicleParams, limits: FeasibilityLimits) -> str:
        """The first violated dynamic limit (THRUST, ROTOR_SPEED) or '' (NaN violates)."""
        if not self.max_thrust_n <= limits.thrust_fraction * vehicle.max_thrust:
            return THRUST
        highest = (limits.rotor_speed_fraction * vehicle.rotor_speed_max) ** 2
        if not (self.max_rotor_speed_squared <= highest
                and self.min_rotor_speed_squared >= vehicle.rotor_speed_min ** 2):
            return ROTOR_SPEED
        return ''


@dataclasses.dataclass(frozen=True)
class FeasibilityResult:
    """The feasible trajectory and what it took.

    trajectory     the input stretched by time_scale
    time_scale     alpha >= 1 (1: the input was feasible)
    binding_limit  SPEED, ACCELERATION, THRUST, ROTOR_SPEED or '' when nothing was violated
    envelope       extremes of the returned trajectory
    """

    trajectory: PiecewisePolynomial
    time_scale: float
    binding_limit: str
    envelope: Envelope


def _kinematic_scale(samples: FlightSamples, limits: FeasibilityLimits) -> tuple[float, str]:
    speed = float(np.linalg.norm(samples.velocity, axis=1).max()) / limits.max_speed_mps
    acceleration = math.sqrt(float(np.linalg.norm(samples.acceleration, axis=1).max())
                             / limits.max_acceleration_mps2)
    if max(speed, acceleration) <= 1.0:
        return 1.0, ''
    return (speed, SPEED) if speed >= acceleration else (acceleration, ACCELERATION)


def make_feasible(trajectory: PiecewisePolynomial, vehicle: VehicleParams,
                  limits: FeasibilityLimits) -> FeasibilityResult:
    """The smallest uniform stretch alpha >= 1 (to limits.scale_tolerance) meeting every limit.

    TrajectoryError(INFEASIBLE) when even alpha = limits.max_time_scale does not (e.g. the
    rotor speed share cannot even hover the vehicle)."""
    samples = FlightSamples.of(trajectory, limits.samples_per_segment)
    scale, binding = _kinematic_scale(samples, limits)
    if Envelope.of(samples.time_scaled(scale), vehicle).violated(vehicle, limits):
        scale, binding = _bisect_dynamic_scale(samples, vehicle, limits, scale)
    if scale > limits.max_time_scale:
        raise TrajectoryError(TrajectoryErrorCode.INFEASIBLE,
                              f'no time stretch up to {limits.max_time_scale:g}x meets the '
                              f'{binding} limit of the vehicle')
    result = trajectory.time_scaled(scale) if scale > 1.0 else trajectory
    return FeasibilityResult(result, scale, binding, Envelope.of(samples.time_scaled(scale),
                                                                 vehicle))


def _bisect_dynamic_scale(samples: FlightSamples, vehicle: VehicleParams,
                          limits: FeasibilityLimits, infeasible: float) -> tuple[float, str]:
    """(a feasible stretch within scale_tolerance of an infeasible one below it, the limit that
    infeasible one violates: the binding limit); inf if none up to max_time_scale."""
    def violation(scale: float) -> str:
        return Envelope.of(samples.time_scaled(scale), vehicle).violated(vehicle, limits)

    low, high = infeasible, infeasible
    binding = violation(high)
    while violation(high):
        if high >= limits.max_time_scale:
            return math.inf, binding
        low, high = high, min(2.0 * high, limits.max_time_scale)
    binding = violation(low)
    while high - low > limits.scale_tolerance * high:
        middle = 0.5 * (low + high)
        violated = violation(middle)
        if violated:
            low, binding = middle, violated
        else:
            high = middle
    return high, binding
