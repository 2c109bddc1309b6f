"""Parameters of the quad_sim node (one ROS parameter per field) and what they build (no rclpy).

config/sim.yaml documents the same fields in ROS --params-file format under the key `quad_sim`.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from quad_common.decimation import view_rate_field
from quad_config.fields import (ConfigError, documented, from_mapping, require, require_choice,
                                require_non_negative, require_positive)
from quad_config.files import read_ros_parameters
from quad_model.rotations import quaternion_from_yaw
from quad_model.state import VehicleState
from quad_model.vehicle import VehicleParams, load_vehicle, vehicle_field
from quad_sim.failsafe import FailsafeConfig
from quad_sim.loop import SimLoop, SimMode
from quad_sim.sensors import OdometryNoiseConfig, OdometrySensor
from quad_sim.simulator import QuadrotorSimulator, SimulatorConfig, SimulatorError
from quad_sim.wind import Wind, WindConfig


@dataclasses.dataclass(frozen=True)
class SimNodeConfig:
    """Rates, mode, start pose, model options and files of the simulator node."""

    control_rate_hz: float = documented(
        500.0, '[Hz] rate of /odom and of the commands (one control period per lock-step)')
    physics_rate_hz: float = documented(1000.0, '[Hz] RK4 sub-step rate of the dynamics')
    clock_rate_hz: float = documented(
        100.0, '[Hz of sim time] rate of /clock: every use_sim_time node pays a callback per '
               '/clock message, so it runs below the control rate (every /odom still carries '
               'its exact stamp); at or above control_rate_hz: one per control period')
    mode: str = documented(
        SimMode.LOCK_STEP.value, "'lock_step': step when the command for the published state "
        "arrived (deterministic, as fast as the graph allows); 'real_time': paced by the wall "
        "clock")
    real_time_factor: float = documented(
        1.0, '[-] real_time mode: sim seconds per wall second')
    wait_for_controller: bool = documented(
        True, 'take no step until a node subscribes to /odom and publishes /cmd_rotor_speeds')
    initial_position: tuple[float, ...] = documented(
        (), '[m] x, y, z of the start in map; empty: the world file\'s start, else the origin '
            'on the floor')
    initial_yaw: float = documented(0.0, '[rad] heading of the start about map z')
    start_hovering: bool = documented(
        True, 'rotors start at the hover speed when the start is above the floor (matters with '
              'motor_lag), else at rest')
    world_file: str = documented(
        '', 'world JSON (MEAM 620 format) for the floor and crash detection; empty: no world, '
            'floor at z = 0, no obstacles')
    vehicle: str = vehicle_field()
    motor_lag: bool = documented(
        True, "model the vehicle's motor lag, if it has one (false: the rotors follow at once)")
    drag: bool = documented(
        True, "model the vehicle's aerodynamics (rotor drag, induced inflow, frame drag), if it "
              'has them: the wind acts through them (false: none)')
    ground: bool = documented(True, 'the floor stops a descent')
    status_period_s: float = documented(
        1.0, '[s] wall period of /sim/status besides publishing on every change')
    wind_rate_hz: float = documented(
        50.0, '[Hz of sim time] rate of /sim/wind (decimated from the control rate)')

    # What viewers draw (quad_common.scene): decimated, so that lock-step pays a comparison per
    # period for them, and a publish only when one is due.
    tf_rate_hz: float = documented(
        100.0, '[Hz of sim time] rate of map -> base_link on /tf, each stamped as the /odom of '
               'the same state; 0: no /tf')
    flown_path_rate_hz: float = documented(
        10.0, '[Hz of sim time] poses per second in /flown_path; 0: no track')
    flown_path_publish_rate_hz: float = documented(
        2.0, '[Hz of sim time] rate at which /flown_path is republished with its new poses')
    flown_path_duration_s: float = documented(
        300.0, '[s of sim time] /flown_path keeps the newest poses of this long')
    # The copies of /odom and /sim/ground_truth for viewers (quad_common.view_copies).
    view_rate_hz: float = view_rate_field()

    def __post_init__(self):
        require_positive(self, 'control_rate_hz', 'physics_rate_hz', 'clock_rate_hz',
                         'real_time_factor', 'status_period_s',
                         'wind_rate_hz', 'flown_path_publish_rate_hz', 'flown_path_duration_s')
        require_non_negative(self, 'tf_rate_hz', 'flown_path_rate_hz', 'view_rate_hz')
        require_choice(self, 'mode', tuple(m.value for m in SimMode))
        require(len(self.initial_position) in (0, 3),
                f'initial_position must be empty or x, y, z, got {self.initial_position}')
        require(all(math.isfinite(v) for v in self.initial_position) and
                math.isfinite(self.initial_yaw), 'initial_position and initial_yaw must be finite')

    @property
    def control_period_ns(self) -> int:
        return round(1e9 / self.control_rate_hz)

    @property
    def simulator_config(self) -> SimulatorConfig:
        return SimulatorConfig(physics_rate_hz=self.physics_rate_hz, motor_lag=self.motor_lag,
                               drag=self.drag, ground=self.ground)


@dataclasses.dataclass(frozen=True)
class SwarmConfig:
    """The swarm's own parameters of the simulator node (declared for a world with vehicles)."""

    telemetry_rate_hz: float = documented(
        100.0, "[Hz of sim time] rate of each vehicle's /cfN/pose, and of its /cfN/odom and "
               '/cfN/sim/ground_truth when control is on board (a Crazyflie radio streams its '
               'pose at 100 Hz; offboard, /cfN/odom runs at the control rate)')

    def __post_init__(self):
        require_positive(self, 'telemetry_rate_hz')


