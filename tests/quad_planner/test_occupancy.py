"""quad_planner.occupancy: voxelisation, inflation against the exact point-to-box distance,
index conversions and point/segment queries."""
import itertools

import numpy as np
import pytest

from quad_planner.occupancy import (DISTANCE_TOLERANCE_M, OccupancyMap, OccupancyMapError,
                                    grid_shape)
from quad_planner.world import Block, World

TIE = 1e-6  # [m] centres this close to the margin are ties either answer may take


def exact_box_distance(points, extents):
    nearest = np.clip(points, extents[0::2], extents[1::2])
    return np.linalg.norm(points - nearest, axis=1)


def overlaps(points, resolution, extents):
    """Whether the voxel of edge `resolution` centred at each point overlaps the box."""
    half = resolution / 2
    return np.all((points - half < extents[1::2]) & (points + half > extents[0::2]), axis=1)


def random_world(seed, blocks=6, size=(3.0, 2.5, 2.0)):
    rng = np.random.default_rng(seed)
    low = rng.uniform(-0.3, np.array(size) - 0.3, size=(blocks, 3))
    high = low + rng.uniform(0.0, 0.9, size=(blocks, 3))
    extents = np.stack([low, high], axis=2).reshape(blocks, 6)
    return World(bounds=[0, size[0], 0, size[1], 0, size[2]],
                 blocks=tuple(Block(e) for e in extents))


def check_against_exact(world, resolution, margin):
    grid = OccupancyMap.from_world(world, resolution, margin)
    indices = np.argwhere(np.ones(grid.shape, dtype=bool))
    centres = grid.center_of(indices)
    distance = np.full(len(centres), np.inf)
    touching = np.zeros(len(centres), dtype=bool)
    for block in world.blocks:
        distance = np.minimum(distance, exact_box_distance(centres, block.extents))
        touching |= overlaps(centres, resolution, block.extents)
    expected = (distance <= margin) | touching | ~world.in_bounds(centres)
    decided = np.abs(distance - margin) > TIE
    actual = grid.occupied[tuple(indices.T)]
    assert np.array_equal(actual[decided], expected[decided])
    return grid


@pytest.mark.parametrize('seed, resolution, margin', [
    (0, 0.1, 0.2), (1, 0.1, 0.0), (2, 0.07, 0.3), (3, 0.15, 0.05), (4, 0.1, 0.45)])
def test_inflation_matches_exact_point_to_box_distance(seed, resolution, margin):
    check_against_exact(random_world(seed), resolution, margin)


def test_default_world_inflation_is_exact_including_ties():
    from tests.fixtures import BLOCK_FIELD
    from quad_planner.world import load_world
    world = load_world(BLOCK_FIELD)
    grid = check_against_exact(world, 0.1, 0.2)
    centres = grid.center_of(np.argwhere(np.ones(grid.shape, dtype=bool)))
    within = world.distance_to_blocks(centres) <= 0.2 + DISTANCE_TOLERANCE_M
    # On this lattice-aligned world ties are frequent: they must all count as occupied.
    assert np.array_equal(grid.occupied.ravel(), within)


def test_thin_block_between_centres_is_not_lost_without_margin():
    world = World(bounds=[0, 1, 0, 1, 0, 1], blocks=(Block([0.41, 0.43, 0, 1, 0, 1]),))
    grid = OccupancyMap.from_world(world, 0.1, 0.0)
    assert grid.occupied[4].all() and grid.occupied.sum() == 100
    assert not grid.is_segment_free([0.1, 0.5, 0.5], [0.9, 0.5, 0.5])


def test_block_outside_the_bounds_inflates_into_the_grid():
    world = World(bounds=[0, 1, 0, 1, 0, 1], blocks=(Block([1.1, 2, 0, 1, 0, 1]),))
    grid = OccupancyMap.from_world(world, 0.1, 0.2)
    assert grid.occupied[9].all() and not grid.occupied[8].any()


def test_empty_world_is_free_and_shape_tolerates_rounding():
    world = World(bounds=[0, 5, 0, 0.3, -1, 1])
    grid = OccupancyMap.from_world(world, 0.1, 0.2)
    assert grid.shape == (50, 3, 20) == grid_shape(world, 0.1)
    assert not grid.occupied.any()
    assert not grid.occupied.flags.writeable


def test_partial_last_voxel_with_centre_outside_is_occupied():
    grid = OccupancyMap.from_world(World(bounds=[0, 1.02, 0, 1, 0, 1]), 0.1, 0.0)
    assert grid.shape == (11, 10, 10)
    assert grid.occupied[10].all() and not grid.occupied[:10].any()
    assert grid.is_occupied([[1.01, 0.5, 0.5]]).tolist() == [True]


