"""Waypoint reduction of a grid path (no rclpy): what the trajectory server smooths.

- 'line-of-sight' (default): a waypoint is dropped whenever the straight segment joining the
  waypoints before and after it is collision-free in the inflated map (exact voxel traversal, as
  OccupancyMap.is_segment_free: passing exactly through an occupied voxel's edge or corner is
  not free, so no kept segment grazes an obstacle), sweeping until nothing more can be dropped.
- 'every-third': the seed paper's rule, every third grid point plus the ends. Where the segment
  between two kept points would cut through an occupied voxel, the points between them are kept
  too, so the result is collision-free like the others.
- 'none': the grid path as it is.

Every result starts and ends with the path's ends, consists of path points in order, and is
never longer than the path (triangle inequality).
"""
import dataclasses
import time

import numpy as np

from quad_planner import kernels
from quad_world.occupancy import OccupancyMap

PRUNING_METHODS = ('line-of-sight', 'every-third', 'none')
EVERY_THIRD_STRIDE = 3
"""Grid points per kept waypoint in the seed paper's reduction."""


@dataclasses.dataclass(frozen=True)
class PruningResult:
    waypoints: np.ndarray
    """(w, 3) [m] the kept points, first and last equal to the path's."""
    length_m: float
    """[m] length of the polyline through the waypoints."""
    time_s: float
    """[s] wall time of the reduction."""
    method: str


class _Grid:
    """The arguments the compiled segment test takes, built once per call."""

    def __init__(self, occupancy_map: OccupancyMap):
        padded = occupancy_map.padded_occupied
        self.occupied = padded.ravel()
        self.padded_shape = np.array(padded.shape, dtype=np.int64)
        self.shape = np.array(occupancy_map.shape, dtype=np.int64)

    def segment_is_free(self, a: np.ndarray, b: np.ndarray) -> bool:
        return kernels.segment_is_free(self.occupied, self.padded_shape, self.shape, a, b)


def _check_inside(occupancy_map: OccupancyMap, points: np.ndarray) -> None:
    if points.ndim != 2 or points.shape[1] != 3 or points.shape[0] < 1:
        raise ValueError(f'a path is an (n >= 1, 3) array of points, got shape {points.shape}')
    if not occupancy_map.in_bounds(points).all():
        raise ValueError('every path point must lie inside the map bounds')


def line_of_sight(occupancy_map: OccupancyMap, points) -> np.ndarray:
    """bool (n,): which of the path `points` (n, 3) [m] line-of-sight pruning keeps."""
    points = np.asarray(points, dtype=np.float64)
    _check_inside(occupancy_map, points)
    grid = _Grid(occupancy_map)
    units = np.ascontiguousarray(occupancy_map.grid_units(points))
    keep = np.ones(points.shape[0], dtype=np.bool_)
    while kernels.line_of_sight_pass(grid.occupied, grid.padded_shape, grid.shape, units, keep):
        pass
    return keep


def every_third(occupancy_map: OccupancyMap, points) -> np.ndarray:
    """bool (n,): every third of `points` (n, 3) [m] and the ends, plus every point between two
    kept ones whose joining segment is not free."""
    points = np.asarray(points, dtype=np.float64)
    _check_inside(occupancy_map, points)
    grid = _Grid(occupancy_map)
    units = occupancy_map.grid_units(points)
    keep = np.zeros(points.shape[0], dtype=bool)
    keep[::EVERY_THIRD_STRIDE] = True
    keep[-1] = True
    kept = np.flatnonzero(keep)
    for first, last in zip(kept[:-1], kept[1:]):
        if not grid.segment_is_free(units[first], units[last]):
            keep[first:last] = True
    return keep


def prune(occupancy_map: OccupancyMap, points, method: str = 'line-of-sight') -> PruningResult:
    """Reduce the grid path `points` (n, 3) [m] with `method` (one of PRUNING_METHODS)."""
    if method not in PRUNING_METHODS:
        raise ValueError(f'pruning must be one of {", ".join(PRUNING_METHODS)}, got {method!r}')
    began = time.perf_counter()
    points = np.asarray(points, dtype=np.float64)
    if method == 'line-of-sight':
        waypoints = points[line_of_sight(occupancy_map, points)]
    elif method == 'every-third':
        waypoints = points[every_third(occupancy_map, points)]
    else:
        _check_inside(occupancy_map, points)
        waypoints = points.copy()
    elapsed = time.perf_counter() - began
    length = float(np.linalg.norm(np.diff(waypoints, axis=0), axis=1).sum())
    return PruningResult(waypoints=waypoints, length_m=length, time_s=elapsed, method=method)
