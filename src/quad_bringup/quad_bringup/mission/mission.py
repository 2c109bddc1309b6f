"""What one `quad-fly` run is asked to do, checked before anything starts (no rclpy).

The mission's world, start, goal and total time come from the command line, else from the world
file (MEAM 620 JSON with the optional "start", "goal" and "total_time" [s] keys). Node parameters
come from config/<node>.yaml, then, for the controller, the gains shipped for the vehicle
(config/controller_<vehicle>.yaml, when there is one; with --odom-noise mocap,
config/controller_odom_noise_mocap.yaml), then the user's --params file, then the
mission's own overrides (world file, vehicle, start position, mode), which the orchestrator writes
to DIR/params.yaml so that a run can be repeated node by node. The world and the vehicle are set
once here for every node that needs them.

A world with `vehicles` is a swarm: each vehicle flies its own start and goals (the file's, no
--start or --goal), its events' goals go to it, and the graph is one planner, one trajectory
server and either one simulator running every vehicle's controller on board (`control`
'onboard', the swarm's default) or one simulator and one controller node for all ('offboard',
the one-vehicle graph's only mode).
"""
from __future__ import annotations

import dataclasses
import math
import pathlib
import typing

import numpy as np
import yaml

from quad_bringup.mission.monitor_criteria import SettleCriteria
from quad_bringup.mission.supervision import DEFAULT_HANG_TIMEOUT_S, DEFAULT_RESTART_LIMIT
from quad_common import names
from quad_config.fields import ConfigError
from quad_config.files import read_json, read_yaml
from quad_config.paths import config_file
from quad_model.vehicle import DEFAULT_VEHICLE, VehicleParams, load_vehicle
from quad_world.updates import Scene, WorldEvent, load_scene
from quad_world.vehicles import VehicleSpec
from quad_world.world import World, WorldFileError

DEFAULT_WORLD = 'default'
NODE_NAMES = (names.PLANNER_NODE, names.TRAJECTORY_NODE, names.CONTROLLER_NODE, names.SIM_NODE)
# A swarm's graph: offboard, the simulator of every vehicle and one controller node for all;
# onboard, no controller node: the simulator node (quad_sim, run by quad_onboard's script) runs
# each vehicle's controller in its step, with the controller's gains.
SWARM_OFFBOARD_NODES = NODE_NAMES
SWARM_ONBOARD_NODES = (names.PLANNER_NODE, names.TRAJECTORY_NODE, names.SIM_NODE)
CONFIG_FILES = {names.PLANNER_NODE: 'planner.yaml', names.TRAJECTORY_NODE: 'trajectory.yaml',
                names.CONTROLLER_NODE: 'controller.yaml', names.SIM_NODE: 'sim.yaml'}
GENERATED_PARAMS = 'params.yaml'
BAG_DIR = 'bag'


# [s] sim time the graph runs after every connection is seen and before the goal is sent: the
# graph view says a subscription exists, not that its first message arrived (the recorder's).
# Here, without rclpy, for what replays a mission's timeline without the graph (quad_batch's
# core engine).
SETTLE_BEFORE_GOAL_S = 0.1


OFFBOARD, ONBOARD = 'offboard', 'onboard'
CONTROL_MODES = (OFFBOARD, ONBOARD)


class MissionError(ValueError):
    """The mission cannot be flown as asked (bad world, start, goal, output directory...)."""


@dataclasses.dataclass(frozen=True)
class Timeouts:
    """[s] how long each phase may take before the run is ended as failed."""

    startup_wall_s: float = 90.0
    """wall time for every node to come up and match its topics (a cold numba cache compiles
    the planner's kernels for up to ~10 s)"""
    planning_wall_s: float = 30.0
    """wall time from the goal to a trajectory"""
    flight_wall_s: float = 600.0
    """wall time of the whole flight"""


