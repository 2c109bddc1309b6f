"""What one `quad-fly` run is asked to do, checked before anything starts (no rclpy).

The mission's world, start, goal and total time come from the command line, else from the world
file (MEAM 620 JSON with the optional "start", "goal" and "total_time" [s] keys). Node parameters
come from config/<node>.yaml, then, for the controller, the gains shipped for the vehicle
(config/controller_<vehicle>.yaml, when there is one), then the user's --params file, then the
mission's own overrides (world file, vehicle, start position, mode), which the orchestrator writes
to DIR/params.yaml so that a run can be repeated node by node. The world and the vehicle are set
once here for every node that needs them.
"""
from __future__ import annotations

import dataclasses
import math
import pathlib
import typing

import numpy as np
import yaml

from quad_bringup.monitor_criteria import SettleCriteria
from quad_common import names
from quad_config.fields import ConfigError
from quad_config.files import read_json, read_yaml
from quad_config.paths import config_file
from quad_model.vehicle import DEFAULT_VEHICLE, VehicleParams, load_vehicle
from quad_world.world import World, WorldFileError, load_world

DEFAULT_WORLD = 'default'
NODE_NAMES = (names.PLANNER_NODE, names.TRAJECTORY_NODE, names.CONTROLLER_NODE, names.SIM_NODE)
CONFIG_FILES = {names.PLANNER_NODE: 'planner.yaml', names.TRAJECTORY_NODE: 'trajectory.yaml',
                names.CONTROLLER_NODE: 'controller.yaml', names.SIM_NODE: 'sim.yaml'}
GENERATED_PARAMS = 'params.yaml'
BAG_DIR = 'bag'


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
    goal: typing.Optional[np.ndarray]
    """None: wait for a goal on /goal_pose from another node (RViz, quad-topic pub)"""
    total_time_s: typing.Optional[float]
    out_dir: pathlib.Path
    record: bool = False
    in_process: bool = False
    real_time_factor: typing.Optional[float] = None
    """None: lock-step; else sim seconds per wall second"""
    params_file: typing.Optional[pathlib.Path] = None
    foxglove_port: typing.Optional[int] = None
    """None: no live view; else the port of the Foxglove bridge (quad_bringup.foxglove_bridge)"""
    criteria: SettleCriteria = SettleCriteria()
    timeouts: Timeouts = Timeouts()

    @property
    def bag_path(self) -> pathlib.Path:
        return self.out_dir / BAG_DIR

    @property
    def mode(self) -> str:
        layout = 'in-process' if self.in_process else 'separate processes'
        timing = ('lock-step' if self.real_time_factor is None
                  else f'real-time x{self.real_time_factor:g}')
        view = '' if self.foxglove_port is None else f', Foxglove on port {self.foxglove_port}'
        return f'{layout}, {timing}{view}'


