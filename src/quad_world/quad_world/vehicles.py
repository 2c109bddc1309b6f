"""The vehicles of a world file: a swarm's names, starts, goals and vehicles (pure: no ROS).

A world file may carry a `vehicles` list and a `separation` mapping:

    "vehicles": [{"name": "cf1", "start": [x, y, z], "goal": [x, y, z]},
                 {"name": "cf2", "start": [...], "goals": [[...], [...]], "vehicle": "crazyflie"}],
    "separation": {"radius_xy": 0.12, "radius_z": 0.3}

Each name is the vehicle's ROS namespace (`/cf1/odom`, quad_common.names.vehicle_topic); `goals`
are flown in order (`goal` is one); `vehicle` is a preset or a VehicleParams YAML file (absent:
the graph's vehicle). `separation` holds quad_model.separation.SeparationModel fields (absent: its
defaults). A world without `vehicles` is one vehicle, unnamed (None), as before: its start and
goal are the file's `start` and `goal`. Everything malformed is refused at load with a
WorldFileError naming the file, the item and the field.
"""
from __future__ import annotations

import dataclasses
import pathlib
import re
import typing

import numpy as np

from quad_config.fields import ConfigError
from quad_model.separation import SeparationModel
from quad_model.vehicle import load_vehicle

VEHICLE_KEYS = ('name', 'start', 'goal', 'goals', 'vehicle')

# A ROS 2 namespace token: letters, digits and underscores, starting with a letter (a leading
# digit is invalid, a leading underscore hides the topics from rosbag2 and `ros2 topic list`),
# no repeated underscores (reserved by the ROS 2 naming rules).
_NAME = re.compile(r'[A-Za-z][A-Za-z0-9_]*')
RESERVED_NAMES = ('all',)
"""Names no vehicle may take: Crazyswarm2's broadcast namespace (quad_common.names)."""


@dataclasses.dataclass(frozen=True, eq=False)
class VehicleSpec:
    """One vehicle of a world: its namespace, where it starts and the goals it flies in order."""

    name: typing.Optional[str]
    """ROS namespace token ('cf1': /cf1/odom, frame cf1); None for a one-vehicle world."""
    start: typing.Optional[np.ndarray]
    """(3,) [m] start position in map; None when a one-vehicle world's file gives none."""
    goals: typing.Tuple[np.ndarray, ...] = ()
    """(3,) [m] each, the goals flown in order; () when the file gives none."""
    vehicle: typing.Optional[str] = None
    """preset name or VehicleParams YAML file; None: the graph's vehicle (quad-fly --vehicle)."""

    def __post_init__(self):
        if self.start is not None:
            object.__setattr__(self, 'start', _frozen(self.start))
        object.__setattr__(self, 'goals', tuple(_frozen(goal) for goal in self.goals))

    @property
    def goal(self) -> typing.Optional[np.ndarray]:
        """(3,) [m] the first goal, None without goals."""
        return self.goals[0] if self.goals else None

    def to_dict(self) -> dict:
        """This vehicle's item of a world file's `vehicles`."""
        data = {'name': self.name, 'start': self.start.tolist(),
                'goals': [goal.tolist() for goal in self.goals]}
        if self.vehicle is not None:
            data['vehicle'] = self.vehicle
        return data


def _frozen(values) -> np.ndarray:
    vector = np.array(values, dtype=np.float64).reshape(3)
    vector.flags.writeable = False
    return vector


def is_vehicle_name(name) -> bool:
    """Whether `name` may name a vehicle: a ROS namespace token that is not reserved."""
    return (isinstance(name, str) and _NAME.fullmatch(name) is not None and '__' not in name
            and name not in RESERVED_NAMES)


# --- parsing (called by quad_world.world; `fail`, `vector` are its error helpers) ---------------

def parse_separation(source: str, data: dict, fail) -> SeparationModel:
    """The world's `separation` (SeparationModel fields), its defaults when absent."""
    if data.get('separation') is None:
        return SeparationModel()
    try:
        return SeparationModel.from_mapping(data['separation'], 'separation')
    except ConfigError as error:
        fail(source, 'separation', str(error).removeprefix('separation: '))


