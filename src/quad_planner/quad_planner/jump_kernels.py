"""Jump point search on the planner's graph: the compiled search (numba, cached; no rclpy).

The same graph as kernels.grid_search (26-connected voxel centres of the padded grid, a move
allowed when the whole box it spans is free, Euclidean costs), the same heuristic (3-D octile)
and open list, but the search expands jump points only. From a voxel entered by move D it looks
at its natural successors and its forced ones (quad_planner.jump_rules, which also says why that
keeps the path costs); between two voxels that have forced successors it scans instead of
searching:

- a face scan goes along its move until the move is blocked (nothing found), it reaches the goal
  or a voxel with a forced successor (a jump point);
- an edge scan steps along its diagonal and, at each voxel, runs the face scans of its two
  components; a voxel where one of them finds something is a jump point;
- a corner scan does the same with its three faces and three edge diagonals.

Face scans read a bit index of the map (build_index): per axis, whether the 3 x 3 cross-section of
free and occupied voxels around a voxel differs from the next one's along the axis. Where it does
not, the voxel has no forced successor for a face move along that axis (checked for every
neighbourhood in the tests) and its centre is free, so a face scan skips to the next set bit, 64
voxels a word, and evaluates the rules only there. Edge and corner scans step voxel by voxel,
carrying the 3 x 3 x 3 neighbourhood as a 27-bit mask (bits as kernels.move_masks) updated from
the voxels entering it, and evaluate the rules where a voxel that can force a successor
(jump_rules.tables' screen) is occupied.

A voxel reached by several moves at the same (exact, integer-counted) cost keeps the set of them
and expands the successors of each; one reached by another such move after its expansion is
expanded again for that move. Path costs are those of Dijkstra on the graph. Expanded nodes are
jump points expanded (again: counted again); cells scanned are the voxels all scans passed.

The scan kernels are compiled without numba's reference counting (_nrt=False: they allocate
nothing): a call with array arguments would otherwise cost two atomic operations per array, and
there are millions of calls on a large world.
"""
import functools

import numba
import numpy as np
from numba.cpython.unsafe.numbers import leading_zeros, trailing_zeros

from quad_planner import jump_rules, open_list
from quad_planner.kernels import (_cost, _occupied_around, _octile_counts, move_masks,
                                  neighbour_offsets)

STATE_BYTES = 3 * 4 + 4 + 8 + 8 + 4 + 8
"""A jump point's state: move counts (int32 x 3), open-list link (int32), arrival and expanded
moves (int64 each), parent (int32), voxel (int64): 44 B; the hash table adds two int32 entries."""
HEAP_ENTRY_BYTES = open_list.ENTRY_BYTES
_UNSEEN = -1
_CLOSED = -2
_START = np.int64(1) << 26
"""The start's 'arrival': every allowed move is a successor."""

FOUND, UNREACHABLE, GROW = 0, 1, 2
# counters[...]
HEAP_SIZE, USED, EXPANDED, GOAL_STATE, SCANNED = 0, 1, 2, 3, 4

# Columns of the per-move table (int64, one row per move d, kernels.neighbour_offsets' order).
OFFSET, MASK, CLASS, KEEP, SHIFT, SCREEN, NATURAL, ENTERING, AXIS, SIGN = range(10)
FACES, EDGES, STEP = 10, 13, 16          # 3 columns each
ENTERING_OFFSETS, ENTERING_BITS = 19, 38  # 19 columns each
_COLUMNS = 57
# geometry[...] (int64): the grid, the index and the goal.
NY, NZ, WORDS, BASES, GOAL, GOAL_I = 0, 1, 2, 5, 8, 9  # WORDS, BASES, GOAL_I: 3 entries each

_INITIAL_STATES = 1024
_INITIAL_TABLE_BITS = 12


# -- tables ---------------------------------------------------------------------------------------

@functools.lru_cache(maxsize=1)
def rule_tables():
    """jump_rules.tables(), derived once per process (about 0.1 s)."""
    return jump_rules.tables()


def move_table(padded_shape) -> np.ndarray:
    """The per-move table of a padded grid's shape (built once per shape, read-only)."""
    return _move_table(tuple(int(n) for n in padded_shape))