def _point(name: str, value, world: World, source: str) -> np.ndarray:
    if value is None:
        raise MissionError(f'no {name}: give --{name} X Y Z or a "{name}" in {source}')
    point = np.asarray(value, dtype=np.float64)
    if point.shape != (3,) or not np.all(np.isfinite(point)):
        raise MissionError(f'{name} must be three finite numbers, got {list(value)}')
    if not world.in_bounds(point)[0]:
        raise MissionError(f'{name} {point.tolist()} is outside the world bounds '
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


def build_mission(world_file=None, start=None, goal=None, total_time_s=None, out_dir=None,
                  record=False, in_process=False, real_time_factor=None,
                  params_file=None, wait_for_goal=False, vehicle=None, foxglove_port=None,
                  lock_step=False) -> Mission:
    """A checked Mission, or MissionError saying what is wrong.

    A person watches a live view (foxglove_port) or picks the goal (wait_for_goal): then the sim
    runs in real time unless `lock_step` or a real_time_factor says otherwise.
    """
    if wait_for_goal and goal is not None:
        raise MissionError('give either --goal or --wait-for-goal, not both')
    if lock_step and real_time_factor is not None:
        raise MissionError('give either --lock-step or --realtime, not both')
    if foxglove_port is not None and not 0 <= foxglove_port <= 65535:
        raise MissionError(f'--foxglove port must be 0..65535, got {foxglove_port}')
    if real_time_factor is None and not lock_step and (
            wait_for_goal or foxglove_port is not None):
        real_time_factor = 1.0
    try:
        world = load_world(world_file or DEFAULT_WORLD)
        vehicle_params = load_vehicle(vehicle or DEFAULT_VEHICLE)
    except (WorldFileError, ConfigError) as error:
        raise MissionError(str(error)) from None
    world_path = pathlib.Path(world.source)
    if total_time_s is None:
        total_time_s = _world_total_time(world_path)
    elif not (math.isfinite(total_time_s) and total_time_s > 0):
        raise MissionError(f'--total-time must be > 0, got {total_time_s}')
    if real_time_factor is not None and not (math.isfinite(real_time_factor)
                                             and real_time_factor > 0):
        raise MissionError(f'--realtime factor must be > 0, got {real_time_factor}')
    if params_file is not None:
        params_file = pathlib.Path(params_file)
        try:
            data = read_yaml(params_file)
        except ConfigError as error:
            raise MissionError(str(error)) from None
        unknown = sorted(set(data) - set(NODE_NAMES) - {'/**'})
        if unknown:
            raise MissionError(f'{params_file}: no node named {", ".join(unknown)}; the nodes '
                               f'are {", ".join(NODE_NAMES)}')
    source = str(world_path)
    return Mission(
        world=world, world_file=world_path.resolve(), vehicle=vehicle_params,
        vehicle_spec=_vehicle_spec(vehicle or DEFAULT_VEHICLE),
        start=_point('start', start if start is not None else world.start, world, source),
        goal=None if wait_for_goal else _point(
            'goal', goal if goal is not None else world.goal, world, source),
        total_time_s=total_time_s, out_dir=_out_dir(pathlib.Path(out_dir), record),
        record=record, in_process=in_process, real_time_factor=real_time_factor,
        params_file=params_file, foxglove_port=foxglove_port)


def _vehicle_spec(spec: str) -> str:
    """A vehicle file as an absolute path (the nodes may run elsewhere); a preset name as is."""
    path = pathlib.Path(spec)
    return str(path.resolve()) if path.exists() else spec


def mission_parameters(mission: Mission) -> dict:
    """The orchestrator's parameter overrides per node, in --params-file layout."""
    world = str(mission.world_file)
    vehicle = mission.vehicle_spec
    sim = {'world_file': world, 'vehicle': vehicle,
           'initial_position': [float(v) for v in mission.start]}
    if mission.real_time_factor is not None:
        sim.update(mode='real_time', real_time_factor=float(mission.real_time_factor))
    trajectory = {'vehicle': vehicle}
    if mission.total_time_s is not None:
        trajectory['total_time_s'] = float(mission.total_time_s)
    overrides = {
        names.PLANNER_NODE: {'world_file': world},
        names.TRAJECTORY_NODE: trajectory,
        names.CONTROLLER_NODE: {'vehicle': vehicle},
        names.SIM_NODE: sim,
    }
    return {node: {'ros__parameters': {'use_sim_time': True, **values}}
            for node, values in overrides.items()}


def write_parameters(mission: Mission) -> pathlib.Path:
    mission.out_dir.mkdir(parents=True, exist_ok=True)
    path = mission.out_dir / GENERATED_PARAMS
    path.write_text('# Written by quad-fly: the mission\'s overrides, applied after '
                    'config/<node>.yaml and --params.\n'
                    + yaml.safe_dump(mission_parameters(mission), sort_keys=False))
    return path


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
    if mission.params_file is not None:
        files.append(mission.params_file)
    return files + [generated]
