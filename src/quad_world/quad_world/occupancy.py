"""A voxel grid of a World with the blocks inflated by a safety margin (no rclpy).

Voxel (i, j, k) (index order x, y, z) spans [low + (i, j, k) * r, low + (i + 1, j + 1, k + 1) * r]
with r the resolution and `low` the lower corner of the world bounds; its centre is the metric
point the planner uses for that cell. A voxel is occupied when

- it overlaps a block (so a block thinner than a voxel is never lost), or
- its centre lies within `margin` of a block (exact Euclidean point-to-box distance, ties within
  DISTANCE_TOLERANCE_M count as within), or
- its centre lies outside the world bounds (only at the far faces, when the bounds are not a whole
  number of voxels).

Each block is inflated in its own neighbourhood (quad_world.kernels.mark_blocks): only the voxels
of the box its inflated extents cover are looked at, with the exact point-to-box distance. A map
therefore costs what its obstacles cost, not what its grid costs, and adding or removing a block
changes only that box (OccupancyMap.updated).

Storage: one byte per voxel. The grid is kept padded by one occupied voxel on every side (the
compiled search, pruning and segment tests then need no bounds checks); `occupied` is a read-only
view of its interior.
"""
import dataclasses
import functools
import itertools
import math

import numpy as np

from quad_world.world import Block, World, as_points, load_world

DEFAULT_RESOLUTION_M = 0.1
"""[m] default voxel edge (the seed paper's and the MEAM 620 worlds' value)."""
DEFAULT_MARGIN_M = 0.2
"""[m] default inflation: a Crazyflie's 0.046 m arm plus tracking error, as in the seed paper."""
DISTANCE_TOLERANCE_M = 1e-9
"""[m] centres this much beyond the margin still count as occupied, so that ties on lattice-aligned
worlds (a centre exactly `margin` from a block) do not flip with floating-point rounding."""
MAX_VOXELS = 250_000_000
"""The largest grid built: one byte per voxel in each process that holds the map (250 MB), and
about as much again while the planner publishes it or a node unpacks it. A 100 x 100 x 10 m world
at 0.1 m is 100 M voxels."""
_FACE_SNAP = 1e-9
"""[voxels] block faces this close to a voxel face count as on it (rounding of x / r)."""
_CROSSING_MERGE = 1e-9
"""Segment parameters closer than this are one crossing (a segment through a voxel edge)."""


class OccupancyMapError(ValueError):
    """Resolution or margin unusable for a world (non-positive, non-finite, too many voxels)."""


def resolve_map_settings(world: World, resolution=None, margin=None) -> tuple:
    """(resolution, margin) [m] to build `world`'s map with: each one given, else the world
    file's, else DEFAULT_RESOLUTION_M / DEFAULT_MARGIN_M. Given values are checked when the map
    is built (OccupancyMapError)."""
    if resolution is None:
        resolution = DEFAULT_RESOLUTION_M if world.resolution is None else world.resolution
    if margin is None:
        margin = DEFAULT_MARGIN_M if world.margin is None else world.margin
    return float(resolution), float(margin)


def grid_shape(bounds, resolution: float) -> tuple:
    """Voxels per axis covering `bounds` (6,) [m]; a tolerance keeps 5.0 / 0.1 at 50, not 51."""
    bounds = np.asarray(bounds, dtype=np.float64)
    extent = bounds[1::2] - bounds[0::2]
    return tuple(max(1, math.ceil(e / resolution - 1e-9)) for e in extent)


def _validate(world: World, resolution: float, margin: float) -> tuple:
    if not (math.isfinite(resolution) and resolution > 0):
        raise OccupancyMapError(f'resolution must be a finite number > 0 m, got {resolution!r}')
    if not (math.isfinite(margin) and margin >= 0):
        raise OccupancyMapError(f'margin must be a finite number >= 0 m, got {margin!r}')
    shape = grid_shape(world.bounds, resolution)
    voxels = math.prod(shape)
    if voxels > MAX_VOXELS:
        raise OccupancyMapError(
            f'{world.source}: resolution {resolution} m gives {shape[0]}x{shape[1]}x{shape[2]} = '
            f'{voxels} voxels, more than the {MAX_VOXELS} this planner builds; use a coarser '
            'resolution')
    return shape