@dataclasses.dataclass(frozen=True)
class Mission:
    world: World
    world_file: pathlib.Path
    vehicle: VehicleParams
    vehicle_spec: str
    """the preset name or file the vehicle came from, as given"""
    start: np.ndarray
    goals: typing.Tuple[np.ndarray, ...]
    """[m] flown in order; with wait_for_goal also the goals other nodes publish"""
    total_time_s: typing.Optional[float]
    out_dir: pathlib.Path
    record: bool = False
    in_process: bool = False
    real_time_factor: typing.Optional[float] = None
    """None: lock-step; else sim seconds per wall second"""
    params_file: typing.Optional[pathlib.Path] = None
    wait_for_goal: bool = False
    """keep flying the goals other nodes publish (RViz, quad-topic pub) until Ctrl-C"""
    events: typing.Tuple[WorldEvent, ...] = ()
    """the world file's scripted events, timed from the first goal (from the start of the
    flight when the mission has no goal of its own)"""
    foxglove_port: typing.Optional[int] = None
    """None: no live view; else the port of the Foxglove bridge (view.foxglove_bridge)"""
    criteria: SettleCriteria = SettleCriteria()
    timeouts: Timeouts = Timeouts()
    environment: dict = dataclasses.field(default_factory=dict)
    """the sim's wind and odometry-noise parameters set by the options (quad_sim.wind.WindConfig
    and quad_sim.sensors.OdometryNoiseConfig fields); empty: the config files' (calm, exact)"""
    restart_limit: int = DEFAULT_RESTART_LIMIT
    """restarts of each of the planner, trajectory server and controller (separate processes;
    quad_bringup.mission.supervision)"""
    hang_timeout_s: float = DEFAULT_HANG_TIMEOUT_S
    """[s] wall time without a node's heartbeat after which it is killed as hung"""
    vehicles: typing.Tuple[VehicleSpec, ...] = ()
    """a swarm's vehicles (the world's, each with its start and goals); () for one vehicle,
    whose start and goals are `start` and `goals`"""
    control: str = OFFBOARD
    """'offboard' (a controller node commands the rotor speeds over the graph) or 'onboard'
    (each vehicle's controller runs inside the simulator's step; a swarm only)"""
    deconfliction: bool = True
    """a swarm's trajectories are deconflicted by the trajectory server (quad_deconfliction);
    False: each vehicle is planned on its own, blind to the others (a swarm only)"""

    @property
    def bag_path(self) -> pathlib.Path:
        return self.out_dir / BAG_DIR

    @property
    def swarm(self) -> bool:
        return bool(self.vehicles)

    @property
    def vehicle_names(self) -> tuple:
        """The vehicles' namespaces; (None,) for one vehicle (the global topics)."""
        return tuple(spec.name for spec in self.vehicles) or (None,)

    def events_of(self, vehicle) -> tuple:
        """The scripted events that the monitor of `vehicle` sends: the goals named for it, and
        (for the first vehicle, which publishes them for the whole graph) the world updates."""
        if not self.swarm:
            return self.events
        first = vehicle == self.vehicles[0].name
        return tuple(event for event in self.events
                     if event.vehicle == vehicle or (first and event.vehicle is None))

    @property
    def node_names(self) -> tuple:
        """The graph's nodes: the one-vehicle graph's, a swarm's offboard (the swarm simulator
        and one controller node for all) or onboard (the simulator with the controllers)."""
        if not self.swarm:
            return NODE_NAMES
        if self.control == ONBOARD:
            return SWARM_ONBOARD_NODES
        return SWARM_OFFBOARD_NODES

    @property
    def mode(self) -> str:
        layout = 'in-process' if self.in_process else 'separate processes'
        timing = ('lock-step' if self.real_time_factor is None
                  else f'real-time x{self.real_time_factor:g}')
        view = '' if self.foxglove_port is None else f', Foxglove on port {self.foxglove_port}'
        swarm = (f', {len(self.vehicles)} vehicles, control {self.control}' if self.swarm
                 else '')
        return f'{layout}, {timing}{swarm}{view}'


