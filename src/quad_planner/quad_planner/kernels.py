"""The compiled inner loops of the planner (numba, cached on disk; no rclpy).

They work on the occupancy grid padded by one occupied voxel on every side
(OccupancyMap.padded_occupied), flattened in C order, so that the 26 neighbours of any inner
voxel (and the voxels a move to one of them touches) are a fixed set of index offsets and the
search needs no bounds checks. Coordinates passed in are grid units u = (p - low) / resolution
of the unpadded grid. Keep this module to plain loops over arrays: the readable definitions are
in search.py and pruning.py, and the tests compare against them (and the search's path costs
against scipy's Dijkstra). The segment test is quad_world's (quad_world.kernels).
"""
import time

import numba
import numpy as np

from quad_planner import open_list
from quad_world import kernels as segment_kernels
from quad_world.kernels import segment_is_free


@numba.njit(cache=True)
def neighbour_offsets(padded_shape):
    """The 26 neighbours: flat index offsets, Euclidean step lengths [voxels] and steps (26, 3)."""
    ny, nz = padded_shape[1], padded_shape[2]
    offsets = np.empty(26, dtype=np.int64)
    costs = np.empty(26, dtype=np.float64)
    steps = np.empty((26, 3), dtype=np.int64)
    count = 0
    for di in range(-1, 2):
        for dj in range(-1, 2):
            for dk in range(-1, 2):
                if di == 0 and dj == 0 and dk == 0:
                    continue
                offsets[count] = (di * ny + dj) * nz + dk
                costs[count] = np.sqrt(float(di * di + dj * dj + dk * dk))
                steps[count, 0], steps[count, 1], steps[count, 2] = di, dj, dk
                count += 1
    return offsets, costs, steps


@numba.njit(cache=True)
def move_masks(steps):
    """For each of the 26 `steps` (26, 3), the voxels the straight move from a voxel centre to
    that neighbour's centre touches besides its own: every voxel of the box spanned by the move
    (1 for a face move, 3 for an edge diagonal, 7 for a corner diagonal), as bits of the
    3 x 3 x 3 neighbourhood mask (bit (di + 1) * 9 + (dj + 1) * 3 + dk + 1 for the voxel at
    offset (di, dj, dk)). A move is allowed only when all of them are free: no corner cutting,
    so the centre-to-centre segment never touches an occupied voxel, not even at an edge or a
    corner. A move is free when its mask and the occupied neighbourhood do not meet."""
    masks = np.zeros(26, dtype=np.int64)
    for d in range(26):
        di, dj, dk = steps[d, 0], steps[d, 1], steps[d, 2]
        for mi in range(2):
            for mj in range(2):
                for mk in range(2):
                    if (mi and di == 0) or (mj and dj == 0) or (mk and dk == 0):
                        continue  # the same corner as with that factor 0
                    if mi == 0 and mj == 0 and mk == 0:
                        continue  # the voxel the move starts from
                    bit = (mi * di + 1) * 9 + (mj * dj + 1) * 3 + mk * dk + 1
                    masks[d] |= np.int64(1) << bit
    return masks


@numba.njit(cache=True, inline='always')
def _occupied_around(occupied, node, ny, nz):
    """The 3 x 3 x 3 block of voxels centred on flat padded index `node` as a 27-bit mask of
    the occupied ones (bit order of move_masks): 27 reads for all 26 moves' boxes."""
    mask = np.int64(0)
    bit = 0
    for di in range(-1, 2):
        for dj in range(-1, 2):
            row = node + (di * ny + dj) * nz
            for dk in range(-1, 2):
                if occupied[row + dk]:
                    mask |= np.int64(1) << bit
                bit += 1
    return mask


# -- costs: exact counts of moves ---------------------------------------------------------------
#
# A path's cost is n1 + n2 sqrt 2 + n3 sqrt 3 voxel edges for n1 face, n2 edge and n3 corner moves.
# The search keeps the counts (int32 each) and evaluates that one expression from them: paths of
# equal cost then have bit-equal costs, whatever order their moves came in, so ties are exact
# (the tie-breaking below sees them) and no path replaces an equal one by a rounding error. Two
# different counts differ in cost by far more than the rounding (1, sqrt 2, sqrt 3 are independent
# over the rationals), so comparisons of the floats are comparisons of the exact costs.

