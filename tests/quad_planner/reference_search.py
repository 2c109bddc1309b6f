"""The planner's search as it was before issue 13 (A* with the Euclidean heuristic and float
costs, a dense state of 13 B per voxel), kept as "today's implementation" for
benchmarks/planner.py and as a second reference the tests compare path costs with.

Works on the free grid padded by one occupied voxel, uint8 with 1 = free (what
OccupancyMap.padded_free was): free_padded(grid) makes it.
"""
import numba
import numpy as np

from quad_planner.kernels import neighbour_offsets

_INITIAL_HEAP = 4096
MOVE_BOX_CELLS = 7
"""Voxels of the 2 x 2 x 2 box a 3-D diagonal move spans, besides the one it starts from."""


@numba.njit(cache=True)
def move_boxes(padded_shape, steps):
    """For each of the 26 `steps` (26, 3), the flat offsets of the voxels the straight move
    from a voxel centre to that neighbour's centre touches besides its own: every voxel of the
    box spanned by the move (1 for a face move, 3 for an edge diagonal, 7 for a corner
    diagonal; the target first). A move is allowed only when all of them are free: no corner
    cutting, so the centre-to-centre segment never touches an occupied voxel, not even at an
    edge or a corner. Returns (offsets (26, MOVE_BOX_CELLS), counts (26,))."""
    ny, nz = padded_shape[1], padded_shape[2]
    offsets = np.zeros((26, MOVE_BOX_CELLS), dtype=np.int64)
    counts = np.zeros(26, dtype=np.int64)
    for d in range(26):
        di, dj, dk = steps[d, 0], steps[d, 1], steps[d, 2]
        offsets[d, 0] = (di * ny + dj) * nz + dk
        count = 1
        # The other corners of the box: each axis either moved (d) or not (0).
        for mi in range(2):
            for mj in range(2):
                for mk in range(2):
                    ci, cj, ck = mi * di, mj * dj, mk * dk
                    if (ci == 0 and cj == 0 and ck == 0) or (ci == di and cj == dj and ck == dk):
                        continue
                    if (mi and di == 0) or (mj and dj == 0) or (mk and dk == 0):
                        continue  # the same corner as with that factor 0
                    offsets[d, count] = (ci * ny + cj) * nz + ck
                    count += 1
        counts[d] = count
    return offsets, counts


def free_padded(grid) -> np.ndarray:
    """uint8 (nx + 2, ny + 2, nz + 2), 1 where free, the border occupied (0)."""
    return (~grid.padded_occupied).astype(np.uint8)


def search(grid, start_cell, goal_cell, heuristic_weight: float = 1.0):
    """(cells (k, 3), expanded nodes, cost [m], state bytes) of today's search between two
    voxels of `grid`; empty cells and cost inf when unreachable."""
    free = free_padded(grid)
    start, goal = (np.ravel_multi_index(tuple(np.asarray(c) + 1), free.shape)
                   for c in (start_cell, goal_cell))
    path, expanded, cost = grid_search(free.ravel(), np.array(free.shape, dtype=np.int64),
                                       start, goal, heuristic_weight)
    cells = np.stack(np.unravel_index(path, free.shape), axis=1) - 1
    return cells, expanded, cost * grid.resolution, (8 + 4 + 1) * free.size


@numba.njit(cache=True, inline='always')
def _move_is_free(free, node, box_offsets, box_counts, d):
    for c in range(box_counts[d]):
        if free[node + box_offsets[d, c]] == 0:
            return False
    return True


@numba.njit(cache=True, inline='always')
def _before(f_a, g_a, f_b, g_b):
    # Lower f first; among equal f the deeper node (larger g) first, which on open ground
    # follows one of the many equal-cost paths instead of widening over all of them.
    return f_a < f_b or (f_a == f_b and g_a > g_b)


@numba.njit(cache=True)
def _sift_up(keys_f, keys_g, nodes, slot, i, f, g, node):
    """Place (f, g, node) at heap position i or above; `slot` maps node -> position."""
    while i > 0:
        parent = (i - 1) >> 1
        if not _before(f, g, keys_f[parent], keys_g[parent]):
            break
        keys_f[i], keys_g[i], nodes[i] = keys_f[parent], keys_g[parent], nodes[parent]
        slot[nodes[i]] = i
        i = parent
    keys_f[i], keys_g[i], nodes[i] = f, g, node
    slot[node] = i