@dataclasses.dataclass(frozen=True)
class _BlockBoxes:
    """Per block (one row each), inclusive voxel index boxes, not clipped to the grid: `touch`,
    the voxels the block overlaps; `reach`, a box holding every voxel whose centre can lie
    within the margin of it (one voxel wider on each side than needed, so that rounding never
    loses one: the exact distance decides inside it)."""

    extents: np.ndarray      # (m, 6) [m]
    touch_first: np.ndarray  # (m, 3) int64
    touch_last: np.ndarray
    reach_first: np.ndarray
    reach_last: np.ndarray

    @classmethod
    def of(cls, extents, low: np.ndarray, resolution: float, margin: float) -> '_BlockBoxes':
        extents = np.ascontiguousarray(np.asarray(extents, dtype=np.float64).reshape(-1, 6))
        block_low = (extents[:, 0::2] - low) / resolution
        block_high = (extents[:, 1::2] - low) / resolution
        # Faces within _FACE_SNAP of a voxel face are on it: 0.5 / 0.1 must not mark voxel 4;
        # a zero-thickness block still marks the voxel it lies in.
        touch_first = np.floor(block_low + _FACE_SNAP).astype(np.int64)
        touch_last = np.maximum(np.ceil(block_high - _FACE_SNAP).astype(np.int64) - 1,
                                touch_first)
        reach = (margin + DISTANCE_TOLERANCE_M) / resolution
        reach_first = np.ceil(block_low - reach - 0.5).astype(np.int64) - 1
        reach_last = np.floor(block_high + reach - 0.5).astype(np.int64) + 1
        return cls(extents, touch_first, touch_last, reach_first, reach_last)

    @property
    def first(self) -> np.ndarray:
        """(m, 3) the first voxel each block affects (touch or reach)."""
        return np.minimum(self.touch_first, self.reach_first)

    @property
    def last(self) -> np.ndarray:
        return np.maximum(self.touch_last, self.reach_last)

    def meeting(self, first: np.ndarray, last: np.ndarray) -> '_BlockBoxes':
        """The blocks whose affected box meets the index box first..last."""
        meets = np.all((self.first <= last) & (self.last >= first), axis=1)
        return _BlockBoxes(*(np.ascontiguousarray(array[meets]) for array in (
            self.extents, self.touch_first, self.touch_last, self.reach_first,
            self.reach_last)))


def _empty_padded(shape: tuple) -> np.ndarray:
    """bool (nx + 2, ny + 2, nz + 2): free inside, a border of occupied voxels around it."""
    padded = np.zeros(tuple(n + 2 for n in shape), dtype=bool)
    for axis in range(3):
        for side in (0, -1):
            index = [slice(None)] * 3
            index[axis] = side
            padded[tuple(index)] = True
    return padded


def _mark_centres_outside(low, high, resolution: float, interior: np.ndarray, first,
                          last) -> None:
    """Occupy the voxels of interior[first..last] whose centre lies beyond the upper bounds."""
    for axis, n in enumerate(interior.shape):
        centres = low[axis] + (np.arange(n) + 0.5) * resolution
        outside = np.flatnonzero(centres > high[axis])  # a tail: the centres increase
        begin = max(int(outside[0]), int(first[axis])) if outside.size else n
        if begin > last[axis]:
            continue
        index = [slice(int(f), int(t) + 1) for f, t in zip(first, last)]
        index[axis] = slice(begin, int(last[axis]) + 1)
        interior[tuple(index)] = True


def _mark(padded: np.ndarray, bounds: np.ndarray, resolution: float, margin: float,
          boxes: _BlockBoxes, first, last) -> None:
    """Occupy, in the free index box first..last of `padded`, what `boxes`' blocks and the
    bounds occupy there (see the module docstring)."""
    from quad_world import kernels  # numba loads when a map is built, not to read one
    first = np.asarray(first, dtype=np.int64)
    last = np.asarray(last, dtype=np.int64)
    low = np.ascontiguousarray(bounds[0::2])
    kernels.mark_blocks(padded, low, resolution, margin + DISTANCE_TOLERANCE_M, boxes.extents,
                        boxes.touch_first, boxes.touch_last, boxes.reach_first,
                        boxes.reach_last, first, last)
    _mark_centres_outside(low, bounds[1::2], resolution, padded[1:-1, 1:-1, 1:-1], first, last)


