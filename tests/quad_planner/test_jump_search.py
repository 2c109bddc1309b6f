"""Jump point search: path costs equal scipy's Dijkstra on random maps (hypothesis,
derandomised) and the other searches' on the shipped worlds; the rules and the bit index it
scans by, checked against their definitions."""
# Tolerances: as in test_search.py: costs are sums of step lengths that differ only in the order
# of addition: rel 1e-12 between searches on the same path, 1e-9 against a whole-grid Dijkstra.
import itertools
import pathlib

import numba
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from quad_planner import jump_kernels, jump_rules, search
from quad_planner.errors import PlanningError, PlanningErrorCode
from quad_planner.search import octile_distance, plan
from quad_world.occupancy import OccupancyMap, resolve_map_settings
from quad_world.world import World, load_world
from tests.quad_planner.test_search import check_path, occupied_map
from tests.quad_world.maps import random_map, reference_costs

WORLDS = sorted((pathlib.Path(__file__).parents[2] / 'config' / 'worlds').glob('*.json'))
PROPERTY = settings(derandomize=True, max_examples=120, deadline=None)


def boxes_map(seed: int, shape, count: int) -> OccupancyMap:
    """A map of `count` random axis-aligned boxes of voxels: walls, slabs and pillars, whose
    edges and corners are where the jump point rules act."""
    rng = np.random.default_rng(seed)
    occupied = np.zeros(shape, dtype=bool)
    for _ in range(count):
        low = rng.integers(0, shape)
        size = rng.integers(1, np.maximum(2, np.array(shape) // 2) + 1)
        occupied[tuple(slice(a, a + b) for a, b in zip(low, size))] = True
    return occupied_map(shape, np.argwhere(occupied)) if occupied.any() else \
        occupied_map(shape, np.empty((0, 3), dtype=int))


def check_against_dijkstra(grid: OccupancyMap, rng) -> None:
    free = np.argwhere(~grid.occupied)
    assume(len(free) >= 1)
    start_cell, goal_cell = free[rng.integers(len(free), size=2)]
    start, goal = (grid.low + (c + rng.uniform(0.05, 0.95, 3)) * grid.resolution
                   for c in (start_cell, goal_cell))
    expected = reference_costs(grid, start_cell)[tuple(goal_cell)]
    if np.isinf(expected):
        with pytest.raises(PlanningError) as error:
            plan(grid, start, goal, 'jps')
        assert error.value.code == PlanningErrorCode.UNREACHABLE
        return
    result = plan(grid, start, goal, 'jps')
    assert result.cost_m == pytest.approx(expected, rel=1e-9)
    check_path(grid, result, start, goal)


shapes = st.tuples(st.integers(2, 13), st.integers(2, 12), st.integers(1, 10))


@PROPERTY
@given(shapes, st.sampled_from([0.0, 0.05, 0.15, 0.3, 0.5, 0.7]), st.integers(0, 2 ** 32 - 1))
def test_costs_equal_dijkstra_on_random_voxels(shape, fill, seed):
    grid = random_map(seed, shape=shape, fill=fill)
    check_against_dijkstra(grid, np.random.default_rng(seed))


@PROPERTY
@given(shapes, st.integers(1, 8), st.integers(0, 2 ** 32 - 1))
def test_costs_equal_dijkstra_among_random_boxes(shape, count, seed):
    grid = boxes_map(seed, shape, count)
    check_against_dijkstra(grid, np.random.default_rng(seed))


def test_costs_equal_dijkstra_while_the_state_grows():
    # 40 x 36 x 30 voxels: more jump points than the first 1024 states, a rehash of the table.
    for seed, fill in ((3, 0.25), (4, 0.45)):
        grid = random_map(seed, shape=(40, 36, 30), fill=fill)
        free = np.argwhere(~grid.occupied)
        start_cell, goal_cell = (free[np.argmin(np.abs(free - corner).sum(axis=1))]
                                 for corner in ((0, 0, 0), grid.shape))
        costs = reference_costs(grid, start_cell)
        start, goal = grid.center_of(start_cell)[0], grid.center_of(goal_cell)[0]
        result = plan(grid, start, goal, 'jps')
        assert result.cost_m == pytest.approx(costs[tuple(goal_cell)], rel=1e-9)
        check_path(grid, result, start, goal)
        assert result.expanded_nodes > jump_kernels._INITIAL_STATES


@pytest.mark.parametrize('path', WORLDS, ids=lambda p: p.stem)
def test_shipped_worlds_cost_what_astar_and_todays_search_cost(path):
    from tests.quad_planner import reference_search
    world = load_world(path)
    grid = OccupancyMap.from_world(world, *resolve_map_settings(world))
    # A swarm's world: each vehicle's start and first goal.
    for spec in world.vehicle_specs:
        start, goal = spec.start, spec.goal
        jps = plan(grid, start, goal, 'jps')
        astar = plan(grid, start, goal, 'astar')
        _, _, today, _ = reference_search.search(grid, *(grid.index_of(p)[0]
                                                         for p in (start, goal)))
        assert jps.cost_m == pytest.approx(astar.cost_m, rel=1e-12)
        assert jps.cost_m == pytest.approx(today, rel=1e-12)
        check_path(grid, jps, start, goal)
        assert jps.expanded_nodes < astar.expanded_nodes and jps.scanned_cells > 0


def test_free_space_is_one_straight_scan():
    grid = OccupancyMap.from_world(World(bounds=[0, 4, 0, 3, 0, 2]), 0.1, 0.0)
    rng = np.random.default_rng(5)
    for _ in range(10):
        start, goal = (grid.center_of(c)[0] for c in rng.integers(0, grid.shape, (2, 3)))
        result = plan(grid, start, goal, 'jps')
        offset = grid.index_of(goal)[0] - grid.index_of(start)[0]
        assert result.cost_m == pytest.approx(octile_distance(offset) * 0.1, rel=1e-12)
        # The start, at most a turn from one move class to the next, and the goal.
        assert result.expanded_nodes <= 4


def test_the_rules_force_nothing_in_free_space():
    natural, first, alternatives, screen = jump_rules.tables()
    table = jump_kernels.move_table((5, 5, 5))
    for arrival in range(26):
        assert jump_kernels._forced(0, arrival, table, first, alternatives) == 0
        subs = {s for s in range(26)
                if np.all((jump_rules.STEPS[s] == 0) |
                          (jump_rules.STEPS[s] == jump_rules.STEPS[arrival]))}
        assert {s for s in range(26) if natural[arrival] >> s & 1} == subs
    # A corner diagonal is never forced: what could force it is in the box of the move into it.
    for arrival in np.flatnonzero(jump_rules.CLASSES == 3):
        back = jump_rules.box_mask(tuple(-jump_rules.STEPS[arrival]),
                                   tuple(jump_rules.STEPS[arrival]))
        assert screen[arrival] & ~back == 0


def test_a_voxel_ending_beside_a_face_move_forces_the_turns_past_it():
    # Along +x past one occupied voxel at (-1, 1, 0) from the voxel reached: the voxel beside,
    # (0, 1, 0), is reached by turning there (the diagonal from before is blocked), and so are
    # the diagonals into the column beyond, (1, 1, 0) and (1, 1, +-1); not (0, 1, +-1), which
    # an edge diagonal then a face move reach as cheaply.
    _, first, alternatives, _ = jump_rules.tables()
    table = jump_kernels.move_table((5, 5, 5))
    plus_x = jump_rules._INDEX[(1, 0, 0)]
    wall_behind = 1 << jump_rules.bit((-1, 1, 0))
    forced = jump_kernels._forced(wall_behind, plus_x, table, first, alternatives)
    turned = {tuple(int(v) for v in jump_rules.STEPS[s]) for s in range(26) if forced >> s & 1}
    assert turned == {(0, 1, 0), (1, 1, 0), (1, 1, 1), (1, 1, -1)}


@numba.njit
def _forced_with_equal_cross_sections(d, axis, sign, table, first, alternatives):
    """How many neighbourhoods whose cross-sections behind and at the voxel are equal (any
    cross-section ahead) give a face move d a forced successor."""
    found = 0
    for section in range(512):
        if section >> 4 & 1:
            continue  # the centre: the voxel before and the voxel itself are free
        for ahead in range(512):
            mask = 0
            for cell in range(9):
                u, v = cell // 3 - 1, cell % 3 - 1
                for layer in range(3):
                    pattern = ahead if layer == 2 else section
                    if pattern >> cell & 1:
                        offset = [0, 0, 0]
                        offset[axis] = (layer - 1) * sign
                        others = [a for a in range(3) if a != axis]
                        offset[others[0]], offset[others[1]] = u, v
                        mask |= 1 << ((offset[0] + 1) * 9 + (offset[1] + 1) * 3 + offset[2] + 1)
            if jump_kernels._forced(mask, d, table, first, alternatives) != 0:
                found += 1
    return found


def test_equal_cross_sections_never_force_a_face_move():
    # What lets face scans skip voxels by the index: exhaustive over the 2^8 x 2^9
    # neighbourhoods of each of the six face moves.
    _, first, alternatives, _ = jump_rules.tables()
    table = jump_kernels.move_table((5, 5, 5))
    for d in np.flatnonzero(jump_rules.CLASSES == 1):
        axis, sign = int(table[d, jump_kernels.AXIS]), int(table[d, jump_kernels.SIGN])
        assert _forced_with_equal_cross_sections(d, axis, sign, table, first, alternatives) == 0


def reference_index(padded: np.ndarray, axis: int) -> np.ndarray:
    """Bit c of each row along `axis`, as bool (rows..., c): the 3 x 3 cross-sections at c and
    c + 1 differ (the last c always)."""
    moved = np.moveaxis(padded, axis, -1)
    differs = np.ones(moved.shape, dtype=bool)
    differs[..., :-1] = moved[..., :-1] != moved[..., 1:]
    padded_differs = np.pad(differs, ((1, 1), (1, 1), (0, 0)))
    out = np.zeros_like(differs)
    for du, dv in itertools.product(range(3), repeat=2):
        out |= padded_differs[du:du + differs.shape[0], dv:dv + differs.shape[1]]
    return out


@pytest.mark.parametrize('seed', range(4))
def test_the_index_is_its_definition(seed):
    rng = np.random.default_rng(seed)
    shape = rng.integers(3, 80, 3)
    padded = np.ones(shape + 2, dtype=bool)
    padded[1:-1, 1:-1, 1:-1] = rng.random(shape) < rng.uniform(0.05, 0.6)
    bits, words, bases = jump_kernels.build_index(padded)
    for axis in range(3):
        expected = reference_index(padded, axis)
        rows = bits[bases[axis]:bases[axis] + expected.shape[0] * expected.shape[1] *
                    words[axis]].reshape(expected.shape[0], expected.shape[1], words[axis])
        unpacked = np.unpackbits(rows.view(np.uint8), axis=-1, bitorder='little')
        np.testing.assert_array_equal(unpacked[..., :expected.shape[2]].astype(bool), expected)


def test_the_index_is_built_once_per_map():
    grid = OccupancyMap.from_world(World(bounds=[0, 1, 0, 1, 0, 1]), 0.1, 0.0)
    assert not search.has_jump_index(grid)
    plan(grid, [0.05, 0.05, 0.05], [0.95, 0.95, 0.95], 'jps')
    index = search.jump_index(grid)
    plan(grid, [0.05, 0.95, 0.05], [0.95, 0.05, 0.95], 'jps')
    assert search.jump_index(grid) is index


@pytest.mark.parametrize('seed, resolution, margin', [(0, 0.1, 0.2), (1, 0.07, 0.0),
                                                      (2, 0.25, 0.37)])
def test_updated_indices_equal_a_full_build(seed, resolution, margin):
    # The live planner's map updates carry the index along: equal to building it again.
    from tests.quad_world.test_inflation import apply_changes, random_world
    rng = np.random.default_rng(seed)
    world = random_world(seed, resolution, 8, aligned=bool(seed % 2))
    grid = OccupancyMap.from_world(world, resolution, margin)
    index = search.jump_index(grid)
    names = (f'block-{n}' for n in range(1000))
    for step in range(12):
        world, changed = apply_changes(rng, world, resolution, names)
        updated = grid.updated(world, changed)
        search.carry_jump_index(grid, updated, grid.update_regions(changed))
        carried, built = search.jump_index(updated), jump_kernels.build_index(
            updated.padded_occupied)
        np.testing.assert_array_equal(carried[0], built[0], err_msg=str(step))
        assert np.array_equal(search.jump_index(grid)[0], index[0]), 'the old map keeps its own'
        grid, index = updated, carried


def test_the_planner_updates_its_map_and_index_together():
    from quad_planner.planner import Planner
    from quad_world.world import Block
    world = World(bounds=[0, 3, 0, 2, 0, 1], start=[0.2, 1.0, 0.5], goal=[2.8, 1.0, 0.5])
    planner = Planner(world, 0.1, 0.1, algorithm='jps')
    straight = planner.plan(world.start, world.goal)
    wall = Block([1.4, 1.6, 0.0, 1.5, 0.0, 1.0], name='wall')
    moved = World(bounds=world.bounds, blocks=(wall,), start=world.start, goal=world.goal)
    planner.update_map(moved, [wall])
    around = planner.plan(world.start, world.goal)
    assert planner.world is moved and search.has_jump_index(planner.map)
    assert around.index_time_s == 0.0 and around.path_length_m > straight.path_length_m + 0.3
    assert around.path_length_m == pytest.approx(planner.plan(world.start, world.goal,
                                                              'astar').path_length_m)
