"""QuadrotorSimulator against analytic cases: hover, free fall, yaw torque, invariants, order."""
# Tolerances: integration_rounding bounds what an RK4 run accumulates in a value that each step
# integrates exactly (8 eps of its size per substep); a constant acceleration from rotor speeds
# adds the command's rounding (atol 1e-10 over 2 s: the thrust is 4 rotor terms to ~10 eps, times
# t^2 / 2); quantities the dynamics conserve (the quaternion's norm, renormalised each step: 1e-15;
# a tumbling body's rotational energy and momentum to RK4's truncation error, rel 1e-8; its
# translational energy, integrated exactly, to rounding, rel 1e-12) and the first-order motor
# lag, an exact exponential per substep (rel 1e-12). Largest error seen over CPU kernels
# and numba's generic target: 0.03 of each (0.2 before these bounds, against one machine's).
import dataclasses
import fractions
import math

import numpy as np
import pytest

from quad_config.fields import ConfigError
from quad_model.rotations import quaternion_to_matrix
from quad_model.state import VehicleState
from quad_model.vehicle import load_vehicle
from quad_sim.simulator import QuadrotorSimulator, SimulatorConfig, SimulatorError
from quad_world.world import Block, World
from tests.numerics import EPS, assert_within

MEAM620 = load_vehicle('meam620')

PARAMS = MEAM620
FREE = SimulatorConfig(ground=False)


def x_layout():
    import dataclasses
    return dataclasses.replace(PARAMS, rotor_layout='x')


def simulator(params=PARAMS, config=FREE, **state):
    return QuadrotorSimulator(params, config, initial_state=VehicleState(**state))


def run(sim, command, duration, period=0.01):
    for _ in range(round(duration / period)):
        sim.step(command, period)
    return sim.state


def integration_rounding(duration, magnitude, config=FREE):
    """Bound on the rounding an RK4 integration accumulates over `duration` [s] in a value of
    size `magnitude`: a few eps of it per substep (the stage sums: 8 eps), added up over every
    substep; each step is exact for these polynomial motions, so nothing else enters."""
    return 8 * EPS * magnitude * round(duration * config.physics_rate_hz)


def speeds_for(params, thrust, moments):
    """Rotor speeds [rad/s] giving collective thrust [N] and body moments [N m]."""
    squared = params.mixer_inverse @ np.array([thrust, *moments])
    assert np.all(squared >= 0)
    return np.sqrt(squared)


def yaw_of(q):
    x, y, z, w = q
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


@pytest.mark.parametrize('params', [PARAMS, x_layout()], ids=['plus', 'x'])
@pytest.mark.parametrize('motor_lag', [False, True])
def test_hover_at_hover_speed_drifts_less_than_a_nanometre_in_10_s(params, motor_lag):
    import dataclasses
    params = dataclasses.replace(params, motor_time_constant=0.03)
    hover = [params.hover_rotor_speed] * 4
    sim = simulator(params, SimulatorConfig(ground=False, motor_lag=motor_lag),
                    position=[1.0, 2.0, 3.0], rotor_speeds=hover)
    state = run(sim, hover, 10.0)
    assert np.linalg.norm(state.position - [1.0, 2.0, 3.0]) < 1e-9
    assert np.linalg.norm(state.velocity) < 1e-9
    assert np.linalg.norm(state.angular_velocity) < 1e-12
    assert sim.time == 10.0 and sim.time_ns == 10 * 10**9


def test_free_fall_follows_the_parabola():
    sim = simulator(position=[0.0, 0.0, 10.0], velocity=[1.0, -2.0, 3.0])
    state = run(sim, [0.0] * 4, 1.5)
    g, t = PARAMS.gravity, 1.5
    expected = [1.0 * t, -2.0 * t, 10.0 + 3.0 * t - 0.5 * g * t * t]
    scale = max(np.abs(expected).max(), 10.0)  # the largest position on the way
    assert state.position == pytest.approx(expected, abs=integration_rounding(t, scale))
    speed = np.abs([1.0, -2.0, 3.0 - g * t]).max()
    assert state.velocity == pytest.approx([1.0, -2.0, 3.0 - g * t],
                                           abs=integration_rounding(t, speed))


def test_constant_vertical_thrust_gives_constant_acceleration():
    thrust = 1.5 * PARAMS.weight
    sim = simulator(position=[0.0, 0.0, 1.0])
    state = run(sim, speeds_for(PARAMS, thrust, [0, 0, 0]), 2.0)
    acceleration = thrust / PARAMS.mass - PARAMS.gravity
    assert state.position[2] == pytest.approx(1.0 + 0.5 * acceleration * 4.0, abs=1e-10)
    assert state.velocity[2] == pytest.approx(acceleration * 2.0, abs=1e-10)


