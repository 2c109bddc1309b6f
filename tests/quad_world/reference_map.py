"""The occupancy map as quad_world built it before issue 13: scipy's Euclidean distance transform
of the whole (padded) grid, then the exact point-to-box distance in a band around the margin.

Kept, unchanged in its semantics, as the reference the property tests compare the local exact
inflation with, and as "today's implementation" benchmarks/planner.py times. A voxel is occupied
when it overlaps a block (faces within FACE_SNAP voxels of a voxel face count as on it), when its
centre is within the margin of a block (exact distance, DISTANCE_TOLERANCE_M), or when its centre
lies outside the bounds.
"""
import math

import numpy as np
from scipy import ndimage

from quad_world.occupancy import DISTANCE_TOLERANCE_M, OccupancyMap, grid_shape
from quad_world.world import World

FACE_SNAP = 1e-9
"""[voxels] block faces this close to a voxel face count as on it (rounding of x / r)."""


def overlap_seeds(world: World, resolution: float, shape: tuple, pad: int) -> np.ndarray:
    """bool grid padded by `pad` voxels per side: True where a voxel overlaps a block."""
    padded = tuple(n + 2 * pad for n in shape)
    seeds = np.zeros(padded, dtype=bool)
    for block in world.blocks:
        first = np.floor((block.low - world.low) / resolution + FACE_SNAP).astype(int) + pad
        last = np.ceil((block.high - world.low) / resolution - FACE_SNAP).astype(int) - 1 + pad
        last = np.maximum(last, first)
        first = np.maximum(first, 0)
        last = np.minimum(last, np.array(padded) - 1)
        if np.any(last < first):
            continue
        seeds[first[0]:last[0] + 1, first[1]:last[1] + 1, first[2]:last[2] + 1] = True
    return seeds


def edt_inflate(world: World, resolution: float, margin: float, shape: tuple) -> np.ndarray:
    """The occupied grid of `world` without the outside-the-bounds rule."""
    pad = math.ceil(margin / resolution) + 2
    seeds = overlap_seeds(world, resolution, shape, pad)
    inner = tuple(slice(pad, pad + n) for n in shape)
    occupied = seeds[inner].copy()
    if not seeds.any():
        return occupied
    distance = ndimage.distance_transform_edt(~seeds, sampling=resolution)[inner]
    # |centre distance - exact distance| <= half the voxel diagonal.
    slack = 0.5 * math.sqrt(3.0) * resolution * (1.0 + 1e-6)
    occupied |= distance <= margin - slack
    band = (distance <= margin + slack) & ~occupied
    if band.any():
        indices = np.argwhere(band)
        centres = world.low + (indices + 0.5) * resolution
        exact = world.distance_to_blocks(centres) <= margin + DISTANCE_TOLERANCE_M
        occupied[tuple(indices[exact].T)] = True
    return occupied


def mark_centres_outside(world: World, resolution: float, occupied: np.ndarray) -> None:
    for axis, n in enumerate(occupied.shape):
        centres = world.low[axis] + (np.arange(n) + 0.5) * resolution
        outside = centres > world.high[axis]
        if outside.any():
            index = [slice(None)] * 3
            index[axis] = outside
            occupied[tuple(index)] = True


def reference_occupied(world: World, resolution: float, margin: float) -> np.ndarray:
    """bool (nx, ny, nz): the occupied voxels of `world` as the EDT implementation marks them."""
    shape = grid_shape(world.bounds, resolution)
    occupied = edt_inflate(world, resolution, margin, shape)
    mark_centres_outside(world, resolution, occupied)
    return occupied


def reference_map(world: World, resolution: float, margin: float) -> OccupancyMap:
    """The OccupancyMap the EDT implementation built (no voxel limit: benchmarks use it too)."""
    return OccupancyMap.from_grid(reference_occupied(world, resolution, margin), resolution,
                                  margin, world.bounds)


def edt_time_s(world: World, resolution: float, margin: float) -> float:
    """[s] scipy's Euclidean distance transform alone on the padded seed grid of `world` (the
    seeds are built before the clock starts): the baseline the issue measures the map against."""
    import time
    shape = grid_shape(world.bounds, resolution)
    seeds = overlap_seeds(world, resolution, shape, math.ceil(margin / resolution) + 2)
    began = time.perf_counter()
    ndimage.distance_transform_edt(~seeds, sampling=resolution)
    return time.perf_counter() - began
