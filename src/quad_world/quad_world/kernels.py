"""The compiled kernels of the occupancy map (numba, cached on disk; pure: no ROS): the
inflation of blocks into the grid, and the segment tests.

They work on the occupancy grid padded by one occupied voxel on every side
(OccupancyMap.padded_occupied; the segment tests take it flattened in C order), so that no lookup
needs a bounds check. Coordinates passed in are grid units u = (p - low) / resolution of the
unpadded grid. Keep this module to plain loops over arrays: the readable definitions are the
module docstring of quad_world.occupancy and OccupancyMap.cells_on_segment, and the tests compare
against them. quad_planner's pruning and the trajectory collision check both walk segments with
these.
"""
import time

import numba
import numpy as np

_CROSSING_MERGE = 1e-9  # as occupancy._CROSSING_MERGE: near-equal face crossings are one


@numba.njit(cache=True)
def _axis_gaps_squared(low, resolution, first, last, block_low, block_high):
    """Squared distance [m^2] along one axis from the centres of voxels first..last to the
    block's interval (0 inside it), computed as world.distance_to_blocks computes it."""
    gaps = np.empty(last - first + 1)
    for index in range(first, last + 1):
        centre = low + (index + 0.5) * resolution
        gap = max(max(block_low - centre, centre - block_high), 0.0)
        gaps[index - first] = gap * gap
    return gaps


@numba.njit(cache=True)
def _mark_near(padded, low, resolution, threshold, extents, first, last):
    """Occupy the voxels of first..last (unpadded, inside the grid) whose centre is within
    `threshold` [m] of the box `extents` (exact Euclidean point-to-box distance)."""
    gx = _axis_gaps_squared(low[0], resolution, first[0], last[0], extents[0], extents[1])
    gy = _axis_gaps_squared(low[1], resolution, first[1], last[1], extents[2], extents[3])
    gz = _axis_gaps_squared(low[2], resolution, first[2], last[2], extents[4], extents[5])
    # A partial sum above this already puts the centre beyond the threshold.
    limit = threshold * threshold * (1.0 + 1e-9)
    for i in range(first[0], last[0] + 1):
        sx = gx[i - first[0]]
        if sx > limit:
            continue
        for j in range(first[1], last[1] + 1):
            sxy = sx + gy[j - first[1]]
            if sxy > limit:
                continue
            # The gap along z falls then rises with k: the centres within form one run.
            low_k = first[2]
            while low_k <= last[2] and not np.sqrt(sxy + gz[low_k - first[2]]) <= threshold:
                low_k += 1
            if low_k > last[2]:
                continue
            high_k = last[2]
            while not np.sqrt(sxy + gz[high_k - first[2]]) <= threshold:
                high_k -= 1
            padded[i + 1, j + 1, low_k + 1:high_k + 2] = True


@numba.njit(cache=True, inline='always')
def _clip_box(first, last, region_first, region_last, clipped_first, clipped_last):
    """Intersect first..last with the region into clipped_*; whether it is not empty."""
    for axis in range(3):
        clipped_first[axis] = max(first[axis], region_first[axis])
        clipped_last[axis] = min(last[axis], region_last[axis])
        if clipped_first[axis] > clipped_last[axis]:
            return False
    return True


@numba.njit(cache=True)
def mark_blocks(padded, low, resolution, threshold, extents, touch_first, touch_last,
                reach_first, reach_last, region_first, region_last):
    """Occupy, inside the region box region_first..region_last (inclusive unpadded indices,
    inside the grid) of the padded bool grid, for each block m (extents[m], [m]): the voxels of
    its overlap box touch_first[m]..touch_last[m], and those of reach_first[m]..reach_last[m]
    whose centre lies within `threshold` [m] of it. `low` (3,) [m]: the grid's lower corner."""
    first = np.empty(3, dtype=np.int64)
    last = np.empty(3, dtype=np.int64)
    for m in range(extents.shape[0]):
        if _clip_box(touch_first[m], touch_last[m], region_first, region_last, first, last):
            padded[first[0] + 1:last[0] + 2, first[1] + 1:last[1] + 2,
                   first[2] + 1:last[2] + 2] = True
        if _clip_box(reach_first[m], reach_last[m], region_first, region_last, first, last):
            _mark_near(padded, low, resolution, threshold, extents[m], first, last)


@numba.njit(cache=True)
def _is_free_at(occupied, padded_shape, shape, u0, u1, u2):
    """Whether the point u (grid units, inside the closed bounds) is in a free voxel."""
    i = min(int(np.floor(u0)), shape[0] - 1) + 1
    j = min(int(np.floor(u1)), shape[1] - 1) + 1
    k = min(int(np.floor(u2)), shape[2] - 1) + 1
    return not occupied[(i * padded_shape[1] + j) * padded_shape[2] + k]


_NO_PLANE = np.iinfo(np.int64).min
"""Marks an axis that crosses no grid plane at a point of a segment."""


@numba.njit(cache=True, inline='always')
def _touched_range(u):
    """(first, last) voxel index a grid coordinate touches: both neighbours on a plane."""
    index = int(np.floor(u))
    if u == index:
        return index - 1, index
    return index, index


@numba.njit(cache=True)
def _box_is_free(occupied, padded_shape, first, last):
    """Whether voxels first..last (inclusive, unpadded indices; -1 and n are the occupied
    border) are all free."""
    for i in range(first[0] + 1, last[0] + 2):
        for j in range(first[1] + 1, last[1] + 2):
            for k in range(first[2] + 1, last[2] + 2):
                if occupied[(i * padded_shape[1] + j) * padded_shape[2] + k]:
                    return False
    return True


