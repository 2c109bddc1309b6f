"""Geometric tracking controller on SE(3) (Lee, Leok & McClamroch 2010; Mellinger & Kumar 2011).

Translation (world frame, both laws): with e_p = p - p_d and e_v = v - v_d,

    f = -K_p e_p - K_v e_v + a_d + g e3          (desired mass-normalised force, m/s^2)
    u1 = m f . b3                                 (collective thrust along the body z axis b3)

and the desired attitude R_d from f and the yaw (quad_control.attitude). Rotation, with
e_R = vee(R_d^T R - R^T R_d) / 2 and e_w = w - R^T R_d w_d:

- 'geometric' (the default):
      tau = J (-K_R e_R - K_w e_w - w x R^T R_d w_d + R^T R_d dw_d/dt) + w x J w
  gains scaled by the inertia J (so they are angular accelerations, the same for any vehicle
  size), the gyroscopic term w x J w cancelled, and the desired body rates w_d and angular
  acceleration fed forward from the reference's jerk, snap and yaw derivatives.
- 'seed' (the seed's eq. (15), for comparison): tau = -K_R e_R - K_w w, with moment gains and
  no feed-forward, so the attitude loop lags on fast segments.

A desired force the vehicle cannot produce (beyond max_tilt or the rotors' maximum thrust, or
pointing down) is replaced by the nearest feasible one with vertical priority, so that large
errors saturate instead of tipping the vehicle over. The four rotor speeds come from
quad_control.mixer, which keeps thrust and roll/pitch authority
before yaw when the demand saturates the rotors.
"""
from __future__ import annotations

import dataclasses
import math

from quad_control.attitude import attitude_error, desired_attitude
from quad_control.config import GEOMETRIC_LAW, ControllerGains
from quad_control.mixer import RotorMixer
from quad_model.flat_outputs import FlatOutputs
from quad_model.rotations import rotation_from_quaternion
from quad_model.state import VehicleState
from quad_model.vector3 import Rotation, Vector3, cross, dot, multiply, rotate, rotate_inverse, sub
from quad_model.vehicle import VehicleParams

_ZERO: Vector3 = (0.0, 0.0, 0.0)


@dataclasses.dataclass(frozen=True)
class ControlOutput:
    """The command of one control step and what it was computed from.

    Vectors are tuples of floats (np.asarray them for array math).
    thrust                  [N] collective thrust u1 the law asks for
    moments                 [N m] (3,) body moments the law asks for
    rotor_speeds            [rad/s] (4,) commanded speeds after mixing and saturation
    saturated               the demand exceeded the rotor limits and was reduced by the mixer
    force_limited           the desired force exceeded max_tilt or the maximum thrust (or
                            pointed down) and was limited before the attitude was computed
    desired_rotation        R_d as its columns (b1_d, b2_d, b3_d) in the world frame
    desired_angular_velocity      [rad/s] (3,) w_d in the desired body frame
    desired_angular_acceleration  [rad/s^2] (3,) dw_d/dt in the desired body frame
    position_error          [m] (3,) p - p_d, world frame
    velocity_error          [m/s] (3,) v - v_d, world frame
    attitude_error          [-] (3,) e_R, body frame (|e_R| = sine of the angle error)
    angular_velocity_error  [rad/s] (3,) w - R^T R_d w_d, body frame (for either law)
    """

    thrust: float
    moments: Vector3
    rotor_speeds: tuple[float, float, float, float]
    saturated: bool
    force_limited: bool
    desired_rotation: Rotation
    desired_angular_velocity: Vector3
    desired_angular_acceleration: Vector3
    position_error: Vector3
    velocity_error: Vector3
    attitude_error: Vector3
    angular_velocity_error: Vector3


