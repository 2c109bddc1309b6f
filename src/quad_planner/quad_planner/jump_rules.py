"""The successor rules of jump point search on the planner's graph, derived (no rclpy, no numba).

The graph: the 26 moves of a voxel, each allowed when every voxel of the box it spans is free
(no corner cutting, kernels.move_masks), costing its Euclidean length. A move's class is its
number of non-zero components: 1 face, 2 edge, 3 corner (cost 1, sqrt 2, sqrt 3).

Why pruning is safe. Among all cheapest paths from the start to a voxel, take the one whose
sequence of moves is largest when moves are compared by class (larger first): the "canonical"
path. Look at two consecutive moves of it, D into voxel n (from p = n - D) and then D' (to
q = n + D'). No other path from p to q can be cheaper, or the canonical path would not be a
cheapest one; and no other two-move path p -> x -> q of the same cost can start with a move of a
larger class than D, or swapping it in would give a cheapest path with a larger sequence. So if
such a path exists and is free, the canonical path does not turn from D to D' at n. Searching
only the turns that survive this test therefore still finds a cheapest path to every voxel: the
canonical one (and it costs what Dijkstra's costs).

The rule for a voxel n entered by D, read from the occupancy of its 3 x 3 x 3 neighbourhood:

- natural successors: the moves whose non-zero components are a subset of D's with the same
  signs (D itself, and for a diagonal D its sub-diagonals and faces); in free space nothing else
  survives (tested), which is why scans in free space go straight;
- a forced successor: any other allowed move D' for which every alternative above is blocked.
  The alternatives are looked for inside the neighbourhood (nodes and move boxes): looking only
  there finds fewer of them, which prunes less and stays safe.

The tables below list, for each arrival D and each other move D', the alternatives as bit masks
of the voxels each one needs free (bit (di + 1) * 9 + (dj + 1) * 3 + dk + 1 for the voxel at offset
(di, dj, dk) from n, as kernels.move_masks), reduced to the minimal ones. jump_kernels evaluates
them; tests/quad_planner/test_jump_search.py checks the resulting path costs against scipy's
Dijkstra.
"""
import itertools

import numpy as np

STEPS = np.array([s for s in itertools.product((-1, 0, 1), repeat=3) if any(s)],
                 dtype=np.int64)
"""(26, 3) the moves, in the order of kernels.neighbour_offsets."""
CLASSES = np.abs(STEPS).sum(axis=1)
"""(26,) 1 face, 2 edge, 3 corner."""
_INDEX = {tuple(s): d for d, s in enumerate(STEPS.tolist())}


def bit(offset) -> int:
    """The neighbourhood bit of the voxel at `offset` (3,) from the centre."""
    return int((offset[0] + 1) * 9 + (offset[1] + 1) * 3 + offset[2] + 1)


_MOVES = [tuple(int(v) for v in step) for step in STEPS]


def box_mask(cell, step) -> int:
    """The bits of every voxel of the box the move `step` from `cell` spans, both ends
    included, or -1 when one of them lies outside the neighbourhood."""
    mask = 0
    for corner in itertools.product(*[(0, s) if s else (0,) for s in step]):
        voxel = (cell[0] + corner[0], cell[1] + corner[1], cell[2] + corner[2])
        if max(abs(v) for v in voxel) > 1:
            return -1
        mask |= 1 << bit(voxel)
    return mask


def natural_mask(arrival: int) -> int:
    """Bits (over the 26 moves) of the natural successors of a voxel entered by move
    `arrival`: the moves whose non-zero components are a subset of its own."""
    step = STEPS[arrival]
    mask = 0
    for d, other in enumerate(STEPS):
        if np.all((other == 0) | (other == step)):
            mask |= 1 << d
    return mask


