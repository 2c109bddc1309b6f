"""Equations of motion, RK4 and floor/crash tests of the simulator: compiled kernels (no rclpy).

The seed's equations (7)-(10): rotor thrusts k_F w^2 along body z and reaction moments k_M w^2
(VehicleParams.mixer), gravity along -z of the world, Newton for the centre of mass, Euler's
equation J dw/dt = tau - w x J w for the body rates (principal axes: diagonal inertia), and the
quaternion kinematics dq/dt = q (x) (w, 0) / 2 in ROS order x, y, z, w; first-order rotor lag,
solved exactly over a sub-step and sampled at the RK4 stage times.

Aerodynamics (option DRAG, rotorpy's Multirotor model): with u = R^T (v - wind) the body-frame
airspeed and u_i = u + w x r_i that of rotor hub i, each rotor adds the force
H_i = -w_i diag(k_d, k_d, k_z) u_i at its hub (rotor drag in the disc plane and the thrust lost
to induced inflow along its axis), and so the moment r_i x H_i; the frame adds the parasitic
drag -|u| diag(c_xy, c_xy, c_z) u at the centre of mass. The wind [m/s, world frame] is held over
a call of `advance` (one control period). `state_derivative` is the right-hand side itself,
pinned against rotorpy's (tests/quad_sim/test_rotorpy_fixture.py).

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
# `state_derivative`: the rigid body's 13 rates, then the 4 rotor accelerations.
DERIVATIVE_SIZE = RIGID_BODY_SIZE + 4

# Model vector layout (float64): constants of one vehicle and simulator configuration.
_INVERSE_MASS, _GRAVITY = 0, 1
_INVERSE_J = 2            # 3 entries: 1 / J_xx, 1 / J_yy, 1 / J_zz
_GYRO = 5                 # 3 entries: (J_z - J_y) / J_x, (J_x - J_z) / J_y, (J_y - J_x) / J_z
_ROTOR_DRAG, _INFLOW = 8, 9  # k_d, k_z [kg/rad]
_MIXER = 10               # 16 entries: VehicleParams.mixer, row-major
_FLOOR = 26               # [m]
_MOTOR_TAU = 27           # [s]
_FRAME_DRAG_XY, _FRAME_DRAG_Z = 28, 29  # c_D [kg/m]
_ROTOR_POSITIONS = 30     # 8 entries: x, y [m] of each rotor hub (body frame, z = 0)
MODEL_SIZE = 38

# Option bits.
LAG, DRAG, GROUND, BOUNDED = 1, 2, 4, 8

# Contact codes returned by `classify` and `advance`; VEHICLE is the swarm's (quad_sim.swarm):
# inside another vehicle's separation ellipsoid.
FREE, OBSTACLE, OUT_OF_BOUNDS, VEHICLE = 0, 1, 2, 3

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
    model[_ROTOR_DRAG] = params.rotor_drag_coefficient
    model[_INFLOW] = params.induced_inflow_coefficient
    model[_MIXER:_MIXER + 16] = params.mixer.ravel()
    model[_FLOOR] = floor
    model[_MOTOR_TAU] = params.motor_time_constant
    model[_FRAME_DRAG_XY] = params.frame_drag_coefficient_xy
    model[_FRAME_DRAG_Z] = params.frame_drag_coefficient_z
    model[_ROTOR_POSITIONS:_ROTOR_POSITIONS + 8] = params.rotor_positions[:, 0:2].ravel()
    return model


@numba.njit(cache=True)
def wrench(model, rotors):
    """(collective thrust [N], tau_x, tau_y, tau_z [N m]) of four rotor speeds [rad/s]."""
    r0, r1, r2, r3 = rotors
    s0, s1, s2, s3 = r0 * r0, r1 * r1, r2 * r2, r3 * r3
    m = _MIXER
    return (model[m] * s0 + model[m + 1] * s1 + model[m + 2] * s2 + model[m + 3] * s3,
            model[m + 4] * s0 + model[m + 5] * s1 + model[m + 6] * s2 + model[m + 7] * s3,
            model[m + 8] * s0 + model[m + 9] * s1 + model[m + 10] * s2 + model[m + 11] * s3,
            model[m + 12] * s0 + model[m + 13] * s1 + model[m + 14] * s2 + model[m + 15] * s3)


@numba.njit(cache=True)
def aerodynamic_wrench(model, rotors, ux, uy, uz, wx, wy, wz):
    """(force (3) [N], moment (3) [N m]) of the rotor and frame drag, body frame, for the
    body-frame airspeed u [m/s] of the centre of mass and the body rates w [rad/s]."""
    kd, kz = model[_ROTOR_DRAG], model[_INFLOW]
    fx = fy = fz = mx = my = mz = 0.0
    for i in range(4):
        rx, ry = model[_ROTOR_POSITIONS + 2 * i], model[_ROTOR_POSITIONS + 2 * i + 1]
        speed = rotors[i]
        # The hub's airspeed u + w x r (r_z = 0), then H = -w diag(k_d, k_d, k_z) u_hub.
        hx = -speed * kd * (ux - wz * ry)
        hy = -speed * kd * (uy + wz * rx)
        hz = -speed * kz * (uz + wx * ry - wy * rx)
        fx += hx
        fy += hy
        fz += hz
        mx += ry * hz
        my -= rx * hz
        mz += rx * hy - ry * hx
    airspeed = math.sqrt(ux * ux + uy * uy + uz * uz)
    fx -= airspeed * model[_FRAME_DRAG_XY] * ux
    fy -= airspeed * model[_FRAME_DRAG_XY] * uy
    fz -= airspeed * model[_FRAME_DRAG_Z] * uz
    return (fx, fy, fz), (mx, my, mz)


@numba.njit(cache=True)
def rates(model, aero, vx, vy, vz, qx, qy, qz, qw, wx, wy, wz, rotors, wind):
    """(dv/dt (3), dq/dt (4), dw/dt (3)) at one state with the rotor speeds `rotors` (4-tuple,
    rad/s) in the `wind` (3-tuple, m/s, world frame; only felt with `aero`)."""
    thrust, tau_x, tau_y, tau_z = wrench(model, rotors)
    inverse_mass = model[_INVERSE_MASS]
    # The columns of R(q): the body axes in the world frame (thrust along the third).
    (xx, xy, xz), (yx, yy, yz), (zx, zy, zz) = _rotation((qx, qy, qz, qw))
    if aero:
        # Body-frame airspeed R^T (v - wind); the drag force is rotated back with R.
        ax, ay, az = vx - wind[0], vy - wind[1], vz - wind[2]
        force, moment = aerodynamic_wrench(
            model, rotors, xx * ax + xy * ay + xz * az, yx * ax + yy * ay + yz * az,
            zx * ax + zy * ay + zz * az, wx, wy, wz)
        fx, fy, fz = force[0], force[1], force[2] + thrust
        ax = (xx * fx + yx * fy + zx * fz) * inverse_mass
        ay = (xy * fx + yy * fy + zy * fz) * inverse_mass
        az = (xz * fx + yz * fy + zz * fz) * inverse_mass - model[_GRAVITY]
        tau_x += moment[0]
        tau_y += moment[1]
        tau_z += moment[2]
    else:
        specific_thrust = thrust * inverse_mass
        ax = specific_thrust * zx
        ay = specific_thrust * zy
        az = specific_thrust * zz - model[_GRAVITY]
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
def state_derivative(body, rotors, command, model, options, wind):
    """The right-hand side at one state: d/dt of the rigid body (13, `body`'s layout) and of the
    4 actual rotor speeds `rotors` under the (clipped) `command` [rad/s]. With motor lag the
    rotor rates are (command - rotors) / tau; without, the rotors run at the command (as in
    `advance`) and their rates are 0. `wind` (3) [m/s], world frame. A new array of
    DERIVATIVE_SIZE."""
    out = np.zeros(DERIVATIVE_SIZE)
    source = rotors if options & LAG else command
    speeds = (source[0], source[1], source[2], source[3])
    a = rates(model, (options & DRAG) != 0, body[3], body[4], body[5], body[6], body[7],
              body[8], body[9], body[10], body[11], body[12], speeds,
              (wind[0], wind[1], wind[2]))
    out[0:3] = body[3:6]
    for i in range(10):
        out[3 + i] = a[i]
    if options & LAG:
        for i in range(4):
            out[RIGID_BODY_SIZE + i] = (command[i] - rotors[i]) / model[_MOTOR_TAU]
    return out


@numba.njit(cache=True)
def rk4_step(body, model, aero, h, rotors_start, rotors_mid, rotors_end, wind):
    """Advance `body` by `h` [s] in place; rotor speeds (4-tuples) at the start, middle and end
    of the step, `wind` (3-tuple) held.

    The quaternion is renormalised afterwards.
    """
    px, py, pz, vx, vy, vz, qx, qy, qz, qw, wx, wy, wz = (
        body[0], body[1], body[2], body[3], body[4], body[5], body[6], body[7], body[8],
        body[9], body[10], body[11], body[12])
    half = 0.5 * h
    a1 = rates(model, aero, vx, vy, vz, qx, qy, qz, qw, wx, wy, wz, rotors_start, wind)
    v2x, v2y, v2z = vx + half * a1[0], vy + half * a1[1], vz + half * a1[2]
    a2 = rates(model, aero, v2x, v2y, v2z,
               qx + half * a1[3], qy + half * a1[4], qz + half * a1[5], qw + half * a1[6],
               wx + half * a1[7], wy + half * a1[8], wz + half * a1[9], rotors_mid, wind)
    v3x, v3y, v3z = vx + half * a2[0], vy + half * a2[1], vz + half * a2[2]
    a3 = rates(model, aero, v3x, v3y, v3z,
               qx + half * a2[3], qy + half * a2[4], qz + half * a2[5], qw + half * a2[6],
               wx + half * a2[7], wy + half * a2[8], wz + half * a2[9], rotors_mid, wind)
    v4x, v4y, v4z = vx + h * a3[0], vy + h * a3[1], vz + h * a3[2]
    a4 = rates(model, aero, v4x, v4y, v4z,
               qx + h * a3[3], qy + h * a3[4], qz + h * a3[5], qw + h * a3[6],
               wx + h * a3[7], wy + h * a3[8], wz + h * a3[9], rotors_end, wind)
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
def advance(body, rotors, command, model, options, bounds, blocks, count, h, wind):
    """`count` sub-steps of `h` [s] holding `command` (4 clipped speeds) and `wind` (3, m/s,
    world frame) from state `body`.

    `rotors` (4,) are the actual rotor speeds, updated in place (equal to the command without
    motor lag). After each sub-step: floor contact (GROUND), then the block and bounds test.
    Returns (sub-steps done, contact code, block index or -1, on_ground); on a contact other
    than FREE the vehicle's velocities are zeroed and the remaining sub-steps skipped.
    """
    aero = (options & DRAG) != 0
    lag = (options & LAG) != 0
    air = (wind[0], wind[1], wind[2])
    c0, c1, c2, c3 = command
    if lag:
        decay_half = math.exp(-0.5 * h / model[_MOTOR_TAU])
        decay_full = math.exp(-h / model[_MOTOR_TAU])
    else:
        rotors[0], rotors[1], rotors[2], rotors[3] = c0, c1, c2, c3
        decay_half = decay_full = 0.0
    start = (rotors[0], rotors[1], rotors[2], rotors[3])
    on_ground = False
    floor = model[_FLOOR]
    for done in range(1, count + 1):
        r0, r1, r2, r3 = start
        mid = (c0 + (r0 - c0) * decay_half, c1 + (r1 - c1) * decay_half,
               c2 + (r2 - c2) * decay_half, c3 + (r3 - c3) * decay_half)
        end = (c0 + (r0 - c0) * decay_full, c1 + (r1 - c1) * decay_full,
               c2 + (r2 - c2) * decay_full, c3 + (r3 - c3) * decay_full)
        rotors[0], rotors[1], rotors[2], rotors[3] = end
        rk4_step(body, model, aero, h, start, mid, end, air)
        start = end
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