class SE3Controller:
    """Stateless geometric controller for one vehicle: `compute(state, reference)`."""

    def __init__(self, params: VehicleParams, gains: ControllerGains = ControllerGains()):
        self.params = params
        self.gains = gains
        self.mixer = RotorMixer(params)
        self._mass = params.mass
        self._gravity = params.gravity
        self._inertia = (params.inertia_xx, params.inertia_yy, params.inertia_zz)
        self._geometric = gains.law == GEOMETRIC_LAW
        self._max_force = self.mixer.max_thrust / params.mass
        self._min_vertical = gains.min_force_norm
        self._tan_max_tilt = math.tan(gains.max_tilt)

    def compute(self, state: VehicleState, reference: FlatOutputs) -> ControlOutput:
        """Thrust, moments and rotor speeds that steer `state` onto `reference`."""
        return self.compute_motion(state.position.tolist(), state.velocity.tolist(),
                                   state.orientation.tolist(), state.angular_velocity.tolist(),
                                   reference)

    def compute_motion(self, position, velocity, orientation, angular_velocity,
                       reference: FlatOutputs) -> ControlOutput:
        """`compute` for a state given as sequences of floats: position [m] and velocity [m/s]
        in the world frame, the unit quaternion x, y, z, w and the body rates [rad/s] (the
        node's path from odometry, which skips building a VehicleState)."""
        gains = self.gains
        rotation = rotation_from_quaternion(orientation)
        omega = tuple(angular_velocity)
        position_error = sub(position, reference.position)
        velocity_error = sub(velocity, reference.velocity)
        force = self._desired_force(position_error, velocity_error, reference.acceleration)
        limited = self._limit_force(force)
        jerk, snap = reference.jerk, reference.snap
        force_limited = limited is not force
        if force_limited:
            # The limit, not the reference, shapes R_d now: its derivatives are not known.
            force, jerk, snap = limited, _ZERO, _ZERO
        thrust = self._mass * dot(force, rotation[2])
        # Feed-forward from the reference alone (the flat trajectory), as in Mellinger & Kumar:
        # on the trajectory f = a_d + g e3, so df/dt = jerk and d2f/dt2 = snap.
        desired = desired_attitude(force, jerk, snap, reference.yaw,
                                   reference.yaw_rate, reference.yaw_acceleration, rotation,
                                   gains.min_force_norm, gains.min_heading_norm)
        e_rotation = attitude_error(desired.rotation, rotation)
        # R^T R_d maps the desired body frame into the actual body frame.
        omega_desired = rotate_inverse(rotation, rotate(desired.rotation,
                                                        desired.angular_velocity))
        e_omega = sub(omega, omega_desired)
        if self._geometric:
            moments = self._geometric_moments(rotation, desired, omega, omega_desired,
                                              e_rotation, e_omega)
        else:
            moments = self._seed_moments(omega, e_rotation)
        rotor_speeds, saturated = self.mixer.mix(thrust, moments)
        return ControlOutput(thrust, moments, rotor_speeds, saturated, force_limited,
                             desired.rotation,
                             desired.angular_velocity, desired.angular_acceleration,
                             position_error, velocity_error, e_rotation, e_omega)

    def _desired_force(self, position_error: Vector3, velocity_error: Vector3,
                       acceleration: Vector3) -> Vector3:
        """f = -K_p e_p - K_v e_v + a_d + g e3 [m/s^2]."""
        kp, kv = self.gains.position_gain, self.gains.velocity_gain
        return (-kp[0] * position_error[0] - kv[0] * velocity_error[0] + acceleration[0],
                -kp[1] * position_error[1] - kv[1] * velocity_error[1] + acceleration[1],
                -kp[2] * position_error[2] - kv[2] * velocity_error[2] + acceleration[2]
                + self._gravity)

    def _limit_force(self, force: Vector3) -> Vector3:
        """`force` itself when feasible, else the nearest force with vertical priority: the
        vertical part at least min_force_norm (the thrust axis never points down) and at most
        the rotors' maximum, then the horizontal part shortened to fit max_tilt and the maximum
        thrust."""
        fx, fy, fz = force
        limited_z = min(max(fz, self._min_vertical), self._max_force)
        horizontal = math.hypot(fx, fy)
        allowed = min(limited_z * self._tan_max_tilt,
                      math.sqrt(max(self._max_force ** 2 - limited_z ** 2, 0.0)))
        if limited_z == fz and horizontal <= allowed:
            return force
        shrink = allowed / horizontal if horizontal > allowed else 1.0
        return (fx * shrink, fy * shrink, limited_z)

    def _geometric_moments(self, rotation, desired, omega, omega_desired, e_rotation,
                           e_omega) -> Vector3:
        kr, kw = self.gains.attitude_gain, self.gains.angular_rate_gain
        alpha_desired = rotate_inverse(rotation, rotate(desired.rotation,
                                                        desired.angular_acceleration))
        transport = cross(omega, omega_desired)
        angular_acceleration = (
            -kr[0] * e_rotation[0] - kw[0] * e_omega[0] - transport[0] + alpha_desired[0],
            -kr[1] * e_rotation[1] - kw[1] * e_omega[1] - transport[1] + alpha_desired[1],
            -kr[2] * e_rotation[2] - kw[2] * e_omega[2] - transport[2] + alpha_desired[2])
        inertia = self._inertia
        gyroscopic = cross(omega, multiply(inertia, omega))
        moments = multiply(inertia, angular_acceleration)
        return (moments[0] + gyroscopic[0], moments[1] + gyroscopic[1],
                moments[2] + gyroscopic[2])

    def _seed_moments(self, omega, e_rotation) -> Vector3:
        kr, kw = self.gains.seed_attitude_gain, self.gains.seed_angular_rate_gain
        return (-kr[0] * e_rotation[0] - kw[0] * omega[0],
                -kr[1] * e_rotation[1] - kw[1] * omega[1],
                -kr[2] * e_rotation[2] - kw[2] * omega[2])