def _paths(start, max_moves: int) -> dict:
    """Every path of 1..max_moves moves from `start` inside the neighbourhood that avoids its
    centre, by end voxel: [(moves per class (3,), bits of the voxels it needs, first move)].
    Beyond two moves only face moves are followed: no longer path is cheaper than two corner
    moves (2 sqrt 3), the dearest turn."""
    by_end = {}
    frontier = [(tuple(start), (0, 0, 0), 0, -1)]
    for moves in range(max_moves):
        grown = []
        for end, counts, mask, first in frontier:
            for d, step in enumerate(_MOVES):
                target = (end[0] + step[0], end[1] + step[1], end[2] + step[2])
                box = box_mask(end, step)
                if box < 0 or target == (0, 0, 0):
                    continue
                moved = list(counts)
                moved[CLASSES[d] - 1] += 1
                path = (target, tuple(moved), mask | box, d if first < 0 else first)
                grown.append(path)
                by_end.setdefault(target, []).append(path[1:])
        frontier = grown if moves == 0 else \
            [path for path in grown if path[1][1] == path[1][2] == 0]
    return by_end


def _cost(counts) -> float:
    return counts[0] + counts[1] * np.sqrt(2.0) + counts[2] * np.sqrt(3.0)


def _minimal(masks) -> list:
    """The masks of `masks` that contain no other one (a path needing more voxels free is
    redundant: the one needing fewer is free whenever it is)."""
    masks = sorted(set(masks), key=lambda m: bin(m).count('1'))
    kept = []
    for mask in masks:
        if not any(mask & k == k for k in kept):
            kept.append(mask)
    return kept


def alternatives(arrival: int, successor: int, paths=None) -> list:
    """Bit masks of the alternatives that prune the turn from move `arrival` into the centre to
    move `successor` out of it: paths from the voxel before to the voxel after, avoiding the
    centre, cheaper, or as cheap in two moves the first of a larger class than `arrival`.
    `paths`: _paths from the voxel before, if already enumerated."""
    before = tuple(-STEPS[arrival])
    if _MOVES[successor] == before:  # straight back: staying at p is cheaper
        return [1 << bit(before)]
    if paths is None:
        paths = _paths(before, 3)
    turn = [0, 0, 0]
    turn[CLASSES[arrival] - 1] += 1
    turn[CLASSES[successor] - 1] += 1
    limit = _cost(turn)
    found = []
    for counts, mask, first in paths.get(_MOVES[successor], ()):
        cost = _cost(counts)
        if cost < limit - 1e-9:
            found.append(mask)
        elif abs(cost - limit) < 1e-9 and sum(counts) == 2 and \
                CLASSES[first] > CLASSES[arrival]:
            found.append(mask)
    return _minimal(found)


def tables():
    """The rules as arrays for the compiled search:

    - natural (26,) int64: bits of each arrival's natural successors;
    - first (26, 27) int64: alternatives of (arrival, successor) are masks[first[a, s]:
      first[a, s + 1]] (none for natural successors);
    - masks (m,) int64: the alternatives' voxel bits;
    - screen (26,) int64: for each arrival, voxels one of which is occupied whenever some
      successor is forced (the union of one alternative per successor, less the successor's own
      box, which must be free for the move to be allowed): a voxel whose neighbourhood has none
      of them occupied has no forced successor, without evaluating the rules.
    """
    natural = np.array([natural_mask(a) for a in range(26)], dtype=np.int64)
    first = np.zeros((26, 27), dtype=np.int64)
    masks = []
    screen = np.zeros(26, dtype=np.int64)
    for a in range(26):
        paths = _paths(tuple(-STEPS[a]), 3)
        for s in range(26):
            first[a, s] = len(masks)
            if natural[a] >> s & 1:
                continue
            found = alternatives(a, s, paths)
            if not found:
                raise AssertionError(f'move {STEPS[s]} after {STEPS[a]} has no alternative: '
                                     'it would be forced in free space')
            masks += found
            own = box_mask((0, 0, 0), STEPS[s])
            screen[a] |= min(found, key=lambda m: bin(m & ~own).count('1')) & ~own
        first[a, 26] = len(masks)
    return natural, first, np.array(masks, dtype=np.int64), screen
