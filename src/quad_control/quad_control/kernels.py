"""The SE(3) law of quad_control.controller compiled with numba, for a batch of vehicles per call.

`control(states, references, parameters, integrators, times, outputs)` runs one control step of
N vehicles: row i of each array is vehicle i. The readable law, and its reference, is
quad_control.controller (with attitude.py and mixer.py); this module repeats it operation for
operation, in the same order, so that the two agree to rounding (tests/quad_control/
test_kernels.py holds them to 1e-12 relative on the pinned and on random cases). Change the law
there first, then here.

Why numba: the law is ~600 floating-point operations on 3-vectors, where a numpy call costs more
than its arithmetic and the tuple code of controller.py still costs ~30 us a step in CPython.
Compiled (cached on disk, like quad_sim.dynamics, which shares quad_model's formulas the same
way), a step of one vehicle costs well under a microsecond, and N vehicles cost one call.

Layouts (float64 rows; the *_SIZE constants are the row lengths):
- state (STATE_SIZE = 13): position [m] (3), velocity [m/s] (3), world frame; unit quaternion
  x, y, z, w (4); body rates [rad/s] (3) (quad_sim.dynamics' rigid-body layout);
- reference (REFERENCE_SIZE = 18): position, velocity, acceleration, jerk, snap (3 each,
  world frame, SI), yaw [rad], yaw rate [rad/s], yaw acceleration [rad/s^2];
- parameters (PARAMETERS_SIZE): the vehicle, gains and mixer constants of one controller,
  built by `parameter_vector`;
- integrator (INTEGRATOR_SIZE = 25): the integral action's disturbance estimate [m/s^2] (3,
  world frame), the time [s] of the previous stateful step (NaN: none yet), then the
  disturbance observer's state (quad_control.disturbance): v_hat [m/s] (3), d_hat [m/s^2] (3,
  at OBSERVED), the modelled rotor speeds [rad/s] (4), the last commanded ones (4), the
  modelled acceleration over the next step [m/s^2] (3), 1.0 once those are known, and the
  filtered rate of d_hat [m/s^3] (3); updated in place;
- times (N,): the step's time [s], NaN for a stateless step (nothing integrated or remembered);
- output (OUTPUT_SIZE): what ControlOutput holds, in the offsets below (flags as 0.0 / 1.0).
"""
from __future__ import annotations

import math

import numba
import numpy as np

from quad_control import disturbance
from quad_control.config import GEOMETRIC_LAW, ControllerGains
from quad_model import vector3
from quad_model.rotations import rotation_from_quaternion
from quad_model.vehicle import VehicleParams

STATE_SIZE = 13
REFERENCE_SIZE = 18
INTEGRATOR_SIZE = 25
# Integrator offsets of the observer's state.
_PREDICTED = 4          # 3: v_hat [m/s]
OBSERVED = 7            # 3: d_hat [m/s^2]
_MODELLED_SPEEDS = 10   # 4 [rad/s]
_COMMANDED_SPEEDS = 14  # 4 [rad/s]
_MODELLED_ACCELERATION = 18  # 3 [m/s^2]
_READY = 21
_OBSERVED_RATE = 22     # 3 [m/s^3]

