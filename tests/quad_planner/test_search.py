"""quad_planner.search: A*/Dijkstra optimality against scipy on seeded random maps, path
validity, and every error case with its code."""
# Tolerances: a path cost is a sum of at most a few hundred step lengths of 0.1 to 0.17 m, each
# an exact multiple of the resolution times 1, sqrt 2 or sqrt 3: the sums differ by their order of
# addition only, ~n eps relative: rel 1e-12 for n up to a few hundred steps; 1e-9 where the
# expected cost is itself a Dijkstra over the whole grid (tens of thousands of additions).
import numpy as np
import pytest

from quad_planner.errors import PlanningError, PlanningErrorCode
from quad_planner.search import plan, polyline_length
from quad_world.occupancy import OccupancyMap
from quad_world.world import Block, World
from tests.quad_world.maps import free_cells, move_box, random_map, reference_costs

# (seed, fraction of occupied voxels): the dense maps are fragmented, some pairs unreachable.
MAPS = [(seed, 0.3) for seed in range(8)] + [(seed, 0.8) for seed in range(8, 14)]


@pytest.fixture(params=['dense', 'bricks'])
def state_layout(request, monkeypatch):
    """Run a test with the search state dense (the small maps' own) and in bricks (what grids
    above kernels.DENSE_VOXELS use), by moving the threshold."""
    from quad_planner import kernels
    if request.param == 'bricks':
        monkeypatch.setattr(kernels, 'DENSE_VOXELS', 0)
    return request.param


def check_path(grid, result, start, goal):
    cells = result.cells
    assert not grid.occupied[tuple(cells.T)].any(), 'a path cell is occupied'
    steps = np.abs(np.diff(cells, axis=0))
    assert np.all(steps.max(axis=1) == 1), 'consecutive cells must be 26-adjacent'
    for cell, step in zip(cells[:-1], np.diff(cells, axis=0)):
        box = cell + move_box(step)
        assert not grid.occupied[tuple(box.T)].any(), f'the move {step} from {cell} cuts a corner'
    assert cells[0].tolist() == grid.index_of(start)[0].tolist()
    assert cells[-1].tolist() == grid.index_of(goal)[0].tolist()
    np.testing.assert_allclose(result.points[0], start)
    np.testing.assert_allclose(result.points[-1], goal)
    centres = grid.center_of(cells)
    assert result.cost_m == pytest.approx(polyline_length(centres), rel=1e-12)
    assert result.length_m == pytest.approx(polyline_length(result.points), rel=1e-12)


@pytest.mark.parametrize('seed, fill', MAPS)
@pytest.mark.parametrize('algorithm', ['astar', 'dijkstra'])
def test_path_cost_equals_scipy_dijkstra(seed, fill, algorithm, state_layout):
    grid = random_map(seed, fill=fill)
    rng = np.random.default_rng(100 + seed)
    start_cell, goal_cell = free_cells(grid, rng, 2)
    costs = reference_costs(grid, start_cell)
    # Random points inside the chosen voxels, not only their centres.
    start, goal = (grid.low + (c + rng.uniform(0.05, 0.95, 3)) * grid.resolution
                   for c in (start_cell, goal_cell))
    expected = costs[tuple(goal_cell)]
    if np.isinf(expected):
        with pytest.raises(PlanningError) as error:
            plan(grid, start, goal, algorithm)
        assert error.value.code == PlanningErrorCode.UNREACHABLE
        return
    result = plan(grid, start, goal, algorithm)
    assert result.cost_m == pytest.approx(expected, rel=1e-9)
    check_path(grid, result, start, goal)
    assert result.algorithm == algorithm and result.time_s >= 0


def test_astar_expands_fewer_nodes_than_dijkstra_in_open_space():
    grid = OccupancyMap.from_world(World(bounds=[0, 3, 0, 3, 0, 3]), 0.1, 0.0)
    astar = plan(grid, [0.05, 0.05, 0.05], [2.95, 2.95, 2.95], 'astar')
    dijkstra = plan(grid, [0.05, 0.05, 0.05], [2.95, 2.95, 2.95], 'dijkstra')
    assert astar.cost_m == pytest.approx(dijkstra.cost_m) == pytest.approx(29 * np.sqrt(3) * 0.1)
    assert astar.expanded_nodes < dijkstra.expanded_nodes / 10
    assert len(astar.cells) == 30


def occupied_map(shape, cells) -> OccupancyMap:
    occupied = np.zeros(shape, dtype=bool)
    occupied[tuple(np.array(cells).T)] = True
    occupied.flags.writeable = False
    bounds = np.zeros(6)
    bounds[1::2] = np.array(shape) * 0.1
    return OccupancyMap(resolution=0.1, margin=0.0, bounds=bounds, occupied=occupied)


