"""One simulated Crazyflie with its firmware's high-level commander on board, and a swarm of them
stepped together (pure: no rclpy).

Each control period, as the firmware's stabilizer loop does it: the commander
(quad_crazyflie.commander) gives the setpoint from the state estimate (here the true state:
the simulator's motion capture is perfect), the project's SE(3) controller (quad_control)
turns it into rotor speeds, and the project's simulator (quad_sim, the 'crazyflie' preset, with
its floor) holds them over the period. The commander's null setpoint (idle, or after an
emergency stop) cuts the motors, and the controller's memory (its integral) is cleared then,
as a vehicle at rest on the ground has nothing to integrate.
"""
from __future__ import annotations

import collections
import dataclasses
import math

import numpy as np

from quad_config.files import read_ros_parameters
from quad_config.fields import from_mapping
from quad_config.paths import config_file
from quad_control.config import ControllerGains
from quad_control.controller import SE3Controller
from quad_crazyflie.commander import EstimatedState, HighLevelCommander, SetpointSource
from quad_crazyflie.pptraj import TrajectoryPoint
from quad_model.flat_outputs import FlatOutputs
from quad_model.rotations import heading_of
from quad_model.state import VehicleState
from quad_model.vehicle import VehicleParams, load_vehicle
from quad_sim.simulator import QuadrotorSimulator, SimulatorConfig

VEHICLE_PRESET = 'crazyflie'
# [Hz] the rate of the project's controller (quad-fly's graph runs it at 500 Hz) and of the
# simulator's steps; the high-level commander gives a setpoint every COMMANDER_DIVIDER-th step
# (100 Hz, the rate docs/crazyflie.md evaluates the firmware's trajectories at), which the
# controller holds in between.
CONTROL_RATE_HZ = 500.0
COMMANDER_DIVIDER = 5
# Samples kept of each vehicle's history (about 8.7 min at the control rate): enough for a
# test or a look back, bounded for a server that runs for hours.
HISTORY_SAMPLES = 2 ** 18
_OFF = (0.0, 0.0, 0.0, 0.0)


def crazyflie_gains() -> ControllerGains:
    """The controller gains of the 'crazyflie' preset: config/controller.yaml, then
    config/controller_crazyflie.yaml (what quad-fly --vehicle crazyflie applies)."""
    mapping = {}
    for name in ('controller.yaml', 'controller_crazyflie.yaml'):
        mapping.update(read_ros_parameters(config_file(name), 'quad_control'))
    gain_names = {f.name for f in dataclasses.fields(ControllerGains)}
    return from_mapping(ControllerGains, {k: v for k, v in mapping.items() if k in gain_names},
                        'config/controller_crazyflie.yaml')


@dataclasses.dataclass(frozen=True)
class Sample:
    """One control period of a vehicle: time [s], position [m] (3,), the setpoint's position
    [m] (3,; NaN with the motors off) and where the setpoint came from."""

    time_s: float
    position: tuple
    setpoint: tuple
    source: SetpointSource


def flat_outputs(point: TrajectoryPoint) -> FlatOutputs:
    """The controller's reference of a commander setpoint (struct traj_eval): position, velocity,
    acceleration, jerk and yaw; the yaw rate is the setpoint's body rate about z (the firmware's
    omega, equal to the yaw rate at level flight)."""
    return FlatOutputs(position=point.position.tolist(), velocity=point.velocity.tolist(),
                       acceleration=point.acceleration.tolist(), jerk=point.jerk.tolist(),
                       yaw=float(point.yaw), yaw_rate=float(point.omega[2]))


class OnboardVehicle:
    """A Crazyflie on the ground at `initial_position` [m], its commander and controller."""

    def __init__(self, name: str, initial_position, params: VehicleParams,
                 gains: ControllerGains, group_mask: int = 0):
        self.name = name
        self.params = params
        self.commander = HighLevelCommander(group_mask)
        self.controller = SE3Controller(params, gains)
        self.simulator = QuadrotorSimulator(
            params, SimulatorConfig(), initial_state=VehicleState(position=initial_position))
        self.locked = False  # an emergency stop: motors off until the server restarts
        self.armed = False
        self.source = SetpointSource.MOTORS_OFF
        self.history = collections.deque(maxlen=HISTORY_SAMPLES)
        self._steps = 0
        # the commander's last setpoint follows the estimate from the start (a takeoff before
        # the first step starts where the vehicle is)
        self._setpoint = self.commander.step(self.simulator.time, self.estimate())

    @property
    def time_s(self) -> float:
        return self.simulator.time

    def estimate(self) -> EstimatedState:
        body = self.simulator.rigid_body
        return EstimatedState(np.array(body[0:3]), np.array(body[3:6]), heading_of(body[6:10]))

    def state(self) -> VehicleState:
        return self.simulator.state

    def refresh(self) -> None:
        """A command came: the next step asks the commander for a new setpoint."""
        self._setpoint = None

    def emergency(self) -> None:
        """The firmware's emergency stop: motors off at once, and locked."""
        self.locked = True
        self.commander.stop()

    @property
    def flying(self) -> bool:
        return self.source is not SetpointSource.MOTORS_OFF and not self.simulator.on_ground

    def step(self, period_s: float) -> None:
        """One control period: the setpoint now, the command, the motion over the period."""
        time = self.simulator.time
        body = self.simulator.rigid_body
        if self._steps % COMMANDER_DIVIDER == 0 or self._setpoint is None:
            self._setpoint = self.commander.step(time, self.estimate())
        self._steps += 1
        setpoint = self._setpoint
        if self.locked or setpoint.point is None:
            self.source = SetpointSource.MOTORS_OFF
            self.controller.reset()
            command, target = _OFF, (math.nan,) * 3
        else:
            self.source = setpoint.source
            reference = flat_outputs(setpoint.point)
            command = self.controller.compute_motion(body[0:3], body[3:6], body[6:10],
                                                     body[10:13], reference, time).rotor_speeds
            target = reference.position
        self.history.append(Sample(time, tuple(body[0:3]), tuple(target), self.source))
        self.simulator.step(command, period_s)


class Swarm:
    """The vehicles of a swarm, stepped together on one clock (sim time [s] from 0)."""

    def __init__(self, robots, control_rate_hz: float = CONTROL_RATE_HZ):
        if not (math.isfinite(control_rate_hz) and control_rate_hz > 0):
            raise ValueError(f'control_rate_hz must be a finite number > 0, got '
                             f'{control_rate_hz!r}')
        params, gains = load_vehicle(VEHICLE_PRESET), crazyflie_gains()
        self.period_s = 1.0 / control_rate_hz
        self.vehicles = {robot.name: OnboardVehicle(robot.name, robot.initial_position, params,
                                                    gains) for robot in robots}
        self._steps = 0

    @property
    def time_s(self) -> float:
        return self._steps * self.period_s

    def advance_to(self, time_s: float) -> int:
        """Step every vehicle until the clock reaches `time_s`; the number of periods."""
        steps = int(math.floor(time_s / self.period_s + 1e-9)) - self._steps
        for _ in range(max(steps, 0)):
            for vehicle in self.vehicles.values():
                vehicle.step(self.period_s)
            self._steps += 1
        return max(steps, 0)