# Parameter offsets.
_MASS, _GRAVITY = 0, 1
_INERTIA = 2            # 3: J_xx, J_yy, J_zz [kg m^2]
_MAX_FORCE = 5          # [m/s^2] the rotors' maximum thrust over the mass
_MIN_FORCE_NORM = 6     # [m/s^2] also the least vertical force of the force limit
_MIN_HEADING_NORM = 7
_TAN_MAX_TILT = 8
_LEAD = 9               # [s] motor-lag lead (0: off)
_DRAG_ON = 10           # 1.0: rotor-drag feed-forward on
_ROTOR_DRAG = 11        # 3: k_d, k_d, k_z [kg/rad]
_THRUST_COEFFICIENT = 14
_GEOMETRIC = 15         # 1.0: the geometric law, 0.0: the seed law
_INTEGRAL = 16          # 1.0: integral action on
_POSITION_GAIN = 17     # 3 each from here: K_p, K_v, K_R, K_w, seed K_R, seed K_w, K_i, limit
_VELOCITY_GAIN = 20
_ATTITUDE_GAIN = 23
_RATE_GAIN = 26
_SEED_ATTITUDE_GAIN = 29
_SEED_RATE_GAIN = 32
_INTEGRAL_GAIN = 35
_INTEGRAL_LIMIT = 38
_BAND_SQUARED = 41      # [m^2] integral_error_band squared
_MAX_STEP = 42          # [s] longest gap integrated over
_PER_NEWTON = 43        # w^2 per newton of collective thrust
_ROLL_PITCH = 44        # 8: (c_x, c_y) per rotor, w^2 per N m of roll and pitch moment
_YAW = 52               # 4: w^2 per N m of yaw moment, per rotor
_LOW, _HIGH = 56, 57    # [rad^2/s^2] the squared rotor speed limits
_MIN_THRUST, _MAX_THRUST = 58, 59  # [N] the collective thrust limits
_OBSERVER = 60          # 1.0: the disturbance observer on
_OBSERVER_RATES = 61    # 2: L1 [1/s], L2 [1/s^2]
_OBSERVER_LIMIT = 63    # 3 [m/s^2]
_MOTOR_TIME_CONSTANT = 66  # [s] the observer's rotor model
_MODEL_DRAG = 67        # 3: the observer's drag model k_d, k_d, k_z [kg/rad] (0: none)
_RATE_FEEDFORWARD = 70  # 1.0: the estimate's rate subtracted from the jerk
_RATE_BANDWIDTH = 71    # [rad/s]
PARAMETERS_SIZE = 72

# Output offsets.
THRUST = 0
MOMENTS = 1               # 3
ROTOR_SPEEDS = 4          # 4
SATURATED = 8
FORCE_LIMITED = 9
DESIRED_ROTATION = 10     # 9: the columns b1_d, b2_d, b3_d
DESIRED_ANGULAR_VELOCITY = 19
DESIRED_ANGULAR_ACCELERATION = 22
POSITION_ERROR = 25
VELOCITY_ERROR = 28
ATTITUDE_ERROR = 31
ANGULAR_VELOCITY_ERROR = 34
DISTURBANCE = 37
OBSERVED_DISTURBANCE = 40
OUTPUT_SIZE = 43

# quad_model's formulas, compiled and inlined (as quad_sim.dynamics does).
_inline = numba.njit(cache=True, inline='always')
_rotation = _inline(rotation_from_quaternion)
_add, _sub, _scale = _inline(vector3.add), _inline(vector3.sub), _inline(vector3.scale)
_multiply, _dot, _cross = _inline(vector3.multiply), _inline(vector3.dot), _inline(vector3.cross)
_norm, _rotate = _inline(vector3.norm), _inline(vector3.rotate)
# The disturbance observer's formulas (quad_control.disturbance), likewise.
_observe = _inline(disturbance.observe)
_rotor_response = _inline(disturbance.rotor_response)
_modelled_acceleration = _inline(disturbance.modelled_acceleration)
_filtered_rate = _inline(disturbance.filtered_rate)


@_inline
def _rotate_inverse(rotation, w):
    """vector3.rotate_inverse, whose call of vector3.dot numba cannot follow."""
    b1, b2, b3 = rotation
    return (_dot(b1, w), _dot(b2, w), _dot(b3, w))


_ZERO = (0.0, 0.0, 0.0)