SQRT2 = np.sqrt(2.0)
SQRT3 = np.sqrt(3.0)


@numba.njit(cache=True, inline='always')
def _cost(n1, n2, n3):
    return n1 + n2 * SQRT2 + n3 * SQRT3


@numba.njit(cache=True, inline='always')
def _octile_counts(di, dj, dk):
    """The moves (face, edge, corner) of a cheapest path across the offset (di, dj, dk) on the
    empty 26-connected grid: the 3-D octile distance, exact there, admissible and consistent on
    any grid (obstacles and the corner rule only remove edges). Sorted by min/max, not by
    branches: the signs of the offsets are a coin toss to the branch predictor."""
    a, b, c = abs(di), abs(dj), abs(dk)
    large = max(a, max(b, c))
    small = min(a, min(b, c))
    middle = a + b + c - large - small
    return large - middle, middle - small, small


# -- search state: dense, or in lazily allocated bricks -------------------------------------------
#
# A search state's parts live in three arrays indexed by the state: the move counts (int32 x 3),
# LINK (int32: the state's open-list row, _UNSEEN or _CLOSED) and the entry direction (uint8,
# written when the cost improves, read only to trace the path back).
#
# Dense (a padded grid of at most DENSE_VOXELS): the state is the voxel's flat padded index, every
# neighbour a fixed offset away; allocated and initialised per search (17 B per voxel).
#
# Bricks (larger grids): the padded grid is cut into bricks of BRICK_EDGE^3 voxels, and a brick's
# states are allocated when the search first reaches its neighbourhood, so memory follows what the
# search reaches, not the grid (the brick table costs 4 B per brick). A state is its brick's slot *
# BRICK_VOXELS + its index in the brick. The (at most 8) bricks around a voxel on a brick's border
# are allocated before its neighbours are looked at, so the neighbour loop never allocates, and a
# voxel inside a brick finds its neighbours at fixed offsets as in the dense state.
#
# Why not bricks for every grid: their strides are powers of two, so the 3 x 3 x 3 neighbourhood
# of a voxel falls into few cache sets, and the brick addressing costs on every border voxel; on
# the shipped worlds (at most 0.5 M voxels) the dense state searches 1.5 to 2x faster.

BRICK_BITS = 3
BRICK_EDGE = 1 << BRICK_BITS
BRICK_VOXELS = BRICK_EDGE ** 3
_LOCAL_MASK = BRICK_EDGE - 1
DENSE_VOXELS = 1 << 21
"""Padded grids up to 2 M voxels (36 MB of state) search with a dense state."""
STATE_BYTES_PER_VOXEL = 3 * 4 + 4 + 1
"""Search state of a voxel (dense, or of an allocated brick): move counts, link, entry."""
HEAP_ENTRY_BYTES = open_list.ENTRY_BYTES
_UNSEEN = -1
_CLOSED = -2

HEURISTIC_NONE = 0     # Dijkstra
HEURISTIC_OCTILE = 1   # A*

# _search's results and requests.
FOUND, UNREACHABLE, GROW = 0, 1, 2
# counters[...]: the search's scalars, kept between calls.
HEAP_SIZE, BRICKS_USED, EXPANDED, GOAL_STATE = 0, 1, 2, 3

_INITIAL_HEAP = 4096
_INITIAL_BRICKS = 64


def uses_dense_state(padded_shape) -> bool:
    """Whether a search on a padded grid of this shape keeps a dense state (else bricks)."""
    return int(np.prod(padded_shape)) <= DENSE_VOXELS


def bricks_shape(padded_shape) -> np.ndarray:
    """(3,) int64: bricks along each axis of the padded grid."""
    return (np.asarray(padded_shape, dtype=np.int64) + BRICK_EDGE - 1) // BRICK_EDGE


@numba.njit(cache=True, inline='always')
def _state_of(i, j, k, dense, ny, nz, bricks_j, bricks_k, brick_table):
    """The state of padded voxel (i, j, k) (its brick allocated)."""
    if dense:
        return (i * ny + j) * nz + k
    brick = ((i >> BRICK_BITS) * bricks_j + (j >> BRICK_BITS)) * bricks_k + (k >> BRICK_BITS)
    return brick_table[brick] * BRICK_VOXELS + \
        ((((i & _LOCAL_MASK) << BRICK_BITS) | (j & _LOCAL_MASK)) << BRICK_BITS | (k & _LOCAL_MASK))


