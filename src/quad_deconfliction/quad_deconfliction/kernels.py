"""The compiled inner loops of the space-time search (numba, cached on disk; no rclpy).

States are (tick, lattice node) flattened as tick * nodes + node. A move takes one tick to one of
the 26 neighbours or waits in place (move 26). The search is A* in time: the cost is the ticks
taken plus `length_weight` times the lattice length flown (so among the plans that arrive
equally early the shortest is taken); the estimate is the fewest moves to the goal on the free
lattice (moves_to_goal: a lower bound of the ticks still needed that knows the walls) or the
wait until the goal is never reserved again, whichever is later, plus the weighted
straight-line length. A state is closed
when it is popped; its parent move is recorded then (lazy deletion: a state may be pushed more
than once, the first pop wins).
"""
import heapq
import math

import numba
import numpy as np

WAIT = 26
"""The move index of waiting in place."""


@numba.njit(cache=True)
def moves_to_goal(move_free, offsets, goal):
    """int64 (nodes,) the fewest moves from each node to `goal` on the free lattice, ignoring
    the other vehicles (a breadth-first search backwards; moves are symmetric), -1 where the
    goal cannot be reached: the search's estimate of the ticks still needed."""
    nodes = move_free.shape[0]
    distance = np.full(nodes, -1, dtype=np.int64)
    queue = np.empty(nodes, dtype=np.int64)
    distance[goal] = 0
    queue[0] = goal
    head, tail = 0, 1
    while head < tail:
        node = queue[head]
        head += 1
        for m in range(26):
            if not move_free[node, m]:
                continue
            neighbour = node + offsets[m]
            if distance[neighbour] < 0:
                distance[neighbour] = distance[node] + 1
                queue[tail] = neighbour
                tail += 1
    return distance


@numba.njit(cache=True)
def _estimate(node, tick, goal, hover_free_from, moves, shape, length_weight):
    nz = shape[2]
    ny = shape[1]
    x, y, z = node // (ny * nz), (node // nz) % ny, node % nz
    gx, gy, gz = goal // (ny * nz), (goal // nz) % ny, goal % nz
    dx, dy, dz = abs(x - gx), abs(y - gy), abs(z - gz)
    wait = hover_free_from[goal] - tick
    return max(moves[node], wait) + length_weight * math.sqrt(dx * dx + dy * dy + dz * dz)


@numba.njit(cache=True)
def space_time_search(move_free, offsets, move_lengths, reserved, hover_free_from, moves,
                      shape, start, goal, max_ticks, max_expansions, length_weight, parents):
    """A* from (tick 0, `start`) to `goal` at a tick from which it is never reserved again.

    move_free        bool (nodes, 27): the move leaves the node to a free neighbour by a free
                     chord (27: waiting, free on every free node)
    offsets          int64 (27,) flat-index offsets of the moves
    move_lengths     float64 (27,) [nodes] their lengths (0 for the wait)
    reserved         bool (ticks, nodes): the node is within another vehicle's envelope around
                     that tick; ticks beyond the last row repeat it (everyone hovers by then)
    hover_free_from  int64 (nodes,) the first tick from which the node is never reserved
    moves            int64 (nodes,) moves_to_goal (-1: the goal is out of reach from there)
    parents          int8 (max_ticks * nodes,), -1 on entry: the move that closed each state
    Returns (goal tick or -1, expansions)."""
    nodes = move_free.shape[0]
    last_row = reserved.shape[0] - 1
    heap = [(_estimate(start, 0, goal, hover_free_from, moves, shape, length_weight), 0.0,
             np.int64(start), np.int64(WAIT))]
    expansions = 0
    while len(heap) > 0 and expansions < max_expansions:
        _, negative_cost, state, move = heapq.heappop(heap)
        if parents[state] >= 0:
            continue
        parents[state] = move
        expansions += 1
        tick, node = state // nodes, state % nodes
        if node == goal and tick >= hover_free_from[goal]:
            return tick, expansions
        following = tick + 1
        if following >= max_ticks:
            continue
        row = min(following, last_row)
        cost = -negative_cost
        for m in range(27):
            if not move_free[node, m]:
                continue
            neighbour = node + offsets[m]
            if reserved[row, neighbour] or moves[neighbour] < 0:
                continue
            successor = following * nodes + neighbour
            if parents[successor] >= 0:
                continue
            successor_cost = cost + 1.0 + length_weight * move_lengths[m]
            estimate = successor_cost + _estimate(neighbour, following, goal, hover_free_from,
                                                  moves, shape, length_weight)
            heapq.heappush(heap, (estimate, -successor_cost, np.int64(successor),
                                  np.int64(m)))
    return -1, expansions


@numba.njit(cache=True)
def mark_envelopes(reserved, last, ticks, points, low, pitch, shape, radii):
    """reserved[tick, node] = True for every lattice node whose position lies strictly inside
    the axis-aligned ellipsoid of `radii` [m] around points[k] [m] at ticks[k], and last[node]
    raised to the latest such tick.

    The node (a, b, c) is at low + (a, b, c) * pitch [m]."""
    ny, nz = shape[1], shape[2]
    for k in range(points.shape[0]):
        box_first = np.empty(3, dtype=np.int64)
        box_last = np.empty(3, dtype=np.int64)
        for axis in range(3):
            box_first[axis] = max(int(math.ceil((points[k, axis] - radii[axis] - low[axis])
                                                / pitch)), 0)
            box_last[axis] = min(int(math.floor((points[k, axis] + radii[axis] - low[axis])
                                                / pitch)), shape[axis] - 1)
        for a in range(box_first[0], box_last[0] + 1):
            u = (low[0] + a * pitch - points[k, 0]) / radii[0]
            for b in range(box_first[1], box_last[1] + 1):
                v = (low[1] + b * pitch - points[k, 1]) / radii[1]
                for c in range(box_first[2], box_last[2] + 1):
                    w = (low[2] + c * pitch - points[k, 2]) / radii[2]
                    if u * u + v * v + w * w < 1.0:
                        node = (a * ny + b) * nz + c
                        reserved[ticks[k], node] = True
                        last[node] = max(last[node], ticks[k])


def warm_up() -> None:
    """Compile (or load from the disk cache) every kernel on a tiny lattice, so that no plan's
    budget pays for it: seconds when they compile, milliseconds from the cache."""
    move_free = np.zeros((2, 27), dtype=np.bool_)
    move_free[:, WAIT] = True
    move_free[0, 13] = move_free[1, 12] = True  # (0, 0, 1) and (0, 0, -1) between two nodes
    offsets = np.zeros(27, dtype=np.int64)
    offsets[13], offsets[12] = 1, -1
    moves = moves_to_goal(move_free, offsets, 1)
    reserved = np.zeros((2, 2), dtype=np.bool_)
    last = np.full(2, -1, dtype=np.int64)
    shape = np.array([1, 1, 2], dtype=np.int64)
    mark_envelopes(reserved, last, np.zeros(1, dtype=np.int64), np.zeros((1, 3)), np.zeros(3),
                   1.0, shape, np.full(3, 0.1))
    space_time_search(move_free, offsets, np.ones(27), reserved, last + 1, moves, shape, 0, 1, 4,
                      100, 0.01, np.full(8, -1, dtype=np.int8))