@pytest.mark.parametrize('params', [PARAMS, x_layout()], ids=['plus', 'x'])
def test_pure_yaw_torque_spins_up_quadratically_and_stays_in_place(params):
    torque = 1e-6  # [N m]
    sim = simulator(params, position=[0.0, 0.0, 2.0])
    t = 1.0
    command = speeds_for(params, params.weight, [0, 0, torque])
    state = run(sim, command, t)
    rate = torque / params.inertia_zz
    # The body moments the command really makes, in exact arithmetic (the command's own rounding
    # is no part of the simulator's error), then integrated: each is a difference of four rotor
    # terms far larger than it (the yaw torque is 1e-3 of them), whose rounding in the dynamics
    # (the moment's two products, the four terms' sum, the inverse inertia: 6 eps of the terms,
    # taken as 10) acts for all of t.
    moments = np.array([float(sum(fractions.Fraction(float(entry)) * fractions.Fraction(
        float(speed)) ** 2 for entry, speed in zip(row, command))) for row in params.mixer[1:]])
    expected = moments / np.diag(params.inertia) * t
    terms = np.abs(params.mixer[1:]) @ command ** 2
    bound = 10 * EPS * terms / np.diag(params.inertia) * t + integration_rounding(t, rate * t)
    assert_within(np.abs(state.angular_velocity - expected), bound, 'body rates')
    # The command asks for the demand to the inverted mixer's residual (cond 300, on terms 1e3
    # times the torque): ~1e-10 of it.
    assert expected == pytest.approx([0, 0, rate * t], abs=1e-9 * rate * t), 'the command'
    assert yaw_of(state.orientation) == pytest.approx(0.5 * rate * t * t, abs=1e-9)
    assert np.linalg.norm(state.position - [0, 0, 2.0]) < 1e-9


def test_moment_signs_follow_the_right_hand_rule():
    """Faster rotors on the +y side roll about +x; faster clockwise rotors yaw about +z."""
    for params, left in ((PARAMS, [1]), (x_layout(), [0, 3])):
        speeds = np.full(4, params.hover_rotor_speed)
        speeds[left] *= 1.01
        state = run(simulator(params, position=[0, 0, 2]), speeds, 0.01)
        # (Pitch only through the small gyroscopic coupling with the yaw the rotors also make.)
        assert state.angular_velocity[0] > 0
        assert abs(state.angular_velocity[1]) < 1e-4 * state.angular_velocity[0]
        clockwise = np.full(4, params.hover_rotor_speed)
        clockwise[params.rotor_directions > 0] *= 1.01
        state = run(simulator(params, position=[0, 0, 2]), clockwise, 0.01)
        assert state.angular_velocity[2] > 0


def tumbling_state():
    return dict(position=[0.0, 0.0, 50.0], velocity=[0.5, 0.0, 1.0],
                orientation=[0.1, -0.2, 0.3, 0.9], angular_velocity=[4.0, -1.0, 2.0])


def test_torque_free_tumbling_conserves_energy_and_angular_momentum():
    sim = simulator(**tumbling_state())
    inertia = PARAMS.inertia

    def invariants(state):
        rotation = quaternion_to_matrix(state.orientation)
        omega = state.angular_velocity
        rotational = 0.5 * omega @ inertia @ omega
        momentum = rotation @ inertia @ omega
        translational = (0.5 * PARAMS.mass * state.velocity @ state.velocity
                         + PARAMS.weight * state.position[2])
        return rotational, momentum, translational

    before = invariants(sim.state)
    after = invariants(run(sim, [0.0] * 4, 2.0))
    assert after[0] == pytest.approx(before[0], rel=1e-8)
    assert np.linalg.norm(after[1] - before[1]) < 1e-8 * np.linalg.norm(before[1])
    assert after[2] == pytest.approx(before[2], rel=1e-12)


