"""Floor contact and crash detection of QuadrotorSimulator in a world."""

import numpy as np
import pytest

from quad_model.state import VehicleState
from quad_model.vehicle import load_vehicle
from quad_sim.contact import Contact, WorldGeometry
from quad_sim.simulator import QuadrotorSimulator, SimulatorConfig, SimulatorError
from quad_world.world import World, load_world
from tests.fixtures import BLOCK_FIELD

MEAM620 = load_vehicle('meam620')

PARAMS = MEAM620
HOVER = [PARAMS.hover_rotor_speed] * 4
# A 4 x 4 x 3 m room with its floor at z = 0.5 and one block across x in [2, 2.5].
ROOM = World.from_dict({'bounds': {'extents': [0, 4, 0, 4, 0.5, 3.5]},
                        'blocks': [{'extents': [0, 4, 3.5, 4, 0.5, 1]},
                                   {'extents': [2, 2.5, 0, 4, 0.5, 3.5]}]}, 'room')


def in_room(config=SimulatorConfig(), **state):
    return QuadrotorSimulator(PARAMS, config, ROOM, VehicleState(**state))


def test_a_fall_stops_on_the_floor_and_the_vehicle_rests_level():
    sim = in_room(position=[1, 1, 1.5], velocity=[0.3, 0, 0], orientation=[0.1, 0, 0, 1],
                  angular_velocity=[1, 2, 3])
    lowest = np.inf
    for _ in range(100):
        result = sim.step([0.0] * 4, 0.01)
        lowest = min(lowest, sim.state.position[2])
    state = sim.state
    assert lowest == 0.5 and state.position[2] == 0.5
    assert result.on_ground and sim.on_ground and not result.crashed
    assert np.all(state.velocity == 0) and np.all(state.angular_velocity == 0)
    assert state.orientation[0] == 0 and state.orientation[1] == 0  # level, yaw kept
    assert abs(state.orientation[2]) > 0


def test_enough_thrust_lifts_off_the_floor():
    sim = in_room(position=[1, 1, 0.5])
    assert sim.on_ground
    assert sim.step(HOVER, 0.5).on_ground  # hover thrust: stays put
    result = sim.step([1.1 * PARAMS.hover_rotor_speed] * 4, 0.5)
    assert not result.on_ground and sim.state.position[2] > 0.5


def test_entering_a_block_is_a_crash_naming_the_block_and_the_vehicle_freezes():
    sim = in_room(position=[1, 2, 2], velocity=[2.0, 0, 0], rotor_speeds=HOVER)
    results = [sim.step(HOVER, 0.01) for _ in range(60)]
    crashed = [r for r in results if r.crashed]
    assert crashed and crashed[0].time == pytest.approx(0.5)  # 1 m at 2 m/s
    crash = crashed[0]
    assert crash.contact is Contact.OBSTACLE and crash.block_index == 1
    assert 'block 1' in crash.message
    assert sim.crash.time == pytest.approx(0.5, abs=1e-3)
    frozen = sim.state
    assert frozen.position[0] == pytest.approx(2.0, abs=0.003)
    later = sim.step(HOVER, 1.0)
    assert later.crashed and later.time == pytest.approx(1.6)
    assert np.array_equal(sim.state.position, frozen.position)


def test_leaving_the_bounds_sideways_or_upwards_is_a_crash():
    for velocity in ([-1.0, 0, 0], [0, 0, 5.0]):
        sim = in_room(position=[0.5, 1, 3], velocity=velocity, rotor_speeds=HOVER)
        result = sim.step(HOVER, 1.0)
        assert result.crashed and result.contact is Contact.OUT_OF_BOUNDS
        assert 'outside the world bounds' in result.message


def test_without_ground_handling_falling_through_the_floor_leaves_the_bounds():
    sim = in_room(SimulatorConfig(ground=False), position=[1, 1, 0.6])
    result = sim.step([0.0] * 4, 1.0)
    assert result.crashed and result.contact is Contact.OUT_OF_BOUNDS


def test_reset_clears_a_crash_and_rejects_starts_inside_blocks():
    sim = in_room(position=[1, 2, 2], velocity=[5.0, 0, 0])
    assert sim.step([0.0] * 4, 1.0).crashed
    sim.reset(VehicleState(position=[1, 1, 2]))
    assert not sim.crashed and not sim.step(HOVER, 0.1).crashed
    with pytest.raises(SimulatorError, match='block 1'):
        sim.reset(VehicleState(position=[2.2, 1, 2]))
    with pytest.raises(SimulatorError, match='bounds'):
        sim.reset(VehicleState(position=[5, 1, 2]))
    with pytest.raises(SimulatorError, match='below the floor'):
        sim.reset(VehicleState(position=[1, 1, 0.2]))


def test_without_a_world_the_floor_is_z_zero():
    sim = QuadrotorSimulator(PARAMS, initial_state=VehicleState(position=[3, 4, 0.2]))
    sim.step([0.0] * 4, 1.0)
    assert sim.on_ground and sim.state.position.tolist() == [3, 4, 0]
    assert not sim.crashed


def test_geometry_agrees_with_the_planner_world_on_a_block_field():
    world = load_world(BLOCK_FIELD)
    geometry = WorldGeometry.from_world(world)
    rng = np.random.default_rng(0)
    low, high = world.bounds[0::2], world.bounds[1::2]
    points = rng.uniform(low - 0.2, high + 0.2, size=(3000, 3))
    inside = world.in_bounds(points)
    for point, in_bounds in zip(points, inside):
        contact, block = geometry.classify(*point)
        if not in_bounds:
            assert contact is Contact.OUT_OF_BOUNDS
        else:
            assert block == world.block_containing(point)
            assert (contact is Contact.OBSTACLE) == (block is not None)
    assert geometry.floor == world.bounds[4]


def test_malformed_geometry_is_rejected():
    with pytest.raises(ValueError, match='6 finite'):
        WorldGeometry.from_world(type('W', (), {'bounds': [0, 1, 0, 1], 'blocks': ()})())
