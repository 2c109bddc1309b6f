"""The disturbance observer: the external acceleration [m/s^2] on the vehicle, estimated each
control step from the commanded rotor speeds, the vehicle model and the measured velocity.

The vehicle model (world frame, mass-normalised):

    dv/dt = a_model + d,   a_model = (k_eta sum w_i^2 / m) b3 - g e3 - (sum w_i) R K R^T v / m

with w_i the rotor speeds the command produces (the commanded speeds through the rotors'
first-order lag of time constant tau, exact for a command held over the step), b3 the body z
axis, K = diag(k_d, k_d, k_z) the rotor drag at the measured velocity in still air (the term
the controller's drag feed-forward adds at the reference velocity, so that the two do not count
the drag twice) and d everything else: the wind's share of the drag, gusts, a model error. The
observer (a Luenberger observer of the velocity extended with a constant disturbance, the
velocity-based form of a disturbance observer)

    dv_hat/dt = a_model + d_hat + L1 (v - v_hat),     dd_hat/dt = L2 (v - v_hat)

has the transfer function from d to d_hat

    H(s) = w^2 / (s^2 + 2 zeta w s + w^2),   L1 = 2 zeta w,  L2 = w^2

a second-order low-pass of bandwidth w and damping zeta: a constant d is recovered exactly, a
ramp of slope r with the lag 2 zeta / w (d - d_hat -> 2 zeta r / w), a sinusoid of frequency
omega with the gain |H(j omega)| and the phase arg H(j omega). The same H filters s v (the
measured acceleration) and a_model alike, so this is INDI's filtered "measured minus modelled
acceleration" (Smeur et al. 2016, Tal & Karaman 2021) with the velocity in place of an
accelerometer: d_hat = H(s) (s v - a_model). The velocity noise reaches d_hat through
s H(s), which rolls off as w^2 / s above w (ControllerGains.disturbance_observer_bandwidth has
why w is what it is).

Discrete step (the controller's stateful step over the time h since the previous one): predict
v_hat + h (a_model + d_hat), then correct both by the innovation e = v - v_hat: v_hat += h L1 e,
d_hat += h L2 e (an alpha-beta filter; it tends to the continuous observer as w h -> 0, at
500 Hz w h = 0.06 for w = 30 rad/s), d_hat bounded per axis.

These functions are the one formula of both laws: quad_control.controller calls them, and
quad_control.kernels compiles them (numba, inlined), so they use floats and tuples only and call
nothing but math.
"""
from __future__ import annotations

import math


def observer_rates(bandwidth: float, damping: float) -> tuple:
    """(L1 [1/s], L2 [1/s^2]) of the observer whose H(s) has `bandwidth` w [rad/s] and
    `damping` zeta [-]."""
    return 2.0 * damping * bandwidth, bandwidth * bandwidth


def rotor_response(speeds, commanded, step, time_constant):
    """[rad/s] the four rotor speeds `step` [s] after `speeds`, the command `commanded` held:
    a first-order lag of `time_constant` [s] (0: the rotors follow at once)."""
    if time_constant <= 0.0:
        return commanded
    decay = math.exp(-step / time_constant)
    return (commanded[0] + (speeds[0] - commanded[0]) * decay,
            commanded[1] + (speeds[1] - commanded[1]) * decay,
            commanded[2] + (speeds[2] - commanded[2]) * decay,
            commanded[3] + (speeds[3] - commanded[3]) * decay)


def modelled_acceleration(rotation, velocity, speeds, mass, gravity, thrust_coefficient,
                          drag):
    """[m/s^2] a_model: the thrust of the rotor `speeds` [rad/s] along b3, gravity and the
    rotor drag at `velocity` [m/s] (still air); `rotation` the columns (b1, b2, b3), `drag`
    (k_d, k_d, k_z) [kg/rad] (zeros: no drag model)."""
    b1, b2, b3 = rotation
    s0, s1, s2, s3 = speeds
    thrust = thrust_coefficient * (s0 * s0 + s1 * s1 + s2 * s2 + s3 * s3) / mass
    scale = (s0 + s1 + s2 + s3) / mass
    ux = b1[0] * velocity[0] + b1[1] * velocity[1] + b1[2] * velocity[2]
    uy = b2[0] * velocity[0] + b2[1] * velocity[1] + b2[2] * velocity[2]
    uz = b3[0] * velocity[0] + b3[1] * velocity[1] + b3[2] * velocity[2]
    dx, dy, dz = -scale * drag[0] * ux, -scale * drag[1] * uy, thrust - scale * drag[2] * uz
    return (b1[0] * dx + b2[0] * dy + b3[0] * dz,
            b1[1] * dx + b2[1] * dy + b3[1] * dz,
            b1[2] * dx + b2[2] * dy + b3[2] * dz - gravity)


def observe(velocity, predicted, estimate, start, end, step, rate_1, rate_2, limit):
    """One observer step of `step` [s]: (v_hat [m/s], d_hat [m/s^2]) from the measured
    `velocity`, the previous v_hat (`predicted`) and d_hat (`estimate`), a_model at the step's
    `start` and `end` (their mean, the trapezoid rule: the thrust and its direction change over
    the step, and a_model at the start alone would lag them by half a step), L1 (`rate_1`), L2
    (`rate_2`) and the bound `limit` of d_hat per axis [m/s^2]."""
    px = predicted[0] + step * (0.5 * (start[0] + end[0]) + estimate[0])
    py = predicted[1] + step * (0.5 * (start[1] + end[1]) + estimate[1])
    pz = predicted[2] + step * (0.5 * (start[2] + end[2]) + estimate[2])
    ex, ey, ez = velocity[0] - px, velocity[1] - py, velocity[2] - pz
    g1, g2 = step * rate_1, step * rate_2
    return ((px + g1 * ex, py + g1 * ey, pz + g1 * ez),
            (min(max(estimate[0] + g2 * ex, -limit[0]), limit[0]),
             min(max(estimate[1] + g2 * ey, -limit[1]), limit[1]),
             min(max(estimate[2] + g2 * ez, -limit[2]), limit[2])))


def filtered_rate(rate, previous, estimate, step, bandwidth):
    """[m/s^3] the rate of d_hat, (estimate - previous) / step, through a first-order low-pass
    of `bandwidth` [rad/s] from the last filtered `rate` (discretised exactly for a rate held
    over the step): the derivative of d_hat is L2 times the innovation, which carries the
    velocity noise at the gain w^2; the low-pass rolls it off above `bandwidth`."""
    blend = 1.0 - math.exp(-step * bandwidth)
    return (rate[0] + blend * ((estimate[0] - previous[0]) / step - rate[0]),
            rate[1] + blend * ((estimate[1] - previous[1]) / step - rate[1]),
            rate[2] + blend * ((estimate[2] - previous[2]) / step - rate[2]))
