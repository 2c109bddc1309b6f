"""Equations of motion, RK4 and floor/crash tests of the simulator: compiled kernels (no rclpy).

The seed's equations (7)-(10): rotor thrusts k_F w^2 along body z and reaction moments k_M w^2
(VehicleParams.mixer), gravity along -z of the world, Newton for the centre of mass, Euler's
equation J dw/dt = tau - w x J w for the body rates (principal axes: diagonal inertia), and the
quaternion kinematics dq/dt = q (x) (w, 0) / 2 in ROS order x, y, z, w; optional linear drag
-R D R^T v (D = diag(c_xy, c_xy, c_z)) and first-order rotor lag, solved exactly over a sub-step
and sampled at the RK4 stage times.

Why numba: the state has 13 entries, where a numpy call costs more than its arithmetic and plain
Python floats still cost ~5 us per RK4 sub-step (measured; benchmarks/sim.py). Compiled (cached
on disk like quad_planner.kernels), a sub-step costs well under a microsecond, and `advance` runs
all sub-steps of a control period, with the floor and obstacle tests after each, in one call.
The arrays are preallocated by the simulator and written in place: no allocation per step.
"""
from __future__ import annotations

import math

import numba
import numpy as np

from quad_model.rotations import heading_of, rotation_from_quaternion
from quad_model.vehicle import VehicleParams

# Flat rigid-body state: position (3), world velocity (3), quaternion x y z w (4), body rates (3).
RIGID_BODY_SIZE = 13

# Model vector layout (float64): constants of one vehicle and simulator configuration.
_INVERSE_MASS, _GRAVITY = 0, 1
_INVERSE_J = 2            # 3 entries: 1 / J_xx, 1 / J_yy, 1 / J_zz
_GYRO = 5                 # 3 entries: (J_z - J_y) / J_x, (J_x - J_z) / J_y, (J_y - J_x) / J_z
_DRAG_XY, _DRAG_Z = 8, 9  # drag coefficients / mass [1/s]
_MIXER = 10               # 16 entries: VehicleParams.mixer, row-major
_FLOOR = 26               # [m]
_MOTOR_TAU = 27           # [s]
MODEL_SIZE = 28

# Option bits.
LAG, DRAG, GROUND, BOUNDED = 1, 2, 4, 8

# Contact codes returned by `classify` and `advance`.
FREE, OBSTACLE, OUT_OF_BOUNDS = 0, 1, 2

# quad_model's rotation formulas, compiled and inlined: LLVM drops the entries a caller ignores.
_rotation = numba.njit(cache=True, inline='always')(rotation_from_quaternion)
_heading = numba.njit(cache=True, inline='always')(heading_of)


def model_vector(params: VehicleParams, floor: float) -> np.ndarray:
    """The constants of `params` (and the floor height [m]) in the kernels' layout."""
    model = np.zeros(MODEL_SIZE)
    jx, jy, jz = params.inertia_xx, params.inertia_yy, params.inertia_zz
    model[_INVERSE_MASS] = 1.0 / params.mass
    model[_GRAVITY] = params.gravity
    model[_INVERSE_J:_INVERSE_J + 3] = (1.0 / jx, 1.0 / jy, 1.0 / jz)
    model[_GYRO:_GYRO + 3] = ((jz - jy) / jx, (jx - jz) / jy, (jy - jx) / jz)
    model[_DRAG_XY] = params.drag_coefficient_xy / params.mass
    model[_DRAG_Z] = params.drag_coefficient_z / params.mass
    model[_MIXER:_MIXER + 16] = params.mixer.ravel()
    model[_FLOOR] = floor
    model[_MOTOR_TAU] = params.motor_time_constant
    return model


@numba.njit(cache=True)
def wrench(model, r0, r1, r2, r3):
    """(collective thrust [N], tau_x, tau_y, tau_z [N m]) of four rotor speeds [rad/s]."""
    s0, s1, s2, s3 = r0 * r0, r1 * r1, r2 * r2, r3 * r3
    m = _MIXER
    return (model[m] * s0 + model[m + 1] * s1 + model[m + 2] * s2 + model[m + 3] * s3,
            model[m + 4] * s0 + model[m + 5] * s1 + model[m + 6] * s2 + model[m + 7] * s3,
            model[m + 8] * s0 + model[m + 9] * s1 + model[m + 10] * s2 + model[m + 11] * s3,
            model[m + 12] * s0 + model[m + 13] * s1 + model[m + 14] * s2 + model[m + 15] * s3)


