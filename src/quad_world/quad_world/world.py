"""World descriptions in the MEAM 620 / rotorpy JSON format (no rclpy).

A world is an axis-aligned box of bounds and a list of axis-aligned blocks (obstacles), with an
optional start, goal, planning resolution and margin:

    {"bounds": {"extents": [xmin, xmax, ymin, ymax, zmin, zmax]},
     "blocks": [{"extents": [...], "color": [r, g, b], "name": "door"}, ...],
     "start": [x, y, z], "goal": [x, y, z], "resolution": 0.1, "margin": 0.2}

or, for a swarm, a `vehicles` list (each with its name, start and goals) and an optional
`separation` in place of `start` and `goal` (quad_world.vehicles). All lengths in metres, map
frame (ENU). Unknown keys are ignored; anything malformed raises WorldFileError naming the file
and the field.
"""
import dataclasses
import math
import typing

import numpy as np

from quad_config.fields import ConfigError
from quad_config.files import read_json
from quad_config.paths import WORLDS, resolve
from quad_model.separation import SeparationModel
from quad_world.vehicles import VehicleSpec, parse_separation, parse_vehicles

# RGB in [0, 1] of a block whose file gives no colour (the grey of the rotorpy renderer).
DEFAULT_BLOCK_COLOR = (0.5, 0.5, 0.5)


class WorldFileError(ValueError):
    """A world file (or dict) that is not a valid world; the message names the source and field."""


def _frozen_vector(values, size: int) -> np.ndarray:
    vector = np.array(values, dtype=np.float64).reshape(size)
    vector.flags.writeable = False
    return vector


def _box_distances(points: np.ndarray, extents: np.ndarray) -> np.ndarray:
    """Euclidean distance [m] of each of `points` (n, 3) to one closed box (0 inside)."""
    low, high = extents[0::2], extents[1::2]
    gap = np.maximum(np.maximum(low - points, points - high), 0.0)
    return np.sqrt(np.einsum('ij,ij->i', gap, gap))


def as_points(points) -> np.ndarray:
    """`points` as a float (n, 3) array; a single point (3,) becomes (1, 3)."""
    array = np.asarray(points, dtype=np.float64)
    if array.ndim == 1:
        array = array[np.newaxis, :]
    if array.ndim != 2 or array.shape[1] != 3:
        raise ValueError(f'expected points of shape (n, 3) or (3,), got {np.shape(points)}')
    return array


# eq=False: the fields are arrays, whose == is element-wise; compare `extents` explicitly.
@dataclasses.dataclass(frozen=True, eq=False)
class Block:
    """An axis-aligned obstacle box."""

    extents: np.ndarray
    """(6,) [m] xmin, xmax, ymin, ymax, zmin, zmax in the map frame."""
    color: np.ndarray = DEFAULT_BLOCK_COLOR
    """(3,) RGB in [0, 1], for display only."""
    name: str = ''
    """What world updates call the block to remove it; '' for a block that is never removed."""

    def __post_init__(self):
        object.__setattr__(self, 'extents', _frozen_vector(self.extents, 6))
        object.__setattr__(self, 'color', _frozen_vector(self.color, 3))

    @property
    def low(self) -> np.ndarray:
        """(3,) [m] the corner xmin, ymin, zmin."""
        return self.extents[0::2]

    @property
    def high(self) -> np.ndarray:
        """(3,) [m] the corner xmax, ymax, zmax."""
        return self.extents[1::2]

    def contains(self, point) -> bool:
        """Whether `point` (3,) [m] lies in the closed box."""
        point = np.asarray(point, dtype=np.float64)
        return bool(np.all(point >= self.low) and np.all(point <= self.high))