def _point(name: str, value, world: World, source: str, from_file: bool = False) -> np.ndarray:
    """The point `value` [m] named `name`, checked; `from_file`: it is the world file's (the
    message then names the file and the field)."""
    if value is None:
        raise MissionError(f'no {name}: give --{name} X Y Z or a "{name}" in {source}')
    what = f'{source}: "{name}"' if from_file else name
    point = np.asarray(value, dtype=np.float64)
    if point.shape != (3,) or not np.all(np.isfinite(point)):
        raise MissionError(f'{what} must be three finite numbers, got {list(value)}')
    if not world.in_bounds(point)[0]:
        raise MissionError(f'{what} {point.tolist()} is outside the world bounds '
                           f'{world.bounds.tolist()}')
    return point


def _world_total_time(path: pathlib.Path):
    """The optional "total_time" [s] of a world file (a mission default, not part of World)."""
    value = read_json(path, MissionError, 'world file').get('total_time')
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
        raise MissionError(f'{path}: total_time must be a number > 0, got {value!r}')
    return float(value)


def _out_dir(path: pathlib.Path, record: bool) -> pathlib.Path:
    """The output directory, refusing one that holds an earlier run: nothing recorded is lost."""
    for existing in ('report.json', BAG_DIR):
        if (path / existing).exists():
            raise MissionError(f'{path} already holds a run ({existing}); choose another --out')
    if path.exists() and not path.is_dir():
        raise MissionError(f'--out {path} exists and is not a directory')
    return path


# Parameters that several nodes share: quad-fly sets each once, for every node, from its option.
SHARED_PARAMETERS = {'world_file': '--world', 'vehicle': '--vehicle', 'use_sim_time': None}


def _check_params_file(path: pathlib.Path) -> None:
    """MissionError for a --params file quad-fly cannot apply as written: unreadable, naming no
    node of the graph, or setting what quad-fly sets once for the whole graph."""
    try:
        data = read_yaml(path)
    except ConfigError as error:
        raise MissionError(str(error)) from None
    unknown = sorted(set(data) - set(NODE_NAMES) - {'/**'})
    if unknown:
        raise MissionError(f'{path}: no node named {", ".join(unknown)}; the nodes are '
                           f'{", ".join(NODE_NAMES)}')
    for node, section in data.items():
        parameters = section.get('ros__parameters', {}) if isinstance(section, dict) else {}
        for name in sorted(set(parameters) & set(SHARED_PARAMETERS)):
            option = SHARED_PARAMETERS[name]
            how = f'set it with {option}' if option else 'quad-fly sets it'
            raise MissionError(f'{path}: {node}: {name} is shared by the whole graph and set '
                               f'once for every node: {how}, not in --params')


def _goals(goals, wait_for_goal: bool, scene: Scene, source: str) -> tuple:
    """The goals to fly in order: the given ones, else the world file's (none with
    --wait-for-goal, or when the world has none and its events give the goals)."""
    world = scene.world
    if goals:
        return tuple(_point(f'goal {i + 1}' if len(goals) > 1 else 'goal', goal, world, source)
                     for i, goal in enumerate(goals))
    if wait_for_goal or (world.goal is None
                         and any(event.goal is not None for event in scene.events)):
        return ()
    return (_point('goal', world.goal, world, source, from_file=True),)