@dataclasses.dataclass(frozen=True, eq=False)
class OccupancyMap:
    """Inflated voxel grid of a world; build it with `OccupancyMap.from_world`, or
    `OccupancyMap.from_grid` for a grid built elsewhere."""

    resolution: float
    """[m] voxel edge length."""
    margin: float
    """[m] inflation distance of the blocks."""
    bounds: np.ndarray
    """(6,) [m] the world bounds xmin, xmax, ymin, ymax, zmin, zmax the grid covers."""
    occupied: np.ndarray
    """bool (nx, ny, nz), read-only, index order x, y, z (a view of `padded_occupied`)."""

    @classmethod
    def from_world(cls, world: World, resolution: float = DEFAULT_RESOLUTION_M,
                   margin: float = DEFAULT_MARGIN_M) -> 'OccupancyMap':
        """Voxelise and inflate `world`; OccupancyMapError for an unusable resolution/margin."""
        resolution, margin = float(resolution), float(margin)
        shape = _validate(world, resolution, margin)
        padded = _empty_padded(shape)
        boxes = _BlockBoxes.of(world.block_extents, world.low, resolution, margin)
        _mark(padded, world.bounds, resolution, margin, boxes, (0, 0, 0),
              np.array(shape) - 1)
        return cls._from_padded(padded, resolution, margin, world.bounds)

    @classmethod
    def from_grid(cls, occupied, resolution: float, margin: float, bounds) -> 'OccupancyMap':
        """A map of an occupancy grid built elsewhere (e.g. received from the planner):
        `occupied` (nx, ny, nz), nonzero where occupied, covering `bounds` (6,) [m] at
        `resolution` [m], inflated by `margin` (copied into the padded storage)."""
        occupied = np.asarray(occupied)
        if occupied.ndim != 3:
            raise OccupancyMapError(f'an occupancy grid has 3 axes, got shape {occupied.shape}')
        padded = _empty_padded(occupied.shape)
        padded[1:-1, 1:-1, 1:-1] = occupied
        return cls._from_padded(padded, resolution, margin, bounds)

    @classmethod
    def _from_padded(cls, padded: np.ndarray, resolution: float, margin: float,
                     bounds) -> 'OccupancyMap':
        padded.flags.writeable = False
        bounds = np.array(bounds, dtype=np.float64).reshape(6)
        bounds.flags.writeable = False
        grid = cls(resolution=float(resolution), margin=float(margin), bounds=bounds,
                   occupied=padded[1:-1, 1:-1, 1:-1])
        grid.__dict__['padded_occupied'] = padded  # the cached_property's value: no copy
        return grid

    def updated(self, world: World, changed_blocks) -> 'OccupancyMap':
        """The map of `world`, which is this map's world with `changed_blocks` (Blocks, or
        their (6,) extents) added or removed: only the voxels those blocks reach (their
        inflated boxes) are inflated again, from the blocks of `world` that reach them. Equal
        to OccupancyMap.from_world(world, self.resolution, self.margin); a new map (this one
        is not changed). OccupancyMapError when `world` has other bounds."""
        if not np.array_equal(world.bounds, self.bounds):
            raise OccupancyMapError(f'{world.source}: bounds {world.bounds.tolist()} differ '
                                    f'from the map\'s {self.bounds.tolist()}; build a new map')
        padded = self.padded_occupied.copy()
        interior = padded[1:-1, 1:-1, 1:-1]
        regions = self.update_regions(changed_blocks)
        everything = _BlockBoxes.of(world.block_extents, self.low, self.resolution, self.margin)
        for first, last in regions:
            interior[tuple(slice(f, t + 1) for f, t in zip(first, last))] = False
            _mark(padded, self.bounds, self.resolution, self.margin,
                  everything.meeting(first, last), first, last)
        return self._from_padded(padded, self.resolution, self.margin, self.bounds)

    def update_regions(self, changed_blocks) -> list:
        """[(first, last)]: the inclusive voxel index boxes (int64 (3,) each, inside the grid)
        that adding or removing `changed_blocks` (Blocks, or their (6,) extents) can change:
        what OccupancyMap.updated inflates again, one box per block that reaches the grid."""
        extents = [block.extents if isinstance(block, Block) else block
                   for block in changed_blocks]
        boxes = _BlockBoxes.of(np.array(extents).reshape(-1, 6), self.low, self.resolution,
                               self.margin)
        first = np.maximum(boxes.first, 0)
        last = np.minimum(boxes.last, np.array(self.shape) - 1)
        return [(f, t) for f, t in zip(first, last) if np.all(f <= t)]

    @property
    def shape(self) -> tuple:
        """Voxels per axis (nx, ny, nz)."""
        return self.occupied.shape

    @property
    def low(self) -> np.ndarray:
        """(3,) [m] the corner of voxel (0, 0, 0) (the lower corner of the bounds)."""
        return self.bounds[0::2]

    @property
    def high(self) -> np.ndarray:
        """(3,) [m] the upper corner of the bounds."""
        return self.bounds[1::2]

    @functools.cached_property
    def padded_occupied(self) -> np.ndarray:
        """bool (nx + 2, ny + 2, nz + 2), read-only: `occupied` inside a border of occupied
        voxels, the grid the compiled search, pruning and segment tests walk (every inner voxel
        has all 26 neighbours). The storage of maps from from_world/from_grid/updated; built
        (copied) on first use for a map constructed directly from an `occupied` array."""
        padded = _empty_padded(self.shape)
        padded[1:-1, 1:-1, 1:-1] = self.occupied
        padded.flags.writeable = False
        return padded

    def in_bounds(self, points) -> np.ndarray:
        """bool (n,): each of `points` (n, 3) [m] lies in the closed bounds (False for NaN)."""
        points = as_points(points)
        return np.all((points >= self.low) & (points <= self.high), axis=1)

    def grid_units(self, points) -> np.ndarray:
        """(n, 3) the points [m] in voxel units from the lower corner ((p - low) / resolution)."""
        return (as_points(points) - self.low) / self.resolution

    def index_of(self, points) -> np.ndarray:
        """(n, 3) int: the voxel containing each point [m].

        A point on an upper face of the bounds belongs to the last voxel. Points outside the
        bounds get indices outside the grid (-1 for NaN); check `in_bounds` first.
        """
        points = as_points(points)
        with np.errstate(invalid='ignore'):
            scaled = np.floor((points - self.low) / self.resolution)
        scaled[~np.isfinite(scaled)] = -1
        indices = scaled.astype(np.int64)
        inside = self.in_bounds(points)
        indices[inside] = np.minimum(indices[inside], np.array(self.shape) - 1)
        return indices

    def center_of(self, indices) -> np.ndarray:
        """(n, 3) [m] the centres of voxels `indices` (n, 3) (or one index (3,))."""
        indices = np.asarray(indices)
        if indices.ndim == 1:
            indices = indices[np.newaxis, :]
        return self.low + (indices + 0.5) * self.resolution

    def is_occupied(self, points) -> np.ndarray:
        """bool (n,): each point [m] is in an occupied voxel or outside the bounds."""
        points = as_points(points)
        result = ~self.in_bounds(points)
        inside = ~result
        if inside.any():
            result[inside] = self.occupied[tuple(self.index_of(points[inside]).T)]
        return result

    def are_points_free(self, points) -> bool:
        """Whether every one of `points` (n, 3) [m] is in a free voxel."""
        return not bool(self.is_occupied(points).any())

    def cells_on_segment(self, a, b) -> np.ndarray:
        """(k, 3) int: the voxels the segment a -> b [m] touches, in the order it reaches them.

        Exact traversal with closed voxels: the segment is cut where it crosses voxel faces;
        each piece is looked up by its midpoint, and wherever it passes exactly through a voxel
        edge or corner (crossing two or three grid planes at once) every voxel sharing that
        edge or corner is listed too (in index order), as is the voxel on each side of a face
        the segment lies in. Conservative there on purpose: a smooth curve following such a
        segment leans a fraction of a millimetre into whichever voxel its curvature points at.
        The two ends are looked up as points (index_of), so a start on a voxel face is not
        refused for the voxel behind it. Indices outside the grid (a segment lying in a face
        of the bounds) may appear; they count as occupied.
        """
        a = np.asarray(a, dtype=np.float64).reshape(3)
        b = np.asarray(b, dtype=np.float64).reshape(3)
        cells = []
        for low, high in _segment_boxes(self, a, b):
            cells.extend(itertools.product(*(range(lo, hi + 1) for lo, hi in zip(low, high))))
        # A convex segment never comes back to a voxel: repeats are neighbouring lookups.
        return np.array(list(dict.fromkeys(cells)), dtype=np.int64).reshape(-1, 3)

    def is_segment_free(self, a, b) -> bool:
        """Whether the straight segment a -> b [m] touches free voxels only (see
        cells_on_segment: passing through an occupied voxel's edge or corner is not free);
        False when an end is outside the bounds or not finite."""
        a = np.asarray(a, dtype=np.float64).reshape(3)
        b = np.asarray(b, dtype=np.float64).reshape(3)
        if not self.in_bounds(np.stack([a, b])).all():
            return False
        cells = self.cells_on_segment(a, b)
        if not np.all((cells >= 0) & (cells < np.array(self.shape))):
            return False
        return not self.occupied[tuple(cells.T)].any()

    def blocked_chords(self, points) -> np.ndarray:
        """bool (n - 1,): which straight chords between consecutive `points` (n, 3) [m] are not
        free (the test of is_segment_free, compiled: touching an occupied voxel, even at an
        edge or corner; a chord with an end outside the bounds counts as blocked). Many short
        chords at once: the trajectory's collision check walks a sampled curve with it, and
        checks a waypoint polyline in one call."""
        from quad_world import kernels  # numba loads on first use; reading a map needs none
        points = as_points(points)
        blocked = np.ones(max(points.shape[0] - 1, 0), dtype=np.bool_)
        inside = self.in_bounds(points)
        chord_inside = inside[:-1] & inside[1:]
        if chord_inside.any():
            padded = self.padded_occupied
            units = np.ascontiguousarray(self.grid_units(points))
            # The kernel reads the grid without bounds checks: points outside (or NaN) become
            # a harmless corner, and the chords they end are blocked anyway below.
            units[~inside] = 0.0
            result = np.zeros_like(blocked)
            kernels.blocked_chords(padded.ravel(), np.array(padded.shape, dtype=np.int64),
                                   np.array(self.shape, dtype=np.int64), units, result)
            blocked = np.where(chord_inside, result, True)
        return blocked

    def is_polyline_free(self, points) -> bool:
        """Whether every segment joining consecutive `points` (n, 3) [m] is free."""
        points = as_points(points)
        if points.shape[0] == 1:
            return self.are_points_free(points)
        return all(self.is_segment_free(p, q) for p, q in zip(points[:-1], points[1:]))


