"""A*, jump point search and Dijkstra on the 26-connected voxel grid of an OccupancyMap (no
rclpy).

No corner cutting: a move to one of the 26 neighbours is an edge of the graph only when every
voxel of the box it spans is free (the target for a face move; the two side neighbours too for
an edge diagonal; all seven others of the 2 x 2 x 2 box for a corner diagonal). The straight
centre-to-centre move then touches no occupied voxel, not even at an edge or corner, so the grid
path is free under OccupancyMap.is_segment_free and line-of-sight pruning starts from a path
that keeps off every occupied voxel (a smooth curve through waypoints on a diagonal grazing an
obstacle's edge would dip into it by a fraction of a millimetre and no repair could fix it).
Edge costs are the Euclidean distances between voxel centres (1, sqrt 2, sqrt 3 voxel edges).
A* uses the 3-D octile distance to the goal as its heuristic: the cost of a cheapest path on the
empty 26-connected grid, so exact in open space, admissible and consistent everywhere (obstacles
and the corner rule only remove edges). Among equal estimates the node with the larger cost so
far comes first, so that on open ground the search follows one of the many cheapest paths
instead of widening over all of them. Jump point search ('jps', quad_planner.jump_kernels) is A*
with the same heuristic that expands only the voxels where a cheapest path may turn and scans
straight between them; it reads a bit index of the map (jump_index, built once per map and kept
while the map lives). Dijkstra is A* without a heuristic. All three return a cheapest path of the
same graph (they may pick different ones among equals). The search state of A* and Dijkstra is
dense on small grids and allocated in bricks as the search reaches them on large ones
(quad_planner.kernels), so its memory follows what it expands, not the grid; jump point search
keeps the jump points it reaches in a hash table. Start and goal are checked first; every failure
is a PlanningError with its code.
"""
import dataclasses
import time
import weakref

import numpy as np

from quad_planner import jump_kernels, kernels
from quad_planner.errors import PlanningError, PlanningErrorCode
from quad_world.occupancy import OccupancyMap

HEURISTICS = {'astar': kernels.HEURISTIC_OCTILE, 'dijkstra': kernels.HEURISTIC_NONE}
"""The heuristic of each grid search: Dijkstra is A* without one."""
ALGORITHMS = ('astar', 'jps', 'dijkstra')


@dataclasses.dataclass(frozen=True)
class SearchResult:
    """A collision-free grid path from a start to a goal."""

    cells: np.ndarray
    """(k, 3) int voxel indices from the start's voxel to the goal's, each 26-adjacent to the
    next with the whole box of the move free."""
    points: np.ndarray
    """(m, 3) [m] the metric path: the exact start, the centres of `cells`, the exact goal
    (an end equal to its voxel centre appears once)."""
    cost_m: float
    """[m] length of the centre-to-centre path through `cells` (what the search minimises)."""
    length_m: float
    """[m] length of the polyline `points`."""
    expanded_nodes: int
    """Voxels taken off the open list and expanded (for 'jps': jump points)."""
    search_memory_bytes: int
    """[B] search state allocated (A*, Dijkstra: the dense state or the bricks it touched, the
    brick table and the heap; jps: the jump points' states, their hash table and the heap)."""
    time_s: float
    """[s] wall time of the search (for 'jps' without building the map's jump index; see
    jump_index)."""
    algorithm: str
    scanned_cells: int = 0
    """Voxels the scans of jump point search passed over (0 for the other algorithms)."""


def octile_distance(offset) -> float:
    """[voxel edges] the 3-D octile distance across the voxel offset (di, dj, dk): the cost of
    a cheapest path on the empty 26-connected grid (corner moves on the smallest component,
    edge moves on the middle one's rest, face moves on the largest one's rest); the A*
    heuristic (its compiled form is kernels._octile_counts)."""
    small, middle, large = sorted(abs(int(v)) for v in offset)
    return float(kernels._cost(large - middle, middle - small, small))


def polyline_length(points) -> float:
    """[m] total length of the polyline through `points` (n, 3)."""
    points = np.asarray(points, dtype=np.float64)
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


def _format_point(point) -> str:
    return '(' + ', '.join(f'{v:.6g}' for v in point) + ')'


def _check_end(grid: OccupancyMap, name: str, point: np.ndarray, not_finite: PlanningErrorCode,
               outside: PlanningErrorCode, occupied: PlanningErrorCode) -> None:
    if not np.all(np.isfinite(point)):
        raise PlanningError(not_finite, f'{name} {_format_point(point)} is not a finite point')
    if not grid.in_bounds(point)[0]:
        low, high = grid.low, grid.high
        box = ' x '.join(f'[{lo:g}, {hi:g}]' for lo, hi in zip(low, high))
        raise PlanningError(outside, f'{name} {_format_point(point)} is outside the world '
                            f'bounds {box} m')
    if grid.is_occupied(point)[0]:
        raise PlanningError(occupied, f'{name} {_format_point(point)} is inside an obstacle '
                            f'inflated by the {grid.margin:g} m margin')


