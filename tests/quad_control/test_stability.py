"""The shipped gains give a stable closed loop: eigenvalues of the sampled system linearised
numerically around hover (quad_sim's RK4 at 1 kHz, the controller at 500 Hz, zero-order hold).

The state is (p, v, theta, w) with the attitude as a rotation vector theta about hover; one
control period maps it to the next, x_{k+1} = F(x_k). Stable iff every eigenvalue of dF/dx is
inside the unit circle; s = ln(lambda) / dt gives the equivalent continuous poles, compared with
the design in quad_control.config.
"""
# Tolerances: hover is an exact equilibrium of the law and the dynamics; one control period of the
# map at the origin returns rounding only (terms of size 1): 1e-12.
import dataclasses

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from quad_control.config import ControllerGains, load_controller_config
from quad_control.controller import SE3Controller
from quad_model.flat_outputs import FlatOutputs
from quad_model.state import VehicleState
from quad_model.vehicle import load_vehicle
from quad_sim.simulator import QuadrotorSimulator, SimulatorConfig
from tests.quad_control.references import crazyflie_vehicle_and_gains
from tests.quad_control.test_config import CONFIG

MEAM620 = load_vehicle('meam620')

DT = 1.0 / 500.0
EPS = 1e-6
HOVER_POINT = (0.0, 0.0, 1.0)


def period_map(params, gains, config=SimulatorConfig(ground=False)):
    """One control period as a map of the state: (p, v, theta, w), then the rotor speed
    offsets with motor lag, then the controller's disturbance estimate with integral action
    (its stateful step over one period)."""
    controller = SE3Controller(params, gains)
    simulator = QuadrotorSimulator(params, config)
    reference = FlatOutputs.hover(HOVER_POINT)
    lag = simulator.models_motor_lag
    integral = gains.integral
    rigid = 16 if lag else 12

    def step(x):
        rotor_offsets = x[12:16] if lag else np.zeros(4)
        state = VehicleState(position=np.add(HOVER_POINT, x[0:3]), velocity=x[3:6],
                             orientation=Rotation.from_rotvec(x[6:9]).as_quat(),
                             angular_velocity=x[9:12],
                             rotor_speeds=params.hover_rotor_speed + rotor_offsets)
        simulator.reset(state)
        if integral:
            controller.reset()
            controller.disturbance = tuple(x[rigid:rigid + 3])
            controller.compute(simulator.state, reference, 0.0)  # only sets the time
            controller.disturbance = tuple(x[rigid:rigid + 3])
            command = controller.compute(simulator.state, reference, DT).rotor_speeds
        else:
            command = controller.compute(simulator.state, reference).rotor_speeds
        simulator.step(command, DT)
        after = simulator.state
        parts = [after.position - HOVER_POINT, after.velocity,
                 Rotation.from_quat(after.orientation).as_rotvec(), after.angular_velocity]
        if lag:
            parts.append(after.rotor_speeds - params.hover_rotor_speed)
        if integral:
            parts.append(np.array(controller.disturbance))
        return np.concatenate(parts)
    return step, rigid + (3 if integral else 0)


def jacobian(step, size):
    columns = []
    for i in range(size):
        dx = np.zeros(size)
        dx[i] = EPS
        columns.append((step(dx) - step(-dx)) / (2 * EPS))
    return np.column_stack(columns)


def poles(params, gains, config=SimulatorConfig(ground=False)):
    step, size = period_map(params, gains, config)
    np.testing.assert_allclose(step(np.zeros(size)), 0.0, atol=1e-12)  # hover is an equilibrium
    eigenvalues = np.linalg.eigvals(jacobian(step, size))
    return eigenvalues, np.log(eigenvalues.astype(complex)) / DT


@pytest.mark.parametrize('law', ['geometric', 'seed'])
def test_shipped_gains_are_stable_around_hover(law):
    gains, _ = load_controller_config(CONFIG)
    eigenvalues, continuous = poles(MEAM620, dataclasses.replace(gains, law=law))
    assert np.abs(eigenvalues).max() < 1.0
    # Margin: the slowest pole (the integral action's, measured -1.5 rad/s) decays at least as
    # fast as exp(-t); without the integral, exp(-2 t).
    assert continuous.real.max() < -1.0
    _, plain = poles(MEAM620, dataclasses.replace(gains, law=law, integral=False))
    assert plain.real.max() < -2.0