def build_mission(world_file=None, start=None, goals=None, total_time_s=None, out_dir=None,
                  record=False, in_process=False, real_time_factor=None,
                  params_file=None, wait_for_goal=False, vehicle=None, wind_speed=None,
                  turbulence=None, seed=None, odom_noise=None, odom_latency=None,
                  foxglove_port=None, lock_step=False, restart_limit=DEFAULT_RESTART_LIMIT,
                  hang_timeout_s=DEFAULT_HANG_TIMEOUT_S, control=None,
                  deconfliction=True) -> Mission:
    """A checked Mission, or MissionError saying what is wrong. `goals`: [m] a list of goals
    (None: the world file's).

    A person watches a live view (foxglove_port) or picks the goals (wait_for_goal): then the
    sim runs in real time unless `lock_step` or a real_time_factor says otherwise.
    """
    if lock_step and real_time_factor is not None:
        raise MissionError('give either --lock-step or --realtime, not both')
    if not restart_limit >= 0:
        raise MissionError(f'--restarts must be >= 0, got {restart_limit}')
    if not (math.isfinite(hang_timeout_s) and hang_timeout_s > 0):
        raise MissionError(f'--hang-timeout must be > 0 s, got {hang_timeout_s}')
    if foxglove_port is not None and not 0 <= foxglove_port <= 65535:
        raise MissionError(f'--foxglove port must be 0..65535, got {foxglove_port}')
    if real_time_factor is None and not lock_step and (
            wait_for_goal or foxglove_port is not None):
        real_time_factor = 1.0
    try:
        scene = load_scene(world_file or DEFAULT_WORLD)
        vehicle_params = load_vehicle(vehicle or DEFAULT_VEHICLE)
    except (WorldFileError, ConfigError) as error:
        raise MissionError(str(error)) from None
    world = scene.world
    world_path = pathlib.Path(world.source)
    own_goal = not goals and not wait_for_goal and world.goal is not None
    if total_time_s is None:
        # The world file's time is for its own start and goal.
        total_time_s = _world_total_time(world_path) if own_goal else None
    elif not (math.isfinite(total_time_s) and total_time_s > 0):
        raise MissionError(f'--total-time must be > 0, got {total_time_s}')
    if real_time_factor is not None and not (math.isfinite(real_time_factor)
                                             and real_time_factor > 0):
        raise MissionError(f'--realtime factor must be > 0, got {real_time_factor}')
    if params_file is not None:
        params_file = pathlib.Path(params_file)
        _check_params_file(params_file)
    source = str(world_path)
    if world.vehicles:
        return _swarm_mission(scene, world_path, vehicle_params, vehicle, start, goals,
                              wait_for_goal, control, total_time_s, deconfliction, dict(
                                  out_dir=_out_dir(pathlib.Path(out_dir), record), record=record,
                                  in_process=in_process, real_time_factor=real_time_factor,
                                  params_file=params_file, foxglove_port=foxglove_port,
                                  environment=_environment(wind_speed, turbulence, seed,
                                                           odom_noise, odom_latency),
                                  restart_limit=int(restart_limit),
                                  hang_timeout_s=float(hang_timeout_s)))
    if control not in (None, OFFBOARD):
        raise MissionError(f'--control {control}: {source} has one vehicle, flown offboard (its '
                           'controller node); onboard control is for a world with "vehicles"')
    return Mission(
        world=world, world_file=world_path.resolve(), vehicle=vehicle_params,
        vehicle_spec=_vehicle_spec(vehicle or DEFAULT_VEHICLE),
        start=_point('start', start if start is not None else world.start, world, source,
                     from_file=start is None),
        goals=_goals(goals, wait_for_goal, scene, source), total_time_s=total_time_s,
        out_dir=_out_dir(pathlib.Path(out_dir), record), record=record, in_process=in_process,
        real_time_factor=real_time_factor, params_file=params_file,
        wait_for_goal=wait_for_goal, events=scene.events, foxglove_port=foxglove_port,
        environment=_environment(wind_speed, turbulence, seed, odom_noise, odom_latency),
        restart_limit=int(restart_limit), hang_timeout_s=float(hang_timeout_s))


