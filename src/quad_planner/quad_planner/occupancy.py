"""A boolean voxel grid of a World with the blocks inflated by a safety margin (no rclpy).

Voxel (i, j, k) (index order x, y, z) spans [low + (i, j, k) * r, low + (i + 1, j + 1, k + 1) * r]
with r the resolution and `low` the lower corner of the world bounds; its centre is the metric
point the planner uses for that cell. A voxel is occupied when

- it overlaps a block (so a block thinner than a voxel is never lost), or
- its centre lies within `margin` of a block (exact Euclidean point-to-box distance), or
- its centre lies outside the world bounds (only at the far faces, when the bounds are not a whole
  number of voxels).

The inflation uses scipy's Euclidean distance transform for the bulk of the grid: the distance
between voxel centres differs from the exact distance to the blocks by at most half a voxel
diagonal, so only voxels within that band of the margin need the exact point-to-box distance.
"""
import dataclasses
import functools
import math

import numpy as np
from scipy import ndimage

from quad_planner.world import World, as_points

DEFAULT_RESOLUTION_M = 0.1
"""[m] default voxel edge (the seed paper's and the MEAM 620 worlds' value)."""
DEFAULT_MARGIN_M = 0.2
"""[m] default inflation: a Crazyflie's 0.046 m arm plus tracking error, as in the seed paper."""
DISTANCE_TOLERANCE_M = 1e-9
"""[m] centres this much beyond the margin still count as occupied, so that ties on lattice-aligned
worlds (a centre exactly `margin` from a block) do not flip with floating-point rounding."""
MAX_VOXELS = 50_000_000
"""The largest grid built (about 1 GB of working memory for the map and the search)."""
_FACE_SNAP = 1e-9
"""[voxels] block faces this close to a voxel face count as on it (rounding of x / r)."""
_CROSSING_MERGE = 1e-9
"""Segment parameters closer than this are one crossing (a segment through a voxel edge)."""


class OccupancyMapError(ValueError):
    """Resolution or margin unusable for a world (non-positive, non-finite, too many voxels)."""


def resolve_map_settings(world: World, resolution=None, margin=None) -> tuple:
    """(resolution, margin) [m] to build `world`'s map with: a value that is None (or, as the
    configuration files write 'unset', a resolution <= 0 or a negative margin) is taken from
    the world file, else from DEFAULT_RESOLUTION_M / DEFAULT_MARGIN_M."""
    if resolution is None or resolution <= 0:
        resolution = DEFAULT_RESOLUTION_M if world.resolution is None else world.resolution
    if margin is None or margin < 0:
        margin = DEFAULT_MARGIN_M if world.margin is None else world.margin
    return float(resolution), float(margin)


def grid_shape(world: World, resolution: float) -> tuple:
    """Voxels per axis covering the bounds; a tolerance keeps 5.0 / 0.1 at 50, not 51."""
    extent = world.high - world.low
    return tuple(max(1, math.ceil(e / resolution - 1e-9)) for e in extent)


def _validate(world: World, resolution: float, margin: float) -> tuple:
    if not (math.isfinite(resolution) and resolution > 0):
        raise OccupancyMapError(f'resolution must be a finite number > 0 m, got {resolution!r}')
    if not (math.isfinite(margin) and margin >= 0):
        raise OccupancyMapError(f'margin must be a finite number >= 0 m, got {margin!r}')
    shape = grid_shape(world, resolution)
    voxels = math.prod(shape)
    if voxels > MAX_VOXELS:
        raise OccupancyMapError(
            f'{world.source}: resolution {resolution} m gives {shape[0]}x{shape[1]}x{shape[2]} = '
            f'{voxels} voxels, more than the {MAX_VOXELS} this planner builds; use a coarser '
            'resolution')
    return shape


def _overlap_seeds(world: World, resolution: float, shape: tuple, pad: int) -> np.ndarray:
    """bool grid padded by `pad` voxels per side: True where a voxel overlaps a block."""
    padded = tuple(n + 2 * pad for n in shape)
    seeds = np.zeros(padded, dtype=bool)
    for block in world.blocks:
        # Faces within _FACE_SNAP of a voxel face are on it: 0.5 / 0.1 must not mark voxel 4.
        first = np.floor((block.low - world.low) / resolution + _FACE_SNAP).astype(int) + pad
        last = np.ceil((block.high - world.low) / resolution - _FACE_SNAP).astype(int) - 1 + pad
        # A zero-thickness block still marks the voxel it lies in.
        last = np.maximum(last, first)
        first = np.maximum(first, 0)
        last = np.minimum(last, np.array(padded) - 1)
        if np.any(last < first):
            continue
        seeds[first[0]:last[0] + 1, first[1]:last[1] + 1, first[2]:last[2] + 1] = True
    return seeds


