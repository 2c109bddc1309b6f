"""The firmware's evaluation of piecewise polynomials, in float32 as pptraj.c does it.

Every operation is the one pptraj.c and math3d.h perform, in the same order, on float32 values,
so that each rounding is the same: numpy rounds each float32 operation once, as C does when it
does not contract a*b+c into a fused multiply-add. The piece is found by subtracting the
(time-scaled) piece durations from the time since the start, one after another, in float32;
the piece is stretched by the timescale (its coefficient k times (1/s)^k, the powers built by
repeated multiplication), then evaluated by Horner's rule at the piece-local time. Derivatives
come from differentiating the float32 coefficients in place (k * c_k, rounded each time).

`piecewise_eval` and `piecewise_eval_reversed` answer one time; `piecewise_positions` the
positions at many times at once, for the export's error figure.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from quad_crazyflie.memory import POLY4D_DEGREE, Poly4dPieces

F32 = np.float32
GRAVITY = F32(9.81)          # GRAV of pptraj.c [m/s^2]
PI = F32(3.14159265358979323846)   # M_PI_F of math3d.h
POSITION = slice(0, 3)
YAW = 3
_DEGREES = np.arange(1, POLY4D_DEGREE + 1, dtype=F32)


@dataclasses.dataclass(frozen=True)
class TrajectoryPoint:
    """`struct traj_eval`: the flat outputs at one time, float32.

    position [m], velocity [m/s], acceleration [m/s^2], jerk [m/s^3]: (3,) each, map frame;
    omega [rad/s] (3,) body rates from the flat outputs; yaw [rad]
    """

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    omega: np.ndarray
    yaw: np.float32

    def at_rest(self) -> TrajectoryPoint:
        """The same point and yaw with every derivative zero (the hold after the end)."""
        zero = np.zeros(3, dtype=F32)
        return TrajectoryPoint(self.position, zero, zero, zero, zero, self.yaw)


def polyval(coefficients: np.ndarray, t) -> np.ndarray:
    """Horner's rule from the highest coefficient (last axis), float32; t broadcasts."""
    t = np.asarray(t, dtype=F32)
    value = np.zeros(np.broadcast_shapes(coefficients.shape[:-1], t.shape), dtype=F32)
    for k in range(coefficients.shape[-1] - 1, -1, -1):
        value = value * t + coefficients[..., k]
    return value


def polyder(coefficients: np.ndarray) -> np.ndarray:
    """The derivative's coefficients, float32 (k * c_k moved down one place, last one 0)."""
    derived = np.zeros_like(coefficients)
    derived[..., :-1] = _DEGREES * coefficients[..., 1:]
    return derived


def stretch_time(coefficients: np.ndarray, scale) -> np.ndarray:
    """polystretchtime: the piece taking `scale` times as long (c_k times (1/scale)^k, the
    power built by repeated float32 multiplication)."""
    recip = F32(1.0) / F32(scale)
    factor = recip
    stretched = np.array(coefficients, dtype=F32)
    for k in range(1, stretched.shape[-1]):
        stretched[..., k] = stretched[..., k] * factor
        factor = factor * recip
    return stretched


def reflect(coefficients: np.ndarray) -> np.ndarray:
    """polyreflect: p(-t) (odd coefficients negated)."""
    reflected = np.array(coefficients, dtype=F32)
    reflected[..., 1::2] = -reflected[..., 1::2]
    return reflected


def _normalize(vector: np.ndarray) -> np.ndarray:
    return vector * (F32(1.0) / _magnitude(vector))


def _dot(a: np.ndarray, b: np.ndarray) -> np.float32:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _magnitude(vector: np.ndarray) -> np.float32:
    return np.sqrt(_dot(vector, vector))


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]], dtype=F32)


def poly4d_eval(coefficients: np.ndarray, t) -> TrajectoryPoint:
    """One (4, 8) float32 piece at piece-local time t [s], with the body rates of pptraj.c."""
    t = F32(t)
    values = polyval(coefficients, t)
    first = polyder(coefficients)
    rates = polyval(first, t)
    second = polyder(first)
    acceleration = polyval(second[POSITION], t)
    jerk = polyval(polyder(second)[POSITION], t)
    thrust = acceleration + np.array([0.0, 0.0, GRAVITY], dtype=F32)
    z_body = _normalize(thrust)
    yaw = values[YAW]
    x_world = np.array([np.cos(yaw), np.sin(yaw), 0.0], dtype=F32)
    y_body = _normalize(_cross(z_body, x_world))
    x_body = _cross(y_body, z_body)
    jerk_orthogonal = jerk + -(_dot(jerk, z_body) * z_body)
    h_w = (F32(1.0) / _magnitude(thrust)) * jerk_orthogonal
    omega = np.array([-_dot(h_w, y_body), _dot(h_w, x_body), z_body[2] * rates[YAW]],
                     dtype=F32)
    return TrajectoryPoint(values[POSITION], rates[POSITION], acceleration, jerk, omega, yaw)


def normalize_radians(angle) -> np.float32:
    """math3d.h's normalize_radians: the angle wrapped into [-pi, pi] (fmodf, float32)."""
    angle = F32(angle)
    signed_pi = np.copysign(PI, angle)
    return F32(np.fmod(angle + signed_pi, F32(2.0) * PI) - signed_pi)