@numba.njit(cache=True)
def rates(model, drag, vx, vy, vz, qx, qy, qz, qw, wx, wy, wz, force):
    """(dv/dt (3), dq/dt (4), dw/dt (3)) at one state under the wrench `force` (4-tuple)."""
    thrust, tau_x, tau_y, tau_z = force
    specific_thrust = thrust * model[_INVERSE_MASS]
    # The columns of R(q): the body axes in the world frame (thrust along the third).
    (xx, xy, xz), (yx, yy, yz), (zx, zy, zz) = _rotation((qx, qy, qz, qw))
    ax = specific_thrust * zx
    ay = specific_thrust * zy
    az = specific_thrust * zz - model[_GRAVITY]
    if drag:
        # Body-frame velocity R^T v, scaled per axis, rotated back: -R D R^T v / m.
        bx = model[_DRAG_XY] * (xx * vx + xy * vy + xz * vz)
        by = model[_DRAG_XY] * (yx * vx + yy * vy + yz * vz)
        bz = model[_DRAG_Z] * (zx * vx + zy * vy + zz * vz)
        ax -= xx * bx + yx * by + zx * bz
        ay -= xy * bx + yy * by + zy * bz
        az -= xz * bx + yz * by + zz * bz
    j, g = _INVERSE_J, _GYRO
    return (ax, ay, az,
            0.5 * (qw * wx + qy * wz - qz * wy),
            0.5 * (qw * wy + qz * wx - qx * wz),
            0.5 * (qw * wz + qx * wy - qy * wx),
            -0.5 * (qx * wx + qy * wy + qz * wz),
            tau_x * model[j] - model[g] * wy * wz,
            tau_y * model[j + 1] - model[g + 1] * wz * wx,
            tau_z * model[j + 2] - model[g + 2] * wx * wy)


@numba.njit(cache=True)
def rk4_step(body, model, drag, h, force_start, force_mid, force_end):
    """Advance `body` by `h` [s] in place; wrenches at the start, middle and end of the step.

    The quaternion is renormalised afterwards.
    """
    px, py, pz, vx, vy, vz, qx, qy, qz, qw, wx, wy, wz = (
        body[0], body[1], body[2], body[3], body[4], body[5], body[6], body[7], body[8],
        body[9], body[10], body[11], body[12])
    half = 0.5 * h
    a1 = rates(model, drag, vx, vy, vz, qx, qy, qz, qw, wx, wy, wz, force_start)
    v2x, v2y, v2z = vx + half * a1[0], vy + half * a1[1], vz + half * a1[2]
    a2 = rates(model, drag, v2x, v2y, v2z,
               qx + half * a1[3], qy + half * a1[4], qz + half * a1[5], qw + half * a1[6],
               wx + half * a1[7], wy + half * a1[8], wz + half * a1[9], force_mid)
    v3x, v3y, v3z = vx + half * a2[0], vy + half * a2[1], vz + half * a2[2]
    a3 = rates(model, drag, v3x, v3y, v3z,
               qx + half * a2[3], qy + half * a2[4], qz + half * a2[5], qw + half * a2[6],
               wx + half * a2[7], wy + half * a2[8], wz + half * a2[9], force_mid)
    v4x, v4y, v4z = vx + h * a3[0], vy + h * a3[1], vz + h * a3[2]
    a4 = rates(model, drag, v4x, v4y, v4z,
               qx + h * a3[3], qy + h * a3[4], qz + h * a3[5], qw + h * a3[6],
               wx + h * a3[7], wy + h * a3[8], wz + h * a3[9], force_end)
    sixth = h / 6.0
    body[0] = px + sixth * (vx + 2.0 * (v2x + v3x) + v4x)
    body[1] = py + sixth * (vy + 2.0 * (v2y + v3y) + v4y)
    body[2] = pz + sixth * (vz + 2.0 * (v2z + v3z) + v4z)
    for i in range(3):
        body[3 + i] += sixth * (a1[i] + 2.0 * (a2[i] + a3[i]) + a4[i])
        body[10 + i] += sixth * (a1[7 + i] + 2.0 * (a2[7 + i] + a3[7 + i]) + a4[7 + i])
    norm = 0.0
    for i in range(4):
        body[6 + i] += sixth * (a1[3 + i] + 2.0 * (a2[3 + i] + a3[3 + i]) + a4[3 + i])
        norm += body[6 + i] * body[6 + i]
    inverse_norm = 1.0 / math.sqrt(norm)
    for i in range(4):
        body[6 + i] *= inverse_norm


