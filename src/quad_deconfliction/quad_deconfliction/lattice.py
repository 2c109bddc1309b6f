"""The space-time search's graph: a lattice of the inflated map's voxels, its moves, the
reservations of the other vehicles, and a found path as timed waypoints (pure: no ROS).

The lattice takes every `stride`-th voxel centre of the OccupancyMap on each axis (the map's
0.1 m voxels are finer than a swarm needs to route around its members). A node is free when its
voxel is; a move to one of the 26 neighbours is free when the straight chord between the two
centres touches free voxels only (OccupancyMap.blocked_chords, the obstacle check's exact
traversal). Every move takes one tick of `tick_s`.

The other vehicles reserve, at tick k, every node inside their envelope (the downwash ellipsoid
grown by `allowance` [m] on each axis) around any of their sampled positions in
[(k - 1/2), (k + 1/2)] ticks. The allowance covers what the plan's own smooth trajectory does
between the nodes (half a diagonal move, and the smoothing's departure from the polyline); it is a
search heuristic, not the guarantee: every smoothed trajectory is verified on the exact
polynomials (separation_check) before it is accepted.
"""
from __future__ import annotations

import dataclasses
import functools
import itertools
import math

import numpy as np

from quad_deconfliction import kernels

MOVES = np.array([m for m in itertools.product((-1, 0, 1), repeat=3) if any(m)] + [(0, 0, 0)],
                 dtype=np.int64)
"""(27, 3) the 26 neighbour steps in node units, then the wait (index kernels.WAIT)."""
ENVELOPE_SAMPLES_PER_TICK = 8
"""samples of each other vehicle's exact trajectory per tick when its envelope is reserved: at
1.5 m/s and 0.25 s ticks they are 4.7 cm apart, within the allowance's smoothing share"""


