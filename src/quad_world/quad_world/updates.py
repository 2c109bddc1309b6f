"""World updates: obstacles that appear and vanish during a flight (pure: no ROS).

An update adds blocks and removes named ones; it carries the sim time it takes effect at, and
every node that holds the world applies the updates in stamp order: `LiveWorld` keeps the ones
applied, so one that arrives late is put in its place and the world recomputed. A bad update
(an unknown name to remove, a name that is taken, a malformed block) is refused with a
WorldUpdateError naming what is wrong, and the world stays as it was.
"""
from __future__ import annotations

import bisect
import dataclasses
import typing

import numpy as np

from quad_config.files import read_json
from quad_world.world import (Block, World, WorldFileError, _fail, _number, _parse_block,
                              _vector, load_world)


class WorldUpdateError(ValueError):
    """An update that cannot be applied to the world; the world is unchanged."""


def checked_block(extents, color=None, name: str = '', where: str = 'block') -> Block:
    """A Block from received values, or WorldUpdateError naming `where` and the field."""
    values = np.asarray(extents, dtype=np.float64).reshape(-1)
    if values.size != 6 or not np.all(np.isfinite(values)):
        raise WorldUpdateError(f'{where}.extents must be 6 finite numbers xmin, xmax, ymin, ymax, '
                               f'zmin, zmax, got {np.asarray(extents).tolist()}')
    for axis, (low, high) in zip('xyz', zip(values[0::2], values[1::2])):
        if low > high:
            raise WorldUpdateError(f'{where}.extents: {axis}min {low:g} > {axis}max {high:g}')
    if color is None:
        return Block(extents=values, name=name)
    rgb = np.asarray(color, dtype=np.float64).reshape(-1)
    if rgb.size != 3 or not np.all((rgb >= 0) & (rgb <= 1)):
        raise WorldUpdateError(f'{where}.color must be 3 numbers in [0, 1], got {rgb.tolist()}')
    return Block(extents=values, color=rgb, name=name)


@dataclasses.dataclass(frozen=True)
class WorldUpdate:
    """Blocks to add and names of blocks to remove, in effect from `stamp_ns`."""

    stamp_ns: int
    """[ns] sim time the update takes effect at (updates are applied in this order)"""
    add_blocks: typing.Tuple[Block, ...] = ()
    remove_blocks: typing.Tuple[str, ...] = ()

    def __post_init__(self):
        object.__setattr__(self, 'add_blocks', tuple(self.add_blocks))
        object.__setattr__(self, 'remove_blocks', tuple(self.remove_blocks))

    def describe(self) -> str:
        parts = [f'add {_names(self.add_blocks)}'] if self.add_blocks else []
        if self.remove_blocks:
            parts.append(f'remove {", ".join(self.remove_blocks)}')
        return '; '.join(parts) or 'nothing'

    def applied_to(self, world: World) -> World:
        """The world after this update: removals first, then additions."""
        if not self.add_blocks and not self.remove_blocks:
            raise WorldUpdateError('a world update must add or remove at least one block')
        names = [block.name for block in world.blocks if block.name]
        for name in self.remove_blocks:
            if not name:
                raise WorldUpdateError('remove_blocks: an empty name names no block')
            if name not in names:
                known = ', '.join(sorted(names)) or 'none'
                raise WorldUpdateError(f'remove_blocks: no block named {name!r} (named blocks: '
                                       f'{known})')
        kept = [block for block in world.blocks if block.name not in self.remove_blocks]
        taken = {block.name for block in kept if block.name}
        for index, block in enumerate(self.add_blocks):
            if block.name and block.name in taken:
                raise WorldUpdateError(f'add_blocks[{index}]: the name {block.name!r} is taken')
            taken.add(block.name)
        return dataclasses.replace(world, blocks=tuple(kept) + self.add_blocks)


def _names(blocks) -> str:
    return ', '.join(block.name or 'an unnamed block' for block in blocks)


class LiveWorld:
    """A world and the updates applied to it, kept in stamp order."""

    def __init__(self, base: World):
        self.base = base
        self.world = base
        self._updates: list = []  # applied, sorted by stamp (ties: arrival order)

    @property
    def version(self) -> int:
        """How many updates the current world has applied."""
        return len(self._updates)

    @property
    def latest_stamp_ns(self) -> int:
        """[ns] the stamp of the newest applied update (-1 before any)."""
        return self._updates[-1].stamp_ns if self._updates else -1

    def apply(self, update: WorldUpdate) -> tuple:
        """(the world after `update`, the blocks it added or removed); WorldUpdateError leaves
        everything as it was. An update older than the newest applied is put in stamp order and
        the later ones applied again after it."""
        stamps = [u.stamp_ns for u in self._updates]
        position = bisect.bisect_right(stamps, update.stamp_ns)
        updates = self._updates[:position] + [update] + self._updates[position:]
        world = self.base if position < len(self._updates) else self.world
        for later in (updates if position < len(self._updates) else [update]):
            world = later.applied_to(world)
        before = {id(block) for block in self.world.blocks}
        after = {id(block) for block in world.blocks}
        changed = tuple(b for b in self.world.blocks if id(b) not in after) + tuple(
            b for b in world.blocks if id(b) not in before)
        self._updates, self.world = updates, world
        return world, changed


