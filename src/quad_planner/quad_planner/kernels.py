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
    any grid (obstacles and the corner rule only remove edges)."""
    a, b, c = abs(di), abs(dj), abs(dk)
    if a < b:
        a, b = b, a
    if b < c:
        b, c = c, b
    if a < b:
        a, b = b, a
    return a - b, b - c, c


# -- search state: lazily allocated bricks --------------------------------------------------------
#
# The padded grid is cut into bricks of BRICK_EDGE^3 voxels; a brick's per-voxel state is
# allocated when the search first touches one of its voxels, so memory follows what the search
# reaches, not the grid (the brick table costs 4 B per brick). A state is addressed by brick slot
# * BRICK_VOXELS + local index. Its record is four int32 in one row, read together for every
# neighbour (one cache line): the move counts n1, n2, n3 and LINK, the state's open-list row
# (>= 0), _UNSEEN or _CLOSED; the entry direction is a byte of its own, written when the cost
# improves and read only to trace the path back.

BRICK_BITS = 3
BRICK_EDGE = 1 << BRICK_BITS
BRICK_VOXELS = BRICK_EDGE ** 3
_LOCAL_MASK = BRICK_EDGE - 1
STATE_BYTES_PER_VOXEL = 4 * 4 + 1
"""Search state of a touched voxel: move counts and open-list link (4 int32), entry direction."""
HEAP_ENTRY_BYTES = 3 * 8
"""An open-list entry: estimate, cost so far, state."""
_LINK = 3
_UNSEEN = -1
_CLOSED = -2

HEURISTIC_NONE = 0     # Dijkstra
HEURISTIC_OCTILE = 1   # A*

# _search's results and requests.
FOUND, UNREACHABLE, GROW_HEAP, GROW_BRICKS = 0, 1, 2, 3
# counters[...]: the search's scalars, kept between calls.
HEAP_SIZE, BRICKS_USED, EXPANDED, GOAL_STATE = 0, 1, 2, 3

_INITIAL_HEAP = 4096
_INITIAL_BRICKS = 64


@numba.njit(cache=True, inline='always')
def _before(heap, a, f, g):
    """Whether heap entry a comes before an entry (f, g): lower estimate first; among equal
    estimates the deeper one (larger cost so far), which on open ground follows one of the many
    equal-cost paths instead of widening over all of them."""
    return heap[a, 0] < f or (heap[a, 0] == f and heap[a, 1] > g)


@numba.njit(cache=True)
def _sift_up(heap, records, i, f, g, state):
    """Place (f, g, state) at heap row i or above, keeping each state's LINK to its row."""
    while i > 0:
        parent = (i - 1) >> 1
        if not (f < heap[parent, 0] or (f == heap[parent, 0] and g > heap[parent, 1])):
            break
        heap[i, 0], heap[i, 1], heap[i, 2] = heap[parent, 0], heap[parent, 1], heap[parent, 2]
        records[int(heap[i, 2]), _LINK] = i
        i = parent
    heap[i, 0], heap[i, 1], heap[i, 2] = f, g, state
    records[state, _LINK] = i


@numba.njit(cache=True)
def _pop(heap, records, size):
    """Remove the first of `size` > 0 entries; returns its state."""
    top = int(heap[0, 2])
    size -= 1
    if size > 0:
        f, g, state = heap[size, 0], heap[size, 1], heap[size, 2]
        i = 0
        while True:
            child = 2 * i + 1
            if child >= size:
                break
            if child + 1 < size and _before(heap, child + 1, heap[child, 0], heap[child, 1]):
                child += 1
            if not _before(heap, child, f, g):
                break
            heap[i, 0], heap[i, 1], heap[i, 2] = heap[child, 0], heap[child, 1], heap[child, 2]
            records[int(heap[i, 2]), _LINK] = i
            i = child
        heap[i, 0], heap[i, 1], heap[i, 2] = f, g, state
        records[int(state), _LINK] = i
    return top


@numba.njit(cache=True, inline='always')
def _brick_of(i, j, k, bricks_shape):
    return ((i >> BRICK_BITS) * bricks_shape[1] + (j >> BRICK_BITS)) * bricks_shape[2] + \
        (k >> BRICK_BITS)


@numba.njit(cache=True, inline='always')
def _local_of(i, j, k):
    return (((i & _LOCAL_MASK) << BRICK_BITS) | (j & _LOCAL_MASK)) << BRICK_BITS | \
        (k & _LOCAL_MASK)


