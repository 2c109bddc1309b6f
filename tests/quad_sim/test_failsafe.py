"""The vehicle's failsafe (quad_sim.failsafe) and the loop's use of it, without ROS: the stages by
the age of the last command (the Crazyflie's commander watchdog), the levelling law in the
simulator's own dynamics, the motors stopping, and commands taking over again."""
import math

import numpy as np
import pytest

from quad_config.fields import ConfigError
from quad_model.rotations import heading_of, quaternion_to_matrix
from quad_model.state import VehicleState
from quad_model.vehicle import load_vehicle
from quad_sim.failsafe import CommanderWatchdog, FailsafeConfig, FailsafeStage
from quad_sim.loop import SimLoop, SimMode
from quad_sim.simulator import QuadrotorSimulator

PERIOD_NS = 2_000_000  # 500 Hz, the node's default


def tilt_of(rigid_body) -> float:
    """[rad] angle between body z and world z."""
    return math.acos(min(1.0, quaternion_to_matrix(rigid_body[6:10])[2, 2]))


def tilted(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Quaternion x, y, z, w of yaw, then pitch, then roll (ZYX)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return np.array([sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
                     cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy])


def real_time_loop(vehicle: str, state: VehicleState, config=FailsafeConfig()) -> SimLoop:
    params = load_vehicle(vehicle)
    return SimLoop(QuadrotorSimulator(params, initial_state=state), PERIOD_NS,
                   SimMode.REAL_TIME, state, failsafe=config)


def test_the_defaults_are_the_firmware_timeouts_and_bad_ones_are_refused():
    config = FailsafeConfig()
    assert (config.command_timeout_s, config.motor_stop_timeout_s) == (0.5, 2.0)
    with pytest.raises(ConfigError, match='motor_stop_timeout_s'):
        FailsafeConfig(command_timeout_s=1.0, motor_stop_timeout_s=1.0)
    with pytest.raises(ConfigError, match='command_timeout_s'):
        FailsafeConfig(command_timeout_s=0.0)


def test_the_stage_follows_the_age_of_the_last_command():
    watchdog = CommanderWatchdog(FailsafeConfig(), load_vehicle('meam620'))
    # The firmware compares "older than": a command exactly 0.5 s old is still in force.
    assert [watchdog.stage(age) for age in (0.0, 0.5, 0.5001, 2.0, 2.0001)] == [
        FailsafeStage.OFF, FailsafeStage.OFF, FailsafeStage.LEVELLING, FailsafeStage.LEVELLING,
        FailsafeStage.MOTORS_STOPPED]


@pytest.mark.parametrize('vehicle', ['meam620', 'crazyflie'])
def test_levelling_brings_a_tilted_spinning_vehicle_level_at_its_heading(vehicle):
    params = load_vehicle(vehicle)
    yaw = 0.7
    start = VehicleState(position=(0.0, 0.0, 5.0), velocity=(1.0, -0.5, 0.0),
                         orientation=tilted(0.35, -0.5, yaw), angular_velocity=(2.0, -1.0, 0.5),
                         rotor_speeds=[params.hover_rotor_speed] * 4)
    simulator = QuadrotorSimulator(params, initial_state=start)
    watchdog = CommanderWatchdog(FailsafeConfig(), params)
    for _ in range(750):  # 1.5 s of sim time at 500 Hz
        simulator.step(watchdog.levelling_command(simulator.rigid_body), PERIOD_NS * 1e-9)
    body = simulator.rigid_body
    # Critically damped at 10 rad/s, an error decays as (1 + w t) exp(-w t): 6e-6 of the
    # 0.6 rad tilt after 1.5 s in the ideal plant; the Crazyflie's 72 ms motor lag (a phase lag
    # the law does not model) makes it ring for about a second (1.5e-3 rad left at 1.4 s):
    # 0.01 rad and 0.05 rad/s bound both with a margin.
    assert tilt_of(body) < 0.01
    assert np.linalg.norm(body[10:13]) < 0.05  # [rad/s] the rates die with the error
    # The heading is held: only the initial yaw rate moved it (0.5 rad/s, damped in ~0.2 s).
    assert abs(heading_of(body[6:10]) - yaw) < 0.2
    # Hover thrust, level: the vertical speed stays what the levelling cost it (a few dm/s at
    # most: thrust short of the weight by 1 - cos(tilt) while tilted).
    assert abs(body[5]) < 0.5


def test_commands_that_stop_give_the_failsafe_then_motors_off_then_back_to_commands():
    params = load_vehicle('meam620')
    hover = (params.hover_rotor_speed,) * 4
    start = VehicleState(position=(0.0, 0.0, 2.0), rotor_speeds=hover)
    loop = real_time_loop('meam620', start)
    loop.advance(tuple(1.01 * v for v in hover))
    loop.take_changed()
    stages = []
    for _ in range(1200):  # 2.4 s without a command
        loop.advance(None)
        stages.append(loop.failsafe)
    # Held for 0.5 s (250 periods), levelling to 2.0 s, then motors off.
    assert stages[:250] == [FailsafeStage.OFF] * 250
    assert stages[250] is FailsafeStage.LEVELLING and stages[999] is FailsafeStage.LEVELLING
    assert stages[1000:] == [FailsafeStage.MOTORS_STOPPED] * 200
    assert loop.simulator.rotor_speeds == pytest.approx((params.rotor_speed_min,) * 4)
    report = loop.report(1.0)
    assert report.failsafe is FailsafeStage.MOTORS_STOPPED and report.failsafe_activations == 1
    assert report.command_age_s == pytest.approx(2.402) and 'motors stopped' in report.message
    assert loop.take_changed()
    loop.advance(hover)
    assert loop.failsafe is FailsafeStage.OFF and 'failsafe off' in loop.report(1.0).message
    assert loop.command_age_s == pytest.approx(0.002)  # the period it was applied in


def test_with_the_motors_stopped_the_vehicle_falls_to_the_floor():
    params = load_vehicle('meam620')
    start = VehicleState(position=(0.0, 0.0, 1.0), rotor_speeds=[params.hover_rotor_speed] * 4)
    loop = real_time_loop('meam620', start, FailsafeConfig(command_timeout_s=0.01,
                                                           motor_stop_timeout_s=0.02))
    for _ in range(500):
        loop.advance(None)
    assert loop.failsafe is FailsafeStage.MOTORS_STOPPED
    assert loop.simulator.on_ground and not loop.simulator.crashed
