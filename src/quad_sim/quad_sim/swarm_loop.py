"""The simulator node's control-period loop for a swarm, without ROS (pure).

One SimLoop per vehicle keeps what a lone vehicle's loop keeps (held command, failsafe, counters,
odometry sensor, wind, status text), each on its own QuadrotorSimulator of one SwarmSimulator;
`SwarmLoop.advance` asks each for the command it applies (SimLoop.applied_command), steps every
vehicle in one compiled call (SwarmSimulator.step) and hands each its result (SimLoop.account).
The world and its updates are the swarm's: one LiveWorld, applied to every vehicle.
"""
from __future__ import annotations

import typing

import numpy as np

from quad_model.rotations import quaternion_from_yaw
from quad_model.state import VehicleState
from quad_model.vehicle import load_vehicle
from quad_sim.failsafe import FailsafeConfig, FailsafeStage
from quad_sim.loop import SimLoop, SimMode, SimPhase, SimReport
from quad_sim.sensors import OdometryNoiseConfig, OdometrySensor
from quad_sim.swarm import SwarmSimulator, SwarmVehicle
from quad_sim.wind import Wind, WindConfig
from quad_world.updates import LiveWorld, WorldUpdateError


class SwarmLoop:
    """Advances a SwarmSimulator one control period at a time, one SimLoop per vehicle."""

    def __init__(self, swarm: SwarmSimulator, loops: typing.Sequence[SimLoop], world=None):
        self.swarm = swarm
        self.loops = tuple(loops)
        self.names = swarm.names
        self.period_ns = self.loops[0].period_ns
        self.mode = self.loops[0].mode
        self._period_s = self.period_ns * 1e-9
        self.world = None if world is None else LiveWorld(world)
        self._winds = np.zeros((len(swarm), 3))
        self._commands = np.zeros((len(swarm), 4))
        self._message = 'waiting to start'

    def __len__(self) -> int:
        return len(self.loops)

    @property
    def time_ns(self) -> int:
        return self.swarm.time_ns

    @property
    def steps(self) -> int:
        return self.loops[0].steps

    def advance(self, commands) -> list:
        """One control period for every vehicle: commands[i] [rad/s] (4) or None (none new for
        vehicle i: its held command, then its failsafe). One StepResult per vehicle."""
        for index, (loop, command) in enumerate(zip(self.loops, commands)):
            self._commands[index] = loop.applied_command(command)
            if loop.wind is not None:
                self._winds[index] = loop.wind.advance()
        results = self.swarm.step(self._commands, self._period_s, self._winds)
        for loop, result in zip(self.loops, results):
            loop.account(result)
        return results

    def measured_rigid_bodies(self) -> list:
        """What each vehicle's /odom carries for its true state this period (13 floats each):
        call once per published state, as SimLoop.measured_rigid_body."""
        truths = self.swarm.bodies.tolist()
        return [loop.measured_rigid_body(truth) for loop, truth in zip(self.loops, truths)]

    def apply_world_update(self, update) -> str:
        """Apply a world update to every vehicle's crash check: '' when applied, else why not."""
        if self.world is None:
            return 'this sim has no world (parameter world_file is empty)'
        try:
            world, _ = self.world.apply(update)
        except WorldUpdateError as error:
            return str(error)
        self.swarm.set_world(world)
        for loop in self.loops:
            loop.note(f'world update applied: {update.describe()}')
        return ''

    def reject(self, index: int, reason: str) -> None:
        self.loops[index].reject(reason)

    def note(self, message: str) -> None:
        self._message = message
        for loop in self.loops:
            loop.note(message)

    def crashed(self) -> list:
        """The names (labels) of the vehicles that have crashed."""
        return [self.swarm.label(i) for i, loop in enumerate(self.loops)
                if loop.phase is SimPhase.CRASHED]

    def report(self, wall_elapsed_s: float) -> SimReport:
        """The swarm's /sim/status: crashed when any vehicle is (naming each with its crash),
        its counters the sum over the vehicles."""
        reports = [loop.report(wall_elapsed_s) for loop in self.loops]
        crashed = [(self.swarm.label(i), r.message) for i, r in enumerate(reports)
                   if r.phase is SimPhase.CRASHED]
        first = reports[0]
        if crashed:
            phase = SimPhase.CRASHED
            message = '; '.join(f'{name}: {text}' for name, text in crashed)
        else:
            phase = first.phase
            message = first.message if self.steps == 0 else (
                f'running {len(self)} vehicles' if first.message == 'running' else first.message)
        return SimReport(phase, first.mode, all(r.on_ground for r in reports), message,
                         first.time_ns, first.steps,
                         sum(r.command_timeouts for r in reports), first.real_time_factor,
                         next((r.failsafe for r in reports if r.failsafe is not FailsafeStage.OFF),
                              FailsafeStage.OFF), max(r.command_age_s for r in reports),
                         sum(r.failsafe_activations for r in reports))


def start_state(position, yaw: float, params, floor: float, hovering: bool) -> VehicleState:
    """A vehicle at rest at `position` [m] heading `yaw` [rad], its rotors at the hover speed
    when `hovering` and above the floor."""
    airborne = position[2] > floor
    speed = params.hover_rotor_speed if hovering and airborne else 0.0
    return VehicleState(position=tuple(float(v) for v in position),
                        orientation=quaternion_from_yaw(yaw),
                        rotor_speeds=[max(speed, params.rotor_speed_min)] * 4)


def build_swarm_loop(config, world, wind: WindConfig = WindConfig(),
                     noise: OdometryNoiseConfig = OdometryNoiseConfig(),
                     failsafe: FailsafeConfig = FailsafeConfig()) -> SwarmLoop:
    """The loop of every vehicle of `world` (a quad_world World with `vehicles`) for the sim
    node's configuration `config` (quad_sim.config.SimNodeConfig): each vehicle its own
    VehicleParams (its `vehicle`, else config.vehicle), start, wind and odometry noise (apart
    streams of wind.seed). quad_sim.simulator.SimulatorError naming the vehicle if one cannot
    start."""
    floor = float(world.bounds[4])
    fleet = []
    for spec in world.vehicles:
        params = load_vehicle(spec.vehicle or config.vehicle)
        fleet.append(SwarmVehicle(spec.name, params, start_state(
            spec.start, config.initial_yaw, params, floor, config.start_hovering)))
    swarm = SwarmSimulator(fleet, config.simulator_config, world, world.separation)
    period_ns = config.control_period_ns
    streams = [np.random.default_rng(s)
               for s in np.random.SeedSequence(wind.seed).spawn(2 * len(fleet))]
    loops = []
    for index, (vehicle, simulator) in enumerate(zip(fleet, swarm.simulators)):
        wind_stream, noise_stream = streams[2 * index], streams[2 * index + 1]
        loops.append(SimLoop(
            simulator, period_ns, SimMode(config.mode), vehicle.initial_state,
            failsafe=failsafe,
            wind=None if wind.calm else Wind(wind, period_ns * 1e-9, wind_stream),
            sensor=None if noise.exact else OdometrySensor(noise, config.control_rate_hz,
                                                           noise_stream)))
    return SwarmLoop(swarm, loops, world)