def _swarm_mission(scene: Scene, world_path: pathlib.Path, vehicle_params, vehicle, start,
                   goals, wait_for_goal, control, total_time_s, deconfliction: bool,
                   options: dict) -> Mission:
    """The Mission of a world with `vehicles`: each flies the file's start and goals."""
    source = str(world_path)
    given = [option for option, value in (('--start', start), ('--goal', goals),
                                          ('--wait-for-goal', wait_for_goal)) if value]
    if given:
        raise MissionError(f'{source} has "vehicles", each with its own start and goals: '
                           f'{", ".join(given)} do not apply (edit the vehicles of the file)')
    if control not in (None,) + CONTROL_MODES:
        raise MissionError(f'--control must be one of {", ".join(CONTROL_MODES)}, got '
                           f'{control!r}')
    specs = scene.world.vehicles
    for index, spec in enumerate(specs):
        if not spec.goals and not any(event.vehicle == spec.name for event in scene.events):
            raise MissionError(f'{source}: vehicles[{index}] ({spec.name}) has no goal: give it '
                               'a "goal" or "goals", or an event naming it with a goal')
        if deconfliction and not spec.goals:
            # The deconfliction plans every vehicle's first goal together, from rest.
            raise MissionError(f'{source}: vehicles[{index}] ({spec.name}) has no goal of its '
                               'own: a deconflicted swarm plans every first goal together '
                               '(give it a "goal", or fly with --no-deconfliction)')
    vehicle, vehicle_params = _swarm_vehicle(source, specs, vehicle, vehicle_params)
    world = scene.world
    return Mission(
        world=world, world_file=world_path.resolve(), vehicle=vehicle_params,
        vehicle_spec=_vehicle_spec(vehicle or DEFAULT_VEHICLE), start=specs[0].start,
        goals=(), total_time_s=total_time_s, events=scene.events, vehicles=specs,
        control=control or ONBOARD, deconfliction=bool(deconfliction),
        **dict(options, restart_limit=0))


def _swarm_vehicle(source: str, specs, vehicle, vehicle_params) -> tuple:
    """(spec, VehicleParams) of a swarm's one vehicle: --vehicle, else the one every vehicle of
    the world names, else the default. Vehicles of different kinds in one swarm are refused:
    the trajectory server and the controller's gains are one for the graph."""
    named = sorted({spec.vehicle for spec in specs if spec.vehicle is not None})
    if vehicle is None and len(named) == 1 and all(spec.vehicle for spec in specs):
        try:
            return named[0], load_vehicle(named[0])
        except ConfigError as error:
            raise MissionError(str(error)) from None
    chosen = vehicle or DEFAULT_VEHICLE
    other = next((name for name in named if name != chosen), None)
    if other is not None:
        raise MissionError(f'{source}: a vehicle of its own kind ({other}) in a swarm of '
                           f'{chosen}: every vehicle of a swarm flies the graph\'s vehicle '
                           '(--vehicle, or the same "vehicle" for all)')
    return vehicle, vehicle_params


ODOM_NOISE_PRESETS = ('mocap',)
ODOM_NOISE_GAINS = 'controller_odom_noise_mocap.yaml'  # the controller's, for that noise


def _environment(wind_speed, turbulence, seed, odom_noise, odom_latency) -> dict:
    """The sim parameters of the wind and noise options, checked by the sim's own dataclasses."""
    from quad_sim.sensors import MOCAP_DENSITIES, OdometryNoiseConfig
    from quad_sim.wind import WindConfig
    wind = {k: v for k, v in (('wind_speed', wind_speed), ('turbulence', turbulence),
                              ('seed', seed)) if v is not None}
    if 'wind_speed' in wind:
        wind['wind_speed'] = [float(v) for v in wind['wind_speed']]
    noise = {}
    if odom_noise is not None:
        if odom_noise not in ODOM_NOISE_PRESETS:
            raise MissionError(f'--odom-noise must be one of {", ".join(ODOM_NOISE_PRESETS)}, '
                               f'got {odom_noise!r}')
        noise.update(MOCAP_DENSITIES)
    if odom_latency is not None:
        noise['latency_periods'] = odom_latency
    try:
        WindConfig(**{k: tuple(v) if k == 'wind_speed' else v for k, v in wind.items()})
        OdometryNoiseConfig(**noise)
    except (ConfigError, TypeError) as error:
        raise MissionError(str(error)) from None
    return {**wind, **noise}


def _vehicle_spec(spec: str) -> str:
    """A vehicle file as an absolute path (the nodes may run elsewhere); a preset name as is."""
    path = pathlib.Path(spec)
    return str(path.resolve()) if path.exists() else spec


