"""The simulated vehicle's own failsafe when commands stop coming (no rclpy).

It does what the Crazyflie's commander watchdog does (crazyflie-firmware: supervisor.c since
2023, commander.c before): a setpoint older than COMMANDER_WDT_TIMEOUT_STABILIZE (500 ms)
is replaced by a level one (roll and pitch 0, yaw rate 0, the thrust kept), and one older than
COMMANDER_WDT_TIMEOUT_SHUTDOWN (2000 ms) by the null setpoint, which stops the motors. Our
vehicle takes rotor speeds, not attitude setpoints, so "level" is a small attitude law of the
vehicle's own, here: level attitude, the heading held, the collective thrust that balances
gravity (hover thrust).

The age of a command is counted on the vehicle's clock, the sim time: a command stays in force
for command_timeout_s, as the firmware keeps its last setpoint. In lock-step no period runs
without its command, so the failsafe acts only in real time. One difference from the current
firmware: after the motors stopped, the next command takes over again (the firmware's supervisor
locks the motors until a reboot), so that a controller that comes back can fly the vehicle.
"""
from __future__ import annotations

import dataclasses
import enum
import math

import numpy as np

from quad_config.fields import documented, require, require_positive
from quad_model.rotations import heading_of, quaternion_to_matrix, vee
from quad_model.vehicle import VehicleParams

# [s] crazyflie-firmware's supervisor (supervisor.c): COMMANDER_WDT_TIMEOUT_STABILIZE and
# COMMANDER_WDT_TIMEOUT_SHUTDOWN (M2T(500), M2T(2000)).
FIRMWARE_STABILIZE_TIMEOUT_S = 0.5
FIRMWARE_SHUTDOWN_TIMEOUT_S = 2.0


class FailsafeStage(str, enum.Enum):
    OFF = 'off'                        # the last command is in force
    LEVELLING = 'levelling'            # level attitude at hover thrust
    MOTORS_STOPPED = 'motors_stopped'  # rotors commanded to their minimum speed


@dataclasses.dataclass(frozen=True)
class FailsafeConfig:
    """When the failsafe takes over and how it levels (quad_sim parameters)."""

    command_timeout_s: float = documented(
        FIRMWARE_STABILIZE_TIMEOUT_S,
        '[s] a command older than this is not used. real_time: the failsafe levels the vehicle '
        'at hover thrust (s of sim time, the vehicle\'s clock; the Crazyflie\'s '
        'COMMANDER_WDT_TIMEOUT_STABILIZE, 0.5 s). lock_step: no step is taken without the '
        'command, and the state waiting for it is published again after this much wall time')
    motor_stop_timeout_s: float = documented(
        FIRMWARE_SHUTDOWN_TIMEOUT_S,
        '[s of sim time] real_time: a command older than this stops the motors (the '
        'Crazyflie\'s COMMANDER_WDT_TIMEOUT_SHUTDOWN, 2 s); the next command takes over again')
    levelling_frequency_rad_s: float = documented(
        10.0, '[rad/s] natural frequency of the failsafe\'s attitude law (inertia-scaled PD): '
              'a tilt settles in about 4 / (damping x frequency) = 0.4 s, well inside the '
              'motor-stop timeout, and below the 1 / 72 ms = 14 rad/s of the Crazyflie\'s motor '
              'lag')
    levelling_damping: float = documented(
        1.0, '[-] damping ratio of the failsafe\'s attitude law (critically damped: no '
             'overshoot through level)')

    def __post_init__(self):
        require_positive(self, 'command_timeout_s', 'motor_stop_timeout_s',
                         'levelling_frequency_rad_s', 'levelling_damping')
        require(self.motor_stop_timeout_s > self.command_timeout_s,
                f'motor_stop_timeout_s ({self.motor_stop_timeout_s} s) must be longer than '
                f'command_timeout_s ({self.command_timeout_s} s)')


class CommanderWatchdog:
    """What the rotors get in a period, from the age of the last command."""

    def __init__(self, config: FailsafeConfig, params: VehicleParams):
        self.config = config
        self.params = params
        self._stiffness = config.levelling_frequency_rad_s ** 2
        self._damping = 2.0 * config.levelling_damping * config.levelling_frequency_rad_s
        self._stopped = (float(params.rotor_speed_min),) * 4

    def stage(self, command_age_s: float) -> FailsafeStage:
        """The stage for a command `command_age_s` [s of sim time] old (the firmware's
        comparisons: strictly older than each timeout)."""
        if command_age_s > self.config.motor_stop_timeout_s:
            return FailsafeStage.MOTORS_STOPPED
        if command_age_s > self.config.command_timeout_s:
            return FailsafeStage.LEVELLING
        return FailsafeStage.OFF

    def command(self, stage: FailsafeStage, rigid_body, held_command) -> tuple:
        """[rad/s] the 4 rotor speeds of a period in `stage`; `rigid_body` is the vehicle's
        state (13 floats: position, velocity, quaternion x y z w, body rates)."""
        if stage is FailsafeStage.OFF:
            return held_command
        if stage is FailsafeStage.MOTORS_STOPPED:
            return self._stopped
        return self.levelling_command(rigid_body)

    def levelling_command(self, rigid_body) -> tuple:
        """[rad/s] rotor speeds that level the vehicle at its heading, at hover thrust: the
        SO(3) attitude error to the level attitude of the same yaw, inertia-scaled PD with the
        gyroscopic term, through the vehicle's mixer, each speed within the rotor limits."""
        quaternion = rigid_body[6:10]
        rates = np.asarray(rigid_body[10:13], dtype=np.float64)
        rotation = quaternion_to_matrix(quaternion)
        yaw = heading_of(quaternion)
        cos_yaw, sin_yaw = math.cos(yaw), math.sin(yaw)
        level = np.array([[cos_yaw, -sin_yaw, 0.0], [sin_yaw, cos_yaw, 0.0], [0.0, 0.0, 1.0]])
        attitude_error = 0.5 * vee(level.T @ rotation - rotation.T @ level)
        inertia = self.params.inertia
        torque = (inertia @ (-self._stiffness * attitude_error - self._damping * rates)
                  + np.cross(rates, inertia @ rates))
        wrench = np.array([self.params.weight, *torque])
        squared = self.params.mixer_inverse @ wrench
        low, high = self.params.rotor_speed_min ** 2, self.params.rotor_speed_max ** 2
        return tuple(math.sqrt(v) for v in np.clip(squared, low, high).tolist())