def test_rk4_converges_with_order_four():
    command = speeds_for(PARAMS, 1.2 * PARAMS.weight, [2e-6, -1e-6, 5e-7])

    def final(rate):
        sim = simulator(config=SimulatorConfig(ground=False, physics_rate_hz=rate),
                        **tumbling_state())
        sim.step(command, 0.5)
        state = sim.state
        return np.concatenate([state.position, state.velocity, state.orientation,
                               state.angular_velocity])

    reference = final(12800.0)
    errors = [np.linalg.norm(final(rate) - reference) for rate in (50.0, 100.0, 200.0)]
    orders = [math.log2(a / b) for a, b in zip(errors, errors[1:])]
    assert all(3.6 < order < 4.4 for order in orders), orders


def test_step_is_deterministic_bit_for_bit():
    rng = np.random.default_rng(5)
    commands = rng.uniform(1500, 2100, size=(200, 4))
    finals = []
    for _ in range(2):
        sim = simulator(**tumbling_state())
        for command in commands:
            sim.step(command, 0.002)
        finals.append(sim.state)
    for name in ('position', 'velocity', 'orientation', 'angular_velocity'):
        assert np.array_equal(getattr(finals[0], name), getattr(finals[1], name))


def test_quaternion_stays_unit():
    sim = simulator(**tumbling_state())
    state = run(sim, speeds_for(PARAMS, PARAMS.weight, [1e-6, 1e-6, 1e-6]), 1.0)
    assert np.linalg.norm(state.orientation) == pytest.approx(1.0, abs=1e-15)


def test_commands_are_clipped_to_the_rotor_limits():
    sim = simulator(position=[0, 0, 5])
    result = sim.step([3000.0, -5.0, 100.0, 2500.0], 0.01)
    assert result.clipped
    assert sim.state.rotor_speeds.tolist() == [2500.0, 0.0, 100.0, 2500.0]
    assert not sim.step([100.0] * 4, 0.01).clipped


def test_motor_lag_is_the_exact_first_order_response():
    import dataclasses
    tau = 0.05
    params = dataclasses.replace(PARAMS, motor_time_constant=tau)
    sim = simulator(params, SimulatorConfig(ground=False, motor_lag=True),
                    position=[0, 0, 5], rotor_speeds=[1000.0] * 4)
    for elapsed in (0.01, 0.05, 0.2):
        sim.reset(VehicleState(position=[0, 0, 5], rotor_speeds=[1000.0] * 4))
        sim.step([2000.0] * 4, elapsed)
        expected = 2000.0 - 1000.0 * math.exp(-elapsed / tau)
        assert sim.state.rotor_speeds == pytest.approx([expected] * 4, rel=1e-12)


def test_motor_lag_delays_the_climb():
    import dataclasses
    params = dataclasses.replace(PARAMS, motor_time_constant=0.05)
    hover = [params.hover_rotor_speed] * 4
    climb = [1.2 * params.hover_rotor_speed] * 4
    lagged = simulator(params, SimulatorConfig(ground=False, motor_lag=True),
                       position=[0, 0, 2], rotor_speeds=hover)
    instant = simulator(params, SimulatorConfig(ground=False, motor_lag=False),
                        position=[0, 0, 2], rotor_speeds=hover)
    assert lagged.models_motor_lag and not instant.models_motor_lag
    assert run(lagged, climb, 0.2).position[2] < run(instant, climb, 0.2).position[2]


def test_frame_drag_is_quadratic_and_gives_the_terminal_speed():
    import dataclasses
    params = dataclasses.replace(PARAMS, frame_drag_coefficient_z=0.002)
    # Falling with the rotors off tends to the terminal speed sqrt(m g / c_z).
    sim = simulator(params, SimulatorConfig(ground=False, drag=True), position=[0, 0, 100])
    state = run(sim, [0.0] * 4, 20.0)
    assert state.velocity[2] == pytest.approx(-math.sqrt(params.weight / 0.002), rel=1e-8)


def test_rotor_drag_brakes_a_hovering_vehicle_and_the_wind_pushes_it():
    import dataclasses
    params = dataclasses.replace(PARAMS, rotor_drag_coefficient=1e-6)
    hover = [params.hover_rotor_speed] * 4
    # H = -4 w k_d v: a horizontal speed decays at the rate 4 w k_d / m (level, no tilt yet).
    sim = simulator(params, SimulatorConfig(ground=False, drag=True), position=[0, 0, 2],
                    velocity=[1.0, 0.0, 0.0])
    sim.step(hover, 0.001)
    rate = 4 * params.hover_rotor_speed * 1e-6 / params.mass
    assert sim.state.velocity[0] == pytest.approx(math.exp(-rate * 0.001), rel=1e-6)
    # At rest in a wind the same force acts along the wind: -H(v - wind) = +H(wind).
    calm = simulator(params, SimulatorConfig(ground=False, drag=True), position=[0, 0, 2])
    derivative = calm.state_derivative(hover, wind=(0.0, -2.0, 0.0))
    assert derivative[3:6] == pytest.approx([0.0, -2.0 * rate, 0.0], abs=1e-12)
    off = simulator(params, SimulatorConfig(ground=False, drag=False), position=[0, 0, 2])
    assert off.state_derivative(hover, wind=(0.0, -2.0, 0.0))[3:6] == pytest.approx(0, abs=1e-12)
    with pytest.raises(SimulatorError, match='wind must be 3 numbers'):
        calm.step(hover, 0.01, wind=(1.0, 2.0))