@numba.njit(cache=True, inline='always')
def _voxel_of(state, dense, ny, nz, bricks_j, bricks_k, brick_ids):
    """Padded (i, j, k) of a state."""
    if dense:
        return state // (ny * nz), (state // nz) % ny, state % nz
    brick = brick_ids[state >> (3 * BRICK_BITS)]
    local = state & (BRICK_VOXELS - 1)
    i = (brick // (bricks_j * bricks_k)) << BRICK_BITS | (local >> (2 * BRICK_BITS))
    j = ((brick // bricks_k) % bricks_j) << BRICK_BITS | ((local >> BRICK_BITS) & _LOCAL_MASK)
    k = (brick % bricks_k) << BRICK_BITS | (local & _LOCAL_MASK)
    return i, j, k


@numba.njit(cache=True)
def _allocate_around(i, j, k, bricks_j, bricks_k, brick_table, brick_ids, link, used):
    """Allocate the bricks the 3 x 3 x 3 neighbourhood of padded voxel (i, j, k) reaches into
    (the caller made sure 8 free slots remain); returns the new number of slots used."""
    for bi in range((i - 1) >> BRICK_BITS, ((i + 1) >> BRICK_BITS) + 1):
        for bj in range((j - 1) >> BRICK_BITS, ((j + 1) >> BRICK_BITS) + 1):
            for bk in range((k - 1) >> BRICK_BITS, ((k + 1) >> BRICK_BITS) + 1):
                brick = (bi * bricks_j + bj) * bricks_k + bk
                if brick_table[brick] < 0:
                    brick_table[brick] = used
                    brick_ids[used] = brick
                    link[used * BRICK_VOXELS:(used + 1) * BRICK_VOXELS] = _UNSEEN
                    used += 1
    return used


@numba.njit(cache=True)
def _search(occupied, padded_shape, start, goal, heuristic, dense, bricks, brick_table,
            brick_ids, counts, link, came_by, estimates, costs, items, counters):
    """Best-first search from padded voxel `start` (3,) to `goal` (3,) on the flat padded grid
    `occupied`, resumable: every piece of state is in the arrays, and the search returns GROW
    (before expanding a node) when the heap or the brick pool may not hold what the next
    expansion adds; the caller grows them and calls again. FOUND (counters[GOAL_STATE] is the
    goal's state) or UNREACHABLE when done. `dense`: the state layout (`bricks`: bricks along
    each axis, when not dense).

    The open list is quad_planner.open_list's heap with decrease-key (LINK is a state's row)."""
    ny, nz = padded_shape[1], padded_shape[2]
    offsets, _, steps = neighbour_offsets(padded_shape)
    masks = move_masks(steps)
    moved = np.abs(steps).sum(axis=1)
    bricks_j, bricks_k = bricks[1], bricks[2]
    # State offset of each move, for voxels whose neighbours all share their brick.
    local_steps = offsets if dense else \
        (steps[:, 0] * BRICK_EDGE + steps[:, 1]) * BRICK_EDGE + steps[:, 2]
    gi, gj, gk = goal[0], goal[1], goal[2]
    size, used, expanded = counters[HEAP_SIZE], counters[BRICKS_USED], counters[EXPANDED]
    if size == 0 and expanded == 0:
        if dense:
            link[:] = _UNSEEN
        else:
            used = _allocate_around(start[0], start[1], start[2], bricks_j, bricks_k,
                                    brick_table, brick_ids, link, used)
        first = _state_of(start[0], start[1], start[2], dense, ny, nz, bricks_j, bricks_k,
                          brick_table)
        counts[first, 0] = counts[first, 1] = counts[first, 2] = 0
        h1, h2, h3 = _octile_counts(start[0] - gi, start[1] - gj, start[2] - gk)
        open_list.sift_up(estimates, costs, items, link, 0,
                          _cost(h1, h2, h3) if heuristic == HEURISTIC_OCTILE else 0.0, 0.0,
                          first)
        size = 1
    while size > 0:
        if size + 26 > items.size or (not dense and used + 8 > brick_ids.size):
            counters[HEAP_SIZE], counters[BRICKS_USED], counters[EXPANDED] = size, used, expanded
            return GROW
        state = open_list.pop(estimates, costs, items, link, size)
        size -= 1
        link[state] = _CLOSED
        expanded += 1
        i, j, k = _voxel_of(state, dense, ny, nz, bricks_j, bricks_k, brick_ids)
        if i == gi and j == gj and k == gk:
            counters[HEAP_SIZE], counters[BRICKS_USED], counters[EXPANDED] = size, used, expanded
            counters[GOAL_STATE] = state
            return FOUND
        around = _occupied_around(occupied, (i * ny + j) * nz + k, ny, nz)
        inside = dense or (((i + 1) & _LOCAL_MASK) > 1 and ((j + 1) & _LOCAL_MASK) > 1 and
                           ((k + 1) & _LOCAL_MASK) > 1)
        if not inside:
            used = _allocate_around(i, j, k, bricks_j, bricks_k, brick_table, brick_ids, link,
                                    used)
        n1, n2, n3 = counts[state, 0], counts[state, 1], counts[state, 2]
        for d in range(26):
            if around & masks[d]:
                continue
            ni, nj, nk = i + steps[d, 0], j + steps[d, 1], k + steps[d, 2]
            if inside:
                neighbour = state + local_steps[d]
            else:
                neighbour = _state_of(ni, nj, nk, False, ny, nz, bricks_j, bricks_k,
                                      brick_table)
            row = link[neighbour]
            if row == _CLOSED:
                continue
            m1, m2, m3 = n1 + (moved[d] == 1), n2 + (moved[d] == 2), n3 + (moved[d] == 3)
            cost = _cost(m1, m2, m3)
            if row != _UNSEEN and not cost < _cost(counts[neighbour, 0],
                                                   counts[neighbour, 1], counts[neighbour, 2]):
                continue
            counts[neighbour, 0], counts[neighbour, 1], counts[neighbour, 2] = m1, m2, m3
            came_by[neighbour] = d
            if heuristic == HEURISTIC_OCTILE:
                h1, h2, h3 = _octile_counts(ni - gi, nj - gj, nk - gk)
                estimate = _cost(m1 + h1, m2 + h2, m3 + h3)
            else:
                estimate = cost
            if row != _UNSEEN:
                open_list.sift_up(estimates, costs, items, link, row, estimate, cost, neighbour)
            else:
                open_list.sift_up(estimates, costs, items, link, size, estimate, cost, neighbour)
                size += 1
    counters[HEAP_SIZE], counters[BRICKS_USED], counters[EXPANDED] = 0, used, expanded
    return UNREACHABLE


@numba.njit(cache=True)
def _trace_back(start, goal_state, padded_shape, dense, bricks, brick_table, brick_ids,
                came_by):
    """The flat padded indices of the path start..goal, from each node's entry direction."""
    ny, nz = padded_shape[1], padded_shape[2]
    _, _, steps = neighbour_offsets(padded_shape)
    goal_i, goal_j, goal_k = _voxel_of(goal_state, dense, ny, nz, bricks[1], bricks[2],
                                       brick_ids)
    length = 0
    path = np.empty(0, dtype=np.int64)
    for write in range(2):  # count the cells, then write them from the goal back
        i, j, k, state = goal_i, goal_j, goal_k, goal_state
        n = length
        while True:
            n -= 1
            if write:
                path[n] = (i * ny + j) * nz + k
            if i == start[0] and j == start[1] and k == start[2]:
                break
            d = came_by[state]
            i, j, k = i - steps[d, 0], j - steps[d, 1], k - steps[d, 2]
            state = _state_of(i, j, k, dense, ny, nz, bricks[1], bricks[2], brick_table)
        if not write:
            length = -n
            path = np.empty(length, dtype=np.int64)
    return path


def _grown(array: np.ndarray, entries: int) -> np.ndarray:
    """`array` with `entries` more uninitialised rows (the search initialises what it uses)."""
    return np.concatenate((array, np.empty((entries,) + array.shape[1:], dtype=array.dtype)))


def grid_search(occupied, padded_shape, start, goal, heuristic):
    """The cheapest path from padded voxel `start` to `goal` ((3,) int each) on the flat
    padded bool grid `occupied` (True = occupied), 26-connected without corner cutting (see
    move_masks); heuristic HEURISTIC_OCTILE is A*, HEURISTIC_NONE Dijkstra.

    Returns (path as flat padded indices start..goal, empty if unreachable; expanded nodes;
    cost in voxel edges, inf if unreachable; bytes of search state allocated).
    """
    padded_shape = np.asarray(padded_shape, dtype=np.int64)
    start = np.asarray(start, dtype=np.int64)
    goal = np.asarray(goal, dtype=np.int64)
    dense = uses_dense_state(padded_shape)
    bricks = bricks_shape(padded_shape)
    brick_table = np.full(1 if dense else int(np.prod(bricks)), -1, dtype=np.int32)
    slots = 1 if dense else _INITIAL_BRICKS
    states = int(np.prod(padded_shape)) if dense else _INITIAL_BRICKS * BRICK_VOXELS
    brick_ids = np.empty(slots, dtype=np.int64)
    counts = np.empty((states, 3), dtype=np.int32)
    link = np.empty(states, dtype=np.int32)
    came_by = np.empty(states, dtype=np.uint8)
    heap = [np.empty(_INITIAL_HEAP), np.empty(_INITIAL_HEAP), np.empty(_INITIAL_HEAP, np.int64)]
    counters = np.zeros(4, dtype=np.int64)
    while True:
        status = _search(occupied, padded_shape, start, goal, heuristic, dense, bricks,
                         brick_table, brick_ids, counts, link, came_by, *heap, counters)
        if status != GROW:
            break
        if counters[HEAP_SIZE] + 26 > heap[0].size:
            heap = [_grown(array, array.size) for array in heap]
        if not dense and counters[BRICKS_USED] + 8 > brick_ids.size:
            more = brick_ids.size
            brick_ids = _grown(brick_ids, more)
            counts, link, came_by = (_grown(a, more * BRICK_VOXELS)
                                     for a in (counts, link, came_by))
    state_voxels = link.size if dense else int(counters[BRICKS_USED]) * BRICK_VOXELS
    memory = (brick_table.nbytes + state_voxels * STATE_BYTES_PER_VOXEL +
              heap[0].size * HEAP_ENTRY_BYTES)
    if status == UNREACHABLE:
        return np.empty(0, dtype=np.int64), int(counters[EXPANDED]), np.inf, int(memory)
    goal_state = counters[GOAL_STATE]
    path = _trace_back(start, goal_state, padded_shape, dense, bricks, brick_table, brick_ids,
                       came_by)
    cost = _cost(*(int(n) for n in counts[goal_state]))
    return path, int(counters[EXPANDED]), float(cost), int(memory)


@numba.njit(cache=True)
def line_of_sight_pass(occupied, padded_shape, shape, points, keep):
    """One sweep of line-of-sight pruning over the kept `points` (grid units): a kept point is
    dropped when the segment from the last kept point before it to the next kept point after it
    is free. Updates `keep` in place; returns how many points were dropped."""
    n = points.shape[0]
    anchor = 0
    dropped = 0
    current = -1
    for i in range(1, n):
        if not keep[i]:
            continue
        if current < 0:
            current = i
            continue
        # `current` lies between `anchor` and `i`: drop it if anchor -> i is free.
        if segment_is_free(occupied, padded_shape, shape, points[anchor], points[i]):
            keep[current] = False
            dropped += 1
        else:
            anchor = current
        current = i
    return dropped


def warm_up() -> float:
    """Compile (or load from the on-disk cache) every kernel of the search and the pruning, and
    quad_world's segment tests; return the seconds it took."""
    began = time.perf_counter()
    segment_kernels.warm_up()
    occupied, padded_shape, shape = segment_kernels.warm_up_grid()
    for heuristic in (HEURISTIC_OCTILE, HEURISTIC_NONE):
        grid_search(occupied, padded_shape, (1, 1, 1), (2, 2, 2), heuristic)
    points = np.array([[0.5, 0.5, 0.5], [1.5, 0.5, 0.5], [1.5, 1.5, 1.5]])
    line_of_sight_pass(occupied, padded_shape, shape, points, np.ones(3, dtype=np.bool_))
    return time.perf_counter() - began
