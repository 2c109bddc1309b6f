"""quad_planner.occupancy: voxelisation, inflation against the exact point-to-box distance,
index conversions and point/segment queries."""
import itertools

import numpy as np
import pytest

from quad_world.occupancy import DISTANCE_TOLERANCE_M, OccupancyMap, OccupancyMapError, grid_shape
from quad_world.world import Block, World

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
    from quad_world.world import load_world
    from tests.fixtures import BLOCK_FIELD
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
    assert grid.shape == (50, 3, 20) == grid_shape(world.bounds, 0.1)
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
    # Through two voxel corners: all eight voxels around each corner are touched.
    diagonal = grid.cells_on_segment([0.05, 0.05, 0.05], [0.25, 0.25, 0.25])
    around = {cell for corner in (1, 2)
              for cell in itertools.product((corner - 1, corner), repeat=3)}
    assert {tuple(c) for c in diagonal} == around and len(diagonal) == len(around)
    assert diagonal[0].tolist() == [0, 0, 0] and diagonal[-1].tolist() == [2, 2, 2]


def grid_with(shape, occupied_cells, resolution=0.1) -> OccupancyMap:
    occupied = np.zeros(shape, dtype=bool)
    occupied[tuple(np.array(occupied_cells).T)] = True
    occupied.flags.writeable = False
    bounds = np.zeros(6)
    bounds[1::2] = np.array(shape) * resolution
    return OccupancyMap(resolution=resolution, margin=0.0, bounds=bounds, occupied=occupied)


def test_segment_through_an_occupied_voxel_edge_is_not_free():
    # The planner's old staircase diagonal, grazing voxel (11, 18, 10) along its edge at
    # x = 1.1, y = 1.9: before, it counted as free and the curve through it dipped inside.
    grid = grid_with((20, 25, 20), [[11, 18, 10]])
    a, b = [1.05, 1.85, 1.05], [1.25, 2.05, 1.05]
    assert [11, 18, 10] in grid.cells_on_segment(a, b).tolist()
    assert not grid.is_segment_free(a, b)
    # A micrometre to the free side it is free; one to the occupied side it enters the voxel.
    assert grid.is_segment_free([1.05 - 1e-6, 1.85 + 1e-6, 1.05], [1.25 - 1e-6, 2.05 + 1e-6, 1.05])
    assert not grid.is_segment_free([1.05 + 1e-6, 1.85 - 1e-6, 1.05],
                                    [1.25 + 1e-6, 2.05 - 1e-6, 1.05])


def test_segment_through_an_occupied_voxel_corner_is_not_free():
    grid = grid_with((4, 4, 4), [[1, 1, 2]], resolution=0.5)
    # Centre of (0, 0, 0) to centre of (2, 2, 2) passes through the corner (1, 1, 1) [m] that
    # voxel (1, 1, 2) shares with the voxels the segment enters.
    assert not grid.is_segment_free([0.25, 0.25, 0.25], [1.25, 1.25, 1.25])
    assert grid.is_segment_free([0.25, 0.25, 0.25], [1.25, 1.25, 1.2])


def touches_closed_box(a, b, lows, highs) -> np.ndarray:
    """bool (n,): whether the segment a -> b meets each closed box lows[i]..highs[i] (slab
    clipping, an independent reference)."""
    a, b = np.asarray(a), np.asarray(b)
    direction = b - a
    enter, leave = np.zeros(len(lows)), np.ones(len(lows))
    hit = np.ones(len(lows), dtype=bool)
    for axis in range(3):
        if direction[axis] == 0:
            hit &= (lows[:, axis] <= a[axis]) & (a[axis] <= highs[:, axis])
            continue
        t0 = (lows[:, axis] - a[axis]) / direction[axis]
        t1 = (highs[:, axis] - a[axis]) / direction[axis]
        enter = np.maximum(enter, np.minimum(t0, t1))
        leave = np.minimum(leave, np.maximum(t0, t1))
    return hit & (enter <= leave)