def test_poles_are_well_damped():
    # The loops are coupled (the attitude lags the desired thrust direction) and sampled, so the
    # poles are not the per-loop design values; they must be well damped and not slow.
    _, continuous = poles(MEAM620, ControllerGains(integral=False))
    damping = -continuous.real / np.abs(continuous)
    assert damping.min() > 0.6
    assert continuous.real.max() < -3.0
    # With the integral action the added poles are damped too (measured zeta 0.93).
    _, continuous = poles(MEAM620, ControllerGains())
    assert (-continuous.real / np.abs(continuous)).min() > 0.6


CRAZYFLIE, LAG_TOLERANT = crazyflie_vehicle_and_gains()
WITH_LAG = SimulatorConfig(ground=False, motor_lag=True, drag=False)


def test_rotorpy_files_differ_from_the_defaults_where_expected():
    assert CRAZYFLIE.motor_time_constant == pytest.approx(0.072)
    assert CRAZYFLIE.rotor_layout == 'x'
    assert LAG_TOLERANT.attitude_gain != ControllerGains().attitude_gain
    assert LAG_TOLERANT.position_gain == ControllerGains().position_gain


def test_motor_lag_needs_the_slower_attitude_gains():
    # The default 25 rad/s attitude loop is unstable with a 72 ms motor lag; the gains of
    # config/controller_crazyflie.yaml are stable.
    shipped, _ = poles(CRAZYFLIE, ControllerGains(), WITH_LAG)
    tolerant, _ = poles(CRAZYFLIE, LAG_TOLERANT, WITH_LAG)
    assert np.abs(tolerant).max() < 1.0 < np.abs(shipped).max()
    lag_free, _ = poles(MEAM620, LAG_TOLERANT)
    assert np.abs(lag_free).max() < 1.0


def test_the_integral_action_keeps_both_presets_stable():
    # The disturbance estimate adds three states; the PID design puts its slowest poles at
    # about -1.7 rad/s (quad_control.config), sampled, coupled and with the lag and the drag.
    shipped, _ = load_controller_config(CONFIG)
    assert shipped.integral and ControllerGains().integral
    eigenvalues, continuous = poles(MEAM620, shipped)
    assert eigenvalues.size == 15 and np.abs(eigenvalues).max() < 1.0
    assert -2.0 < continuous.real.max() < -1.0, 'the integral poles are the slowest'
    real = SimulatorConfig(ground=False, motor_lag=True, drag=True)
    eigenvalues, continuous = poles(CRAZYFLIE, LAG_TOLERANT, real)
    assert eigenvalues.size == 19 and np.abs(eigenvalues).max() < 1.0
    assert continuous.real.max() < -1.0
    # Without the integral the slowest pole is the PD loops' (-3.6 rad/s, see above).
    plain, _ = poles(MEAM620, dataclasses.replace(shipped, integral=False))
    assert plain.size == 12


def test_too_large_an_integral_gain_is_detected_as_unstable():
    # Routh: s^3 + K_v s^2 + K_p s + K_i needs K_i < K_v K_p = 115 in x and y.
    gains = ControllerGains(integral_gain=(200.0, 200.0, 30.0))
    eigenvalues, _ = poles(MEAM620, gains)
    assert np.abs(eigenvalues).max() > 1.0


def test_too_aggressive_attitude_gains_are_detected_as_unstable():
    # The check can fail: attitude poles far beyond what the 500 Hz sampling supports.
    gains = ControllerGains(attitude_gain=(4e5, 4e5, 1e5), angular_rate_gain=(1500.0,) * 3)
    eigenvalues, _ = poles(MEAM620, gains)
    assert np.abs(eigenvalues).max() > 1.0


