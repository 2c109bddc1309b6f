"""The disturbance observer (quad_control.disturbance) recovers known external accelerations
within its stated lag: a constant, a ramp and a sinusoid, fed through an exact plant.

The plant is the observer's own model, integrated exactly over each step: v_k = v_{k-1} +
h a_model + integral of d over the step, with a_model held over the step (as a command is).
Then the discrete observer is a linear system whose steady-state responses are known in closed
form (derived in the docstrings below from the update of quad_control.disturbance.observe), so
the tolerances are the transient still left when the comparison starts (the envelope
exp(-zeta w t) of the observer's poles, 6e-16 after the 1 s settled here at the shipped
w = 50 rad/s, zeta = 0.7) plus rounding: the plant's velocity carries ~1e-15 m/s of it, which
reaches d_hat through the stable filter at the gain ~L2 h per step, ~1e-14 m/s^2 (1e-12 taken;
1e-10 for the ramp, whose values reach 7 m/s),
and never a fitted number. The continuous H(s) = w^2 / (s^2 + 2 zeta w s + w^2) that the
configuration documents differs from the discrete response by O(w h): the last test bounds that
difference at the shipped rate.
"""
import cmath
import math

import numpy as np
import pytest

from quad_control import disturbance
from quad_control.config import ControllerGains

GAINS = ControllerGains()
BANDWIDTH = GAINS.disturbance_observer_bandwidth    # [rad/s]
DAMPING = GAINS.disturbance_observer_damping
STEP_S = 0.002                                      # [s] the node's 500 Hz
LIMIT = (100.0, 100.0, 100.0)                       # [m/s^2] far above the cases: inactive
SETTLE_S = 1.0                                      # [s] exp(-0.7 * 50 * 1) = 6e-16
TRANSIENT = math.exp(-DAMPING * BANDWIDTH * SETTLE_S) * 10.0  # the envelope, with margin
RATE_1, RATE_2 = disturbance.observer_rates(BANDWIDTH, DAMPING)


def run(step_integral, duration_s: float = 3.0):
    """(times, d_hat x) of the observer on the exact plant: `step_integral(t0, t1)` is the
    integral of d over a step [m/s]; a_model an arbitrary known sequence (it cancels)."""
    steps = int(round(duration_s / STEP_S))
    velocity, predicted, estimate = (0.3, -0.2, 0.1), (0.3, -0.2, 0.1), (0.0, 0.0, 0.0)
    times, estimates = [], []
    for k in range(1, steps + 1):
        t0, t1 = (k - 1) * STEP_S, k * STEP_S
        modelled = (math.sin(3.0 * t0), 0.5, -0.2 * t0)
        gust = step_integral(t0, t1)
        velocity = tuple(v + STEP_S * a + gust for v, a in zip(velocity, modelled))
        predicted, estimate = disturbance.observe(velocity, predicted, estimate, modelled,
                                                  modelled, STEP_S, RATE_1, RATE_2, LIMIT)
        times.append(t1)
        estimates.append(estimate[0])
    return np.array(times), np.array(estimates)


def settled(times):
    return times >= SETTLE_S


def test_a_constant_force_is_recovered_exactly():
    """For a constant d, d_hat = d is the observer's fixed point (the prediction then matches
    the plant to rounding): only the decayed transient remains."""
    d = 0.8
    times, estimates = run(lambda t0, t1: d * (t1 - t0))
    np.testing.assert_allclose(estimates[settled(times)], d, rtol=0, atol=TRANSIENT * d + 1e-12)


def test_a_ramp_is_followed_with_the_stated_lag():
    """d = r t: in steady state d_hat rises by r h a step, so the innovation is p = r / L2 and
    the corrected error (1 - h L1) p; the innovation is that error plus the step's
    h (d_avg - d_hat_{k-1}), so d_avg - d_hat_{k-1} = L1 r / L2, and with d_avg = d(t_k) -
    r h / 2, d_hat_{k-1} = d_hat_k - r h: d(t_k) - d_hat_k = r (2 zeta / w - h / 2), the
    continuous lag 2 zeta / w less half a step (the observer sees the step's average force)."""
    r = 1.5  # [m/s^3]
    times, estimates = run(lambda t0, t1: 0.5 * r * (t1 * t1 - t0 * t0))
    lag = 2.0 * DAMPING / BANDWIDTH - STEP_S / 2.0
    mask = settled(times)
    # Rounding: the ramp reaches ~4.5 m/s^2 here, a few ulps of it a step over 1500 steps.
    np.testing.assert_allclose(estimates[mask], r * (times[mask] - lag), rtol=0,
                               atol=TRANSIENT * r + 1e-10)


def discrete_response(omega: float) -> complex:
    """d_hat / d at t_k for d = exp(j omega t), from the update: with z = exp(j omega h),
    P = z^-1 U + h (D_avg - z^-1 D_hat), U = (1 - h L1) P, D_hat (1 - z^-1) = h L2 P give
    D_hat / D_avg = h^2 L2 / ((1 - z^-1)(1 - (1 - h L1) z^-1) + h^2 L2 z^-1), and the step's
    average of exp(j omega t) is exp(j omega t_k) exp(-j omega h / 2) sinc(omega h / 2)."""
    h = STEP_S
    z_inverse = cmath.exp(-1j * omega * h)
    transfer = h * h * RATE_2 / ((1 - z_inverse) * (1 - (1 - h * RATE_1) * z_inverse)
                                 + h * h * RATE_2 * z_inverse)
    half = omega * h / 2
    return transfer * cmath.exp(-1j * half) * math.sin(half) / half


