"""Seeded random maps and an independent scipy reference for the planner tests."""
import itertools

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from quad_world.occupancy import OccupancyMap

STEPS = np.array([s for s in itertools.product((-1, 0, 1), repeat=3) if any(s)])


def move_box(step) -> np.ndarray:
    """(k, 3) the offsets of every voxel of the box the move `step` spans, the start's (0, 0, 0)
    included: the move is an edge of the graph only when all of them are free."""
    return np.array(list(itertools.product(*[(0, s) if s else (0,) for s in step])))


def random_map(seed: int, shape=(14, 11, 8), fill: float = 0.3,
               resolution: float = 0.1) -> OccupancyMap:
    """A map with voxels occupied independently with probability `fill`."""
    rng = np.random.default_rng(seed)
    occupied = rng.random(shape) < fill
    occupied.flags.writeable = False
    bounds = np.zeros(6)
    bounds[1::2] = np.array(shape) * resolution
    return OccupancyMap(resolution=resolution, margin=0.0, bounds=bounds, occupied=occupied)


def free_cells(grid: OccupancyMap, rng, count: int) -> np.ndarray:
    cells = np.argwhere(~grid.occupied)
    return cells[rng.choice(len(cells), size=count, replace=False)]


def reference_costs(grid: OccupancyMap, source) -> np.ndarray:
    """Cheapest 26-connected centre-to-centre cost [m] from `source` (3,) to every voxel
    (inf where unreachable), from scipy's compiled Dijkstra on the explicit graph. No corner
    cutting, as the planner: a move is an edge only when its whole move_box is free."""
    shape = np.array(grid.shape)
    free = ~grid.occupied
    rows, cols, weights = [], [], []
    cells = np.argwhere(free)
    for step in STEPS:
        target = cells + step
        inside = np.all((target >= 0) & (target < shape), axis=1)
        source_cells, target = cells[inside], target[inside]
        ok = np.ones(len(source_cells), dtype=bool)
        for offset in move_box(step):
            ok &= free[tuple((source_cells + offset).T)]
        rows.append(np.ravel_multi_index(tuple(source_cells[ok].T), grid.shape))
        cols.append(np.ravel_multi_index(tuple(target[ok].T), grid.shape))
        weights.append(np.full(int(ok.sum()), np.linalg.norm(step) * grid.resolution))
    size = int(np.prod(shape))
    graph = coo_matrix((np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(size, size)).tocsr()
    start = np.ravel_multi_index(tuple(source), grid.shape)
    return dijkstra(graph, indices=start).reshape(grid.shape)