@dataclasses.dataclass(frozen=True, eq=False)
class Lattice:
    """Every `stride`-th voxel of an inflated OccupancyMap, and which moves between them are
    free."""

    occupancy_map: object
    stride: int
    low: np.ndarray
    """(3,) [m] the position of node (0, 0, 0)"""
    shape: tuple
    move_free: np.ndarray
    """bool (nodes, 27)"""

    @classmethod
    def of(cls, occupancy_map, spacing_m: float) -> 'Lattice':
        """The lattice of nodes about `spacing_m` [m] apart (a whole number of voxels, >= 1)."""
        stride = max(int(round(spacing_m / occupancy_map.resolution)), 1)
        offset = stride // 2
        shape = tuple(max((n - offset + stride - 1) // stride, 1) for n in occupancy_map.shape)
        low = occupancy_map.low + (offset + 0.5) * occupancy_map.resolution
        nodes = np.arange(math.prod(shape))
        return cls(occupancy_map, stride, low, shape,
                   _free_moves(occupancy_map, offset, stride, shape, nodes))

    def updated(self, occupancy_map) -> 'Lattice':
        """This lattice on a changed map of the same grid (a block added or removed): only the
        nodes whose moves reach a changed voxel are looked at again."""
        old = self.occupancy_map
        if (occupancy_map.shape != old.shape or occupancy_map.resolution != old.resolution
                or not np.array_equal(occupancy_map.bounds, old.bounds)):
            return Lattice.of(occupancy_map, self.pitch)
        changed = np.argwhere(occupancy_map.occupied != old.occupied)
        move_free = self.move_free.copy()
        if changed.size:
            # A node's moves span the voxels within one stride of its own.
            offset = self.stride // 2
            first = np.maximum((changed.min(axis=0) - offset) // self.stride - 1, 0)
            last = np.minimum(-((offset - changed.max(axis=0)) // self.stride) + 1,
                              np.array(self.shape) - 1)
            box = np.indices(tuple(last - first + 1)).reshape(3, -1).T + first
            nodes = np.ravel_multi_index(tuple(box.T), self.shape)
            move_free[nodes] = _free_moves(occupancy_map, offset, self.stride, self.shape, nodes)
        return Lattice(occupancy_map, self.stride, self.low, self.shape, move_free)

    @property
    def pitch(self) -> float:
        """[m] the distance between neighbouring nodes along an axis."""
        return self.stride * self.occupancy_map.resolution

    @property
    def nodes(self) -> int:
        return math.prod(self.shape)

    @functools.cached_property
    def offsets(self) -> np.ndarray:
        """(27,) int64 the flat-index offsets of the moves."""
        _, ny, nz = self.shape
        return MOVES @ np.array([ny * nz, nz, 1], dtype=np.int64)

    @functools.cached_property
    def move_lengths(self) -> np.ndarray:
        return np.linalg.norm(MOVES, axis=1).astype(np.float64)

    def moves_to(self, goal: int) -> np.ndarray:
        """int64 (nodes,) the fewest moves from each node to `goal` (-1: unreachable), kept for
        the last few goals (a swarm's replans ask for the same ones again)."""
        cache = self.__dict__.setdefault('_moves_to', {})
        if goal not in cache:
            if len(cache) >= 64:
                cache.pop(next(iter(cache)))
            cache[goal] = kernels.moves_to_goal(self.move_free, self.offsets, goal)
        return cache[goal]

    def positions(self, nodes) -> np.ndarray:
        """(k, 3) [m] the positions of flat node indices (k,)."""
        index = np.stack(np.unravel_index(np.asarray(nodes, dtype=np.int64), self.shape), -1)
        return self.low + index * self.pitch

    def nearest_free(self, point):
        """The free node nearest `point` [m] (3,) joined to it by a free chord, or None."""
        point = np.asarray(point, dtype=np.float64)
        centre = np.round((point - self.low) / self.pitch).astype(np.int64)
        around = centre + np.array(list(itertools.product((-1, 0, 1), repeat=3)))
        inside = np.all((around >= 0) & (around < np.array(self.shape)), axis=1)
        nodes = np.ravel_multi_index(tuple(around[inside].T), self.shape)
        nodes = nodes[self.move_free[nodes, kernels.WAIT]]
        if nodes.size == 0:
            return None
        positions = self.positions(nodes)
        order = np.argsort(np.linalg.norm(positions - point, axis=1), kind='stable')
        chords = np.empty((2 * order.size, 3))
        chords[0::2], chords[1::2] = point, positions[order]
        blocked = self.occupancy_map.blocked_chords(chords)[0::2]
        free = np.flatnonzero(~blocked)
        return int(nodes[order[free[0]]]) if free.size else None


def _free_moves(occupancy_map, offset, stride, shape, nodes) -> np.ndarray:
    """bool (len(nodes), 27): the move from each of `nodes` (flat indices), when free, reaches
    a free node through free voxels only. The chord between two voxel centres lies inside the
    box of voxels they span, at least half a voxel from its faces, so every voxel it touches
    (closed voxels, edges and corners included) is in that box: a box of free voxels (counted
    with a summed-volume table) frees the move; conservative by the box's other voxels."""
    index = np.stack(np.unravel_index(nodes, shape), axis=-1)
    voxel = offset + stride * index
    free = ~occupancy_map.occupied[tuple(voxel.T)]
    table = np.zeros(tuple(n + 1 for n in occupancy_map.shape), dtype=np.int64)
    table[1:, 1:, 1:] = occupancy_map.occupied.astype(np.int64).cumsum(0).cumsum(1).cumsum(2)
    result = np.zeros((len(nodes), 27), dtype=np.bool_)
    result[:, kernels.WAIT] = free
    for m, step in enumerate(MOVES[:kernels.WAIT]):
        target = index + step
        inside = np.all((target >= 0) & (target < np.array(shape)), axis=1) & free
        candidates = np.flatnonzero(inside)
        first = voxel[candidates] + np.minimum(step, 0) * stride
        last = voxel[candidates] + np.maximum(step, 0) * stride + 1
        result[candidates, m] = _box_count(table, first, last) == 0
    return result


def _box_count(table, first, last) -> np.ndarray:
    """Occupied voxels in the boxes [first, last) (n, 3) by inclusion-exclusion."""
    total = np.zeros(first.shape[0], dtype=np.int64)
    for corner in itertools.product((0, 1), repeat=3):
        pick = np.where(np.array(corner)[:, None], last.T, first.T)
        sign = (-1) ** (3 - sum(corner))
        total += sign * table[tuple(pick)]
    return total


class Reservations:
    """Which nodes the other vehicles' envelopes (ellipsoids of `radii` [m]) cover at each
    tick from `start_time` [s]; vehicles are added one by one as they are planned."""

    def __init__(self, lattice: Lattice, start_time: float, tick_s: float, radii):
        self.lattice, self.start_time, self.tick_s = lattice, float(start_time), float(tick_s)
        self.radii = np.asarray(radii, dtype=np.float64)
        self.reserved = np.zeros((2, lattice.nodes), dtype=np.bool_)
        """bool (ticks, nodes); the last row holds for every later tick (all others hover)"""
        self.last = np.full(lattice.nodes, -1, dtype=np.int64)

    @classmethod
    def of(cls, lattice: Lattice, motions, start_time: float, tick_s: float,
           radii) -> 'Reservations':
        table = cls(lattice, start_time, tick_s, radii)
        for motion in motions:
            table.add(motion)
        return table

    def add(self, motion) -> None:
        """Reserve `motion`'s envelope at every tick (it hovers at its end in the last row)."""
        ticks = max(int(math.ceil((motion.end_time - self.start_time) / self.tick_s)), 0) + 2
        if ticks > self.reserved.shape[0]:
            # The rows beyond the old last one are the others hovering: copies of it.
            old = self.reserved.shape[0]
            grown = np.empty((ticks, self.lattice.nodes), dtype=np.bool_)
            grown[:old] = self.reserved
            grown[old:] = self.reserved[-1]
            self.last[self.reserved[-1]] = ticks - 1
            self.reserved = grown
        rows = self.reserved.shape[0]
        fractions = (np.arange(ENVELOPE_SAMPLES_PER_TICK) + 0.5) / ENVELOPE_SAMPLES_PER_TICK
        tick_of = np.repeat(np.arange(rows), ENVELOPE_SAMPLES_PER_TICK)
        times = self.start_time + (tick_of + np.tile(fractions, rows) - 0.5) * self.tick_s
        kernels.mark_envelopes(self.reserved, self.last, tick_of,
                               np.ascontiguousarray(motion.positions(times)), self.lattice.low,
                               self.lattice.pitch, np.array(self.lattice.shape, dtype=np.int64),
                               self.radii)

    @property
    def hover_free_from(self) -> np.ndarray:
        """int64 (nodes,) the first tick from which a node is never reserved again (a node
        reserved in the last row: never, so no goal there)."""
        result = self.last + 1
        result[self.reserved[-1]] = np.iinfo(np.int32).max
        return result


@dataclasses.dataclass(frozen=True)
class SpaceTimePath:
    """A found plan: the node at every tick 0..arrival."""

    nodes: np.ndarray
    expansions: int


def search(lattice: Lattice, reservations: Reservations, start: int, goal: int,
           max_ticks: int, max_expansions: int, length_weight: float):
    """(SpaceTimePath or None, expansions): the earliest arrival at `goal` that is never
    disturbed afterwards, from `start` at tick 0."""
    max_ticks = max(int(max_ticks), reservations.reserved.shape[0])
    hover_free_from = reservations.hover_free_from
    moves = lattice.moves_to(goal)
    if hover_free_from[goal] >= max_ticks or moves[start] < 0:
        return None, 0
    parents = np.full(max_ticks * lattice.nodes, -1, dtype=np.int8)
    arrival, expansions = kernels.space_time_search(
        lattice.move_free, lattice.offsets, lattice.move_lengths, reservations.reserved,
        hover_free_from, moves, np.array(lattice.shape, dtype=np.int64), start, goal,
        max_ticks, max_expansions, length_weight, parents)
    if arrival < 0:
        return None, expansions
    nodes = np.empty(arrival + 1, dtype=np.int64)
    node = goal
    for tick in range(arrival, -1, -1):
        nodes[tick] = node
        node -= lattice.offsets[parents[tick * lattice.nodes + node]]
    return SpaceTimePath(nodes, expansions), expansions


def timed_waypoints(path: SpaceTimePath, lattice: Lattice, tick_s: float,
                    max_run_ticks: int, ramp_ticks: int = 0) -> tuple:
    """((w, 3) [m] waypoints, (w - 1,) [s] segment durations) through the path's nodes: one
    wherever the move changes (a turn, a wait beginning or ending) and at least every
    `max_run_ticks` ticks, each at its tick's time, so that the smooth trajectory keeps the
    schedule the search reserved; none within `ramp_ticks` of either end, where the trajectory
    speeds up from rest and slows down to it (the search's moves take full speed at once)."""
    nodes = path.nodes
    if nodes.size == 1:
        return lattice.positions(nodes[[0, 0]]), np.array([tick_s])
    steps = np.diff(nodes)
    keep = [0]
    for tick in range(1, nodes.size - 1):
        if tick < ramp_ticks or tick > nodes.size - 1 - ramp_ticks:
            continue
        if steps[tick] != steps[tick - 1] or tick - keep[-1] >= max_run_ticks:
            keep.append(tick)
    keep.append(nodes.size - 1)
    keep = np.array(keep)
    return lattice.positions(nodes[keep]), np.diff(keep) * tick_s