def observer_period_map(params, gains, config):
    """period_map with the disturbance observer's state as well (the compiled law's integrator
    row, quad_control.kernels' layout): the integral estimate, v_hat, d_hat, the modelled and the
    commanded rotor speeds (offsets from hover), a_model (offset from its hover value, zero to
    rounding) and the estimate's filtered rate: 16 + 3 + 20 states."""
    from quad_control import disturbance, kernels
    controller = SE3Controller(params, gains)
    simulator = QuadrotorSimulator(params, config)
    reference = FlatOutputs.hover(HOVER_POINT)
    hover = params.hover_rotor_speed
    row = controller.integrator_row
    drag = (params.rotor_drag_coefficient, params.rotor_drag_coefficient,
            params.induced_inflow_coefficient)
    level = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    still = np.array(disturbance.modelled_acceleration(
        level, (0.0, 0.0, 0.0), (hover,) * 4, params.mass, params.gravity,
        params.thrust_coefficient, drag))
    observed = kernels.OBSERVED
    # (row slice, offset from hover) of each observer part, in the state's order after 19.
    parts = ((slice(0, 3), 0.0), (slice(4, 7), 0.0), (slice(observed, observed + 3), 0.0),
             (slice(10, 14), hover), (slice(14, 18), hover), (slice(18, 21), still),
             (slice(22, 25), 0.0))

    def step(x):
        state = VehicleState(position=np.add(HOVER_POINT, x[0:3]), velocity=x[3:6],
                             orientation=Rotation.from_rotvec(x[6:9]).as_quat(),
                             angular_velocity=x[9:12], rotor_speeds=hover + x[12:16])
        simulator.reset(state)
        controller.reset()
        start = 16
        for part, offset in parts:
            size = part.stop - part.start
            row[part] = offset + x[start:start + size]
            start += size
        row[3], row[21] = 0.0, 1.0  # a previous step at t = 0, the observer running
        command = controller.compute(simulator.state, reference, DT).rotor_speeds
        simulator.step(command, DT)
        after = simulator.state
        return np.concatenate(
            [after.position - HOVER_POINT, after.velocity,
             Rotation.from_quat(after.orientation).as_rotvec(), after.angular_velocity,
             after.rotor_speeds - hover] + [row[part] - offset for part, offset in parts])
    return step, 39


def test_the_disturbance_observer_keeps_the_crazyflie_stable():
    """The shipped crazyflie gains (observer on, its rate fed forward) with motor lag and drag:
    the 39-state sampled loop is stable, its slowest pole still the integral's (measured
    -1.37 rad/s; the least damped, zeta 0.10, the lag-limited attitude loop's, as without the
    observer); and with the noisy-odometry setting (15 rad/s, no rate) too."""
    assert LAG_TOLERANT.disturbance_observer
    real = SimulatorConfig(ground=False, motor_lag=True, drag=True)
    noisy = dataclasses.replace(LAG_TOLERANT, disturbance_observer_bandwidth=15.0,
                                disturbance_rate_feedforward=False)
    for gains in (LAG_TOLERANT, noisy):
        step, size = observer_period_map(CRAZYFLIE, gains, real)
        # Rotor speeds are ~1800 rad/s: rounding of 1e-12 relative of them (see the top).
        np.testing.assert_allclose(step(np.zeros(size)), 0.0,
                                   atol=1e-12 * CRAZYFLIE.hover_rotor_speed)
        eigenvalues = np.linalg.eigvals(jacobian(step, size))
        assert np.abs(eigenvalues).max() < 1.0
        nonzero = eigenvalues[np.abs(eigenvalues) > 1e-9]
        assert (np.log(nonzero.astype(complex)) / DT).real.max() < -1.0


def test_too_fast_an_observer_is_detected_as_unstable():
    # The check can fail: at w = 2000 rad/s (w h = 4) the discrete observer itself diverges.
    gains = dataclasses.replace(LAG_TOLERANT, disturbance_observer_bandwidth=2000.0)
    step, size = observer_period_map(CRAZYFLIE, gains,
                                     SimulatorConfig(ground=False, motor_lag=True, drag=True))
    assert np.abs(np.linalg.eigvals(jacobian(step, size))).max() > 1.0
