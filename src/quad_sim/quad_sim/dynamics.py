"""Rigid-body equations of motion of the quadrotor and their RK4 sub-step (pure, no rclpy).

The seed's equations (7)-(10): rotor thrusts k_F w^2 along body z and reaction moments k_M w^2
(the mixer of CrazyflieParams), gravity along -z of the world, Newton for the centre of mass,
Euler's equation J dw/dt = tau - w x J w for the body rates (principal axes: diagonal inertia),
and the quaternion kinematics dq/dt = q (x) (w, 0) / 2 in ROS order x, y, z, w.

Why scalar Python instead of numpy: the state has 13 entries and the matrices are 3x3, where a
numpy call (about 1 us) costs more than the arithmetic it does; plain float expressions on local
variables make one RK4 sub-step a few microseconds and allocate no arrays (benchmarks/sim.py).
"""
from __future__ import annotations

import math

from quad_sim.params import CrazyflieParams

# Layout of the flat rigid-body state list used by the integrator.
POSITION = slice(0, 3)
VELOCITY = slice(3, 6)
ORIENTATION = slice(6, 10)   # x, y, z, w
ANGULAR_VELOCITY = slice(10, 13)
RIGID_BODY_SIZE = 13


class RigidBodyDynamics:
    """The equations of motion of one vehicle, constants bound once for fast evaluation.

    `drag`: add linear drag -D R^T v in the body frame, D = diag(c_xy, c_xy, c_z) from the
    params (an approximation of rotor drag at moderate speed; off by default as in the seed).
    """

    def __init__(self, params: CrazyflieParams, drag: bool = False):
        self.params = params
        self.drag = drag
        mixer = params.mixer
        self._thrust_row = tuple(float(v) for v in mixer[0])
        self._roll_row = tuple(float(v) for v in mixer[1])
        self._pitch_row = tuple(float(v) for v in mixer[2])
        self._yaw_row = tuple(float(v) for v in mixer[3])
        self.rates = _make_rates(params, drag)

    def wrench(self, w0: float, w1: float, w2: float, w3: float):
        """(collective thrust [N], tau_x, tau_y, tau_z [N m]) of the rotor speeds [rad/s]."""
        s0, s1, s2, s3 = w0 * w0, w1 * w1, w2 * w2, w3 * w3
        t, r, p, y = self._thrust_row, self._roll_row, self._pitch_row, self._yaw_row
        return (t[0] * s0 + t[1] * s1 + t[2] * s2 + t[3] * s3,
                r[0] * s0 + r[1] * s1 + r[2] * s2 + r[3] * s3,
                p[0] * s0 + p[1] * s1 + p[2] * s2 + p[3] * s3,
                y[0] * s0 + y[1] * s1 + y[2] * s2 + y[3] * s3)

    def rk4_step(self, s: list, h: float, wrench_start, wrench_mid, wrench_end) -> None:
        """Advance the rigid-body state `s` (list, layout above) by `h` [s] in place.

        The wrenches are (thrust, tau_x, tau_y, tau_z) at the start, middle and end of the step
        (all equal without motor lag). The quaternion is renormalised afterwards.
        """
        rates = self.rates
        px, py, pz, vx, vy, vz, qx, qy, qz, qw, wx, wy, wz = s
        half = 0.5 * h

        a1 = rates(vx, vy, vz, qx, qy, qz, qw, wx, wy, wz, wrench_start)
        v2x, v2y, v2z = vx + half * a1[0], vy + half * a1[1], vz + half * a1[2]
        a2 = rates(v2x, v2y, v2z,
                   qx + half * a1[3], qy + half * a1[4], qz + half * a1[5], qw + half * a1[6],
                   wx + half * a1[7], wy + half * a1[8], wz + half * a1[9], wrench_mid)
        v3x, v3y, v3z = vx + half * a2[0], vy + half * a2[1], vz + half * a2[2]
        a3 = rates(v3x, v3y, v3z,
                   qx + half * a2[3], qy + half * a2[4], qz + half * a2[5], qw + half * a2[6],
                   wx + half * a2[7], wy + half * a2[8], wz + half * a2[9], wrench_mid)
        v4x, v4y, v4z = vx + h * a3[0], vy + h * a3[1], vz + h * a3[2]
        a4 = rates(v4x, v4y, v4z,
                   qx + h * a3[3], qy + h * a3[4], qz + h * a3[5], qw + h * a3[6],
                   wx + h * a3[7], wy + h * a3[8], wz + h * a3[9], wrench_end)

        sixth = h / 6.0
        s[0] = px + sixth * (vx + 2.0 * (v2x + v3x) + v4x)
        s[1] = py + sixth * (vy + 2.0 * (v2y + v3y) + v4y)
        s[2] = pz + sixth * (vz + 2.0 * (v2z + v3z) + v4z)
        s[3] = vx + sixth * (a1[0] + 2.0 * (a2[0] + a3[0]) + a4[0])
        s[4] = vy + sixth * (a1[1] + 2.0 * (a2[1] + a3[1]) + a4[1])
        s[5] = vz + sixth * (a1[2] + 2.0 * (a2[2] + a3[2]) + a4[2])
        qx += sixth * (a1[3] + 2.0 * (a2[3] + a3[3]) + a4[3])
        qy += sixth * (a1[4] + 2.0 * (a2[4] + a3[4]) + a4[4])
        qz += sixth * (a1[5] + 2.0 * (a2[5] + a3[5]) + a4[5])
        qw += sixth * (a1[6] + 2.0 * (a2[6] + a3[6]) + a4[6])
        inverse_norm = 1.0 / math.sqrt(qx * qx + qy * qy + qz * qz + qw * qw)
        s[6] = qx * inverse_norm
        s[7] = qy * inverse_norm
        s[8] = qz * inverse_norm
        s[9] = qw * inverse_norm
        s[10] = wx + sixth * (a1[7] + 2.0 * (a2[7] + a3[7]) + a4[7])
        s[11] = wy + sixth * (a1[8] + 2.0 * (a2[8] + a3[8]) + a4[8])
        s[12] = wz + sixth * (a1[9] + 2.0 * (a2[9] + a3[9]) + a4[9])