def _inflate(world: World, resolution: float, margin: float, shape: tuple) -> np.ndarray:
    """The occupied grid of `world` (see the module docstring)."""
    # Blocks outside the bounds but within the margin of them still inflate into the grid.
    pad = math.ceil(margin / resolution) + 2
    seeds = _overlap_seeds(world, resolution, shape, pad)
    inner = tuple(slice(pad, pad + n) for n in shape)
    occupied = seeds[inner].copy()
    if not seeds.any():
        return occupied
    distance = ndimage.distance_transform_edt(~seeds, sampling=resolution)[inner]
    # |centre distance - exact distance| <= half the voxel diagonal (a seed voxel overlaps its
    # block, and a block point lies in a seed voxel); the factor covers rounding.
    slack = 0.5 * math.sqrt(3.0) * resolution * (1.0 + 1e-6)
    occupied |= distance <= margin - slack
    band = (distance <= margin + slack) & ~occupied
    if band.any():
        indices = np.argwhere(band)
        centres = world.low + (indices + 0.5) * resolution
        exact = world.distance_to_blocks(centres) <= margin + DISTANCE_TOLERANCE_M
        occupied[tuple(indices[exact].T)] = True
    return occupied


def _mark_centres_outside(world: World, resolution: float, occupied: np.ndarray) -> None:
    for axis, n in enumerate(occupied.shape):
        centres = world.low[axis] + (np.arange(n) + 0.5) * resolution
        outside = centres > world.high[axis]
        if outside.any():
            index = [slice(None)] * 3
            index[axis] = outside
            occupied[tuple(index)] = True


@dataclasses.dataclass(frozen=True, eq=False)
class OccupancyMap:
    """Inflated voxel grid of a world; build it with `OccupancyMap.from_world`."""

    resolution: float
    """[m] voxel edge length."""
    margin: float
    """[m] inflation distance of the blocks."""
    bounds: np.ndarray
    """(6,) [m] the world bounds xmin, xmax, ymin, ymax, zmin, zmax the grid covers."""
    occupied: np.ndarray
    """bool (nx, ny, nz), read-only, index order x, y, z."""

    @classmethod
    def from_world(cls, world: World, resolution: float = DEFAULT_RESOLUTION_M,
                   margin: float = DEFAULT_MARGIN_M) -> 'OccupancyMap':
        """Voxelise and inflate `world`; OccupancyMapError for an unusable resolution/margin."""
        resolution, margin = float(resolution), float(margin)
        shape = _validate(world, resolution, margin)
        occupied = _inflate(world, resolution, margin, shape)
        _mark_centres_outside(world, resolution, occupied)
        occupied.flags.writeable = False
        bounds = world.bounds.copy()
        bounds.flags.writeable = False
        return cls(resolution=resolution, margin=margin, bounds=bounds, occupied=occupied)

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
    def padded_free(self) -> np.ndarray:
        """uint8 (nx + 2, ny + 2, nz + 2): 1 where free, inside a border of occupied voxels.

        The grid the compiled search and pruning walk: every inner voxel has all 26 neighbours.
        Built on first use and kept (about one byte per voxel).
        """
        padded = np.zeros(tuple(n + 2 for n in self.shape), dtype=np.uint8)
        padded[1:-1, 1:-1, 1:-1] = ~self.occupied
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
        """(k, 3) int: the voxels the segment a -> b [m] passes through, in order.

        Exact traversal: the segment is cut where it crosses voxel faces and each piece is
        looked up by its midpoint, so no voxel it enters is skipped. Voxels it only touches
        at a point or along an edge (passing exactly through a voxel corner) are not listed.
        """
        a = np.asarray(a, dtype=np.float64).reshape(3)
        b = np.asarray(b, dtype=np.float64).reshape(3)
        cells = self.index_of(_segment_samples(self, a, b))
        repeated = np.concatenate(([False], np.all(cells[1:] == cells[:-1], axis=1)))
        return cells[~repeated]

    def is_segment_free(self, a, b) -> bool:
        """Whether the straight segment a -> b [m] lies in free voxels only (see
        cells_on_segment); False when an end is outside the bounds or not finite."""
        a = np.asarray(a, dtype=np.float64).reshape(3)
        b = np.asarray(b, dtype=np.float64).reshape(3)
        if not self.in_bounds(np.stack([a, b])).all():
            return False
        return self.are_points_free(_segment_samples(self, a, b))

    def is_polyline_free(self, points) -> bool:
        """Whether every segment joining consecutive `points` (n, 3) [m] is free."""
        points = as_points(points)
        if points.shape[0] == 1:
            return self.are_points_free(points)
        return all(self.is_segment_free(p, q) for p, q in zip(points[:-1], points[1:]))


def _segment_samples(grid: OccupancyMap, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The ends of a -> b and one point inside each piece between voxel-face crossings."""
    u_a = (a - grid.low) / grid.resolution
    u_b = (b - grid.low) / grid.resolution
    crossings = [np.zeros(1), np.ones(1)]
    for axis in range(3):
        lo, hi = sorted((u_a[axis], u_b[axis]))
        planes = np.arange(math.floor(lo) + 1, math.ceil(hi))
        if planes.size:
            crossings.append((planes - u_a[axis]) / (u_b[axis] - u_a[axis]))
    t = np.sort(np.concatenate(crossings))
    # Keep the last of each cluster of near-equal parameters, so t still ends at 1.
    t = t[np.concatenate((np.diff(t) > _CROSSING_MERGE, [True]))]
    middles = 0.5 * (t[:-1] + t[1:])
    samples = np.concatenate(([0.0], middles, [1.0]))
    return a + samples[:, np.newaxis] * (b - a)