@numba.njit(cache=True)
def _state_of(i, j, k, bricks_shape, brick_table, brick_ids, records, counters):
    """The state index of padded voxel (i, j, k), allocating its brick on first touch (the
    caller made sure a free brick remains)."""
    brick = _brick_of(i, j, k, bricks_shape)
    used = brick_table[brick]
    if used < 0:
        used = counters[BRICKS_USED]
        counters[BRICKS_USED] += 1
        brick_table[brick] = used
        brick_ids[used] = brick
        records[used * BRICK_VOXELS:(used + 1) * BRICK_VOXELS, _LINK] = _UNSEEN
    return used * BRICK_VOXELS + _local_of(i, j, k)


@numba.njit(cache=True, inline='always')
def _voxel_of(state, bricks_shape, brick_ids):
    """Padded (i, j, k) of a state index."""
    brick = brick_ids[state >> (3 * BRICK_BITS)]
    local = state & (BRICK_VOXELS - 1)
    i = (brick // (bricks_shape[1] * bricks_shape[2])) << BRICK_BITS | \
        (local >> (2 * BRICK_BITS))
    j = ((brick // bricks_shape[2]) % bricks_shape[1]) << BRICK_BITS | \
        ((local >> BRICK_BITS) & _LOCAL_MASK)
    k = (brick % bricks_shape[2]) << BRICK_BITS | (local & _LOCAL_MASK)
    return i, j, k


@numba.njit(cache=True, inline='always')
def _estimate(heuristic, m1, m2, m3, i, j, k, goal):
    if heuristic == HEURISTIC_NONE:
        return _cost(m1, m2, m3)
    h1, h2, h3 = _octile_counts(i - goal[0], j - goal[1], k - goal[2])
    return _cost(m1 + h1, m2 + h2, m3 + h3)


@numba.njit(cache=True)
def _search(occupied, padded_shape, start, goal, heuristic, bricks_shape, brick_table,
            brick_ids, records, came_by, heap, counters):
    """Best-first search from padded voxel `start` (3,) to `goal` (3,) on the flat padded grid
    `occupied`, resumable: every piece of state is in the arrays, and the search returns
    GROW_HEAP or GROW_BRICKS (before expanding a node) when the heap or the brick pool may not
    hold what the next expansion adds; the caller grows that array and calls again. FOUND
    (counters[GOAL_STATE] is the goal's state) or UNREACHABLE when done.

    The open list is a binary heap of (estimate, cost so far, state) rows with decrease-key
    (a state's LINK is its row), so each open state is in it once."""
    ny, nz = padded_shape[1], padded_shape[2]
    _, _, steps = neighbour_offsets(padded_shape)
    masks = move_masks(steps)
    moved = np.abs(steps).sum(axis=1)
    # State offset of each move within a brick, for voxels whose neighbours all share it.
    local_steps = (steps[:, 0] * BRICK_EDGE + steps[:, 1]) * BRICK_EDGE + steps[:, 2]
    size = counters[HEAP_SIZE]
    if size == 0 and counters[EXPANDED] == 0:
        first = _state_of(start[0], start[1], start[2], bricks_shape, brick_table, brick_ids,
                          records, counters)
        records[first, 0] = records[first, 1] = records[first, 2] = 0
        _sift_up(heap, records, 0,
                 _estimate(heuristic, 0, 0, 0, start[0], start[1], start[2], goal), 0.0, first)
        size = 1
    while size > 0:
        if size + 26 > heap.shape[0]:
            counters[HEAP_SIZE] = size
            return GROW_HEAP
        if counters[BRICKS_USED] + 8 > brick_ids.size:  # 26 neighbours span <= 8 bricks
            counters[HEAP_SIZE] = size
            return GROW_BRICKS
        state = _pop(heap, records, size)
        size -= 1
        records[state, _LINK] = _CLOSED
        counters[EXPANDED] += 1
        i, j, k = _voxel_of(state, bricks_shape, brick_ids)
        if i == goal[0] and j == goal[1] and k == goal[2]:
            counters[HEAP_SIZE] = size
            counters[GOAL_STATE] = state
            return FOUND
        around = _occupied_around(occupied, (i * ny + j) * nz + k, ny, nz)
        inside = ((i + 1) & _LOCAL_MASK) > 1 and ((j + 1) & _LOCAL_MASK) > 1 and \
            ((k + 1) & _LOCAL_MASK) > 1
        n1, n2, n3 = records[state, 0], records[state, 1], records[state, 2]
        for d in range(26):
            if around & masks[d]:
                continue
            ni, nj, nk = i + steps[d, 0], j + steps[d, 1], k + steps[d, 2]
            if inside:
                neighbour = state + local_steps[d]
            else:
                neighbour = _state_of(ni, nj, nk, bricks_shape, brick_table, brick_ids,
                                      records, counters)
            link = records[neighbour, _LINK]
            if link == _CLOSED:
                continue
            m1, m2, m3 = n1 + (moved[d] == 1), n2 + (moved[d] == 2), n3 + (moved[d] == 3)
            cost = _cost(m1, m2, m3)
            if link != _UNSEEN and not cost < _cost(records[neighbour, 0],
                                                    records[neighbour, 1],
                                                    records[neighbour, 2]):
                continue
            records[neighbour, 0], records[neighbour, 1], records[neighbour, 2] = m1, m2, m3
            came_by[neighbour] = d
            estimate = _estimate(heuristic, m1, m2, m3, ni, nj, nk, goal)
            if link != _UNSEEN:
                _sift_up(heap, records, link, estimate, cost, neighbour)
            else:
                _sift_up(heap, records, size, estimate, cost, neighbour)
                size += 1
    counters[HEAP_SIZE] = 0
    return UNREACHABLE


@numba.njit(cache=True)
def _trace_back(start, goal_state, padded_shape, bricks_shape, brick_table, brick_ids, came_by):
    """The flat padded indices of the path start..goal, from each node's entry direction."""
    ny, nz = padded_shape[1], padded_shape[2]
    _, _, steps = neighbour_offsets(padded_shape)
    length = 1
    state = goal_state
    i, j, k = _voxel_of(state, bricks_shape, brick_ids)
    while not (i == start[0] and j == start[1] and k == start[2]):
        d = came_by[state]
        i, j, k = i - steps[d, 0], j - steps[d, 1], k - steps[d, 2]
        state = brick_table[_brick_of(i, j, k, bricks_shape)] * BRICK_VOXELS + \
            _local_of(i, j, k)
        length += 1
    path = np.empty(length, dtype=np.int64)
    state = goal_state
    i, j, k = _voxel_of(state, bricks_shape, brick_ids)
    for n in range(length - 1, -1, -1):
        path[n] = (i * ny + j) * nz + k
        if n > 0:
            d = came_by[state]
            i, j, k = i - steps[d, 0], j - steps[d, 1], k - steps[d, 2]
            state = brick_table[_brick_of(i, j, k, bricks_shape)] * BRICK_VOXELS + \
                _local_of(i, j, k)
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
    bricks_shape = (padded_shape + BRICK_EDGE - 1) // BRICK_EDGE
    brick_table = np.full(int(np.prod(bricks_shape)), -1, dtype=np.int32)
    brick_ids = np.empty(_INITIAL_BRICKS, dtype=np.int64)
    records = np.empty((_INITIAL_BRICKS * BRICK_VOXELS, 4), dtype=np.int32)
    came_by = np.empty(_INITIAL_BRICKS * BRICK_VOXELS, dtype=np.uint8)
    heap = np.empty((_INITIAL_HEAP, 3))
    counters = np.zeros(4, dtype=np.int64)
    while True:
        status = _search(occupied, padded_shape, start, goal, heuristic, bricks_shape,
                         brick_table, brick_ids, records, came_by, heap, counters)
        if status == GROW_HEAP:
            heap = _grown(heap, heap.shape[0])
        elif status == GROW_BRICKS:
            bricks = brick_ids.size
            brick_ids = _grown(brick_ids, bricks)
            records, came_by = (_grown(a, bricks * BRICK_VOXELS) for a in (records, came_by))
        else:
            break
    memory = (brick_table.nbytes + counters[BRICKS_USED] * BRICK_VOXELS * STATE_BYTES_PER_VOXEL
              + heap.nbytes)
    if status == UNREACHABLE:
        return np.empty(0, dtype=np.int64), int(counters[EXPANDED]), np.inf, int(memory)
    goal_state = counters[GOAL_STATE]
    path = _trace_back(start, goal_state, padded_shape, bricks_shape, brick_table, brick_ids,
                       came_by)
    cost = _cost(*(int(n) for n in records[goal_state, :3]))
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