@pytest.mark.parametrize('frequency_hz', (0.2, 1.0, 2.0, 5.0))
def test_a_sinusoid_is_followed_with_the_filters_gain_and_phase(frequency_hz):
    """d = A sin(omega t): d_hat_k = A |G| sin(omega t_k + arg G), G the discrete response."""
    amplitude, omega = 0.5, 2 * math.pi * frequency_hz
    times, estimates = run(lambda t0, t1: amplitude * (math.cos(omega * t0)
                                                       - math.cos(omega * t1)) / omega)
    response = discrete_response(omega)
    expected = amplitude * abs(response) * np.sin(omega * times + cmath.phase(response))
    mask = settled(times)
    np.testing.assert_allclose(estimates[mask], expected[mask], rtol=0,
                               atol=TRANSIENT * amplitude + 1e-12)


@pytest.mark.parametrize('frequency_hz', (0.2, 1.0, 2.0, 5.0))
def test_the_discrete_response_is_the_documented_filter_within_w_h(frequency_hz):
    """The configuration documents H(j omega) = w^2 / (w^2 - omega^2 + 2 j zeta w omega); at
    500 Hz the discrete observer differs from it by O(w h) = 0.06, mostly the half-step delay
    (a phase of omega h / 2) and the prediction's one-step lag (h L1 = 2 zeta w h): bounded
    here by 2 w h |H| relative."""
    omega = 2 * math.pi * frequency_hz
    continuous = BANDWIDTH ** 2 / (BANDWIDTH ** 2 - omega ** 2
                                   + 2j * DAMPING * BANDWIDTH * omega)
    # tolerance: model (the discretisation's O(w h), not rounding)
    assert abs(discrete_response(omega) - continuous) <= 2 * BANDWIDTH * STEP_S * abs(continuous)


def test_the_estimate_is_bounded():
    _, estimate = disturbance.observe((10.0, -10.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0),
                                      (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), STEP_S, RATE_1, 1e6,
                                      (5.0, 4.0, 3.0))
    assert estimate == (5.0, -4.0, 0.0)


def test_the_rotor_model_is_a_first_order_lag():
    """After one time constant a held command is reached to 1 - 1/e; without a lag, at once."""
    speeds = disturbance.rotor_response((1000.0,) * 4, (2000.0,) * 4, 0.072, 0.072)
    np.testing.assert_allclose(speeds, 2000.0 - 1000.0 / math.e, rtol=1e-15)
    assert disturbance.rotor_response((1.0,) * 4, (2.0,) * 4, 0.1, 0.0) == (2.0,) * 4


# -- in the controller ---------------------------------------------------------------------------

@pytest.mark.parametrize('compiled', (True, False))
def test_the_controller_recovers_a_constant_force_on_its_model(compiled):
    """The Crazyflie (72 ms motor lag, rotor drag) held level, moving along x at 0.5 m/s with a
    constant external acceleration d: the plant is the observer's own model (the command's
    rotor speeds through the exact lag, the step's thrust and drag the mean of their values at
    its ends, solved for the end's velocity by fixed-point iteration), so
    after the transients (the observer's exp(-zeta w t), and the rotor model's start at the
    first command instead of at hover, exp(-t / tau) = 1e-12 by the 2 s flown) the estimate
    is d to rounding; a
    vertical-only check would miss the drag model, the horizontal one the thrust."""
    from quad_control.controller import SE3Controller
    from quad_model.flat_outputs import FlatOutputs
    from quad_model.rotations import rotation_from_quaternion
    from tests.quad_control.references import crazyflie_vehicle_and_gains
    import dataclasses
    params, gains = crazyflie_vehicle_and_gains()
    gains = dataclasses.replace(gains, disturbance_observer=True)
    controller = SE3Controller(params, gains, compiled=compiled)
    d = (0.3, -0.2, 0.5)
    drag = (params.rotor_drag_coefficient, params.rotor_drag_coefficient,
            params.induced_inflow_coefficient)
    orientation = (0.0, 0.0, 0.0, 1.0)
    rotation = rotation_from_quaternion(orientation)
    velocity, speeds = (0.5, 0.0, 0.0), (params.hover_rotor_speed,) * 4

    def modelled(velocity, speeds):
        return disturbance.modelled_acceleration(rotation, velocity, speeds, params.mass,
                                                 params.gravity, params.thrust_coefficient, drag)
    for k in range(1000):
        output = controller.compute_motion((0.5 * k * STEP_S, 0.0, 1.0), velocity, orientation,
                                           (0.0, 0.0, 0.0), FlatOutputs.hover((0.0, 0.0, 1.0)),
                                           k * STEP_S)
        start = modelled(velocity, speeds)
        speeds = disturbance.rotor_response(speeds, output.rotor_speeds, STEP_S,
                                            params.motor_time_constant)
        end_velocity = velocity
        for _ in range(5):  # the drag's h k_d w / m ~ 5e-4 an iteration: 1e-16 after five
            end = modelled(end_velocity, speeds)
            end_velocity = tuple(v + STEP_S * (0.5 * (a + b) + e)
                                 for v, a, b, e in zip(velocity, start, end, d))
        velocity = end_velocity
    np.testing.assert_allclose(controller.observed_disturbance, d, rtol=0, atol=1e-9)