def parameter_vector(params: VehicleParams, gains: ControllerGains, mixer, max_step: float
                     ) -> np.ndarray:
    """The constants of one controller in the kernels' layout: `mixer` is its RotorMixer
    (the allocation), `max_step` [s] the longest gap integrated over."""
    p = np.zeros(PARAMETERS_SIZE)
    p[_MASS], p[_GRAVITY] = params.mass, params.gravity
    p[_INERTIA:_INERTIA + 3] = (params.inertia_xx, params.inertia_yy, params.inertia_zz)
    p[_MAX_FORCE] = mixer.max_thrust / params.mass
    p[_MIN_FORCE_NORM], p[_MIN_HEADING_NORM] = gains.min_force_norm, gains.min_heading_norm
    p[_TAN_MAX_TILT] = math.tan(gains.max_tilt)
    p[_LEAD] = (params.motor_time_constant
                if gains.motor_lag_compensation and params.motor_time_constant > 0 else 0.0)
    drag = (params.rotor_drag_coefficient, params.rotor_drag_coefficient,
            params.induced_inflow_coefficient)
    p[_DRAG_ON] = float(gains.drag_compensation and any(drag))
    p[_ROTOR_DRAG:_ROTOR_DRAG + 3] = drag
    p[_THRUST_COEFFICIENT] = params.thrust_coefficient
    p[_GEOMETRIC] = float(gains.law == GEOMETRIC_LAW)
    p[_INTEGRAL] = float(gains.integral)
    for offset, triple in ((_POSITION_GAIN, gains.position_gain),
                           (_VELOCITY_GAIN, gains.velocity_gain),
                           (_ATTITUDE_GAIN, gains.attitude_gain),
                           (_RATE_GAIN, gains.angular_rate_gain),
                           (_SEED_ATTITUDE_GAIN, gains.seed_attitude_gain),
                           (_SEED_RATE_GAIN, gains.seed_angular_rate_gain),
                           (_INTEGRAL_GAIN, gains.integral_gain),
                           (_INTEGRAL_LIMIT, gains.integral_limit)):
        p[offset:offset + 3] = triple
    p[_BAND_SQUARED] = gains.integral_error_band ** 2
    p[_MAX_STEP] = max_step
    per_newton, roll_pitch, yaw, low, high = mixer.allocation()
    p[_PER_NEWTON] = per_newton
    p[_ROLL_PITCH:_ROLL_PITCH + 8] = np.ravel(roll_pitch)
    p[_YAW:_YAW + 4] = yaw
    p[_LOW], p[_HIGH] = low, high
    p[_MIN_THRUST], p[_MAX_THRUST] = mixer.min_thrust, mixer.max_thrust
    p[_OBSERVER] = float(gains.disturbance_observer)
    p[_OBSERVER_RATES:_OBSERVER_RATES + 2] = disturbance.observer_rates(
        gains.disturbance_observer_bandwidth, gains.disturbance_observer_damping)
    p[_OBSERVER_LIMIT:_OBSERVER_LIMIT + 3] = gains.disturbance_observer_limit
    p[_MOTOR_TIME_CONSTANT] = params.motor_time_constant
    if p[_DRAG_ON]:
        p[_MODEL_DRAG:_MODEL_DRAG + 3] = drag
    p[_RATE_FEEDFORWARD] = float(gains.disturbance_rate_feedforward)
    p[_RATE_BANDWIDTH] = gains.disturbance_rate_bandwidth
    return p


def reference_row(reference) -> list:
    """The reference layout of a FlatOutputs (18 floats)."""
    return [*reference.position, *reference.velocity, *reference.acceleration, *reference.jerk,
            *reference.snap, reference.yaw, reference.yaw_rate, reference.yaw_acceleration]


def output_row(output) -> list:
    """The output layout of a ControlOutput (OUTPUT_SIZE floats, flags as 0.0 / 1.0)."""
    return [output.thrust, *output.moments, *output.rotor_speeds, float(output.saturated),
            float(output.force_limited), *output.desired_rotation[0],
            *output.desired_rotation[1], *output.desired_rotation[2],
            *output.desired_angular_velocity, *output.desired_angular_acceleration,
            *output.position_error, *output.velocity_error, *output.attitude_error,
            *output.angular_velocity_error, *output.disturbance_estimate,
            *output.observed_disturbance]