def test_a_vehicle_without_lag_or_drag_flies_the_same_with_the_options_on_or_off():
    # The options model what the vehicle has: the ideal meam620 has neither.
    flights = []
    for lag, drag in ((False, False), (True, True)):
        sim = simulator(PARAMS, SimulatorConfig(ground=False, motor_lag=lag, drag=drag),
                        position=[0, 0, 2], velocity=[1.0, 0.5, 0.0])
        run(sim, [1.1 * PARAMS.hover_rotor_speed] * 4, 0.5)
        flights.append(sim.rigid_body)
        assert not sim.models_motor_lag
    assert flights[0] == flights[1]


def test_a_physics_rate_that_is_not_positive_is_a_configuration_error():
    with pytest.raises(ConfigError, match='physics_rate_hz'):
        SimulatorConfig(physics_rate_hz=0.0)


@pytest.mark.parametrize('command', [[1.0, 2.0, 3.0], [float('nan')] * 4, 'abcd', None])
def test_bad_commands_raise_and_leave_the_state_alone(command):
    sim = simulator(position=[0, 0, 5])
    before = sim.state
    with pytest.raises(SimulatorError, match='rotor speed command'):
        sim.step(command, 0.01)
    assert np.array_equal(sim.state.position, before.position) and sim.time == 0.0


@pytest.mark.parametrize('duration', [-0.01, float('inf'), float('nan')])
def test_bad_durations_raise(duration):
    with pytest.raises(SimulatorError, match='duration'):
        simulator().step([0.0] * 4, duration)


def test_a_duration_that_is_not_a_multiple_of_the_physics_step_is_integrated_exactly():
    sim = simulator(position=[0, 0, 10])
    sim.step([0.0] * 4, 1 / 300)  # 3.33 sub-steps of 1 ms: 4 equal sub-steps
    t = 1 / 300
    assert sim.state.position[2] == pytest.approx(10 - 0.5 * PARAMS.gravity * t * t, abs=1e-13)
    assert sim.time_ns == 3_333_333


def test_state_is_a_copy():
    sim = simulator(position=[0, 0, 5])
    state = sim.state
    state.position[:] = 99.0
    assert sim.state.position.tolist() == [0, 0, 5]


def test_reset_sets_state_and_time_and_checks_limits():
    sim = simulator(position=[0, 0, 5])
    sim.step([0.0] * 4, 0.1)
    sim.reset(VehicleState(position=[1, 1, 1]), time=3.0)
    assert sim.time == 3.0 and sim.state.position.tolist() == [1, 1, 1]
    with pytest.raises(SimulatorError, match='rotor speeds'):
        sim.reset(VehicleState(rotor_speeds=[3000.0] * 4))
    with pytest.raises(SimulatorError, match='time'):
        sim.reset(VehicleState(), time=-1.0)


def test_a_new_world_changes_the_blocks_of_the_crash_check_not_its_bounds():
    room = World(bounds=np.array([0.0, 4.0, 0.0, 4.0, 0.0, 4.0]))
    simulator = QuadrotorSimulator(MEAM620, SimulatorConfig(), room,
                                   VehicleState(position=(2.0, 2.0, 2.0),
                                                rotor_speeds=[MEAM620.hover_rotor_speed] * 4))
    assert not simulator.step([MEAM620.hover_rotor_speed] * 4, 0.01).crashed
    simulator.set_world(dataclasses.replace(room, blocks=(
        Block(extents=np.array([1.5, 2.5, 1.5, 2.5, 1.5, 2.5])),)))
    assert simulator.step([MEAM620.hover_rotor_speed] * 4, 0.01).crashed
    with pytest.raises(ValueError, match='keeps the world bounds'):
        simulator.set_world(World(bounds=np.array([0.0, 5.0, 0.0, 4.0, 0.0, 4.0])))