@numba.njit(cache=True)
def classify(bounds, blocks, options, x, y, z):
    """(contact code, block index or -1) of a point [m]: inside a block, out of bounds, free.

    Boxes are closed (a point on a face is inside). Below the floor is out of bounds: with
    ground handling on, the caller has already put a descending vehicle back on the floor.
    """
    if not options & BOUNDED:
        return FREE, -1
    if not (bounds[0] <= x <= bounds[1] and bounds[2] <= y <= bounds[3]
            and bounds[4] <= z <= bounds[5]):
        return OUT_OF_BOUNDS, -1
    for index in range(blocks.shape[0]):
        if (blocks[index, 0] <= x <= blocks[index, 1] and blocks[index, 2] <= y <= blocks[index, 3]
                and blocks[index, 4] <= z <= blocks[index, 5]):
            return OBSTACLE, index
    return FREE, -1


@numba.njit(cache=True)
def rest_on_floor(body, floor):
    """Stop the vehicle on the floor: no penetration, no sliding, level, yaw kept."""
    body[2] = floor
    for i in (3, 4, 5, 10, 11, 12):
        body[i] = 0.0
    yaw = _heading((body[6], body[7], body[8], body[9]))
    body[6], body[7], body[8], body[9] = 0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)


@numba.njit(cache=True)
def advance(body, rotors, command, model, options, bounds, blocks, count, h):
    """`count` sub-steps of `h` [s] holding `command` (4 clipped speeds) from state `body`.

    `rotors` (4,) are the actual rotor speeds, updated in place (equal to the command without
    motor lag). After each sub-step: floor contact (GROUND), then the block and bounds test.
    Returns (sub-steps done, contact code, block index or -1, on_ground); on a contact other
    than FREE the vehicle's velocities are zeroed and the remaining sub-steps skipped.
    """
    drag = (options & DRAG) != 0
    lag = (options & LAG) != 0
    c0, c1, c2, c3 = command
    if lag:
        decay_half = math.exp(-0.5 * h / model[_MOTOR_TAU])
        decay_full = math.exp(-h / model[_MOTOR_TAU])
    else:
        rotors[0], rotors[1], rotors[2], rotors[3] = c0, c1, c2, c3
        decay_half = decay_full = 0.0
    force_start = wrench(model, rotors[0], rotors[1], rotors[2], rotors[3])
    on_ground = False
    floor = model[_FLOOR]
    for done in range(1, count + 1):
        r0, r1, r2, r3 = rotors[0], rotors[1], rotors[2], rotors[3]
        force_mid = wrench(model, c0 + (r0 - c0) * decay_half, c1 + (r1 - c1) * decay_half,
                           c2 + (r2 - c2) * decay_half, c3 + (r3 - c3) * decay_half)
        rotors[0] = c0 + (r0 - c0) * decay_full
        rotors[1] = c1 + (r1 - c1) * decay_full
        rotors[2] = c2 + (r2 - c2) * decay_full
        rotors[3] = c3 + (r3 - c3) * decay_full
        force_end = wrench(model, rotors[0], rotors[1], rotors[2], rotors[3])
        rk4_step(body, model, drag, h, force_start, force_mid, force_end)
        force_start = force_end
        on_ground = False
        if options & GROUND and body[2] <= floor:
            if body[5] <= 0.0:
                rest_on_floor(body, floor)
                on_ground = True
            else:
                body[2] = floor
        contact, index = classify(bounds, blocks, options, body[0], body[1], body[2])
        if contact != FREE:
            for i in (3, 4, 5, 10, 11, 12):
                body[i] = 0.0
            return done, contact, index, on_ground
    return count, FREE, -1, on_ground