def test_index_and_centre_conversions():
    grid = OccupancyMap.from_world(World(bounds=[-1, 1, 0, 2, 0, 1]), 0.25, 0.0)
    assert grid.shape == (8, 8, 4)
    indices = np.array(list(itertools.product(range(8), range(8), range(4))))
    np.testing.assert_array_equal(grid.index_of(grid.center_of(indices)), indices)
    # Upper faces of the bounds belong to the last voxel; outside points get outside indices.
    assert grid.index_of([1, 2, 1]).tolist() == [[7, 7, 3]]
    assert grid.index_of([[-1.1, 0, 0]])[0, 0] == -1
    assert grid.index_of([[np.nan, 0, 0]])[0, 0] == -1
    np.testing.assert_allclose(grid.center_of([0, 0, 0]), [[-0.875, 0.125, 0.125]])


def test_point_queries_treat_outside_as_occupied():
    world = World(bounds=[0, 2, 0, 2, 0, 2], blocks=(Block([0.8, 1.2, 0.8, 1.2, 0, 2]),))
    grid = OccupancyMap.from_world(world, 0.1, 0.1)
    points = [[0.5, 0.5, 1], [1, 1, 1], [0.75, 1, 1], [2.5, 1, 1], [np.nan, 1, 1], [0.65, 1, 1]]
    assert grid.is_occupied(points).tolist() == [False, True, True, True, True, False]
    assert grid.in_bounds(points).tolist() == [True, True, True, False, False, True]
    assert grid.are_points_free([[0.5, 0.5, 1], [1.5, 1.5, 1]])
    assert not grid.are_points_free(points)


def test_cells_on_segment_is_an_exact_traversal():
    grid = OccupancyMap.from_world(World(bounds=[0, 1, 0, 1, 0, 1]), 0.1, 0.0)
    cells = grid.cells_on_segment([0.05, 0.05, 0.05], [0.35, 0.25, 0.05])
    assert cells.tolist() == [[0, 0, 0], [1, 0, 0], [1, 1, 0], [2, 1, 0], [2, 2, 0], [3, 2, 0]]
    # Through a voxel corner: the two voxels touched at a point only are not entered.
    diagonal = grid.cells_on_segment([0.05, 0.05, 0.05], [0.25, 0.25, 0.25])
    assert diagonal.tolist() == [[0, 0, 0], [1, 1, 1], [2, 2, 2]]


def test_segment_clipping_one_voxel_corner_is_caught():
    world = World(bounds=[0, 1, 0, 1, 0, 1], blocks=(Block([0.5, 0.6, 0.5, 0.6, 0, 1]),))
    grid = OccupancyMap.from_world(world, 0.1, 0.0)
    # Diagonals passing 0.7 mm outside the block's corner (0.5, 0.5), then 0.7 mm inside it.
    assert grid.is_segment_free([0.2, 0.799, 0.5], [0.799, 0.2, 0.5])
    assert not grid.is_segment_free([0.2, 0.801, 0.5], [0.801, 0.2, 0.5])
    # Dense sampling at a fraction of a voxel agrees with the traversal on random segments.
    rng = np.random.default_rng(3)
    for _ in range(200):
        a, b = rng.uniform(0, 1, size=(2, 3))
        dense = a + np.linspace(0, 1, 4000)[:, None] * (b - a)
        assert grid.is_segment_free(a, b) == grid.are_points_free(dense)


def test_segment_with_an_end_outside_is_not_free():
    grid = OccupancyMap.from_world(World(bounds=[0, 1, 0, 1, 0, 1]), 0.1, 0.0)
    assert grid.is_segment_free([0.1, 0.1, 0.1], [0.9, 0.9, 0.9])
    assert not grid.is_segment_free([0.1, 0.1, 0.1], [1.1, 0.9, 0.9])
    assert not grid.is_segment_free([0.1, 0.1, 0.1], [np.inf, 0.9, 0.9])
    assert grid.is_polyline_free([[0.1, 0.1, 0.1], [0.9, 0.1, 0.1], [0.9, 0.9, 0.9]])


@pytest.mark.parametrize('resolution, margin, words', [
    (0.0, 0.2, 'resolution'), (float('nan'), 0.2, 'resolution'), (0.1, -0.1, 'margin'),
    (0.1, float('inf'), 'margin'), (0.0001, 0.2, 'voxels')])
def test_unusable_settings_are_rejected(resolution, margin, words):
    with pytest.raises(OccupancyMapError, match=words):
        OccupancyMap.from_world(World(bounds=[0, 5, 0, 5, 0, 5]), resolution, margin)