def _touched_range(u: float) -> tuple:
    """The voxel indices (first, last) a point at grid coordinate `u` touches on one axis:
    both neighbours when it lies on a grid plane, else the one it is in."""
    index = math.floor(u)
    return (index - 1, index) if u == index else (index, index)


def _piece_box(u_a: np.ndarray, u_b: np.ndarray, s: float, crossed: dict) -> tuple:
    """(low, high) inclusive voxel indices touched at parameter `s` of u_a -> u_b; `crossed`
    maps an axis to the grid plane it crosses there (both its neighbours are touched)."""
    point = u_a + s * (u_b - u_a)
    ranges = [(crossed[axis] - 1, crossed[axis]) if axis in crossed
              else _touched_range(point[axis]) for axis in range(3)]
    return tuple(r[0] for r in ranges), tuple(r[1] for r in ranges)


def _segment_boxes(grid: OccupancyMap, a: np.ndarray, b: np.ndarray) -> list:
    """The index boxes (low, high) the segment a -> b [m] touches (see cells_on_segment): its
    two ends as points, every piece between consecutive face crossings by its midpoint, and
    every crossing (a cluster of near-equal ones: an edge or a corner) with both sides of each
    plane crossed there. The compiled kernels.segment_is_free walks the same boxes."""
    u_a = (a - grid.low) / grid.resolution
    u_b = (b - grid.low) / grid.resolution
    first, last = (tuple(int(i) for i in grid.index_of(p)[0]) for p in (a, b))
    boxes = [(first, first)]
    if np.array_equal(u_a, u_b):
        return boxes  # a point: no interior
    crossings = []  # (t, axis, plane)
    for axis in range(3):
        lo, hi = sorted((u_a[axis], u_b[axis]))
        for plane in range(math.floor(lo) + 1, math.ceil(hi)):
            crossings.append(((plane - u_a[axis]) / (u_b[axis] - u_a[axis]), axis, plane))
    crossings.sort()
    previous, crossed = 0.0, {}
    for m, (t, axis, plane) in enumerate(crossings):
        crossed[axis] = plane
        # The last of each cluster of near-equal crossings stands for the cluster.
        if m + 1 < len(crossings) and crossings[m + 1][0] - t <= _CROSSING_MERGE:
            continue
        boxes.append(_piece_box(u_a, u_b, 0.5 * (previous + t), {}))
        boxes.append(_piece_box(u_a, u_b, t, crossed))
        previous, crossed = t, {}
    boxes.append(_piece_box(u_a, u_b, 0.5 * (previous + 1.0), {}))
    boxes.append((last, last))
    return boxes


def load_occupancy_map(world_file, resolution=None, margin=None) -> OccupancyMap:
    """The inflated map of a world file; resolution and margin as in resolve_map_settings (the
    world file's, else the defaults). WorldFileError / OccupancyMapError naming the problem."""
    world = load_world(world_file)
    resolution, margin = resolve_map_settings(world, resolution, margin)
    return OccupancyMap.from_world(world, resolution, margin)
