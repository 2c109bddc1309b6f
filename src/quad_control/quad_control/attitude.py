"""The desired attitude of a quadrotor and its body rates from a thrust direction and a yaw.

A quadrotor can only point its thrust along body z, so the desired rotation R_d = [b1 b2 b3]
follows from the desired (mass-normalised) force f and the yaw psi (Mellinger & Kumar 2011):

    b3 = f / |f|,  c1 = (cos psi, sin psi, 0),  b2 = (b3 x c1) / |b3 x c1|,  b1 = b2 x b3.

Differentiating this construction with the time derivatives of f (jerk, snap of the reference)
and of psi gives the desired body rates w_d = vee(R_d^T dR_d/dt) and angular acceleration: the
feed-forward that lets the attitude loop follow fast segments without lag. The derivatives are
exact for the construction, so they are also exact on the flat trajectory (f = a + g e3).
"""
from __future__ import annotations

import math
import typing

from quad_model.vector3 import Rotation, Vector3, add, cross, dot, norm, scale, sub

_ZERO: Vector3 = (0.0, 0.0, 0.0)


class DesiredAttitude(typing.NamedTuple):
    """R_d as its columns, and its body rates [rad/s] and angular acceleration [rad/s^2] in the
    desired body frame."""

    rotation: Rotation
    angular_velocity: Vector3
    angular_acceleration: Vector3


def _unit_with_derivatives(v: Vector3, v_dot: Vector3, v_ddot: Vector3, length: float):
    """u = v/|v| and its first two time derivatives (length = |v| > 0, already computed)."""
    u = scale(1.0 / length, v)
    length_dot = dot(u, v_dot)
    u_dot = scale(1.0 / length, sub(v_dot, scale(length_dot, u)))
    length_ddot = dot(u_dot, v_dot) + dot(u, v_ddot)
    u_ddot = scale(1.0 / length,
                   sub(sub(v_ddot, scale(2.0 * length_dot, u_dot)), scale(length_ddot, u)))
    return u, u_dot, u_ddot


def desired_attitude(force: Vector3, force_rate: Vector3, force_acceleration: Vector3,
                     yaw: float, yaw_rate: float, yaw_acceleration: float,
                     fallback_rotation: Rotation, min_force_norm: float,
                     min_heading_norm: float) -> DesiredAttitude:
    """R_d and its rates from f [m/s^2], df/dt [m/s^3], d2f/dt2 [m/s^4] and yaw [rad, rad/s,
    rad/s^2].

    Singular cases keep the controller defined instead of dividing by zero: a desired force below
    `min_force_norm` (commanded free fall) keeps the current thrust axis (fallback_rotation's b3);
    a thrust axis within asin(min_heading_norm) of the heading c1 takes the heading from the
    current body x axis instead. Rates are zero in both cases (no meaningful feed-forward).
    """
    force_norm = norm(force)
    if force_norm < min_force_norm:
        b3, b3_dot, b3_ddot = fallback_rotation[2], _ZERO, _ZERO
    else:
        b3, b3_dot, b3_ddot = _unit_with_derivatives(force, force_rate, force_acceleration,
                                                     force_norm)
    cos_yaw, sin_yaw = math.cos(yaw), math.sin(yaw)
    c1 = (cos_yaw, sin_yaw, 0.0)
    c1_dot = (-yaw_rate * sin_yaw, yaw_rate * cos_yaw, 0.0)
    c1_ddot = (-yaw_acceleration * sin_yaw - yaw_rate * yaw_rate * cos_yaw,
               yaw_acceleration * cos_yaw - yaw_rate * yaw_rate * sin_yaw, 0.0)
    n = cross(b3, c1)
    n_norm = norm(n)
    if force_norm < min_force_norm or n_norm < min_heading_norm:
        if n_norm < min_heading_norm:
            n = cross(b3, fallback_rotation[0])
            n_norm = norm(n)
            if n_norm < min_heading_norm:  # b3 along the current x axis too: use current y
                n = fallback_rotation[1]
                n_norm = norm(n)
        b2 = scale(1.0 / n_norm, n)
        return DesiredAttitude((cross(b2, b3), b2, b3), _ZERO, _ZERO)
    n_dot = add(cross(b3_dot, c1), cross(b3, c1_dot))
    n_ddot = add(add(cross(b3_ddot, c1), scale(2.0, cross(b3_dot, c1_dot))), cross(b3, c1_ddot))
    b2, b2_dot, b2_ddot = _unit_with_derivatives(n, n_dot, n_ddot, n_norm)
    b1 = cross(b2, b3)
    b1_dot = add(cross(b2_dot, b3), cross(b2, b3_dot))
    b1_ddot = add(add(cross(b2_ddot, b3), scale(2.0, cross(b2_dot, b3_dot))),
                  cross(b2, b3_ddot))
    # hat(w) = R^T dR/dt, so w = ((R^T R')_32, (R^T R')_13, (R^T R')_21) with (R^T R')_ij =
    # b_i . b_j'. The angular acceleration is the skew part of R^T R'' (the symmetric part of
    # R^T R'' cancels R'^T R', which is symmetric).
    angular_velocity = (dot(b3, b2_dot), dot(b1, b3_dot), dot(b2, b1_dot))
    angular_acceleration = (0.5 * (dot(b3, b2_ddot) - dot(b2, b3_ddot)),
                            0.5 * (dot(b1, b3_ddot) - dot(b3, b1_ddot)),
                            0.5 * (dot(b2, b1_ddot) - dot(b1, b2_ddot)))
    return DesiredAttitude((b1, b2, b3), angular_velocity, angular_acceleration)


def attitude_error(desired: Rotation, actual: Rotation) -> Vector3:
    """e_R = vee(R_d^T R - R^T R_d) / 2 (Lee et al. 2010), body frame; |e_R| = sin(angle)."""
    d1, d2, d3 = desired
    b1, b2, b3 = actual
    return (0.5 * (dot(d3, b2) - dot(b3, d2)),
            0.5 * (dot(d1, b3) - dot(b1, d3)),
            0.5 * (dot(d2, b1) - dot(b2, d1)))
