"""SimLoop (the node's period bookkeeping) and SimNodeConfig/build_loop, without ROS."""
import pathlib

import pytest

from quad_config.fields import ConfigError
from quad_model.state import VehicleState
from quad_model.vehicle import load_vehicle
from quad_sim.config import (SimNodeConfig, build_loop, initial_state, load_sim_config,
                             load_world_file)
from quad_sim.failsafe import FailsafeConfig, FailsafeStage
from quad_sim.sensors import OdometryNoiseConfig
from quad_sim.wind import WindConfig
from quad_sim.loop import SimLoop, SimMode, SimPhase
from quad_sim.simulator import QuadrotorSimulator
from tests.fixtures import BLOCK_FIELD

MEAM620 = load_vehicle('meam620')

ROOT = pathlib.Path(__file__).parents[2]
PARAMS = MEAM620
HOVER = (PARAMS.hover_rotor_speed,) * 4


def make_loop(position=(0.0, 0.0, 1.0)):
    start = VehicleState(position=position, rotor_speeds=HOVER)
    return SimLoop(QuadrotorSimulator(PARAMS, initial_state=start), 2_000_000,
                   SimMode.LOCK_STEP, start)


def test_periods_advance_the_clock_exactly_and_a_missing_command_holds_the_last_one():
    loop = make_loop()
    assert loop.phase is SimPhase.IDLE and loop.take_changed()
    loop.advance((0.0,) * 4)
    assert loop.time_ns == 2_000_000 and loop.phase is SimPhase.RUNNING
    assert loop.take_changed() and not loop.take_changed()
    loop.advance(None)
    assert loop.command_timeouts == 1 and loop.held_command == (0.0,) * 4
    assert loop.simulator.rotor_speeds == (0.0,) * 4
    report = loop.report(wall_elapsed_s=0.001)
    assert report.time_ns == 4_000_000 and report.steps == 2 and report.command_timeouts == 1
    assert report.real_time_factor == pytest.approx(4.0)
    assert report.failsafe is FailsafeStage.OFF and report.command_age_s == pytest.approx(0.004)
    assert not loop.take_changed(), 'a missed period within command_timeout_s says nothing'


def test_rejected_commands_are_counted_without_flagging_a_status():
    loop = make_loop()
    loop.take_changed()
    loop.reject('stamp 1.0 s, waiting for 0.5 s')
    assert loop.ignored_commands == 1 and not loop.take_changed()
    assert 'ignored a command' in loop.report(1.0).message


def test_reset_takes_effect_at_the_end_of_the_period_and_keeps_the_clock():
    loop = make_loop()
    for _ in range(50):
        loop.advance(tuple(1.2 * v for v in HOVER))
    assert loop.simulator.state.position[2] > 1.0
    message = loop.request_reset()
    assert 'end of the period' in message
    assert loop.simulator.state.position[2] > 1.0  # not yet
    loop.advance(None)
    assert loop.simulator.state.position.tolist() == [0, 0, 1]
    assert loop.time_ns == 51 * 2_000_000 and loop.held_command == HOVER


def test_a_crash_is_reported_and_cleared_by_a_reset(tmp_path):
    world = tmp_path / 'box.json'
    world.write_text('{"bounds": {"extents": [0, 2, 0, 2, 0, 2]}}')
    loop = build_loop(SimNodeConfig(world_file=str(world), initial_position=(1.0, 1.0, 1.9)))
    loop.take_changed()
    for _ in range(100):
        loop.advance(tuple(1.5 * v for v in HOVER))
    assert loop.phase is SimPhase.CRASHED and loop.take_changed()
    assert 'outside the world bounds' in loop.report(1.0).message
    loop.request_reset()
    loop.advance(None)
    assert loop.phase is SimPhase.RUNNING


def test_the_shipped_parameter_file_holds_the_defaults():
    assert load_sim_config(ROOT / 'config' / 'sim.yaml') == (
        SimNodeConfig(), WindConfig(), OdometryNoiseConfig(), FailsafeConfig())


def test_start_comes_from_the_parameter_the_world_or_the_floor():
    world = load_world_file(str(BLOCK_FIELD))
    from_world = initial_state(SimNodeConfig(), PARAMS, world)
    assert from_world.position.tolist() == world.start.tolist()
    assert from_world.rotor_speeds.tolist() == list(HOVER)
    given = initial_state(SimNodeConfig(initial_position=(1.0, 2.0, 0.0), initial_yaw=1.0),
                          PARAMS, world)
    assert given.position.tolist() == [1, 2, 0] and given.rotor_speeds.tolist() == [0] * 4
    assert given.orientation[2] == pytest.approx(0.479425538604203)
    assert initial_state(SimNodeConfig(), PARAMS, None).position.tolist() == [0, 0, 0]


@pytest.mark.parametrize('overrides, match', [
    (dict(mode='fast'), 'mode'),
    (dict(control_rate_hz=0.0), 'control_rate_hz'),
    (dict(initial_position=(1.0, 2.0)), 'initial_position'),
    (dict(world_file='/nonexistent/world.json'), 'world.json'),
    (dict(vehicle='/nonexistent/vehicle.yaml'), 'vehicle.yaml'),
    (dict(vehicle='falcon'), 'not a shipped vehicle'),
    (dict(world_file=str(BLOCK_FIELD),
          initial_position=(1.0, 1.2, 1.0)), 'inside obstacle block 0'),
])
def test_unusable_configurations_are_config_errors(overrides, match):
    with pytest.raises(ConfigError, match=match):
        build_loop(SimNodeConfig(**overrides))


def test_the_crazyflie_preset_builds_with_its_motor_lag_and_drag():
    loop = build_loop(SimNodeConfig(vehicle='crazyflie', initial_position=(0.0, 0.0, 1.0)))
    assert loop.simulator.models_motor_lag
    for _ in range(100):
        loop.advance(None)
    assert loop.simulator.state.position[2] == pytest.approx(1.0, abs=1e-6)
