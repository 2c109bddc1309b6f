"""SwarmSimulator: one compiled call per period steps every vehicle as N lone simulators would;
vehicles within the separation crash together, naming each other; world crashes stay each
vehicle's own."""
# Tolerances: the batch runs the same compiled dynamics.advance per vehicle on the same inputs;
# only a different FMA contraction of the inlined kernel could tell them apart, a rounding of a
# few eps per operation of each stage sum: the bound of tests/quad_sim/test_simulator.py's
# integration_rounding (8 eps of a value per substep), over a short flight (0.2 s) so that the
# open loop's growth of a rounding difference (its attitude is unstable) stays below a factor 2.
import numpy as np
import pytest

from quad_model.separation import SeparationModel
from quad_model.state import VehicleState
from quad_model.vehicle import load_vehicle
from quad_sim.contact import Contact
from quad_sim.simulator import QuadrotorSimulator, SimulatorConfig, SimulatorError
from quad_sim.swarm import SwarmSimulator, SwarmVehicle
from quad_world.world import World

EPS = np.finfo(float).eps
CRAZYFLIE = load_vehicle('crazyflie')
MEAM620 = load_vehicle('meam620')
PERIOD = 0.002
WORLD = World.from_dict({'bounds': {'extents': [-1, 9, -2, 2, 0, 3]},
                         'blocks': [{'extents': [4.0, 4.2, -2, 2, 0, 3], 'name': 'wall'}]})


def hovering(params, position):
    return VehicleState(position=position, rotor_speeds=[params.hover_rotor_speed] * 4)


def vehicles(count, params_of=lambda i: CRAZYFLIE):
    return [SwarmVehicle(f'cf{i + 1}', params_of(i), hovering(params_of(i), [0.5 * i, 0, 1]))
            for i in range(count)]


def test_the_batch_steps_every_vehicle_as_lone_simulators_do():
    fleet = vehicles(5, lambda i: CRAZYFLIE if i % 2 else MEAM620)
    swarm = SwarmSimulator(fleet)
    lone = [QuadrotorSimulator(v.params, SimulatorConfig(), None, v.initial_state)
            for v in fleet]
    rng = np.random.default_rng(17)
    hover = np.array([[v.params.hover_rotor_speed] for v in fleet])
    steps = 100
    for _ in range(steps):
        commands = hover * (1 + 0.02 * rng.standard_normal((5, 4)))
        winds = rng.normal(0, 2.0, (5, 3))
        results = swarm.step(commands, PERIOD, winds)
        for index, simulator in enumerate(lone):
            expected = simulator.step(commands[index], PERIOD, winds[index])
            assert results[index] == expected
    substeps = steps * round(PERIOD * SimulatorConfig().physics_rate_hz)
    for index, simulator in enumerate(lone):
        state, batch = np.array(simulator.rigid_body), swarm.bodies[index]
        scale = np.maximum(np.abs(state), 1.0)  # each value's size, at least the unit
        assert np.all(np.abs(batch - state) <= 8 * EPS * scale * substeps)
        assert swarm.simulators[index].rotor_speeds == pytest.approx(
            simulator.rotor_speeds, rel=8 * EPS * substeps)
    assert swarm.time_ns == lone[0].time_ns == steps * round(PERIOD * 1e9)


def test_commands_are_clipped_per_vehicle_limits():
    swarm = SwarmSimulator(vehicles(2, lambda i: (MEAM620, CRAZYFLIE)[i]))
    commands = [[1e5] * 4, [CRAZYFLIE.hover_rotor_speed] * 4]
    first, second = swarm.step(commands, PERIOD)
    assert first.clipped and not second.clipped
    assert swarm.simulators[0].rotor_speeds == (MEAM620.rotor_speed_max,) * 4