def new_integrators(count: int) -> np.ndarray:
    """(count, INTEGRATOR_SIZE): zero estimates, no previous step."""
    integrators = np.zeros((count, INTEGRATOR_SIZE))
    integrators[:, 3] = np.nan
    return integrators


@numba.njit(cache=True)
def control(states, references, parameters, integrators, times, outputs):
    """One control step of each vehicle i (row i of every argument; see the module docstring):
    `outputs` written and `integrators` updated in place."""
    for i in range(states.shape[0]):
        s, r = states[i], references[i]
        result = _law((s[0], s[1], s[2]), (s[3], s[4], s[5]), (s[6], s[7], s[8], s[9]),
                      (s[10], s[11], s[12]), (r[0], r[1], r[2]), (r[3], r[4], r[5]),
                      (r[6], r[7], r[8]), (r[9], r[10], r[11]), (r[12], r[13], r[14]), r[15],
                      r[16], r[17], parameters[i], integrators[i], times[i])
        _write(outputs[i], result)


@numba.njit(cache=True)
def step(position, velocity, orientation, angular_velocity, reference_position,
         reference_velocity, acceleration, jerk, snap, yaw, yaw_rate, yaw_acceleration,
         parameters, integrator, t):
    """One control step of one vehicle from tuples of floats (the state's and the reference's
    fields, `parameters` and `integrator` its rows, `t` NaN for a stateless step): the
    fields of ControlOutput as one tuple, in its order. The per-step path of SE3Controller:
    tuples in and out cost less than filling and reading arrays."""
    return _law(position, velocity, orientation, angular_velocity, reference_position,
                reference_velocity, acceleration, jerk, snap, yaw, yaw_rate, yaw_acceleration,
                parameters, integrator, t)


@numba.njit(cache=True)
def _write(out, result):
    """`_law`'s result into an output row."""
    (thrust, moments, speeds, saturated, force_limited, rotation, rate, acceleration,
     position_error, velocity_error, e_rotation, e_omega, estimate, observed) = result
    out[THRUST] = thrust
    _put(out, MOMENTS, moments)
    for i in range(4):
        out[ROTOR_SPEEDS + i] = speeds[i]
    out[SATURATED] = 1.0 if saturated else 0.0
    out[FORCE_LIMITED] = 1.0 if force_limited else 0.0
    for column in range(3):
        _put(out, DESIRED_ROTATION + 3 * column, rotation[column])
    _put(out, DESIRED_ANGULAR_VELOCITY, rate)
    _put(out, DESIRED_ANGULAR_ACCELERATION, acceleration)
    _put(out, POSITION_ERROR, position_error)
    _put(out, VELOCITY_ERROR, velocity_error)
    _put(out, ATTITUDE_ERROR, e_rotation)
    _put(out, ANGULAR_VELOCITY_ERROR, e_omega)
    _put(out, DISTURBANCE, estimate)
    _put(out, OBSERVED_DISTURBANCE, observed)


@numba.njit(cache=True)
def _triple(row, offset):
    return (row[offset], row[offset + 1], row[offset + 2])


@numba.njit(cache=True)
def _put(row, offset, vector):
    row[offset], row[offset + 1], row[offset + 2] = vector[0], vector[1], vector[2]