@pytest.mark.parametrize('algorithm', ['astar', 'dijkstra'])
def test_no_corner_cutting(algorithm):
    # An edge diagonal past one occupied voxel would touch it along their shared edge.
    flat = occupied_map((2, 2, 1), [[1, 0, 0]])
    result = plan(flat, flat.center_of([0, 0, 0])[0], flat.center_of([1, 1, 0])[0], algorithm)
    assert result.cells.tolist() == [[0, 0, 0], [0, 1, 0], [1, 1, 0]]
    assert result.cost_m == pytest.approx(0.2)
    # A corner diagonal touches all 8 voxels of its box: one occupied forbids it, and the
    # cheapest path is a face move then an edge diagonal whose box is free.
    cube = occupied_map((2, 2, 2), [[1, 1, 0]])
    result = plan(cube, cube.center_of([0, 0, 0])[0], cube.center_of([1, 1, 1])[0], algorithm)
    assert result.cost_m == pytest.approx(0.1 * (1 + np.sqrt(2)))
    # Squeezing between two occupied side neighbours is no way through at all.
    squeeze = occupied_map((2, 2, 1), [[1, 0, 0], [0, 1, 0]])
    with pytest.raises(PlanningError) as error:
        plan(squeeze, squeeze.center_of([0, 0, 0])[0], squeeze.center_of([1, 1, 0])[0],
             algorithm)
    assert error.value.code == PlanningErrorCode.UNREACHABLE


def test_same_cell_start_and_goal():
    grid = OccupancyMap.from_world(World(bounds=[0, 1, 0, 1, 0, 1]), 0.1, 0.0)
    result = plan(grid, [0.51, 0.52, 0.53], [0.55, 0.58, 0.59])
    assert result.cells.tolist() == [[5, 5, 5]] and result.cost_m == 0.0
    assert len(result.points) == 3  # start, the voxel centre, goal


def test_start_on_its_voxel_centre_appears_once():
    grid = OccupancyMap.from_world(World(bounds=[0, 1, 0, 1, 0, 1]), 0.1, 0.0)
    result = plan(grid, [0.05, 0.05, 0.05], [0.25, 0.05, 0.05])
    np.testing.assert_allclose(result.points, [[0.05, 0.05, 0.05], [0.15, 0.05, 0.05],
                                               [0.25, 0.05, 0.05]])


# A wall across x = 1 and a small block beyond it.
WALLED = World(bounds=[0, 2, 0, 1, 0, 1],
               blocks=(Block([0.9, 1.1, 0, 1, 0, 1]), Block([1.5, 1.6, 0.4, 0.6, 0.4, 0.6])))


@pytest.mark.parametrize('start, goal, code, words', [
    ([0.2, 0.5, 0.5], [np.nan, 0.5, 0.5], PlanningErrorCode.INVALID_GOAL, 'goal (nan'),
    ([0.2, 0.5, 0.5], [1.8, np.inf, 0.5], PlanningErrorCode.INVALID_GOAL, 'not a finite'),
    ([np.nan, 0.5, 0.5], [0.2, 0.6, 0.5], PlanningErrorCode.START_OUT_OF_BOUNDS, 'start'),
    ([-0.1, 0.5, 0.5], [0.2, 0.6, 0.5], PlanningErrorCode.START_OUT_OF_BOUNDS,
     'outside the world bounds [0, 2] x [0, 1] x [0, 1]'),
    ([1.0, 0.5, 0.5], [0.2, 0.5, 0.5], PlanningErrorCode.START_OCCUPIED, 'inflated'),
    ([0.2, 0.5, 0.5], [0.2, 0.5, 1.5], PlanningErrorCode.GOAL_OUT_OF_BOUNDS, 'goal'),
    ([0.2, 0.5, 0.5], [1.55, 0.5, 0.5], PlanningErrorCode.GOAL_OCCUPIED, 'goal (1.55'),
    ([0.2, 0.5, 0.5], [1.8, 0.5, 0.5], PlanningErrorCode.UNREACHABLE, 'no collision-free'),
])
def test_errors_have_their_own_code(start, goal, code, words):
    grid = OccupancyMap.from_world(WALLED, 0.1, 0.05)
    with pytest.raises(PlanningError) as error:
        plan(grid, start, goal)
    assert error.value.code == code
    assert words in str(error.value)


def test_goal_is_checked_before_start():
    grid = OccupancyMap.from_world(WALLED, 0.1, 0.05)
    with pytest.raises(PlanningError) as error:
        plan(grid, [np.nan, 0, 0], [5, 5, 5])
    assert error.value.code == PlanningErrorCode.GOAL_OUT_OF_BOUNDS


def test_unknown_algorithm_is_a_value_error():
    grid = OccupancyMap.from_world(WALLED, 0.1, 0.05)
    with pytest.raises(ValueError, match='algorithm'):
        plan(grid, [0.2, 0.5, 0.5], [0.3, 0.5, 0.5], 'bfs')