@dataclasses.dataclass(frozen=True, eq=False)
class World:
    """Bounds, obstacle blocks and the optional planning settings of one world file."""

    bounds: np.ndarray
    """(6,) [m] xmin, xmax, ymin, ymax, zmin, zmax of the flyable space."""
    blocks: typing.Tuple[Block, ...] = ()
    start: typing.Optional[np.ndarray] = None
    """(3,) [m] default start position, if the file gives one."""
    goal: typing.Optional[np.ndarray] = None
    """(3,) [m] default goal position, if the file gives one."""
    resolution: typing.Optional[float] = None
    """[m] voxel edge length the file suggests, if any."""
    margin: typing.Optional[float] = None
    """[m] obstacle inflation the file suggests, if any."""
    source: str = '<world>'
    """Where the world came from (file path), for error messages."""
    vehicles: typing.Tuple[VehicleSpec, ...] = ()
    """The swarm's vehicles (quad_world.vehicles); () for a one-vehicle world (start, goal)."""
    separation: SeparationModel = SeparationModel()
    """How close two vehicles may come (the downwash ellipsoid)."""

    def __post_init__(self):
        object.__setattr__(self, 'bounds', _frozen_vector(self.bounds, 6))
        object.__setattr__(self, 'blocks', tuple(self.blocks))
        object.__setattr__(self, 'vehicles', tuple(self.vehicles))
        for name in ('start', 'goal'):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, _frozen_vector(value, 3))

    @property
    def vehicle_specs(self) -> typing.Tuple[VehicleSpec, ...]:
        """Every vehicle the world flies: its `vehicles`, or the one unnamed vehicle (name None)
        of its start and goal."""
        if self.vehicles:
            return self.vehicles
        return (VehicleSpec(name=None, start=self.start,
                            goals=() if self.goal is None else (self.goal,)),)

    @property
    def vehicle_names(self) -> tuple:
        """The namespaces of the world's vehicles: (None,) for a one-vehicle world."""
        return tuple(spec.name for spec in self.vehicle_specs)

    @property
    def low(self) -> np.ndarray:
        """(3,) [m] the corner xmin, ymin, zmin of the bounds."""
        return self.bounds[0::2]

    @property
    def high(self) -> np.ndarray:
        """(3,) [m] the corner xmax, ymax, zmax of the bounds."""
        return self.bounds[1::2]

    @property
    def block_extents(self) -> np.ndarray:
        """(m, 6) [m] the extents of all blocks, one row per block."""
        return np.array([block.extents for block in self.blocks]).reshape(-1, 6)

    @classmethod
    def from_dict(cls, data, source: str = '<world>') -> 'World':
        """The world described by a parsed JSON document, or WorldFileError naming the field."""
        return _parse_world(data, str(source))

    def to_dict(self) -> dict:
        """The JSON document of this world (the inverse of from_dict)."""
        data = {'bounds': {'extents': self.bounds.tolist()},
                'blocks': [{'extents': b.extents.tolist(), 'color': b.color.tolist(),
                            **({'name': b.name} if b.name else {})} for b in self.blocks]}
        for name in ('start', 'goal'):
            if getattr(self, name) is not None:
                data[name] = getattr(self, name).tolist()
        for name in ('resolution', 'margin'):
            if getattr(self, name) is not None:
                data[name] = getattr(self, name)
        if self.vehicles:
            data['vehicles'] = [spec.to_dict() for spec in self.vehicles]
        if self.separation != SeparationModel():
            data['separation'] = dataclasses.asdict(self.separation)
        return data

    def in_bounds(self, points) -> np.ndarray:
        """bool (n,): whether each of `points` (n, 3) [m] lies in the closed bounds."""
        points = as_points(points)
        return np.all((points >= self.low) & (points <= self.high), axis=1)

    def distance_to_blocks(self, points) -> np.ndarray:
        """(n,) [m] exact Euclidean distance of each point to the nearest block.

        0 inside a block, +inf when the world has no blocks. Vectorised over points; one pass
        per block keeps memory at O(n).
        """
        points = as_points(points)
        distance = np.full(points.shape[0], np.inf)
        for block in self.blocks:
            np.minimum(distance, _box_distances(points, block.extents), out=distance)
        return distance

    def block_containing(self, point) -> typing.Optional[int]:
        """Index of a block whose closed box contains `point` (3,) [m], or None."""
        point = np.asarray(point, dtype=np.float64).reshape(3)
        extents = self.block_extents
        inside = np.all((point >= extents[:, 0::2]) & (point <= extents[:, 1::2]), axis=1)
        hits = np.flatnonzero(inside)
        return int(hits[0]) if hits.size else None


def load_world(spec) -> World:
    """The world in the JSON file `spec` (or the shipped world of that name: 'default', 'maze',
    ...), or WorldFileError naming the file and the field."""
    try:
        path = resolve(spec, WORLDS)
    except ConfigError as error:
        raise WorldFileError(f'world: {error}') from None
    data = read_json(path, WorldFileError, 'world file')
    return World.from_dict(data, str(path))