@numba.njit(cache=True)
def _touched_is_free(occupied, padded_shape, a, b, s, planes, first, last):
    """Whether the voxels the segment a -> b touches at parameter s are free: on each axis both
    neighbours of the grid plane planes[axis] it crosses there, or where planes[axis] is
    _NO_PLANE those of its coordinate (see _touched_range). first, last: scratch (3,)."""
    for axis in range(3):
        if planes[axis] != _NO_PLANE:
            first[axis], last[axis] = planes[axis] - 1, planes[axis]
        else:
            first[axis], last[axis] = _touched_range(a[axis] + s * (b[axis] - a[axis]))
    return _box_is_free(occupied, padded_shape, first, last)


@numba.njit(cache=True)
def segment_is_free(occupied, padded_shape, shape, a, b):
    """Whether the segment a -> b (grid units, both ends inside the closed bounds) touches
    free voxels only, exactly as occupancy.OccupancyMap.is_segment_free: the ends looked up as
    points, one point between each pair of consecutive voxel-face crossings, and at each
    crossing (a cluster of near-equal ones: an edge or corner) the voxels on both sides of
    every plane crossed there."""
    for end in range(2):
        p = a if end == 0 else b
        if not _is_free_at(occupied, padded_shape, shape, p[0], p[1], p[2]):
            return False
    if a[0] == b[0] and a[1] == b[1] and a[2] == b[2]:
        return True  # a point: no interior
    count = 0
    for axis in range(3):
        lo, hi = min(a[axis], b[axis]), max(a[axis], b[axis])
        count += max(0, int(np.ceil(hi)) - int(np.floor(lo)) - 1)
    t = np.empty(count)
    axes = np.empty(count, dtype=np.int64)
    plane_of = np.empty(count, dtype=np.int64)
    n = 0
    for axis in range(3):
        lo, hi = min(a[axis], b[axis]), max(a[axis], b[axis])
        for plane in range(int(np.floor(lo)) + 1, int(np.ceil(hi))):
            t[n] = (plane - a[axis]) / (b[axis] - a[axis])
            axes[n], plane_of[n] = axis, plane
            n += 1
    order = np.argsort(t)
    none = np.full(3, _NO_PLANE, dtype=np.int64)
    planes = none.copy()
    first = np.empty(3, dtype=np.int64)
    last = np.empty(3, dtype=np.int64)
    previous = 0.0
    for m in range(count):
        c = order[m]
        planes[axes[c]] = plane_of[c]
        # The last of each cluster of near-equal crossings stands for the cluster.
        if m + 1 < count and t[order[m + 1]] - t[c] <= _CROSSING_MERGE:
            continue
        if not _touched_is_free(occupied, padded_shape, a, b, 0.5 * (previous + t[c]), none,
                                first, last):
            return False
        if not _touched_is_free(occupied, padded_shape, a, b, t[c], planes, first, last):
            return False
        previous = t[c]
        planes[:] = _NO_PLANE
    return _touched_is_free(occupied, padded_shape, a, b, 0.5 * (previous + 1.0), none, first,
                            last)


@numba.njit(cache=True)
def blocked_chords(occupied, padded_shape, shape, points, blocked):
    """For each chord points[i] -> points[i + 1] (grid units, inside the closed bounds), set
    blocked[i] when it is not free (the exact test of segment_is_free); returns the count."""
    count = 0
    for i in range(points.shape[0] - 1):
        blocked[i] = not segment_is_free(occupied, padded_shape, shape, points[i], points[i + 1])
        count += blocked[i]
    return count


def warm_up() -> float:
    """Compile (or load from the on-disk cache) every kernel; return the seconds it took."""
    began = time.perf_counter()
    padded = np.zeros((4, 4, 4), dtype=np.bool_)
    box = np.zeros((1, 3), dtype=np.int64)
    mark_blocks(padded, np.zeros(3), 0.5, 0.3, np.array([[0.0, 0.4, 0.0, 0.4, 0.0, 0.4]]), box,
                box, box, box + 1, np.zeros(3, dtype=np.int64), np.ones(3, dtype=np.int64))
    occupied, padded_shape, shape = warm_up_grid()
    points = np.array([[0.5, 0.5, 0.5], [1.5, 0.5, 0.5], [1.5, 1.5, 1.5]])
    segment_is_free(occupied, padded_shape, shape, points[0], points[2])
    blocked_chords(occupied, padded_shape, shape, points, np.zeros(2, dtype=np.bool_))
    return time.perf_counter() - began


def warm_up_grid():
    """(occupied, padded_shape, shape) of a free 2 x 2 x 2 grid: the smallest input that runs
    every branch the warm-ups need, flat and read-only like OccupancyMap.padded_occupied.ravel()
    so that the same compiled specialisation serves."""
    padded_shape = np.array([4, 4, 4], dtype=np.int64)
    shape = np.array([2, 2, 2], dtype=np.int64)
    occupied = np.ones(64, dtype=np.bool_)
    for i in (1, 2):
        for j in (1, 2):
            occupied[(i * 4 + j) * 4 + 1:(i * 4 + j) * 4 + 3] = False
    occupied.flags.writeable = False
    return occupied, padded_shape, shape