SECTIONS = (SimNodeConfig, WindConfig, OdometryNoiseConfig, FailsafeConfig)
"""The dataclasses whose fields are the quad_sim node's parameters."""


def load_sim_config(path, node_name: str = 'quad_sim') -> tuple:
    """(SimNodeConfig, WindConfig, OdometryNoiseConfig, FailsafeConfig) from a ROS
    --params-file section, each key going to the dataclass that has it (unknown keys
    rejected)."""
    mapping = {k: v for k, v in read_ros_parameters(path, node_name).items()
               if k != 'use_sim_time'}
    parts = []
    for config_cls in SECTIONS:
        keys = {f.name for f in dataclasses.fields(config_cls)}
        parts.append({k: mapping.pop(k) for k in list(mapping) if k in keys})
    if mapping:
        # The first section names what is unknown.
        parts[0].update(mapping)
    return tuple(from_mapping(cls, part, str(path)) for cls, part in zip(SECTIONS, parts))


def load_world_file(path: str):
    """The quad_world World of `path`, None for ''; ConfigError naming the file otherwise."""
    if not path:
        return None
    from quad_world.world import WorldFileError, load_world
    try:
        return load_world(path)
    except WorldFileError as error:
        raise ConfigError(str(error)) from None


def initial_state(config: SimNodeConfig, params: VehicleParams, world) -> VehicleState:
    """The start: initial_position, else the world's start, else the origin on the floor."""
    floor = float(world.bounds[4]) if world is not None else 0.0
    if config.initial_position:
        position = config.initial_position
    elif world is not None and world.start is not None:
        position = tuple(float(v) for v in world.start)
    else:
        position = (0.0, 0.0, floor)
    airborne = position[2] > floor
    speed = params.hover_rotor_speed if config.start_hovering and airborne else 0.0
    return VehicleState(position=position, orientation=quaternion_from_yaw(config.initial_yaw),
                        rotor_speeds=[max(speed, params.rotor_speed_min)] * 4)


def build_loop(config: SimNodeConfig, wind: WindConfig = WindConfig(),
               noise: OdometryNoiseConfig = OdometryNoiseConfig(),
               failsafe: FailsafeConfig = FailsafeConfig()) -> SimLoop:
    """Vehicle, world, simulator, wind, odometry sensor and loop of a node configuration;
    ConfigError if unusable. The wind's seed also seeds the odometry noise (apart streams)."""
    params = load_vehicle(config.vehicle)
    world = load_world_file(config.world_file)
    start = initial_state(config, params, world)
    try:
        simulator = QuadrotorSimulator(params, config.simulator_config, world, start)
    except SimulatorError as error:
        raise ConfigError(f'initial state: {error}') from None
    period_ns = config.control_period_ns
    wind_stream, noise_stream = (np.random.default_rng(s)
                                 for s in np.random.SeedSequence(wind.seed).spawn(2))
    return SimLoop(simulator, period_ns, SimMode(config.mode), start, world=world,
                   failsafe=failsafe,
                   wind=None if wind.calm else Wind(wind, period_ns * 1e-9, wind_stream),
                   sensor=None if noise.exact else OdometrySensor(noise, config.control_rate_hz,
                                                                  noise_stream))


def swarm_world(world) -> bool:
    """Whether the simulator node runs `world` (None: no world) as a swarm."""
    return world is not None and bool(world.vehicles)