# --- parsing -------------------------------------------------------------------------------------

def _fail(source: str, field: str, problem: str) -> typing.NoReturn:
    raise WorldFileError(f'{source}: {field}: {problem}')


def _vector(source: str, field: str, value, size: int) -> typing.List[float]:
    """`value` as `size` finite floats, or WorldFileError naming the field."""
    if not isinstance(value, (list, tuple)):
        _fail(source, field, f'expected a list of {size} numbers, got {value!r}')
    if len(value) != size:
        _fail(source, field, f'expected {size} numbers, got {len(value)}')
    return [_number(source, f'{field}[{i}]', v) for i, v in enumerate(value)]


def _number(source: str, field: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        _fail(source, field, f'expected a number, got {value!r}')
    if not math.isfinite(value):
        _fail(source, field, f'expected a finite number, got {value!r}')
    return float(value)


def _extents(source: str, field: str, value, strict: bool) -> typing.List[float]:
    """Six numbers with min <= max per axis (min < max when `strict`)."""
    extents = _vector(source, field, value, 6)
    for axis, (low, high) in zip('xyz', zip(extents[0::2], extents[1::2])):
        if low > high or (strict and low == high):
            relation = '<' if strict else '<='
            _fail(source, field, f'{axis}min must be {relation} {axis}max, got {axis}min={low} '
                  f'and {axis}max={high}')
    return extents


def _extents_of(source: str, field: str, entry, strict: bool) -> typing.List[float]:
    if not isinstance(entry, dict) or 'extents' not in entry:
        _fail(source, field, 'expected an object with "extents": [xmin, xmax, ymin, ymax, '
              'zmin, zmax]')
    return _extents(source, f'{field}.extents', entry['extents'], strict)


def _parse_block(source: str, field: str, entry) -> Block:
    extents = _extents_of(source, field, entry, strict=False)
    color = DEFAULT_BLOCK_COLOR
    if entry.get('color') is not None:
        color = _vector(source, f'{field}.color', entry['color'], 3)
    name = entry.get('name', '')
    if not isinstance(name, str):
        _fail(source, f'{field}.name', f'expected a string, got {name!r}')
    return Block(extents=extents, color=color, name=name)


def _check_unique_names(source: str, blocks) -> None:
    seen = {}
    for index, block in enumerate(blocks):
        if block.name and block.name in seen:
            _fail(source, f'blocks[{index}].name', f'{block.name!r} is also the name of '
                  f'blocks[{seen[block.name]}]; names identify blocks for world updates')
        seen.setdefault(block.name, index)


def _optional_positive(source: str, data: dict, name: str, allow_zero: bool):
    if data.get(name) is None:
        return None
    value = _number(source, name, data[name])
    if value < 0 or (value == 0 and not allow_zero):
        _fail(source, name, f'expected a number {">=" if allow_zero else ">"} 0, got {value}')
    return value


def _parse_world(data, source: str) -> World:
    if not isinstance(data, dict):
        _fail(source, 'top level', 'expected a JSON object with "bounds" and "blocks"')
    if 'bounds' not in data:
        _fail(source, 'bounds', 'missing (expected {"extents": [xmin, xmax, ymin, ymax, zmin, '
              'zmax]})')
    bounds = _extents_of(source, 'bounds', data['bounds'], strict=True)
    entries = data.get('blocks')
    entries = [] if entries is None else entries
    if not isinstance(entries, list):
        _fail(source, 'blocks', f'expected a list of blocks, got {entries!r}')
    blocks = tuple(_parse_block(source, f'blocks[{i}]', e) for i, e in enumerate(entries))
    _check_unique_names(source, blocks)
    points = {name: _vector(source, name, data[name], 3)
              for name in ('start', 'goal') if data.get(name) is not None}
    world = World(bounds=bounds, blocks=blocks, start=points.get('start'),
                  goal=points.get('goal'),
                  resolution=_optional_positive(source, data, 'resolution', allow_zero=False),
                  margin=_optional_positive(source, data, 'margin', allow_zero=True),
                  source=source, separation=parse_separation(source, data, _fail))
    vehicles = parse_vehicles(source, data, world, _fail, _vector)
    return dataclasses.replace(world, vehicles=vehicles) if vehicles else world