def test_segment_is_free_when_it_meets_no_closed_occupied_voxel():
    # Centre to centre on a dyadic grid (exact arithmetic), small offsets: many of these
    # segments pass exactly through voxel edges and corners.
    rng = np.random.default_rng(8)
    occupied = rng.random((10, 10, 10)) < 0.12
    grid = grid_with(occupied.shape, np.argwhere(occupied), resolution=0.5)
    lows = np.argwhere(occupied) * 0.5
    highs = lows + 0.5
    starts = rng.integers(0, 10, size=(600, 3))
    ends = np.clip(starts + rng.integers(-3, 4, size=(600, 3)), 0, 9)
    grazing = 0
    for first, last in zip(starts, ends):
        if occupied[tuple(first)] or occupied[tuple(last)]:
            continue
        a, b = grid.center_of(first)[0], grid.center_of(last)[0]
        expected = not touches_closed_box(a, b, lows, highs).any()
        assert grid.is_segment_free(a, b) == expected, (first, last)
        dense = a + np.linspace(0, 1, 2001)[:, None] * (b - a)
        grazing += not expected and grid.are_points_free(dense)
    assert grazing > 10, 'the cases must include segments touching occupied voxels only at edges'


def test_segment_lying_in_a_face_touches_both_sides_but_its_ends_are_points():
    grid = grid_with((4, 4, 1), [[0, 1, 0]], resolution=0.5)
    # Along the plane x = 0.5 m, beside the occupied voxel (0, 1, 0) on its x side.
    assert not grid.is_segment_free([0.5, 0.25, 0.25], [0.5, 1.75, 0.25])
    assert grid.is_segment_free([0.75, 0.25, 0.25], [0.75, 1.75, 0.25])
    # An end on that face is a point of the free voxel behind it; the segment leaves it.
    assert grid.is_segment_free([0.5, 0.75, 0.25], [1.25, 0.75, 0.25])
    assert grid.is_segment_free([0.5, 0.75, 0.25], [0.5, 0.75, 0.25])
    # Lying in a face of the bounds: the outside counts as occupied.
    assert not grid.is_segment_free([1.25, 0.0, 0.25], [1.75, 0.0, 0.25])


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


def test_blocked_chords_is_the_segment_test_on_each_chord():
    world = World(bounds=[0, 1, 0, 1, 0, 1], blocks=(Block([0.5, 0.6, 0.5, 0.6, 0, 1]),))
    grid = OccupancyMap.from_world(world, 0.1, 0.0)
    rng = np.random.default_rng(4)
    points = np.concatenate([rng.uniform(-0.05, 1.05, (300, 3)), [[np.nan, 0.5, 0.5]],
                             [[0.35, 0.65, 0.5], [0.65, 0.35, 0.5], [0.3, 0.3, 0.3]],
                             [[0.3, 0.3, 0.3]]])
    blocked = grid.blocked_chords(points)
    expected = [not grid.is_segment_free(a, b) for a, b in zip(points[:-1], points[1:])]
    assert blocked.tolist() == expected
    assert {True, False} == set(expected)
    assert blocked[299] and blocked[300]  # the chords to and from the NaN point
    # Along the block's edge at (0.5, 0.5): touching only, yet blocked; a repeated point is not.
    graze = points[-4] + np.linspace(0, 1, 3000)[:, None] * (points[-3] - points[-4])
    assert grid.are_points_free(graze) and blocked[-3]
    assert not blocked[-1]
    assert grid.blocked_chords(points[:1]).shape == (0,)


@pytest.mark.parametrize('resolution, margin, words', [
    (0.0, 0.2, 'resolution'), (float('nan'), 0.2, 'resolution'), (0.1, -0.1, 'margin'),
    (0.1, float('inf'), 'margin'), (0.0001, 0.2, 'voxels')])
def test_unusable_settings_are_rejected(resolution, margin, words):
    with pytest.raises(OccupancyMapError, match=words):
        OccupancyMap.from_world(World(bounds=[0, 5, 0, 5, 0, 5]), resolution, margin)