@numba.njit(cache=True)
def _law(position, velocity, orientation, omega, reference_position, reference_velocity,
         acceleration, jerk, snap, yaw, yaw_rate, yaw_acceleration, p, integrator, t):
    """SE3Controller._compute_python of one vehicle, step by step: ControlOutput's fields."""
    rotation = _rotation(orientation)
    position_error = _sub(position, reference_position)
    velocity_error = _sub(velocity, reference_velocity)
    if p[_DRAG_ON] != 0.0:
        acceleration, jerk, snap = _add_drag(p, rotation, reference_velocity, acceleration, jerk,
                                             snap)
    step = _integration_step(p, integrator, t)
    estimate = _triple(integrator, 0)
    if p[_INTEGRAL] != 0.0:
        acceleration = _sub(acceleration, estimate)
    if p[_OBSERVER] != 0.0:
        _observer_step(p, integrator, rotation, velocity, step, t)
        acceleration = _sub(acceleration, _triple(integrator, OBSERVED))
        if p[_RATE_FEEDFORWARD] != 0.0:
            jerk = _sub(jerk, _triple(integrator, _OBSERVED_RATE))
    force = _desired_force(p, position_error, velocity_error, acceleration)
    force_limited, limited = _limit_force(p, force)
    if force_limited:
        force, jerk, snap = limited, _ZERO, _ZERO
    thrust = p[_MASS] * _dot(force, rotation[2])
    if p[_LEAD] != 0.0 and not force_limited:
        thrust += _thrust_lead(p, force, jerk)
    desired_rotation, desired_rate, desired_acceleration = _desired_attitude(
        force, jerk, snap, yaw, yaw_rate, yaw_acceleration, rotation, p[_MIN_FORCE_NORM],
        p[_MIN_HEADING_NORM])
    e_rotation = _attitude_error(desired_rotation, rotation)
    omega_desired = _rotate_inverse(rotation, _rotate(desired_rotation, desired_rate))
    e_omega = _sub(omega, omega_desired)
    if p[_GEOMETRIC] != 0.0:
        moments = _geometric_moments(p, rotation, desired_rotation, desired_acceleration, omega,
                                     omega_desired, e_rotation, e_omega)
    else:
        kr, kw = _triple(p, _SEED_ATTITUDE_GAIN), _triple(p, _SEED_RATE_GAIN)
        moments = (-kr[0] * e_rotation[0] - kw[0] * omega[0],
                   -kr[1] * e_rotation[1] - kw[1] * omega[1],
                   -kr[2] * e_rotation[2] - kw[2] * omega[2])
    speeds, saturated = _mix(p, thrust, moments)
    if p[_OBSERVER] != 0.0 and not math.isnan(t):
        _remember_command(p, integrator, rotation, velocity, speeds)
    if step != 0.0 and p[_INTEGRAL] != 0.0 and not (force_limited or saturated) and \
            _dot(position_error, position_error) <= p[_BAND_SQUARED]:
        # Anti-windup as in SE3Controller._integrate; the estimate is used from the next step.
        for axis in range(3):
            limit = p[_INTEGRAL_LIMIT + axis]
            integrator[axis] = min(max(
                estimate[axis] + p[_INTEGRAL_GAIN + axis] * position_error[axis] * step,
                -limit), limit)
    return (thrust, moments, speeds, saturated, force_limited, desired_rotation, desired_rate,
            desired_acceleration, position_error, velocity_error, e_rotation, e_omega,
            _triple(integrator, 0), _triple(integrator, OBSERVED))


@numba.njit(cache=True)
def _quadruple(row, offset):
    return (row[offset], row[offset + 1], row[offset + 2], row[offset + 3])


@numba.njit(cache=True)
def _observer_step(p, integrator, rotation, velocity, step, t):
    """SE3Controller._observe."""
    if step != 0.0 and integrator[_READY] != 0.0:
        speeds = _rotor_response(_quadruple(integrator, _MODELLED_SPEEDS),
                                 _quadruple(integrator, _COMMANDED_SPEEDS), step,
                                 p[_MOTOR_TIME_CONSTANT])
        end = _modelled_acceleration(rotation, velocity, speeds, p[_MASS], p[_GRAVITY],
                                     p[_THRUST_COEFFICIENT], _triple(p, _MODEL_DRAG))
        previous = _triple(integrator, OBSERVED)
        predicted, observed = _observe(
            velocity, _triple(integrator, _PREDICTED), previous,
            _triple(integrator, _MODELLED_ACCELERATION), end, step, p[_OBSERVER_RATES],
            p[_OBSERVER_RATES + 1], _triple(p, _OBSERVER_LIMIT))
        _put(integrator, _PREDICTED, predicted)
        _put(integrator, OBSERVED, observed)
        _put(integrator, _OBSERVED_RATE, _filtered_rate(
            _triple(integrator, _OBSERVED_RATE), previous, observed, step, p[_RATE_BANDWIDTH]))
        for i in range(4):
            integrator[_MODELLED_SPEEDS + i] = speeds[i]
        _put(integrator, _MODELLED_ACCELERATION, end)
    elif not math.isnan(t):
        _put(integrator, _PREDICTED, velocity)
        _put(integrator, _OBSERVED_RATE, _ZERO)
        integrator[_READY] = 0.0


