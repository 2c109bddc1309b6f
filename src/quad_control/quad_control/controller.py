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

Terms for a real vehicle (ControllerGains switches each; their sources there):
- integral action: f -= d, the disturbance estimate d = K_i * integral of e_p, integrated by
  the stateful step `compute(state, reference, t)` over the time since the previous step,
  frozen while the force is limited, the rotors saturate or the error is beyond a band
  (anti-windup), and bounded per axis;
- rotor-drag feed-forward (Faessler et al. 2018): f += (sum w_i) R K R^T v_d / m with
  K = diag(k_d, k_d, k_z) and the rotor speeds the reference's thrust needs;
- motor-lag lead: the thrust command leads by tau du1/dt = m tau (f / |f|) . j_d, the
  reference's thrust rate times the motor time constant (the attitude, and so the direction
  of the force, is already led by the body-rate and angular-acceleration feed-forward).
Without `t` the step is stateless (no integration), as are the first step and every step after
`reset()`: the estimate starts at zero, so the first command is the plain law's.

Two implementations of one law: this module (with attitude.py and mixer.py) is the readable
one and the reference; quad_control.kernels is the same law compiled with numba, operation for
operation, for a batch of vehicles per call. SE3Controller steps with the compiled one by
default (`compiled=True`, ~20x faster: the node's per-step path); `compiled=False` steps with
this module's. tests/quad_control/test_kernels.py holds the two together.

A desired force the vehicle cannot produce (beyond max_tilt or the rotors' maximum thrust, or
pointing down) is replaced by the nearest feasible one with vertical priority, so that large
errors saturate instead of tipping the vehicle over. The four rotor speeds come from
quad_control.mixer, which keeps thrust and roll/pitch authority
before yaw when the demand saturates the rotors.
"""
from __future__ import annotations

import math
import typing

import numpy as np

from quad_control import disturbance as observer
from quad_control import kernels
from quad_control.attitude import attitude_error, desired_attitude
from quad_control.config import GEOMETRIC_LAW, ControllerGains
from quad_control.mixer import RotorMixer
from quad_model.flat_outputs import FlatOutputs
from quad_model.rotations import rotation_from_quaternion
from quad_model.state import VehicleState
from quad_model.vector3 import Rotation, Vector3, cross, dot, multiply, rotate, rotate_inverse, sub
from quad_model.vehicle import VehicleParams

_ZERO: Vector3 = (0.0, 0.0, 0.0)


class ControlOutput(typing.NamedTuple):
    """The command of one control step and what it was computed from.

    Vectors are tuples of floats (np.asarray them for array math). A named tuple rather than a
    frozen dataclass: the compiled step returns its fields as one tuple, which becomes a
    ControlOutput at the cost of one tuple copy (a dataclass costs a microsecond more per step).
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
    disturbance_estimate    [m/s^2] (3,) the integral action's estimate d, world frame
    observed_disturbance    [m/s^2] (3,) the disturbance observer's estimate d_hat of the
                            external acceleration (quad_control.disturbance), world frame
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
    disturbance_estimate: Vector3 = _ZERO
    observed_disturbance: Vector3 = _ZERO


# [s] a longer gap between two stateful steps is not integrated over (a paused or reset clock).
MAX_INTEGRATION_STEP_S = 0.1


class SE3Controller:
    """Geometric controller for one vehicle: `compute(state, reference, t)`, one control step.

    The step is stateful only through the integral action: `disturbance` [m/s^2] (world frame)
    and the time of the previous step; `reset()` clears both. Pure: usable without ROS.
    `compiled`: step with quad_control.kernels (the default) or with this module's Python law
    (the reference).
    """

    def __init__(self, params: VehicleParams, gains: ControllerGains = ControllerGains(),
                 compiled: bool = True):
        self.params = params
        self.gains = gains
        self.compiled = bool(compiled)
        self.mixer = RotorMixer(params)
        self._mass = params.mass
        self._gravity = params.gravity
        self._inertia = (params.inertia_xx, params.inertia_yy, params.inertia_zz)
        self._geometric = gains.law == GEOMETRIC_LAW
        self._max_force = self.mixer.max_thrust / params.mass
        self._min_vertical = gains.min_force_norm
        self._tan_max_tilt = math.tan(gains.max_tilt)
        self._lead = (params.motor_time_constant
                      if gains.motor_lag_compensation and params.motor_time_constant > 0 else 0.0)
        # Rotor drag per rotor speed [kg/rad], body x, y, z: Faessler's D times m / sum(w).
        drag = (params.rotor_drag_coefficient, params.rotor_drag_coefficient,
                params.induced_inflow_coefficient)
        self._rotor_drag = drag if gains.drag_compensation and any(drag) else None
        self._band_squared = gains.integral_error_band ** 2
        self._disturbance: Vector3 = _ZERO
        self._last_time = None
        # The disturbance observer (quad_control.disturbance): its rates L1, L2, the model's
        # constants, and its state (ready: a modelled acceleration of the last step is known).
        self._observer = gains.disturbance_observer
        self._observer_rates = observer.observer_rates(gains.disturbance_observer_bandwidth,
                                                       gains.disturbance_observer_damping)
        self._model_drag = drag if self._rotor_drag is not None else _ZERO
        self._observer_ready = False
        self._predicted_velocity: Vector3 = _ZERO
        self._observed: Vector3 = _ZERO
        self._observed_rate: Vector3 = _ZERO
        self._modelled_speeds = (0.0, 0.0, 0.0, 0.0)
        self._commanded_speeds = (0.0, 0.0, 0.0, 0.0)
        self._modelled_acceleration: Vector3 = _ZERO
        # The compiled step's constants and integral state (quad_control.kernels' layouts).
        self._parameters = kernels.parameter_vector(params, gains, self.mixer,
                                                    MAX_INTEGRATION_STEP_S)
        self._integrator = kernels.new_integrators(1)[0]
        if self.compiled:
            # Load the kernel (compile it, with a cold cache) now, not at the first odometry
            # message, where the lock-step simulator would wait for it: a stateless step.
            self.compute_motion(_ZERO, _ZERO, (0.0, 0.0, 0.0, 1.0), _ZERO,
                                FlatOutputs.hover(_ZERO))

    @property
    def parameter_row(self) -> np.ndarray:
        """This controller's constants in quad_control.kernels' parameter layout (a copy): a
        row of the batch call `kernels.control`."""
        return self._parameters.copy()

    @property
    def integrator_row(self) -> np.ndarray:
        """The compiled law's integral state itself (kernels' integrator layout), for a compiled
        loop that steps this controller with `kernels` directly; updated in place."""
        if not self.compiled:
            raise ValueError('integrator_row is the compiled law\'s state: this controller '
                             'steps with the Python law')
        return self._integrator

    @property
    def disturbance(self) -> Vector3:
        """[m/s^2] the disturbance estimate of the integral action (world frame)."""
        if self.compiled:
            return tuple(self._integrator[0:3].tolist())
        return self._disturbance

    @disturbance.setter
    def disturbance(self, value) -> None:
        x, y, z = (float(v) for v in value)
        self._disturbance = (x, y, z)
        self._integrator[0:3] = self._disturbance

    @property
    def observed_disturbance(self) -> Vector3:
        """[m/s^2] the disturbance observer's estimate d_hat (world frame)."""
        if self.compiled:
            return tuple(self._integrator[kernels.OBSERVED:kernels.OBSERVED + 3].tolist())
        return self._observed

    def reset(self) -> None:
        """Forget the disturbance estimates and the time of the last step."""
        self.disturbance = _ZERO
        self._last_time = None
        self._observer_ready = False
        self._observed = self._observed_rate = _ZERO
        self._integrator[:] = kernels.new_integrators(1)[0]

    def compute(self, state: VehicleState, reference: FlatOutputs, t=None) -> ControlOutput:
        """Thrust, moments and rotor speeds that steer `state` onto `reference` at time `t` [s]
        (None: a stateless step, nothing integrated or remembered)."""
        return self.compute_motion(state.position.tolist(), state.velocity.tolist(),
                                   state.orientation.tolist(), state.angular_velocity.tolist(),
                                   reference, t)

    def compute_motion(self, position, velocity, orientation, angular_velocity,
                       reference: FlatOutputs, t=None) -> ControlOutput:
        """`compute` for a state given as sequences of floats: position [m] and velocity [m/s]
        in the world frame, the unit quaternion x, y, z, w and the body rates [rad/s] (the
        node's path from odometry, which skips building a VehicleState)."""
        if not self.compiled:
            return self._compute_python(position, velocity, orientation, angular_velocity,
                                        reference, t)
        reference_time = math.nan if t is None else float(t)
        return tuple.__new__(ControlOutput, kernels.step(
            tuple(position), tuple(velocity), tuple(orientation), tuple(angular_velocity),
            reference.position, reference.velocity, reference.acceleration, reference.jerk,
            reference.snap, reference.yaw, reference.yaw_rate, reference.yaw_acceleration,
            self._parameters, self._integrator, reference_time))

    def _compute_python(self, position, velocity, orientation, angular_velocity,
                        reference: FlatOutputs, t=None) -> ControlOutput:
        """`compute_motion` with this module's law (the reference of quad_control.kernels)."""
        gains = self.gains
        rotation = rotation_from_quaternion(orientation)
        omega = tuple(angular_velocity)
        position_error = sub(position, reference.position)
        velocity_error = sub(velocity, reference.velocity)
        acceleration, jerk, snap = reference.acceleration, reference.jerk, reference.snap
        if self._rotor_drag is not None:
            acceleration, jerk, snap = self._add_drag(rotation, reference)
        step = self._integration_step(t)
        if gains.integral:
            # The estimate so far: the first step (zero estimate) is the plain law's.
            acceleration = sub(acceleration, self._disturbance)
        if self._observer:
            self._observe(rotation, velocity, step, t)
            acceleration = sub(acceleration, self._observed)
            if gains.disturbance_rate_feedforward:
                # The force must turn with the disturbance: its rate leads the attitude
                # (body rates) and the thrust (motor-lag lead) as the reference's jerk does.
                jerk = sub(jerk, self._observed_rate)
        force = self._desired_force(position_error, velocity_error, acceleration)
        limited = self._limit_force(force)
        force_limited = limited is not force
        if force_limited:
            # The limit, not the reference, shapes R_d now: its derivatives are not known.
            force, jerk, snap = limited, _ZERO, _ZERO
        thrust = self._mass * dot(force, rotation[2])
        if self._lead and not force_limited:
            thrust += self._thrust_lead(force, jerk)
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
        if self._observer and t is not None:
            self._remember_command(rotation, velocity, rotor_speeds)
        if step and gains.integral and not (force_limited or saturated) and \
                dot(position_error, position_error) <= self._band_squared:
            # Anti-windup: nothing is integrated while the command is limited.
            self._integrate(position_error, step)
        return ControlOutput(thrust, moments, rotor_speeds, saturated, force_limited,
                             desired.rotation,
                             desired.angular_velocity, desired.angular_acceleration,
                             position_error, velocity_error, e_rotation, e_omega,
                             self._disturbance, self._observed)

    def _observe(self, rotation, velocity, step: float, t) -> None:
        """The observer's step to this measurement: over `step` [s] from the last one (the
        rotors' modelled speeds and a_model brought to now), or a restart (v_hat = v, d_hat
        kept) at a stateful step that has no previous one."""
        if step and self._observer_ready:
            speeds = observer.rotor_response(self._modelled_speeds, self._commanded_speeds,
                                             step, self.params.motor_time_constant)
            end = observer.modelled_acceleration(
                rotation, velocity, speeds, self._mass, self._gravity,
                self.params.thrust_coefficient, self._model_drag)
            rate_1, rate_2 = self._observer_rates
            previous = self._observed
            self._predicted_velocity, self._observed = observer.observe(
                velocity, self._predicted_velocity, self._observed,
                self._modelled_acceleration, end, step, rate_1, rate_2,
                self.gains.disturbance_observer_limit)
            self._observed_rate = observer.filtered_rate(
                self._observed_rate, previous, self._observed, step,
                self.gains.disturbance_rate_bandwidth)
            self._modelled_speeds, self._modelled_acceleration = speeds, end
        elif t is not None:
            self._predicted_velocity = tuple(velocity)
            self._observed_rate = _ZERO
            self._observer_ready = False

    def _remember_command(self, rotation, velocity, rotor_speeds) -> None:
        """The command of this step, held until the next; at a restart the rotors are taken at
        it, and a_model now from them."""
        if not self._observer_ready:
            self._modelled_speeds = rotor_speeds
            self._modelled_acceleration = observer.modelled_acceleration(
                rotation, velocity, rotor_speeds, self._mass, self._gravity,
                self.params.thrust_coefficient, self._model_drag)
        self._commanded_speeds = rotor_speeds
        self._observer_ready = True

    def _thrust_lead(self, force: Vector3, jerk: Vector3) -> float:
        """[N] tau du1/dt of the reference: the thrust a first-order rotor lag of time constant
        tau delivers late, m tau (f / |f|) . j_d (on the trajectory d|f|/dt = f . j_d / |f|)."""
        norm = math.sqrt(dot(force, force))
        return self._mass * self._lead * dot(force, jerk) / norm if norm > 0 else 0.0

    def _integration_step(self, t) -> float:
        """[s] the time to integrate over at the step at `t` (0: none), remembering `t`."""
        if t is None or not (self.gains.integral or self._observer):
            return 0.0
        last, self._last_time = self._last_time, float(t)
        if last is None:
            return 0.0
        step = self._last_time - last
        return step if 0.0 < step <= MAX_INTEGRATION_STEP_S else 0.0

    def _integrate(self, position_error: Vector3, step: float) -> None:
        """d += K_i e_p dt, each axis bounded by integral_limit (used from the next step)."""
        ki, limit = self.gains.integral_gain, self.gains.integral_limit
        previous = self._disturbance
        self._disturbance = tuple(
            min(max(previous[i] + ki[i] * position_error[i] * step, -limit[i]), limit[i])
            for i in range(3))

    def _add_drag(self, rotation, reference: FlatOutputs) -> tuple:
        """(a_d, j_d, s_d) with the rotor drag added: D v_d, D a_d, D j_d for
        D = (sum w) R K R^T / m, the rotor speeds those the reference's thrust needs (shared
        equally) and R the current attitude (Faessler et al.'s feed-forward and its
        derivatives, the slow change of D neglected)."""
        params = self.params
        acceleration = reference.acceleration
        fx, fy, fz = acceleration[0], acceleration[1], acceleration[2] + self._gravity
        thrust = self._mass * math.sqrt(fx * fx + fy * fy + fz * fz)
        scale = 4.0 * math.sqrt(thrust / (4.0 * params.thrust_coefficient)) / self._mass
        kx, ky, kz = self._rotor_drag
        kx, ky, kz = scale * kx, scale * ky, scale * kz

        def drag(vector, base):
            body = rotate_inverse(rotation, vector)
            extra = rotate(rotation, (kx * body[0], ky * body[1], kz * body[2]))
            return (base[0] + extra[0], base[1] + extra[1], base[2] + extra[2])
        return (drag(reference.velocity, acceleration), drag(acceleration, reference.jerk),
                drag(reference.jerk, reference.snap))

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