def check_endpoints(grid: OccupancyMap, start, goal) -> tuple:
    """(start, goal) as float (3,) arrays, or the PlanningError of the first failed check."""
    start = np.asarray(start, dtype=np.float64).reshape(3)
    goal = np.asarray(goal, dtype=np.float64).reshape(3)
    codes = PlanningErrorCode
    _check_end(grid, 'goal', goal, codes.INVALID_GOAL, codes.GOAL_OUT_OF_BOUNDS,
               codes.GOAL_OCCUPIED)
    _check_end(grid, 'start', start, codes.START_OUT_OF_BOUNDS, codes.START_OUT_OF_BOUNDS,
               codes.START_OCCUPIED)
    return start, goal


def _metric_points(grid: OccupancyMap, cells: np.ndarray, start, goal) -> np.ndarray:
    centres = grid.center_of(cells)
    points = np.vstack([start, centres, goal])
    repeated = np.concatenate(([False], np.all(points[1:] == points[:-1], axis=1)))
    return points[~repeated]


_JUMP_INDICES = weakref.WeakKeyDictionary()


def jump_index(occupancy_map: OccupancyMap) -> tuple:
    """The bit index jump point search reads (jump_kernels.build_index: 3 bits per voxel), built
    on first use and kept as long as the map lives (maps are immutable; an updated map is a new
    map and gets its own)."""
    index = _JUMP_INDICES.get(occupancy_map)
    if index is None:
        index = jump_kernels.build_index(occupancy_map.padded_occupied)
        jump_kernels.move_table(occupancy_map.padded_occupied.shape)  # cached per shape
        _JUMP_INDICES[occupancy_map] = index
    return index


def carry_jump_index(old_map: OccupancyMap, new_map: OccupancyMap, regions) -> None:
    """Give `new_map` (old_map.updated(...) with `regions` = old_map.update_regions(the changed
    blocks)) its jump index from old_map's, updated where it can differ, if old_map has one."""
    index = _JUMP_INDICES.get(old_map)
    if index is not None:
        _JUMP_INDICES[new_map] = jump_kernels.updated_index(index, new_map.padded_occupied,
                                                            regions)


def has_jump_index(occupancy_map: OccupancyMap) -> bool:
    """Whether `occupancy_map`'s jump index is built already."""
    return occupancy_map in _JUMP_INDICES


def warm_up() -> float:
    """Compile (or load from the on-disk cache) every kernel of the searches and the pruning,
    and quad_world's segment tests; return the seconds it took."""
    began = time.perf_counter()
    kernels.warm_up()
    jump_kernels.warm_up()
    return time.perf_counter() - began


def plan(occupancy_map: OccupancyMap, start, goal, algorithm: str = 'astar') -> SearchResult:
    """The cheapest grid path (26-connected, no corner cutting) from `start` to `goal` [m] (3,),
    or PlanningError (out of bounds, occupied, unreachable); ValueError for an unknown
    algorithm."""
    if algorithm not in ALGORITHMS:
        raise ValueError(f'algorithm must be one of {", ".join(ALGORITHMS)}, got {algorithm!r}')
    start, goal = check_endpoints(occupancy_map, start, goal)
    index = jump_index(occupancy_map) if algorithm == 'jps' else None
    began = time.perf_counter()
    padded = occupancy_map.padded_occupied
    first, last = (occupancy_map.index_of(p)[0] + 1 for p in (start, goal))
    scanned = 0
    if algorithm == 'jps':
        flat_path, expanded, cost, memory, scanned = jump_kernels.jump_search(
            padded.ravel(), padded.shape, first, last, index)
    else:
        flat_path, expanded, cost, memory = kernels.grid_search(
            padded.ravel(), padded.shape, first, last, HEURISTICS[algorithm])
    elapsed = time.perf_counter() - began
    if flat_path.size == 0:
        raise PlanningError(PlanningErrorCode.UNREACHABLE,
                            f'no collision-free path from {_format_point(start)} to '
                            f'{_format_point(goal)} at margin {occupancy_map.margin:g} m '
                            f'({expanded} voxels searched)')
    cells = np.stack(np.unravel_index(flat_path, padded.shape), axis=1) - 1
    points = _metric_points(occupancy_map, cells, start, goal)
    return SearchResult(cells=cells, points=points, cost_m=float(cost) * occupancy_map.resolution,
                        length_m=polyline_length(points), expanded_nodes=int(expanded),
                        search_memory_bytes=memory, time_s=elapsed, algorithm=algorithm,
                        scanned_cells=int(scanned))