@numba.njit(cache=True)
def _remember_command(p, integrator, rotation, velocity, speeds):
    """SE3Controller._remember_command."""
    if integrator[_READY] == 0.0:
        for i in range(4):
            integrator[_MODELLED_SPEEDS + i] = speeds[i]
        _put(integrator, _MODELLED_ACCELERATION, _modelled_acceleration(
            rotation, velocity, speeds, p[_MASS], p[_GRAVITY], p[_THRUST_COEFFICIENT],
            _triple(p, _MODEL_DRAG)))
    for i in range(4):
        integrator[_COMMANDED_SPEEDS + i] = speeds[i]
    integrator[_READY] = 1.0


@numba.njit(cache=True)
def _integration_step(p, integrator, t):
    """SE3Controller._integration_step: [s] to integrate over (0: none), remembering t."""
    if math.isnan(t) or (p[_INTEGRAL] == 0.0 and p[_OBSERVER] == 0.0):
        return 0.0
    last = integrator[3]
    integrator[3] = t
    if math.isnan(last):
        return 0.0
    step = t - last
    return step if 0.0 < step <= p[_MAX_STEP] else 0.0


@numba.njit(cache=True)
def _add_drag(p, rotation, velocity, acceleration, jerk, snap):
    """SE3Controller._add_drag: (a_d, j_d, s_d) plus D v_d, D a_d, D j_d."""
    mass = p[_MASS]
    fx, fy, fz = acceleration[0], acceleration[1], acceleration[2] + p[_GRAVITY]
    thrust = mass * math.sqrt(fx * fx + fy * fy + fz * fz)
    scale = 4.0 * math.sqrt(thrust / (4.0 * p[_THRUST_COEFFICIENT])) / mass
    k = (scale * p[_ROTOR_DRAG], scale * p[_ROTOR_DRAG + 1], scale * p[_ROTOR_DRAG + 2])
    return (_drag(rotation, k, velocity, acceleration), _drag(rotation, k, acceleration, jerk),
            _drag(rotation, k, jerk, snap))


@numba.njit(cache=True)
def _drag(rotation, k, vector, base):
    body = _rotate_inverse(rotation, vector)
    extra = _rotate(rotation, (k[0] * body[0], k[1] * body[1], k[2] * body[2]))
    return (base[0] + extra[0], base[1] + extra[1], base[2] + extra[2])


@numba.njit(cache=True)
def _desired_force(p, position_error, velocity_error, acceleration):
    """f = -K_p e_p - K_v e_v + a_d + g e3 [m/s^2]."""
    kp, kv = _triple(p, _POSITION_GAIN), _triple(p, _VELOCITY_GAIN)
    return (-kp[0] * position_error[0] - kv[0] * velocity_error[0] + acceleration[0],
            -kp[1] * position_error[1] - kv[1] * velocity_error[1] + acceleration[1],
            -kp[2] * position_error[2] - kv[2] * velocity_error[2] + acceleration[2]
            + p[_GRAVITY])