@dataclasses.dataclass(frozen=True, eq=False)
class WorldEvent:
    """What a world file scripts at `time_s` of sim time after the first goal is sent."""

    time_s: float
    """[s] after the first goal"""
    index: int
    """its position in the file's "events", for messages"""
    add_blocks: typing.Tuple[Block, ...] = ()
    remove_blocks: typing.Tuple[str, ...] = ()
    goal: typing.Optional[tuple] = None
    """[m] (3,) a goal, sent on /goal_pose like any other (the vehicle's, in a swarm)"""
    vehicle: typing.Optional[str] = None
    """the vehicle whose goal it is (a swarm's world); None in a one-vehicle world"""

    def update(self, stamp_ns: int) -> typing.Optional[WorldUpdate]:
        """The world update this event publishes at `stamp_ns`, or None (a goal only)."""
        if not self.add_blocks and not self.remove_blocks:
            return None
        return WorldUpdate(stamp_ns, self.add_blocks, self.remove_blocks)

    def describe(self) -> str:
        update = self.update(0)
        parts = [update.describe()] if update else []
        if self.goal is not None:
            owner = f'{self.vehicle} ' if self.vehicle is not None else ''
            parts.append(owner + 'goal (' + ', '.join(f'{v:g}' for v in self.goal) + ')')
        return '; '.join(parts)


def in_time_order(events) -> list:
    """The events by time, file order among equal times."""
    return sorted(events, key=lambda event: (event.time_s, event.index))


@dataclasses.dataclass(frozen=True, eq=False)
class Scene:
    """A world file's world and its scripted events (quad-fly publishes them)."""

    world: World
    events: typing.Tuple[WorldEvent, ...] = ()


EVENT_KEYS = ('time', 'add_blocks', 'remove_blocks', 'goal', 'vehicle')


def load_scene(spec) -> Scene:
    """The world of a world file (or a shipped world's name) and its "events":

        "events": [{"time": 1.5, "add_blocks": [{"name": "door", "extents": [...]}]},
                   {"time": 6.0, "remove_blocks": ["door"]},
                   {"time": 4.0, "goal": [5.0, 3.5, 2.0]}]

    In a world with `vehicles`, a goal names its vehicle: {"time": 2.0, "vehicle": "cf2",
    "goal": [...]}. `time` [s] of sim time after the first goal is sent. WorldFileError naming
    the file, the event index and the field for a malformed event, or for one that cannot be
    applied when the events are replayed in time order (removing a block that is not there, a
    name taken)."""
    world = load_world(spec)
    data = read_json(world.source, WorldFileError, 'world file')
    entries = data.get('events') or []
    if not isinstance(entries, list):
        _fail(world.source, 'events', f'expected a list of events, got {entries!r}')
    names = tuple(spec.name for spec in world.vehicles)
    events = tuple(_parse_event(world.source, index, entry, names)
                   for index, entry in enumerate(entries))
    _check_replay(world, events)
    return Scene(world, events)


def _parse_event(source: str, index: int, entry, vehicle_names=()) -> WorldEvent:
    field = f'events[{index}]'
    if not isinstance(entry, dict):
        _fail(source, field, f'expected an object with "time" and one of "add_blocks", '
              f'"remove_blocks", "goal", got {entry!r}')
    unknown = sorted(set(entry) - set(EVENT_KEYS))
    if unknown:
        _fail(source, f'{field}.{unknown[0]}',
              f'unknown key (an event has {", ".join(EVENT_KEYS)})')
    if 'time' not in entry:
        _fail(source, f'{field}.time', 'missing: [s] of sim time after the first goal')
    time_s = _number(source, f'{field}.time', entry['time'])
    if time_s < 0:
        _fail(source, f'{field}.time', f'expected a number >= 0, got {time_s:g}')
    additions = entry.get('add_blocks', [])
    removals = entry.get('remove_blocks', [])
    if not isinstance(additions, list):
        _fail(source, f'{field}.add_blocks', f'expected a list of blocks, got {additions!r}')
    if not isinstance(removals, list) or not all(isinstance(n, str) and n for n in removals):
        _fail(source, f'{field}.remove_blocks', f'expected a list of block names, got '
              f'{removals!r}')
    blocks = tuple(_parse_block(source, f'{field}.add_blocks[{i}]', b)
                   for i, b in enumerate(additions))
    goal = None
    if entry.get('goal') is not None:
        goal = tuple(_vector(source, f'{field}.goal', entry['goal'], 3))
    if not blocks and not removals and goal is None:
        _fail(source, field, 'does nothing: give add_blocks, remove_blocks or a goal')
    vehicle = _event_vehicle(source, field, entry, goal, vehicle_names)
    return WorldEvent(time_s, index, blocks, tuple(removals), goal, vehicle)


def _event_vehicle(source: str, field: str, entry: dict, goal, vehicle_names):
    """The vehicle an event's goal is for: named in a swarm's world, absent in a one-vehicle
    world."""
    vehicle = entry.get('vehicle')
    if vehicle is None:
        if goal is not None and vehicle_names:
            _fail(source, f'{field}.vehicle', f'missing: a goal in a world with vehicles names '
                  f'its vehicle (one of {", ".join(vehicle_names)})')
        return None
    if not vehicle_names:
        _fail(source, f'{field}.vehicle', 'this world has no "vehicles" to name')
    if vehicle not in vehicle_names:
        _fail(source, f'{field}.vehicle', f'{vehicle!r} is not a vehicle of this world (its '
              f'vehicles: {", ".join(vehicle_names)})')
    if goal is None:
        _fail(source, f'{field}.goal', 'missing: an event naming a vehicle gives its goal')
    return vehicle


def _check_replay(world: World, events) -> None:
    """The events' block changes replayed in time order on `world`: WorldFileError for the
    first that cannot be applied (a removal of an unknown name, a taken name)."""
    current = world
    for event in in_time_order(events):
        update = event.update(0)
        if update is None:
            continue
        try:
            current = update.applied_to(current)
        except WorldUpdateError as error:
            _fail(world.source, f'events[{event.index}]', f'at {event.time_s:g} s: {error}')