def test_two_vehicles_within_the_separation_crash_naming_each_other():
    fleet = [SwarmVehicle('cf1', CRAZYFLIE, hovering(CRAZYFLIE, [0.0, 0, 1])),
             SwarmVehicle('cf2', CRAZYFLIE, hovering(CRAZYFLIE, [0.5, 0, 1])),
             SwarmVehicle('cf3', CRAZYFLIE, hovering(CRAZYFLIE, [3.0, 0, 1]))]
    swarm = SwarmSimulator(fleet, world=WORLD)
    # cf1 and cf2 fly at each other at 1 m/s each (no drag felt from a still start: set v).
    swarm.bodies[0, 3], swarm.bodies[1, 3] = 1.0, -1.0
    hover = np.full((3, 4), CRAZYFLIE.hover_rotor_speed)
    for _ in range(200):
        results = swarm.step(hover, PERIOD)
        if results[0].crashed:
            break
    first, second, third = results
    assert first.crashed and second.crashed and not third.crashed
    assert first.contact is Contact.VEHICLE and second.contact is Contact.VEHICLE
    assert 'collided with cf2' in first.message and 'collided with cf1' in second.message
    gap = (swarm.bodies[1, 0:3] - swarm.bodies[0, 0:3]) / SeparationModel().radii
    assert np.linalg.norm(gap) < 1.0
    # 0.5 m apart less two 0.12 m radii at 2 m/s closing: about 0.13 s, within one period.
    assert first.time == pytest.approx((0.5 - 0.12) / 2.0, abs=PERIOD + 0.02)
    frozen = swarm.bodies[0:2].copy()
    results = swarm.step(hover, PERIOD)
    assert np.array_equal(swarm.bodies[0:2], frozen) and results[0].crashed
    assert results[0].message == first.message, 'the first crash is kept'


def test_a_world_crash_is_the_vehicle_s_own():
    fleet = [SwarmVehicle('cf1', CRAZYFLIE, hovering(CRAZYFLIE, [3.9, 0, 1])),
             SwarmVehicle('cf2', CRAZYFLIE, hovering(CRAZYFLIE, [1.0, 1, 1]))]
    swarm = SwarmSimulator(fleet, world=WORLD)
    swarm.bodies[0, 3] = 2.0
    hover = np.full((2, 4), CRAZYFLIE.hover_rotor_speed)
    for _ in range(100):
        results = swarm.step(hover, PERIOD)
    assert results[0].crashed and results[0].contact is Contact.OBSTACLE
    assert results[0].block_index == 0 and not results[1].crashed


def test_bad_input_is_refused_naming_the_vehicle_and_nothing_moves():
    swarm = SwarmSimulator(vehicles(3))
    before = swarm.bodies.copy()
    commands = np.full((3, 4), CRAZYFLIE.hover_rotor_speed)
    commands[2, 1] = np.nan
    with pytest.raises(SimulatorError, match='cf3: rotor speed command must be finite'):
        swarm.step(commands, PERIOD)
    with pytest.raises(SimulatorError, match=r'\(3, 4\)'):
        swarm.step(commands[:2], PERIOD)
    with pytest.raises(SimulatorError, match='cf1: wind'):
        swarm.step(np.nan_to_num(commands, nan=1.0), PERIOD, [[np.inf, 0, 0]] + [[0, 0, 0]] * 2)
    assert np.array_equal(swarm.bodies, before) and swarm.time_ns == 0


def test_starts_within_the_separation_or_in_a_block_are_refused():
    close = [SwarmVehicle('cf1', CRAZYFLIE, hovering(CRAZYFLIE, [0, 0, 1])),
             SwarmVehicle('cf2', CRAZYFLIE, hovering(CRAZYFLIE, [0, 0, 1.2]))]
    with pytest.raises(SimulatorError, match='cf2 starts 0.667 of the separation from cf1'):
        SwarmSimulator(close)
    inside = [SwarmVehicle('cf1', CRAZYFLIE, hovering(CRAZYFLIE, [4.1, 0, 1]))]
    with pytest.raises(SimulatorError, match='cf1: initial position .* obstacle'):
        SwarmSimulator(inside, world=WORLD)
    with pytest.raises(SimulatorError, match='one vehicle or more'):
        SwarmSimulator([])
