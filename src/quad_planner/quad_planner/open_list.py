"""The open list of the compiled searches: a binary heap with decrease-key (numba, no rclpy).

Entries are (estimate, cost so far, item) in three parallel 1-D arrays (`estimates`, `costs`,
`items`); `rows[item]` is the item's row in the heap, kept up to date on every move, so that an
item already open is moved up in place (decrease-key) instead of being pushed again and each
open item is in the heap once. Order: lower estimate first; among equal estimates the larger cost
so far (the deeper entry), which on open ground follows one of the many equal-cost paths instead
of widening over all of them. Equal estimates are common and exact (the searches compute costs
from integer move counts), so the tie-break decides often.
"""
import numba

ENTRY_BYTES = 3 * 8
"""An entry: estimate and cost so far (float64), item (int64)."""


@numba.njit(cache=True, inline='always')
def _before(estimate_a, cost_a, estimate_b, cost_b):
    return estimate_a < estimate_b or (estimate_a == estimate_b and cost_a > cost_b)


@numba.njit(cache=True)
def sift_up(estimates, costs, items, rows, row, estimate, cost, item):
    """Place (estimate, cost, item) at heap row `row` or above: `row` = the heap's size pushes
    a new entry (the caller counts it), `row` = rows[item] lowers an open item's key."""
    while row > 0:
        parent = (row - 1) >> 1
        if not _before(estimate, cost, estimates[parent], costs[parent]):
            break
        estimates[row], costs[row], items[row] = estimates[parent], costs[parent], items[parent]
        rows[items[row]] = row
        row = parent
    estimates[row], costs[row], items[row] = estimate, cost, item
    rows[item] = row


@numba.njit(cache=True)
def pop(estimates, costs, items, rows, size):
    """Remove the first of `size` > 0 entries and return its item (the caller counts it)."""
    top = items[0]
    size -= 1
    if size > 0:
        estimate, cost, item = estimates[size], costs[size], items[size]
        row = 0
        while True:
            child = 2 * row + 1
            if child >= size:
                break
            if child + 1 < size and _before(estimates[child + 1], costs[child + 1],
                                            estimates[child], costs[child]):
                child += 1
            if not _before(estimates[child], costs[child], estimate, cost):
                break
            estimates[row], costs[row], items[row] = estimates[child], costs[child], items[child]
            rows[items[row]] = row
            row = child
        estimates[row], costs[row], items[row] = estimate, cost, item
        rows[item] = row
    return top
