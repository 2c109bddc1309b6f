"""The firmware planner's own trajectories (planner.c, pptraj.c), in float32.

takeoff, land and go_to each plan one 7th-order piece from the current setpoint to the target
over the given duration: position, velocity and acceleration given at both ends and the jerk
zero at both (poly7_nojerk of pptraj.c; rest-to-rest from a hover, so the path is a straight
line), the yaw the same way with zero acceleration, turned the shorter way round. Each
coefficient is computed by the firmware's own closed form, operation for operation in float32.
"""
from __future__ import annotations

import numpy as np

from quad_crazyflie.memory import POLY4D_AXES, POLY4D_COEFFICIENTS, Poly4dPieces
from quad_crazyflie.pptraj import F32, normalize_radians, shortest_signed_angle


def poly7_nojerk(duration, x0, dx0, ddx0, xf, dxf, ddxf) -> np.ndarray:
    """(8,) float32 coefficients of the 7th-order polynomial from (x0, dx0, ddx0) at 0 to
    (xf, dxf, ddxf) at `duration` [s] with zero jerk at both ends; for a duration <= 0, the
    end state as a constant-acceleration polynomial (as the firmware does)."""
    T, x0, dx0, ddx0 = F32(duration), F32(x0), F32(dx0), F32(ddx0)
    xf, dxf, ddxf = F32(xf), F32(dxf), F32(ddxf)
    p = np.zeros(POLY4D_COEFFICIENTS, dtype=F32)
    if T <= 0:
        p[0], p[1], p[2] = xf, dxf, ddxf / F32(2)
        return p
    T2 = T * T
    T3 = T2 * T
    T4 = T3 * T
    T5 = T4 * T
    T6 = T5 * T
    T7 = T6 * T
    p[0], p[1], p[2], p[3] = x0, dx0, ddx0 / F32(2), F32(0)
    p[4] = -(F32(5) * (F32(14) * x0 - F32(14) * xf + F32(8) * T * dx0 + F32(6) * T * dxf
                       + F32(2) * T2 * ddx0 - T2 * ddxf)) / (F32(2) * T4)
    p[5] = (F32(84) * x0 - F32(84) * xf + F32(45) * T * dx0 + F32(39) * T * dxf
            + F32(10) * T2 * ddx0 - F32(7) * T2 * ddxf) / T5
    p[6] = -(F32(140) * x0 - F32(140) * xf + F32(72) * T * dx0 + F32(68) * T * dxf
             + F32(15) * T2 * ddx0 - F32(13) * T2 * ddxf) / (F32(2) * T6)
    p[7] = (F32(2) * (F32(10) * x0 - F32(10) * xf + F32(5) * T * dx0 + F32(5) * T * dxf
                      + T2 * ddx0 - T2 * ddxf)) / T7
    return p


def plan_7th_order_no_jerk(duration, start, start_yaw, start_velocity, start_yaw_rate,
                           start_acceleration, end, end_yaw, end_velocity, end_yaw_rate,
                           end_acceleration) -> Poly4dPieces:
    """piecewise_plan_7th_order_no_jerk: one piece, x, y, z and yaw (yaw with zero
    acceleration at both ends)."""
    coefficients = np.zeros((POLY4D_AXES, POLY4D_COEFFICIENTS), dtype=F32)
    for axis in range(3):
        coefficients[axis] = poly7_nojerk(duration, start[axis], start_velocity[axis],
                                          start_acceleration[axis], end[axis],
                                          end_velocity[axis], end_acceleration[axis])
    coefficients[3] = poly7_nojerk(duration, start_yaw, start_yaw_rate, 0.0, end_yaw,
                                   end_yaw_rate, 0.0)
    return Poly4dPieces([F32(duration)], coefficients[np.newaxis])


def turned_yaw(current_yaw, target_yaw) -> tuple:
    """(current, goal) [rad] float32: both wrapped, the goal the current plus the shortest
    signed turn to the target."""
    current = normalize_radians(current_yaw)
    target = normalize_radians(target_yaw)
    return current, F32(current + shortest_signed_angle(current, target))


def rest_to_rest(duration, position, yaw, target_position, target_yaw) -> Poly4dPieces:
    """plan_takeoff_or_landing: from rest at (position, yaw) to rest at the target."""
    current, goal = turned_yaw(yaw, target_yaw)
    zero = np.zeros(3, dtype=F32)
    return plan_7th_order_no_jerk(duration, position, current, zero, 0.0, zero,
                                  target_position, goal, zero, 0.0, zero)