@numba.njit(cache=True)
def _limit_force(p, force):
    """SE3Controller._limit_force: (whether limited, the force to use)."""
    fx, fy, fz = force
    max_force = p[_MAX_FORCE]
    limited_z = min(max(fz, p[_MIN_FORCE_NORM]), max_force)
    horizontal = math.hypot(fx, fy)
    allowed = min(limited_z * p[_TAN_MAX_TILT],
                  math.sqrt(max(max_force ** 2 - limited_z ** 2, 0.0)))
    if limited_z == fz and horizontal <= allowed:
        return False, force
    shrink = allowed / horizontal if horizontal > allowed else 1.0
    return True, (fx * shrink, fy * shrink, limited_z)


@numba.njit(cache=True)
def _thrust_lead(p, force, jerk):
    """SE3Controller._thrust_lead: [N] m tau (f / |f|) . j_d."""
    norm = math.sqrt(_dot(force, force))
    return p[_MASS] * p[_LEAD] * _dot(force, jerk) / norm if norm > 0 else 0.0


@numba.njit(cache=True)
def _geometric_moments(p, rotation, desired_rotation, desired_acceleration, omega,
                       omega_desired, e_rotation, e_omega):
    """SE3Controller._geometric_moments."""
    kr, kw = _triple(p, _ATTITUDE_GAIN), _triple(p, _RATE_GAIN)
    alpha_desired = _rotate_inverse(rotation, _rotate(desired_rotation, desired_acceleration))
    transport = _cross(omega, omega_desired)
    angular_acceleration = (
        -kr[0] * e_rotation[0] - kw[0] * e_omega[0] - transport[0] + alpha_desired[0],
        -kr[1] * e_rotation[1] - kw[1] * e_omega[1] - transport[1] + alpha_desired[1],
        -kr[2] * e_rotation[2] - kw[2] * e_omega[2] - transport[2] + alpha_desired[2])
    inertia = _triple(p, _INERTIA)
    gyroscopic = _cross(omega, _multiply(inertia, omega))
    moments = _multiply(inertia, angular_acceleration)
    return (moments[0] + gyroscopic[0], moments[1] + gyroscopic[1],
            moments[2] + gyroscopic[2])


# -- attitude.py --------------------------------------------------------------------------------

@numba.njit(cache=True)
def _unit_with_derivatives(v, v_dot, v_ddot, length):
    u = _scale(1.0 / length, v)
    length_dot = _dot(u, v_dot)
    u_dot = _scale(1.0 / length, _sub(v_dot, _scale(length_dot, u)))
    length_ddot = _dot(u_dot, v_dot) + _dot(u, v_ddot)
    u_ddot = _scale(1.0 / length,
                    _sub(_sub(v_ddot, _scale(2.0 * length_dot, u_dot)), _scale(length_ddot, u)))
    return u, u_dot, u_ddot


@numba.njit(cache=True)
def _desired_attitude(force, force_rate, force_acceleration, yaw, yaw_rate, yaw_acceleration,
                      fallback_rotation, min_force_norm, min_heading_norm):
    """attitude.desired_attitude: (R_d as columns, w_d, dw_d/dt)."""
    force_norm = _norm(force)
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
    n = _cross(b3, c1)
    n_norm = _norm(n)
    if force_norm < min_force_norm or n_norm < min_heading_norm:
        if n_norm < min_heading_norm:
            n = _cross(b3, fallback_rotation[0])
            n_norm = _norm(n)
            if n_norm < min_heading_norm:
                n = fallback_rotation[1]
                n_norm = _norm(n)
        b2 = _scale(1.0 / n_norm, n)
        return (_cross(b2, b3), b2, b3), _ZERO, _ZERO
    n_dot = _add(_cross(b3_dot, c1), _cross(b3, c1_dot))
    n_ddot = _add(_add(_cross(b3_ddot, c1), _scale(2.0, _cross(b3_dot, c1_dot))),
                  _cross(b3, c1_ddot))
    b2, b2_dot, b2_ddot = _unit_with_derivatives(n, n_dot, n_ddot, n_norm)
    b1 = _cross(b2, b3)
    b1_dot = _add(_cross(b2_dot, b3), _cross(b2, b3_dot))
    b1_ddot = _add(_add(_cross(b2_ddot, b3), _scale(2.0, _cross(b2_dot, b3_dot))),
                   _cross(b2, b3_ddot))
    angular_velocity = (_dot(b3, b2_dot), _dot(b1, b3_dot), _dot(b2, b1_dot))
    angular_acceleration = (0.5 * (_dot(b3, b2_ddot) - _dot(b2, b3_ddot)),
                            0.5 * (_dot(b1, b3_ddot) - _dot(b3, b1_ddot)),
                            0.5 * (_dot(b2, b1_ddot) - _dot(b1, b2_ddot)))
    return (b1, b2, b3), angular_velocity, angular_acceleration


