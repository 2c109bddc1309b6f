"""quad_planner.pruning: reduced paths stay collision-free and never get longer; the compiled
segment test agrees with OccupancyMap.is_segment_free."""
import numpy as np
import pytest

from quad_planner import kernels
from quad_planner.pruning import PRUNING_METHODS, every_third, line_of_sight, prune
from quad_planner.search import plan, polyline_length
from quad_world.occupancy import OccupancyMap
from quad_world.world import Block, World
from tests.quad_world.maps import free_cells, random_map


def compiled_segment_is_free(grid, a, b):
    padded = grid.padded_occupied
    return kernels.segment_is_free(padded.ravel(), np.array(padded.shape),
                                   np.array(grid.shape), grid.grid_units(a)[0],
                                   grid.grid_units(b)[0])


def test_compiled_segment_test_agrees_with_the_reference():
    grid = random_map(5, shape=(12, 12, 12), fill=0.08)
    rng = np.random.default_rng(11)
    size = np.array(grid.shape) * grid.resolution
    cases = [rng.uniform(0, size, size=(2, 3)) for _ in range(1500)]
    # Voxel centres to voxel centres, as pruning checks them, including axis-aligned and
    # exact diagonals through voxel corners and edges.
    centres = grid.center_of(rng.integers(0, 12, size=(600, 3)))
    cases += [centres[i:i + 2] for i in range(0, 600, 2)]
    cases += [np.array([[0.05, 0.05, 0.05], [0.05 + 0.1 * k, 0.05 + 0.1 * k, 0.05]])
              for k in range(1, 11)]
    cases += [np.array([[0.0, 0.0, 0.0], [1.2, 1.2, 1.2]]), np.array([[0.3, 0.3, 0.3]] * 2)]
    # Short centre-to-centre moves (through voxel edges and corners), segments lying in grid
    # planes and in the faces of the bounds, ends on grid planes.
    near = rng.integers(0, 12, size=(800, 3))
    far = np.clip(near + rng.integers(-3, 4, size=(800, 3)), 0, 11)
    cases += [grid.center_of(np.stack([c, d])) for c, d in zip(near, far)]
    planes = rng.integers(0, 13, size=(300, 3)) * grid.resolution
    cases += [np.array([p, p + [0.0, q, 0.0]]) for p, q in zip(
        planes, rng.uniform(-0.6, 0.6, 300)) if 0 <= p[1] + q <= 1.2]
    cases += [np.array([p, p + d]) for p, d in zip(planes, rng.uniform(-0.3, 0.3, (300, 3)))
              if np.all((p + d >= 0) & (p + d <= 1.2))]
    disagreements = [(a, b) for a, b in cases
                     if compiled_segment_is_free(grid, a, b) != grid.is_segment_free(a, b)]
    assert not disagreements
    verdicts = {grid.is_segment_free(a, b) for a, b in cases}
    assert verdicts == {True, False}


@pytest.mark.parametrize('seed', range(10))
@pytest.mark.parametrize('method', PRUNING_METHODS)
def test_pruned_path_is_free_no_longer_and_keeps_the_ends(seed, method):
    grid = random_map(seed, shape=(16, 14, 10), fill=0.25)
    start_cell, goal_cell = free_cells(grid, np.random.default_rng(seed), 2)
    found = plan(grid, grid.center_of(start_cell)[0], grid.center_of(goal_cell)[0])
    result = prune(grid, found.points, method)
    waypoints = result.waypoints
    np.testing.assert_array_equal(waypoints[0], found.points[0])
    np.testing.assert_array_equal(waypoints[-1], found.points[-1])
    for a, b in zip(waypoints[:-1], waypoints[1:]):
        assert grid.is_segment_free(a, b)
    assert result.length_m <= found.length_m + 1e-12
    assert result.length_m == pytest.approx(polyline_length(waypoints))
    # Waypoints are path points in path order.
    positions = [int(np.flatnonzero(np.all(found.points == w, axis=1))[0]) for w in waypoints]
    assert positions == sorted(positions)
    if method == 'none':
        np.testing.assert_array_equal(waypoints, found.points)


def test_line_of_sight_reduces_an_open_path_to_its_ends():
    grid = OccupancyMap.from_world(World(bounds=[0, 3, 0, 2, 0, 1]), 0.1, 0.0)
    found = plan(grid, [0.12, 0.13, 0.5], [2.81, 1.7, 0.42])
    assert len(found.points) > 20
    waypoints = prune(grid, found.points).waypoints
    np.testing.assert_allclose(waypoints, [[0.12, 0.13, 0.5], [2.81, 1.7, 0.42]])


def test_line_of_sight_keeps_the_corner_around_a_wall():
    world = World(bounds=[0, 3, 0, 3, 0, 0.3], blocks=(Block([1.0, 1.2, 0.0, 2.0, 0, 0.3]),))
    grid = OccupancyMap.from_world(world, 0.1, 0.1)
    found = plan(grid, [0.5, 0.5, 0.15], [2.0, 0.5, 0.15])
    waypoints = prune(grid, found.points).waypoints
    assert len(waypoints) >= 3
    assert all(grid.is_segment_free(a, b) for a, b in zip(waypoints[:-1], waypoints[1:]))
    assert waypoints[:, 1].max() > 2.0  # around the end of the wall


def test_every_third_keeps_the_stride_and_repairs_cut_corners():
    grid = OccupancyMap.from_world(World(bounds=[0, 2, 0, 0.1, 0, 0.1]), 0.1, 0.0)
    points = grid.center_of(np.array([[i, 0, 0] for i in range(20)]))
    assert np.flatnonzero(every_third(grid, points)).tolist() == list(range(0, 20, 3)) + [19]
    # An L-shaped path whose every-third shortcut would cut the occupied corner.
    world = World(bounds=[0, 1, 0, 1, 0, 0.1], blocks=(Block([0.0, 0.5, 0.5, 1.0, 0, 0.1]),))
    grid = OccupancyMap.from_world(world, 0.1, 0.0)
    cells = [[i, 4, 0] for i in range(6)] + [[5, j, 0] for j in range(5, 10)]
    points = grid.center_of(np.array(cells))
    assert grid.is_polyline_free(points)
    keep = every_third(grid, points)
    kept = points[keep]
    assert all(grid.is_segment_free(a, b) for a, b in zip(kept[:-1], kept[1:]))
    assert keep.sum() > len(range(0, 11, 3)) + 1


def test_bad_input_is_rejected():
    grid = OccupancyMap.from_world(World(bounds=[0, 1, 0, 1, 0, 1]), 0.1, 0.0)
    with pytest.raises(ValueError, match='pruning'):
        prune(grid, [[0.1, 0.1, 0.1]], 'spline')
    with pytest.raises(ValueError, match='inside the map'):
        line_of_sight(grid, [[0.1, 0.1, 0.1], [1.5, 0.1, 0.1]])
    with pytest.raises(ValueError, match='shape'):
        prune(grid, np.zeros((0, 3)))
    single = prune(grid, [[0.1, 0.1, 0.1]])
    assert single.waypoints.tolist() == [[0.1, 0.1, 0.1]] and single.length_m == 0.0