def _make_rates(params: CrazyflieParams, drag: bool):
    """rates(v, q, w, wrench) -> (dv/dt (3), dq/dt (4), dw/dt (3)) for the vehicle `params`.

    A closure so that the constants are cell variables (fast to read) rather than attributes.
    """
    inverse_mass = 1.0 / params.mass
    gravity = params.gravity
    jx, jy, jz = params.inertia_xx, params.inertia_yy, params.inertia_zz
    # Euler's equation per axis: dw_x/dt = (tau_x - (J_z - J_y) w_y w_z) / J_x, and cyclic.
    gyro_x, gyro_y, gyro_z = (jz - jy) / jx, (jx - jz) / jy, (jy - jx) / jz
    inverse_jx, inverse_jy, inverse_jz = 1.0 / jx, 1.0 / jy, 1.0 / jz
    drag_xy = params.drag_coefficient_xy * inverse_mass
    drag_z = params.drag_coefficient_z * inverse_mass

    def rates(vx, vy, vz, qx, qy, qz, qw, wx, wy, wz, wrench):
        thrust, tau_x, tau_y, tau_z = wrench
        specific_thrust = thrust * inverse_mass
        # Third column of R(q): the body z axis in the world frame.
        zx = 2.0 * (qx * qz + qy * qw)
        zy = 2.0 * (qy * qz - qx * qw)
        zz = 1.0 - 2.0 * (qx * qx + qy * qy)
        ax = specific_thrust * zx
        ay = specific_thrust * zy
        az = specific_thrust * zz - gravity
        if drag:
            xx, xy, xz = (1.0 - 2.0 * (qy * qy + qz * qz), 2.0 * (qx * qy + qz * qw),
                          2.0 * (qx * qz - qy * qw))
            yx, yy, yz = (2.0 * (qx * qy - qz * qw), 1.0 - 2.0 * (qx * qx + qz * qz),
                          2.0 * (qy * qz + qx * qw))
            # Body-frame velocity R^T v, scaled per axis, rotated back: -R D R^T v / m.
            bx = drag_xy * (xx * vx + xy * vy + xz * vz)
            by = drag_xy * (yx * vx + yy * vy + yz * vz)
            bz = drag_z * (zx * vx + zy * vy + zz * vz)
            ax -= xx * bx + yx * by + zx * bz
            ay -= xy * bx + yy * by + zy * bz
            az -= xz * bx + yz * by + zz * bz
        return (ax, ay, az,
                0.5 * (qw * wx + qy * wz - qz * wy),
                0.5 * (qw * wy + qz * wx - qx * wz),
                0.5 * (qw * wz + qx * wy - qy * wx),
                -0.5 * (qx * wx + qy * wy + qz * wz),
                (tau_x * inverse_jx - gyro_x * wy * wz),
                (tau_y * inverse_jy - gyro_y * wz * wx),
                (tau_z * inverse_jz - gyro_z * wx * wy))

    return rates