@functools.lru_cache(maxsize=8)
def _move_table(padded_shape: tuple) -> np.ndarray:
    """(26, _COLUMNS) int64: per move, its flat offset, move mask, class, how the 27-bit
    neighbourhood mask follows a step along it (KEEP: the bits that stay, at their new place;
    SHIFT: how far they move, mask >> shift, negative <<; ENTERING: how many voxels enter,
    their flat offsets from the new voxel and their bits), the rules' SCREEN and NATURAL
    successors, its AXIS and SIGN (face moves; -1 and 0 otherwise), its FACES and EDGES (the
    face moves and edge diagonals among its natural successors other than itself, -1 padded)
    and its STEP (3,)."""
    ny, nz = int(padded_shape[1]), int(padded_shape[2])
    offsets, _, steps = neighbour_offsets(np.asarray(padded_shape, dtype=np.int64))
    natural, _, _, screen = rule_tables()
    table = np.full((26, _COLUMNS), 0, dtype=np.int64)
    table[:, OFFSET] = offsets
    table[:, MASK] = move_masks(steps)
    table[:, CLASS] = np.abs(steps).sum(axis=1)
    table[:, SCREEN] = screen
    table[:, NATURAL] = natural
    table[:, STEP:STEP + 3] = steps
    for d, step in enumerate(steps):
        table[d, SHIFT] = step[0] * 9 + step[1] * 3 + step[2]
        count = 0
        for offset in np.ndindex(3, 3, 3):
            offset = np.array(offset) - 1
            bit = jump_rules.bit(offset)
            if np.abs(offset + step).max() <= 1:  # it was in the previous neighbourhood
                table[d, KEEP] |= np.int64(1) << bit
            else:
                table[d, ENTERING_OFFSETS + count] = (offset[0] * ny + offset[1]) * nz + \
                    offset[2]
                table[d, ENTERING_BITS + count] = bit
                count += 1
        table[d, ENTERING] = count
        table[d, AXIS] = int(np.flatnonzero(step)[0]) if table[d, CLASS] == 1 else -1
        table[d, SIGN] = int(step.sum()) if table[d, CLASS] == 1 else 0
        subs = [s for s in range(26) if natural[d] >> s & 1 and s != d]
        faces = [s for s in subs if np.abs(steps[s]).sum() == 1]
        edges = [s for s in subs if np.abs(steps[s]).sum() == 2]
        table[d, FACES:FACES + 3] = faces + [-1] * (3 - len(faces))
        table[d, EDGES:EDGES + 3] = edges + [-1] * (3 - len(edges))
    table.flags.writeable = False
    return table


# -- the index of cross-section changes -----------------------------------------------------------

@numba.njit(cache=True)
def _changes(occupied, words):
    """Per axis, bit c of a row along it: whether voxel c and voxel c + 1 differ (the last
    voxel of a row always counts as differing). Rows along x are indexed j * nz + k, along y
    i * nz + k, along z i * ny + j; `words` (3,) per row."""
    nx, ny, nz = occupied.shape
    along_x = np.zeros(ny * nz * words[0], dtype=np.uint64)
    along_y = np.zeros(nx * nz * words[1], dtype=np.uint64)
    along_z = np.zeros(nx * ny * words[2], dtype=np.uint64)
    one = np.uint64(1)
    for i in range(nx):
        bit_i = one << np.uint64(i & 63)
        for j in range(ny):
            bit_j = one << np.uint64(j & 63)
            row_z = (i * ny + j) * words[2]
            word = np.uint64(0)
            for k in range(nz):
                here = occupied[i, j, k]
                if k == nz - 1 or here != occupied[i, j, k + 1]:
                    word |= one << np.uint64(k & 63)
                if k & 63 == 63 or k == nz - 1:
                    along_z[row_z + (k >> 6)] = word
                    word = np.uint64(0)
                if i == nx - 1 or here != occupied[i + 1, j, k]:
                    along_x[(j * nz + k) * words[0] + (i >> 6)] |= bit_i
                if j == ny - 1 or here != occupied[i, j + 1, k]:
                    along_y[(i * nz + k) * words[1] + (j >> 6)] |= bit_j
    return along_x, along_y, along_z


@numba.njit(cache=True)
def _dilate(changes, rows_u, rows_v, words, out):
    """out[row (u, v)] = OR of changes over rows (u + du, v + dv), du, dv in -1..1 (inside the
    grid): a change anywhere in the 3 x 3 cross-section."""
    for u in range(rows_u):
        for v in range(rows_v):
            base = (u * rows_v + v) * words
            for du in range(max(u - 1, 0), min(u + 2, rows_u)):
                for dv in range(max(v - 1, 0), min(v + 2, rows_v)):
                    other = (du * rows_v + dv) * words
                    for w in range(words):
                        out[base + w] |= changes[other + w]