@numba.njit(cache=True)
def _pop(keys_f, keys_g, nodes, slot, size):
    """Remove and return the first node of a heap of `size` > 0 entries."""
    top = nodes[0]
    size -= 1
    if size > 0:
        f, g, node = keys_f[size], keys_g[size], nodes[size]
        i = 0
        while True:
            child = 2 * i + 1
            if child >= size:
                break
            if child + 1 < size and _before(keys_f[child + 1], keys_g[child + 1],
                                            keys_f[child], keys_g[child]):
                child += 1
            if not _before(keys_f[child], keys_g[child], f, g):
                break
            keys_f[i], keys_g[i], nodes[i] = keys_f[child], keys_g[child], nodes[child]
            slot[nodes[i]] = i
            i = child
        keys_f[i], keys_g[i], nodes[i] = f, g, node
        slot[node] = i
    return top


_UNSEEN = -1
_CLOSED = -2


@numba.njit(cache=True)
def _trace_back(start, goal, offsets, came_by):
    """The flat path start..goal from the direction each node was entered by."""
    length = 1
    node = goal
    while node != start:
        node -= offsets[came_by[node]]
        length += 1
    path = np.empty(length, dtype=np.int64)
    node = goal
    for i in range(length - 1, -1, -1):
        path[i] = node
        if i > 0:
            node -= offsets[came_by[node]]
    return path


@numba.njit(cache=True)
def grid_search(free, padded_shape, start, goal, heuristic_weight):
    """Best-first search on the padded flat grid `free` (uint8, 1 = free) from `start` to `goal`
    (flat padded indices); heuristic_weight 1 is A* with the Euclidean heuristic, 0 Dijkstra.
    The graph: 26-connected without corner cutting (see move_boxes).

    A binary heap with decrease-key (each open node once, `slot` = its heap position) keeps the
    heap small. Memory per voxel: 8 B cost, 4 B slot, 1 B entry direction.
    Returns (path as flat padded indices start..goal, empty if unreachable; expanded nodes;
    path cost in voxel edges).
    """
    ny, nz = padded_shape[1], padded_shape[2]
    goal_i = goal // (ny * nz)
    goal_j = (goal - goal_i * ny * nz) // nz
    goal_k = goal - goal_i * ny * nz - goal_j * nz
    offsets, costs, steps = neighbour_offsets(padded_shape)
    box_offsets, box_counts = move_boxes(padded_shape, steps)
    cost_to = np.full(free.size, np.inf)
    slot = np.full(free.size, _UNSEEN, dtype=np.int32)
    came_by = np.zeros(free.size, dtype=np.uint8)
    keys_f = np.empty(_INITIAL_HEAP)
    keys_g = np.empty(_INITIAL_HEAP)
    nodes = np.empty(_INITIAL_HEAP, dtype=np.int64)
    cost_to[start] = 0.0
    _sift_up(keys_f, keys_g, nodes, slot, 0, 0.0, 0.0, start)
    size = 1
    expanded = 0
    while size > 0:
        node = _pop(keys_f, keys_g, nodes, slot, size)
        size -= 1
        slot[node] = _CLOSED
        expanded += 1
        if node == goal:
            return _trace_back(start, goal, offsets, came_by), expanded, cost_to[goal]
        base = cost_to[node]
        # The node's offset from the goal; each neighbour's is this plus its step.
        di = node // (ny * nz) - goal_i
        dj = (node // nz) % ny - goal_j
        dk = node % nz - goal_k
        for d in range(26):
            neighbour = node + offsets[d]
            if slot[neighbour] == _CLOSED or not _move_is_free(free, node, box_offsets,
                                                               box_counts, d):
                continue
            cost = base + costs[d]
            if cost >= cost_to[neighbour]:
                continue
            cost_to[neighbour] = cost
            came_by[neighbour] = d
            ei, ej, ek = di + steps[d, 0], dj + steps[d, 1], dk + steps[d, 2]
            estimate = cost + heuristic_weight * np.sqrt(float(ei * ei + ej * ej + ek * ek))
            position = slot[neighbour]
            # Two call sites on purpose: one shared call after the growth branch makes numba
            # count references to the (possibly reallocated) heap arrays on every push, 3x
            # slower.
            if position != _UNSEEN:
                _sift_up(keys_f, keys_g, nodes, slot, position, estimate, cost, neighbour)
                continue
            if size == keys_f.size:
                keys_f = np.concatenate((keys_f, np.empty(size)))
                keys_g = np.concatenate((keys_g, np.empty(size)))
                nodes = np.concatenate((nodes, np.empty(size, dtype=np.int64)))
            _sift_up(keys_f, keys_g, nodes, slot, size, estimate, cost, neighbour)
            size += 1
    return np.empty(0, dtype=np.int64), expanded, np.inf