def test_octile_distance_is_exact_on_the_empty_grid_and_a_lower_bound_elsewhere():
    from quad_planner.search import octile_distance
    empty = OccupancyMap.from_grid(np.zeros((7, 6, 5), dtype=bool), 0.1, 0.0, [0, 0.7, 0, 0.6, 0,
                                                                               0.5])
    source = np.array([2, 1, 3])
    exact = reference_costs(empty, source) / 0.1
    cells = np.argwhere(np.ones(empty.shape, dtype=bool))
    octile = np.array([octile_distance(c - source) for c in cells])
    np.testing.assert_allclose(octile, exact[tuple(cells.T)], rtol=1e-12)
    for seed in range(4):
        grid = random_map(seed, fill=0.3)
        goal = free_cells(grid, np.random.default_rng(seed), 1)[0]
        # The graph is symmetric: costs from the goal are costs to it.
        to_goal = reference_costs(grid, goal) / grid.resolution
        free = np.argwhere(~grid.occupied)
        bound = np.array([octile_distance(c - goal) for c in free])
        assert np.all(bound <= to_goal[tuple(free.T)] * (1 + 1e-12))


def test_astar_follows_one_cheapest_path_on_open_ground():
    # Exact ties and the deeper node first: on the empty grid A* expands the path and no more.
    grid = OccupancyMap.from_world(World(bounds=[0, 4, 0, 3, 0, 2]), 0.1, 0.0)
    rng = np.random.default_rng(21)
    for _ in range(20):
        start, goal = (grid.center_of(c)[0] for c in rng.integers(0, grid.shape, (2, 3)))
        result = plan(grid, start, goal)
        assert result.expanded_nodes == len(result.cells)
        offset = grid.index_of(goal)[0] - grid.index_of(start)[0]
        from quad_planner.search import octile_distance
        assert result.cost_m == pytest.approx(octile_distance(offset) * 0.1, rel=1e-12)


@pytest.mark.parametrize('algorithm', ['astar', 'dijkstra'])
def test_search_state_grows_beyond_its_first_bricks_and_heap(algorithm, state_layout):
    # 48 x 40 x 36 voxels: Dijkstra touches far more than the 64 bricks and 4096 heap rows the
    # search starts with, so both grow while it runs (in bricks; dense, the heap grows).
    grid = random_map(31, shape=(48, 40, 36), fill=0.2)
    free = np.argwhere(~grid.occupied)
    start_cell, goal_cell = (free[np.argmin(np.abs(free - corner).sum(axis=1))]
                             for corner in ((0, 0, 0), grid.shape))
    costs = reference_costs(grid, start_cell)
    result = plan(grid, grid.center_of(start_cell)[0], grid.center_of(goal_cell)[0], algorithm)
    assert result.cost_m == pytest.approx(costs[tuple(goal_cell)], rel=1e-9)
    check_path(grid, result, grid.center_of(start_cell)[0], grid.center_of(goal_cell)[0])
    if algorithm == 'dijkstra':
        from quad_planner import kernels
        assert result.expanded_nodes > kernels._INITIAL_BRICKS * kernels.BRICK_VOXELS


def test_small_grids_search_with_a_dense_state():
    # The state of every padded voxel (17 B), the brick table's one entry and the first heap.
    from quad_planner import kernels
    grid = OccupancyMap.from_world(World(bounds=[0, 3, 0, 2, 0, 1]), 0.1, 0.0)
    assert kernels.uses_dense_state(grid.padded_occupied.shape)
    result = plan(grid, [0.05, 0.05, 0.05], [2.95, 1.95, 0.95])
    assert result.search_memory_bytes == (32 * 22 * 12 * kernels.STATE_BYTES_PER_VOXEL + 4 +
                                          4096 * kernels.HEAP_ENTRY_BYTES)


def test_search_memory_follows_what_the_search_touches():
    # 400 x 400 x 100 voxels (16 M): a straight A* across touches a few bricks, not the grid.
    grid = OccupancyMap.from_world(World(bounds=[0, 40, 0, 40, 0, 10]), 0.1, 0.2)
    result = plan(grid, [0.5, 0.5, 5.0], [39.5, 31.5, 6.0])
    assert result.expanded_nodes == len(result.cells)
    # Measured 1.45 MB: under 1 % of the 14 B per voxel (224 MB) a dense search state takes.
    assert result.search_memory_bytes < 0.01 * 14 * grid.occupied.size


def test_costs_equal_the_search_it_replaced():
    from tests.quad_planner import reference_search
    for seed in range(6):
        grid = random_map(seed, fill=0.3)
        start_cell, goal_cell = free_cells(grid, np.random.default_rng(seed), 2)
        cells, _, cost, _ = reference_search.search(grid, start_cell, goal_cell)
        if not len(cells):
            continue
        result = plan(grid, grid.center_of(start_cell)[0], grid.center_of(goal_cell)[0])
        assert result.cost_m == pytest.approx(cost, rel=1e-12)


def test_move_masks_are_the_boxes_of_the_moves():
    from quad_planner import kernels
    _, _, steps = kernels.neighbour_offsets(np.array([5, 5, 5]))
    masks = kernels.move_masks(steps)
    for step, mask in zip(steps, masks):
        bits = {int(b) for b in range(27) if mask >> b & 1}
        box = {int((o[0] + 1) * 9 + (o[1] + 1) * 3 + o[2] + 1) for o in move_box(step)
               if any(o)}
        assert bits == box, step