def parse_vehicles(source: str, data: dict, world, fail, vector) -> tuple:
    """The `vehicles` of a world file's `data`, checked against `world` (bounds, blocks,
    separation): a tuple of VehicleSpec, () when the file has none."""
    entries = data.get('vehicles')
    if entries is None:
        return ()
    if not isinstance(entries, list) or not entries:
        fail(source, 'vehicles', f'expected a non-empty list of {{"name", "start", "goal"}} '
             f'objects, got {entries!r}')
    for key in ('start', 'goal'):
        if data.get(key) is not None:
            fail(source, key, 'a world with "vehicles" gives each vehicle its own start and '
                 'goal: move it into a vehicle')
    specs = tuple(_parse_vehicle(source, f'vehicles[{i}]', entry, fail, vector)
                  for i, entry in enumerate(entries))
    _check_names(source, specs, fail)
    for index, spec in enumerate(specs):
        _check_placement(source, f'vehicles[{index}]', spec, world, fail)
    _check_start_separation(source, specs, world.separation, fail)
    return specs


def _parse_vehicle(source: str, field: str, entry, fail, vector) -> VehicleSpec:
    if not isinstance(entry, dict):
        fail(source, field, f'expected an object with "name", "start" and "goal", got {entry!r}')
    unknown = sorted(set(entry) - set(VEHICLE_KEYS))
    if unknown:
        fail(source, f'{field}.{unknown[0]}',
             f'unknown key (a vehicle has {", ".join(VEHICLE_KEYS)})')
    for key in ('name', 'start'):
        if key not in entry:
            fail(source, f'{field}.{key}', 'missing')
    name = entry['name']
    if not is_vehicle_name(name):
        fail(source, f'{field}.name', f'{name!r} is not a vehicle name: a ROS namespace token '
             f'(a letter, then letters, digits or single underscores), not '
             f'{", ".join(RESERVED_NAMES)}')
    start = vector(source, f'{field}.start', entry['start'], 3)
    goals = _parse_goals(source, field, entry, fail, vector)
    vehicle = entry.get('vehicle')
    if vehicle is not None:
        vehicle = _checked_vehicle(source, f'{field}.vehicle', vehicle, fail)
    return VehicleSpec(name=name, start=start, goals=goals, vehicle=vehicle)


def _parse_goals(source: str, field: str, entry: dict, fail, vector) -> tuple:
    if 'goal' in entry and 'goals' in entry:
        fail(source, f'{field}.goals', 'give "goal" or "goals", not both')
    if entry.get('goal') is not None:
        return (vector(source, f'{field}.goal', entry['goal'], 3),)
    goals = entry.get('goals')
    if goals is None:
        return ()
    if not isinstance(goals, list):
        fail(source, f'{field}.goals', f'expected a list of [x, y, z] points, got {goals!r}')
    return tuple(vector(source, f'{field}.goals[{i}]', goal, 3) for i, goal in enumerate(goals))


def _checked_vehicle(source: str, field: str, vehicle, fail) -> str:
    """The vehicle spec, a relative file taken from the world file's folder when it is there."""
    if not isinstance(vehicle, str) or not vehicle:
        fail(source, field, f'expected a preset name or a vehicle file, got {vehicle!r}')
    beside = pathlib.Path(source).parent / vehicle
    if not pathlib.Path(vehicle).is_absolute() and beside.is_file():
        vehicle = str(beside)
    try:
        load_vehicle(vehicle)
    except ConfigError as error:
        fail(source, field, str(error))
    return vehicle


def _check_names(source: str, specs, fail) -> None:
    seen = {}
    for index, spec in enumerate(specs):
        if spec.name in seen:
            fail(source, f'vehicles[{index}].name', f'{spec.name!r} is also the name of '
                 f'vehicles[{seen[spec.name]}]; names are namespaces and must be unique')
        seen[spec.name] = index


def _check_placement(source: str, field: str, spec: VehicleSpec, world, fail) -> None:
    points = [('start', spec.start)] + [
        ('goal' if len(spec.goals) == 1 else f'goals[{i}]', goal)
        for i, goal in enumerate(spec.goals)]
    for key, point in points:
        where = ', '.join(f'{v:g}' for v in point)
        if not world.in_bounds(point)[0]:
            fail(source, f'{field}.{key}', f'({where}) is out of the world bounds')
        block = world.block_containing(point)
        if block is not None:
            fail(source, f'{field}.{key}', f'({where}) is inside blocks[{block}]')


def _check_start_separation(source: str, specs, separation: SeparationModel, fail) -> None:
    if len(specs) < 2:
        return
    i, j, distance = separation.closest_pair([spec.start for spec in specs])
    if distance < 1.0:
        fail(source, f'vehicles[{j}].start', f'{distance:.3g} of the separation from '
             f'vehicles[{i}] ({specs[i].name}): two starts must be at least the separation '
             f'ellipsoid apart (normalised distance >= 1, radii {separation.radius_xy:g}, '
             f'{separation.radius_xy:g}, {separation.radius_z:g} m)')