@numba.njit(cache=True)
def _attitude_error(desired, actual):
    """attitude.attitude_error: e_R = vee(R_d^T R - R^T R_d) / 2."""
    d1, d2, d3 = desired
    b1, b2, b3 = actual
    return (0.5 * (_dot(d3, b2) - _dot(b3, d2)),
            0.5 * (_dot(d1, b3) - _dot(b1, d3)),
            0.5 * (_dot(d2, b1) - _dot(b2, d1)))


# -- mixer.py -----------------------------------------------------------------------------------

@numba.njit(cache=True)
def _mix(p, thrust, moments):
    """RotorMixer.mix: (the four rotor speeds [rad/s], whether saturated), the rotors unrolled
    (no array is allocated per step)."""
    low, high = p[_LOW], p[_HIGH]
    clipped = min(max(thrust, p[_MIN_THRUST]), p[_MAX_THRUST])
    collective = clipped * p[_PER_NEWTON]
    tau_x, tau_y, tau_z = moments
    c = _ROLL_PITCH
    d0 = p[c] * tau_x + p[c + 1] * tau_y
    d1 = p[c + 2] * tau_x + p[c + 3] * tau_y
    d2 = p[c + 4] * tau_x + p[c + 5] * tau_y
    d3 = p[c + 6] * tau_x + p[c + 7] * tau_y
    spread = max(d0, d1, d2, d3) - min(d0, d1, d2, d3)
    roll_pitch_scale = 1.0
    if spread > high - low:
        roll_pitch_scale = (high - low) / spread
        d0, d1, d2, d3 = (roll_pitch_scale * d0, roll_pitch_scale * d1, roll_pitch_scale * d2,
                          roll_pitch_scale * d3)
    lowest, highest = collective + min(d0, d1, d2, d3), collective + max(d0, d1, d2, d3)
    shift = low - lowest if lowest < low else (high - highest if highest > high else 0.0)
    base = (collective + shift + d0, collective + shift + d1, collective + shift + d2,
            collective + shift + d3)
    y = _YAW
    yaw = (p[y] * tau_z, p[y + 1] * tau_z, p[y + 2] * tau_z, p[y + 3] * tau_z)
    # mixer._max_scale(base, yaw, low, high)
    yaw_scale = 1.0
    for i in range(4):
        b, d = base[i], yaw[i]
        if d > 0.0 and b + d > high:
            yaw_scale = min(yaw_scale, (high - b) / d)
        elif d < 0.0 and b + d < low:
            yaw_scale = min(yaw_scale, (low - b) / d)
    yaw_scale = max(yaw_scale, 0.0)
    speeds = (math.sqrt(min(max(base[0] + yaw_scale * yaw[0], low), high)),
              math.sqrt(min(max(base[1] + yaw_scale * yaw[1], low), high)),
              math.sqrt(min(max(base[2] + yaw_scale * yaw[2], low), high)),
              math.sqrt(min(max(base[3] + yaw_scale * yaw[3], low), high)))
    return speeds, (clipped != thrust or roll_pitch_scale < 1.0 or shift != 0.0
                    or yaw_scale < 1.0)