def mission_parameters(mission: Mission) -> dict:
    """The orchestrator's parameter overrides per node, in --params-file layout."""
    world = str(mission.world_file)
    vehicle = mission.vehicle_spec
    sim = {'world_file': world, 'vehicle': vehicle}
    if not mission.swarm:  # a swarm's starts are its world's
        sim['initial_position'] = [float(v) for v in mission.start]
    if mission.real_time_factor is not None:
        sim.update(mode='real_time', real_time_factor=float(mission.real_time_factor))
    sim.update(mission.environment)
    trajectory = {'vehicle': vehicle}
    if mission.total_time_s is not None:
        trajectory['total_time_s'] = float(mission.total_time_s)
    controller = {'vehicle': vehicle}
    if mission.swarm:
        # The nodes without a world serve the world's vehicles, named here.
        trajectory['vehicles'] = [spec.name for spec in mission.vehicles]
        controller['vehicles'] = list(trajectory['vehicles'])  # no YAML alias: rcl refuses one
        separation = mission.world.separation
        trajectory.update(deconfliction=mission.deconfliction,
                          separation_radius_xy=float(separation.radius_xy),
                          separation_radius_z=float(separation.radius_z))
    overrides = {
        names.PLANNER_NODE: {'world_file': world},
        names.TRAJECTORY_NODE: trajectory,
        names.CONTROLLER_NODE: controller,
        names.SIM_NODE: sim,
    }
    if mission.control == ONBOARD:
        sim.update(onboard_gains(mission))
    overrides = {node: values for node, values in overrides.items()
                 if node in mission.node_names}
    return {node: {'ros__parameters': {'use_sim_time': True, **values}}
            for node, values in overrides.items()}


def write_parameters(mission: Mission) -> pathlib.Path:
    mission.out_dir.mkdir(parents=True, exist_ok=True)
    path = mission.out_dir / GENERATED_PARAMS
    path.write_text('# Written by quad-fly: the mission\'s overrides, applied after '
                    'config/<node>.yaml and --params.\n'
                    + yaml.safe_dump(mission_parameters(mission), sort_keys=False))
    return path


def onboard_gains(mission: Mission) -> dict:
    """The controller gains of an onboard swarm, for the simulator node that runs the laws: the
    controller's own parameter files' (config/controller.yaml, the preset's gains, the --params
    file's quad_control section), in their precedence."""
    import dataclasses as _dataclasses

    from quad_config.files import read_ros_parameters
    from quad_control.config import ControllerGains
    fields = {field.name for field in _dataclasses.fields(ControllerGains)}
    files = [config_file(CONFIG_FILES[names.CONTROLLER_NODE])]
    gains_file = vehicle_gains_file(mission.vehicle_spec)
    if gains_file is not None:
        files.append(gains_file)
    if mission.params_file is not None:
        files.append(mission.params_file)
    gains = {}
    for path in files:
        gains.update({key: value for key, value in read_ros_parameters(
            path, names.CONTROLLER_NODE).items() if key in fields})
    return gains


def vehicle_gains_file(vehicle_spec: str):
    """config/controller_<preset>.yaml, the gains shipped for a vehicle preset, or None."""
    if pathlib.Path(vehicle_spec).exists():
        return None
    path = config_file(f'controller_{vehicle_spec}.yaml')
    return path if path.exists() else None


def parameter_files(mission: Mission, node_name: str, generated: pathlib.Path) -> list:
    """The --params-file list of one node, lowest precedence first."""
    files = [config_file(CONFIG_FILES[node_name])]
    gains = vehicle_gains_file(mission.vehicle_spec)
    if node_name == names.CONTROLLER_NODE and gains is not None:
        files.append(gains)
    if node_name == names.CONTROLLER_NODE and 'velocity_noise_density' in mission.environment:
        # --odom-noise mocap: the disturbance observer slowed to the noise it differentiates.
        files.append(config_file(ODOM_NOISE_GAINS))
    if mission.params_file is not None:
        files.append(mission.params_file)
    return files + [generated]