def build_index(padded_occupied: np.ndarray) -> tuple:
    """The jump index of a padded grid: (index (uint64, the three axes' rows one after the
    other), words (3,) per row, bases (3,) where each axis' rows start). Bit c of the row of
    (j, k) along x says that the 3 x 3 cross-sections (y, z around j, k) at x = c and c + 1
    differ; likewise along y (rows (i, k)) and z (rows (i, j)). 3 bits per voxel."""
    occupied = np.ascontiguousarray(padded_occupied, dtype=np.bool_)
    nx, ny, nz = occupied.shape
    words = np.array([(n + 63) // 64 for n in (nx, ny, nz)], dtype=np.int64)
    rows = np.array([ny * nz, nx * nz, nx * ny], dtype=np.int64)
    sizes = rows * words
    bases = np.concatenate(([0], np.cumsum(sizes)[:2])).astype(np.int64)
    index = np.zeros(int(sizes.sum()), dtype=np.uint64)
    changes = _changes(occupied, words)
    for axis, (rows_u, rows_v) in enumerate(((ny, nz), (nx, nz), (nx, ny))):
        _dilate(changes[axis], rows_u, rows_v, int(words[axis]),
                index[bases[axis]:bases[axis] + sizes[axis]])
    return index, words, bases


@numba.njit(cache=True)
def _recompute(occupied, index, words, bases, axis, first, last):
    """Set the index bits of `axis` for the rows (u, v) and positions c inside the inclusive
    box first..last (padded (c, u, v) order, inside the grid) from `occupied` again."""
    shape = occupied.shape
    one = np.uint64(1)
    rows_v = shape[2] if axis < 2 else shape[1]
    for u in range(first[1], last[1] + 1):
        for v in range(first[2], last[2] + 1):
            base = bases[axis] + (u * rows_v + v) * words[axis]
            for c in range(first[0], last[0] + 1):
                bit = one << np.uint64(c & 63)
                differs = c == shape[axis] - 1
                for du in range(max(u - 1, 0), min(u + 2, shape[1 if axis == 0 else 0])):
                    for dv in range(max(v - 1, 0), min(v + 2, rows_v)):
                        if differs:
                            break
                        if axis == 0:
                            differs = occupied[c, du, dv] != occupied[c + 1, du, dv]
                        elif axis == 1:
                            differs = occupied[du, c, dv] != occupied[du, c + 1, dv]
                        else:
                            differs = occupied[du, dv, c] != occupied[du, dv, c + 1]
                if differs:
                    index[base + (c >> 6)] |= bit
                else:
                    index[base + (c >> 6)] &= ~bit


def updated_index(index: tuple, padded_occupied: np.ndarray, regions) -> tuple:
    """The index of `padded_occupied`, the grid of `index` with only the voxels of `regions`
    changed ([(first, last)] inclusive unpadded boxes, as OccupancyMap.update_regions lists
    them): a copy whose bits that can depend on those voxels are computed again (a voxel's
    change reaches the bits at it and before it along each axis, in its 3 x 3 cross-section).
    Equal to build_index(padded_occupied)."""
    bits, words, bases = index
    bits = bits.copy()
    shape = np.array(padded_occupied.shape)
    for first, last in regions:
        first, last = np.asarray(first) + 1, np.asarray(last) + 1  # padded
        for axis in range(3):
            across = [a for a in range(3) if a != axis]
            low = np.array([first[axis] - 1, *(first[a] - 1 for a in across)])
            high = np.array([last[axis], *(last[a] + 1 for a in across)])
            extent = shape[[axis, *across]] - 1
            _recompute(padded_occupied, bits, words, bases, axis,
                       np.clip(low, 0, extent).astype(np.int64),
                       np.clip(high, 0, extent).astype(np.int64))
    return bits, words, bases


# -- scans ----------------------------------------------------------------------------------------

@numba.njit(cache=True, _nrt=False)
def _forced(mask, arrival, table, first, alternatives):
    """Bits of the forced successors of a voxel entered by move `arrival`, its neighbourhood
    `mask`: the allowed non-natural moves none of whose alternatives is free."""
    forced = np.int64(0)
    for s in range(26):
        low, high = first[arrival, s], first[arrival, s + 1]
        if low == high or mask & table[s, MASK]:
            continue  # natural, or not allowed
        pruned = False
        for a in range(low, high):
            if mask & alternatives[a] == 0:
                pruned = True
                break
        if not pruned:
            forced |= np.int64(1) << s
    return forced


@numba.njit(cache=True, _nrt=False)
def _step_mask(mask, d, node, occupied, table):
    """The neighbourhood mask of `node` (just reached by move d) from the previous voxel's."""
    shift = table[d, SHIFT]
    if shift > 0:
        mask = (mask >> shift) & table[d, KEEP]
    else:
        mask = (mask << -shift) & table[d, KEEP]
    for e in range(table[d, ENTERING]):
        if occupied[node + table[d, ENTERING_OFFSETS + e]]:
            mask |= np.int64(1) << table[d, ENTERING_BITS + e]
    return mask


@numba.njit(cache=True, _nrt=False)
def _next_change(index, base, c):
    """The first bit >= c set in the row at `base` (one exists: a row's last bit is set)."""
    w = c >> 6
    word = index[base + w] & (np.uint64(0xFFFFFFFFFFFFFFFF) << np.uint64(c & 63))
    while word == 0:
        w += 1
        word = index[base + w]
    return (w << 6) + np.int64(trailing_zeros(word))


@numba.njit(cache=True, _nrt=False)
def _previous_change(index, base, c):
    """The last bit <= c >= 0 set in the row at `base` (one exists: bit 0 is set next to a
    free voxel 1, the border being occupied)."""
    w = c >> 6
    word = index[base + w] & (np.uint64(0xFFFFFFFFFFFFFFFF) >> np.uint64(63 - (c & 63)))
    while word == 0:
        w -= 1
        word = index[base + w]
    return (w << 6) + 63 - np.int64(leading_zeros(word))


@numba.njit(cache=True, _nrt=False)
def _scan_face(node, i, j, k, d, occupied, table, first, alternatives, index, geometry):
    """Scan from padded voxel `node` = (i, j, k) along face move d: (jump point or -1, voxels
    passed)."""
    ny, nz = geometry[NY], geometry[NZ]
    axis, sign = table[d, AXIS], table[d, SIGN]
    if axis == 0:
        at, base = i, geometry[BASES] + (j * nz + k) * geometry[WORDS]
        on_goal_row = j == geometry[GOAL_I + 1] and k == geometry[GOAL_I + 2]
    elif axis == 1:
        at, base = j, geometry[BASES + 1] + (i * nz + k) * geometry[WORDS + 1]
        on_goal_row = i == geometry[GOAL_I] and k == geometry[GOAL_I + 2]
    else:
        at, base = k, geometry[BASES + 2] + (i * ny + j) * geometry[WORDS + 2]
        on_goal_row = i == geometry[GOAL_I] and j == geometry[GOAL_I + 1]
    goal_at = geometry[GOAL_I + axis]
    start = at
    while True:
        # The next voxel whose cross-section differs from the one before it along the scan.
        if sign > 0:
            at = _next_change(index, base, at) + 1
            if on_goal_row and start < goal_at <= at:
                return geometry[GOAL], goal_at - start
        else:
            at = _previous_change(index, base, at - 1)
            if on_goal_row and at <= goal_at < start:
                return geometry[GOAL], start - goal_at
        passed = (at - start) * sign
        reached = node + passed * table[d, OFFSET]
        if occupied[reached]:
            return -1, passed - 1
        mask = _occupied_around(occupied, reached, ny, nz)
        if _forced(mask, d, table, first, alternatives) != 0:
            return reached, passed


@numba.njit(cache=True, _nrt=False)
def _is_jump_point(mask, d, table, first, alternatives):
    return mask & table[d, SCREEN] != 0 and _forced(mask, d, table, first, alternatives) != 0


@numba.njit(cache=True, _nrt=False)
def _scan_edge(node, mask, i, j, k, d, occupied, table, first, alternatives, index, geometry,
               scanned):
    """Scan from `node` = (i, j, k) (neighbourhood `mask`) along edge move d, running the face
    scans of its components at each voxel: (jump point or -1, voxels passed along d). Adds the
    voxels the face scans pass to scanned[0]."""
    steps = 0
    while True:
        if mask & table[d, MASK]:
            return -1, steps
        node += table[d, OFFSET]
        i, j, k = i + table[d, STEP], j + table[d, STEP + 1], k + table[d, STEP + 2]
        steps += 1
        mask = _step_mask(mask, d, node, occupied, table)
        if node == geometry[GOAL] or _is_jump_point(mask, d, table, first, alternatives):
            return node, steps
        for f in range(2):
            found, passed = _scan_face(node, i, j, k, table[d, FACES + f], occupied, table,
                                       first, alternatives, index, geometry)
            scanned[0] += passed
            if found >= 0:
                return node, steps


@numba.njit(cache=True, _nrt=False)
def _scan_corner(node, mask, i, j, k, d, occupied, table, first, alternatives, index, geometry,
                 scanned):
    """Scan along corner move d, running the scans of its three faces and three edge diagonals
    at each voxel: (jump point or -1, voxels passed along d)."""
    steps = 0
    while True:
        if mask & table[d, MASK]:
            return -1, steps
        node += table[d, OFFSET]
        i, j, k = i + table[d, STEP], j + table[d, STEP + 1], k + table[d, STEP + 2]
        steps += 1
        mask = _step_mask(mask, d, node, occupied, table)
        if node == geometry[GOAL] or _is_jump_point(mask, d, table, first, alternatives):
            return node, steps
        for f in range(3):
            found, passed = _scan_face(node, i, j, k, table[d, FACES + f], occupied, table,
                                       first, alternatives, index, geometry)
            scanned[0] += passed
            if found >= 0:
                return node, steps
        for e in range(3):
            found, passed = _scan_edge(node, mask, i, j, k, table[d, EDGES + e], occupied,
                                       table, first, alternatives, index, geometry, scanned)
            scanned[0] += passed
            if found >= 0:
                return node, steps


@numba.njit(cache=True, _nrt=False)
def _scan(node, mask, i, j, k, d, occupied, table, first, alternatives, index, geometry,
          scanned):
    """The scan of move d's class from `node`: (jump point or -1, voxels passed along d)."""
    if table[d, CLASS] == 1:
        found, passed = _scan_face(node, i, j, k, d, occupied, table, first, alternatives,
                                   index, geometry)
    elif table[d, CLASS] == 2:
        found, passed = _scan_edge(node, mask, i, j, k, d, occupied, table, first,
                                   alternatives, index, geometry, scanned)
    else:
        found, passed = _scan_corner(node, mask, i, j, k, d, occupied, table, first,
                                     alternatives, index, geometry, scanned)
    scanned[0] += passed
    return found, passed


# -- the states: a hash table of the jump points reached ------------------------------------------

@numba.njit(cache=True, inline='always')
def _hash(node, bits):
    return (np.uint64(node) * np.uint64(0x9E3779B97F4A7C15)) >> np.uint64(64 - bits)


@numba.njit(cache=True, _nrt=False)
def _state_of(node, table, bits, voxels, used):
    """(state of voxel `node`, whether it is new): its state in the hash table, or the next
    free one (the caller made sure the table has room)."""
    slot = np.int64(_hash(node, bits))
    size_mask = table.size - 1
    while True:
        state = table[slot]
        if state < 0:
            table[slot] = used
            voxels[used] = node
            return np.int64(used), True
        if voxels[state] == node:
            return np.int64(state), False
        slot = (slot + 1) & size_mask


@numba.njit(cache=True)
def rehash(hash_table, bits, voxels, used):
    """Fill the empty hash table (2^bits entries) with the first `used` states."""
    size_mask = hash_table.size - 1
    for state in range(used):
        slot = np.int64(_hash(voxels[state], bits))
        while hash_table[slot] >= 0:
            slot = (slot + 1) & size_mask
        hash_table[slot] = state


# -- the search -----------------------------------------------------------------------------------

@numba.njit(cache=True)
def _search(occupied, start, goal, table, first, alternatives, index, geometry, hash_table,
            bits, voxels, counts, link, arrivals, expanded_moves, parents, estimates, costs,
            items, counters):
    """A* over jump points from flat padded voxel `start` to `goal`, resumable as
    kernels._search: GROW when the heap, the states or the hash table may not hold what the
    next expansion adds; FOUND (counters[GOAL_STATE]) or UNREACHABLE."""
    ny, nz = geometry[NY], geometry[NZ]
    gi, gj, gk = geometry[GOAL_I], geometry[GOAL_I + 1], geometry[GOAL_I + 2]
    size, used, expanded = counters[HEAP_SIZE], counters[USED], counters[EXPANDED]
    scanned = counters[SCANNED:SCANNED + 1]
    if size == 0 and expanded == 0:
        state, _ = _state_of(start, hash_table, bits, voxels, used)
        used += 1
        counts[state, 0] = counts[state, 1] = counts[state, 2] = 0
        arrivals[state], expanded_moves[state], parents[state] = _START, 0, -1
        h1, h2, h3 = _octile_counts(start // (ny * nz) - gi, (start // nz) % ny - gj,
                                    start % nz - gk)
        open_list.sift_up(estimates, costs, items, link, 0, _cost(h1, h2, h3), 0.0, state)
        size = 1
    while size > 0:
        if size + 26 > items.size or used + 26 > voxels.size or \
                2 * (used + 26) > hash_table.size:
            counters[HEAP_SIZE], counters[USED], counters[EXPANDED] = size, used, expanded
            return GROW
        state = open_list.pop(estimates, costs, items, link, size)
        size -= 1
        link[state] = _CLOSED
        moves = arrivals[state] & ~expanded_moves[state]
        expanded_moves[state] |= moves
        expanded += 1
        node = voxels[state]
        if node == goal:
            counters[HEAP_SIZE], counters[USED], counters[EXPANDED] = size, used, expanded
            counters[GOAL_STATE] = state
            return FOUND
        mask = _occupied_around(occupied, node, ny, nz)
        allowed = np.int64(0)
        for d in range(26):
            if mask & table[d, MASK] == 0:
                allowed |= np.int64(1) << d
        successors = allowed
        if not moves & _START:
            successors = 0
            for d in range(26):
                if moves >> d & 1:
                    successors |= table[d, NATURAL] | _forced(mask, d, table, first,
                                                              alternatives)
            successors &= allowed
        i, j, k = node // (ny * nz), (node // nz) % ny, node % nz
        n1, n2, n3 = counts[state, 0], counts[state, 1], counts[state, 2]
        for d in range(26):
            if not successors >> d & 1:
                continue
            found, length = _scan(node, mask, i, j, k, d, occupied, table, first, alternatives,
                                  index, geometry, scanned)
            if found < 0:
                continue
            move_class = table[d, CLASS]
            m1 = n1 + length * (move_class == 1)
            m2 = n2 + length * (move_class == 2)
            m3 = n3 + length * (move_class == 3)
            cost = _cost(m1, m2, m3)
            h1, h2, h3 = _octile_counts(i + length * table[d, STEP] - gi,
                                        j + length * table[d, STEP + 1] - gj,
                                        k + length * table[d, STEP + 2] - gk)
            estimate = _cost(m1 + h1, m2 + h2, m3 + h3)
            arrival = np.int64(1) << d
            other, new = _state_of(found, hash_table, bits, voxels, used)
            row = _UNSEEN
            if new:
                used += 1
            else:
                row = link[other]
                old = _cost(counts[other, 0], counts[other, 1], counts[other, 2])
                if cost == old:  # another cheapest way in: its successors count too
                    if not arrivals[other] & arrival:
                        arrivals[other] |= arrival
                        if row == _CLOSED:  # expanded already: again, for this move
                            open_list.sift_up(estimates, costs, items, link, size, estimate,
                                              cost, other)
                            size += 1
                    continue
                if not cost < old:
                    continue
            counts[other, 0], counts[other, 1], counts[other, 2] = m1, m2, m3
            arrivals[other], expanded_moves[other], parents[other] = arrival, 0, state
            if row >= 0:
                open_list.sift_up(estimates, costs, items, link, row, estimate, cost, other)
            else:
                open_list.sift_up(estimates, costs, items, link, size, estimate, cost, other)
                size += 1
    counters[HEAP_SIZE], counters[USED], counters[EXPANDED] = 0, used, expanded
    return UNREACHABLE


@numba.njit(cache=True)
def _trace_back(goal_state, ny, nz, voxels, parents):
    """The flat padded indices of the path start..goal: the jump points from the goal back by
    their parents, and the straight runs of moves between them."""
    length = 1
    state = goal_state
    while parents[state] >= 0:
        a, b = voxels[parents[state]], voxels[state]
        length += max(abs(a // (ny * nz) - b // (ny * nz)),
                      max(abs((a // nz) % ny - (b // nz) % ny), abs(a % nz - b % nz)))
        state = parents[state]
    path = np.empty(length, dtype=np.int64)
    n = length - 1
    path[n] = voxels[goal_state]
    state = goal_state
    while parents[state] >= 0:
        a, b = voxels[parents[state]], voxels[state]
        step = (np.sign(b // (ny * nz) - a // (ny * nz)) * ny +
                np.sign((b // nz) % ny - (a // nz) % ny)) * nz + np.sign(b % nz - a % nz)
        node = b
        while node != a:
            node -= step
            n -= 1
            path[n] = node
        state = parents[state]
    return path


def _grown(array: np.ndarray, entries: int) -> np.ndarray:
    return np.concatenate((array, np.empty((entries,) + array.shape[1:], dtype=array.dtype)))


def jump_search(occupied, padded_shape, start, goal, index):
    """The cheapest path from padded voxel `start` to `goal` ((3,) int each) on the flat padded
    bool grid `occupied`, by jump point search on its `index` (build_index); the same graph and
    costs as kernels.grid_search. Returns (path as flat padded indices start..goal, empty if
    unreachable; jump points expanded; cost in voxel edges, inf if unreachable; bytes of search
    state; cells scanned)."""
    padded_shape = np.asarray(padded_shape, dtype=np.int64)
    ny, nz = int(padded_shape[1]), int(padded_shape[2])
    start_node, goal_node = ((int(c[0]) * ny + int(c[1])) * nz + int(c[2]) for c in (start, goal))
    _, first, alternatives, _ = rule_tables()
    table = move_table(padded_shape)
    bits_array, words, bases = index
    geometry = np.array([ny, nz, *words, *bases, goal_node, *(int(c) for c in goal)],
                        dtype=np.int64)
    bits = _INITIAL_TABLE_BITS
    hash_table = np.full(1 << bits, -1, dtype=np.int32)
    states = [np.empty(_INITIAL_STATES, dtype=np.int64),       # voxels
              np.empty((_INITIAL_STATES, 3), dtype=np.int32),  # counts
              np.empty(_INITIAL_STATES, dtype=np.int32),       # link
              np.empty(_INITIAL_STATES, dtype=np.int64),       # arrivals
              np.empty(_INITIAL_STATES, dtype=np.int64),       # expanded moves
              np.empty(_INITIAL_STATES, dtype=np.int32)]       # parents
    heap = [np.empty(_INITIAL_STATES), np.empty(_INITIAL_STATES),
            np.empty(_INITIAL_STATES, dtype=np.int64)]
    counters = np.zeros(5, dtype=np.int64)
    while True:
        status = _search(occupied, start_node, goal_node, table, first, alternatives,
                         bits_array, geometry, hash_table, bits, *states, *heap, counters)
        if status != GROW:
            break
        if counters[HEAP_SIZE] + 26 > heap[0].size:
            heap = [_grown(array, array.size) for array in heap]
        if counters[USED] + 26 > states[0].size:
            states = [_grown(array, array.shape[0]) for array in states]
        if 2 * (counters[USED] + 26) > hash_table.size:
            bits += 1
            hash_table = np.full(1 << bits, -1, dtype=np.int32)
            rehash(hash_table, bits, states[0], counters[USED])
    memory = (hash_table.nbytes + states[0].size * STATE_BYTES +
              heap[0].size * HEAP_ENTRY_BYTES)
    scanned = int(counters[SCANNED])
    if status == UNREACHABLE:
        return np.empty(0, dtype=np.int64), int(counters[EXPANDED]), np.inf, memory, scanned
    goal_state = counters[GOAL_STATE]
    path = _trace_back(goal_state, ny, nz, states[0], states[5])
    cost = _cost(*(int(n) for n in states[1][goal_state]))
    return path, int(counters[EXPANDED]), float(cost), int(memory), scanned


def warm_up() -> None:
    """Compile (or load from the on-disk cache) the index build and the jump point search, for
    read-only grids like OccupancyMap.padded_occupied (another specialisation otherwise)."""
    occupied = np.ones((6, 6, 6), dtype=bool)
    occupied[1:-1, 1:-1, 1:-1] = False
    occupied[2, 2, 2] = True
    occupied.flags.writeable = False
    index = build_index(occupied)
    jump_search(occupied.ravel(), occupied.shape, (1, 1, 1), (4, 4, 4), index)