def shortest_signed_angle(start, goal) -> np.float32:
    """math3d.h's shortest_signed_angle_radians (floored modulo, float32)."""
    difference = F32(goal) - F32(start)
    period = F32(2.0) * PI
    shifted = difference + PI
    return F32(shifted - np.floor(shifted / period) * period - PI)


def rotate_and_shift(point: TrajectoryPoint, shift: np.ndarray, rotation) -> TrajectoryPoint:
    """traj_eval_transform: position, velocity and acceleration turned about z by `rotation`
    [rad] (Rodrigues' matrix of math3d.h), the yaw turned with them, then the position shifted."""
    angle = normalize_radians(rotation)
    if angle == 0:
        # the identity matrix: 1 * x + 0 * y + 0 * z is x exactly (a -0 becomes +0)
        return dataclasses.replace(point, position=point.position
                                   + np.asarray(shift, dtype=F32), yaw=F32(point.yaw + angle))
    sine, one_minus_cosine = np.sin(angle), F32(1.0) - np.cos(angle)
    diagonal = F32(1.0) + -one_minus_cosine
    matrix = np.array([[diagonal, -sine, 0.0], [sine, diagonal, 0.0], [0.0, 0.0, 1.0]],
                      dtype=F32)

    def turned(vector):
        return np.array([matrix[i, 0] * vector[0] + matrix[i, 1] * vector[1]
                         + matrix[i, 2] * vector[2] for i in range(3)], dtype=F32)

    return TrajectoryPoint(turned(point.position) + np.asarray(shift, dtype=F32),
                           turned(point.velocity), turned(point.acceleration), point.jerk,
                           point.omega, F32(point.yaw + angle))


@dataclasses.dataclass(frozen=True, eq=False)
class PiecewiseTrajectory:
    """`struct piecewise_traj`: pieces started at `start_time` [s], run `timescale` times
    slower (> 1: slower), turned by `shift_yaw` [rad] and shifted by `shift` [m]."""

    pieces: Poly4dPieces
    start_time: np.float32 = F32(0.0)
    timescale: np.float32 = F32(1.0)
    shift: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3, dtype=F32))
    shift_yaw: np.float32 = F32(0.0)

    @property
    def duration(self) -> np.float32:
        """piecewise_duration: the sum of the piece durations (float32) times the timescale."""
        total = F32(0.0)
        for duration in self.pieces.durations:
            total = total + duration
        return total * F32(self.timescale)

    def is_finished(self, t) -> bool:
        return bool(F32(t) - F32(self.start_time) >= self.duration)


def piecewise_eval(trajectory: PiecewiseTrajectory, t) -> TrajectoryPoint:
    """The flat outputs at time t [s] (firmware clock); after the end, the last piece's end
    point at rest."""
    pieces = trajectory.pieces
    timescale = F32(trajectory.timescale)
    local = F32(t) - F32(trajectory.start_time)
    for index in range(pieces.count):
        span = pieces.durations[index] * timescale
        if local <= span:
            piece = stretch_time(pieces.coefficients[index], timescale)
            return rotate_and_shift(poly4d_eval(piece, local), trajectory.shift,
                                    trajectory.shift_yaw)
        local = local - span
    last = pieces.count - 1
    end = poly4d_eval(pieces.coefficients[last], pieces.durations[last])
    return rotate_and_shift(end, trajectory.shift, trajectory.shift_yaw).at_rest()


def piecewise_eval_reversed(trajectory: PiecewiseTrajectory, t) -> TrajectoryPoint:
    """The trajectory run backwards from its end: as pptraj.c, each piece shifted (not turned:
    the firmware ignores shift_yaw here), stretched and reflected, evaluated at the local time
    minus the piece's span; after the end, the first piece's start at rest."""
    pieces = trajectory.pieces
    timescale = F32(trajectory.timescale)
    shift = np.asarray(trajectory.shift, dtype=F32)
    local = F32(t) - F32(trajectory.start_time)
    for index in range(pieces.count - 1, -1, -1):
        span = pieces.durations[index] * timescale
        if local <= span:
            piece = np.array(pieces.coefficients[index], dtype=F32)
            piece[POSITION, 0] = piece[POSITION, 0] + shift
            piece = reflect(stretch_time(piece, timescale))
            return poly4d_eval(piece, local - span)
        local = local - span
    start = poly4d_eval(pieces.coefficients[0], F32(0.0))
    return dataclasses.replace(start.at_rest(), position=start.position + shift)


def piecewise_positions(pieces: Poly4dPieces, times, timescale=1.0) -> np.ndarray:
    """(m, 3) float32 positions at the times [s] since the start (float32), as piecewise_eval
    finds them, with no shift; after the end, the last piece's end point."""
    timescale = F32(timescale)
    local = np.asarray(times, dtype=F32).copy()
    positions = np.zeros(local.shape + (3,), dtype=F32)
    pending = np.ones(local.shape, dtype=bool)
    for index in range(pieces.count):
        span = pieces.durations[index] * timescale
        here = pending & (local <= span)
        if np.any(here):
            piece = stretch_time(pieces.coefficients[index][POSITION], timescale)
            positions[here] = polyval(piece[np.newaxis], local[here][:, np.newaxis])
        pending &= ~here
        local = np.where(pending, local - span, local)
    if np.any(pending):
        last = pieces.count - 1
        positions[pending] = polyval(pieces.coefficients[last][POSITION],
                                     pieces.durations[last])
    return positions
