"""quad_world.occupancy's local exact inflation equals the distance-transform implementation it
replaced (tests/quad_world/reference_map.py) voxel for voxel on random worlds, incremental
updates equal a full rebuild, and the map is stored in one byte per voxel."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from quad_world.occupancy import OccupancyMap, OccupancyMapError
from quad_world.world import Block, World
from tests.quad_world.reference_map import reference_occupied

PROPERTIES = settings(derandomize=True, max_examples=200, deadline=None)
RESOLUTIONS = (0.1, 0.07, 0.25, 0.125)
MARGINS = (0.0, 0.05, 0.2, 0.37)


def random_block(rng, bounds, resolution, aligned: bool) -> Block:
    """A box anywhere in and around `bounds`, sometimes flat or thinner than a voxel; with
    `aligned`, its faces on voxel faces and centres, so that centres tie with the margin
    often."""
    low, high = bounds[0::2], bounds[1::2]
    corner = rng.uniform(low - 0.6, high + 0.2)
    size = rng.choice([0.0, 0.03, rng.uniform(0.05, 1.2)], size=3, p=[0.1, 0.1, 0.8])
    extents = np.stack([corner, corner + size], axis=1).ravel()
    if aligned:
        origin = np.repeat(low, 2)
        extents = origin + np.round((extents - origin) / (resolution / 2)) * (resolution / 2)
    return Block(extents)


def random_world(seed: int, resolution: float, blocks: int, aligned: bool) -> World:
    rng = np.random.default_rng(seed)
    # Bounds that are often not a whole number of voxels (partial last voxels).
    size = rng.uniform(0.5, 2.5, 3)
    low = rng.uniform(-1.0, 1.0, 3)
    bounds = np.stack([low, low + size], axis=1).ravel()
    return World(bounds=bounds, blocks=tuple(random_block(rng, bounds, resolution, aligned)
                                             for _ in range(blocks)))


@PROPERTIES
@given(st.integers(0, 2 ** 31), st.sampled_from(RESOLUTIONS), st.sampled_from(MARGINS),
       st.integers(0, 12), st.booleans())
def test_map_equals_the_distance_transform_reference(seed, resolution, margin, blocks, aligned):
    world = random_world(seed, resolution, blocks, aligned)
    grid = OccupancyMap.from_world(world, resolution, margin)
    expected = reference_occupied(world, resolution, margin)
    assert grid.occupied.shape == expected.shape
    assert np.array_equal(grid.occupied, expected)


def test_reference_cases_include_ties_partial_voxels_and_outside_blocks():
    """The generator reaches the cases that matter: centres exactly at the margin, centres
    outside the bounds, blocks outside the bounds inflating into the grid."""
    world = random_world(3, 0.1, 12, aligned=True)
    grid = OccupancyMap.from_world(world, 0.1, 0.2)
    centres = grid.center_of(np.argwhere(np.ones(grid.shape, dtype=bool)))
    distance = world.distance_to_blocks(centres)
    assert np.any(np.abs(distance - 0.2) < 1e-12)
    assert not world.in_bounds(centres).all()
    outside = [b for b in world.blocks if not np.all((b.low < world.high) & (b.high > world.low))]
    assert outside


def test_shipped_worlds_equal_the_reference():
    from quad_world.occupancy import resolve_map_settings
    from quad_world.world import load_world
    for name in ('default', 'maze', 'forest', 'window'):
        world = load_world(name)
        resolution, margin = resolve_map_settings(world)
        grid = OccupancyMap.from_world(world, resolution, margin)
        assert np.array_equal(grid.occupied, reference_occupied(world, resolution, margin)), name


def test_storage_is_one_padded_byte_per_voxel():
    world = random_world(5, 0.1, 6, aligned=False)
    grid = OccupancyMap.from_world(world, 0.1, 0.2)
    padded = grid.padded_occupied
    assert padded.dtype == np.bool_ and padded.shape == tuple(n + 2 for n in grid.shape)
    assert np.shares_memory(padded, grid.occupied)
    assert padded.nbytes == np.prod(np.array(grid.shape) + 2)
    border = padded.copy()
    border[1:-1, 1:-1, 1:-1] = True
    assert border.all(), 'the border is occupied'
    assert not padded.flags.writeable and not grid.occupied.flags.writeable
    received = OccupancyMap.from_grid(grid.occupied.astype(np.uint8), 0.1, 0.2, grid.bounds)
    assert np.array_equal(received.padded_occupied, padded)


def test_from_grid_needs_three_axes():
    with pytest.raises(OccupancyMapError, match='3 axes'):
        OccupancyMap.from_grid(np.zeros((3, 4), dtype=bool), 0.1, 0.0, [0, 0.3, 0, 0.4, 0, 1])


def apply_changes(rng, world: World, resolution: float, names: iter) -> tuple:
    """`world` with one to three blocks added or removed at random: (new world, changed)."""
    blocks = list(world.blocks)
    changed = []
    for _ in range(rng.integers(1, 4)):
        if blocks and rng.random() < 0.45:
            changed.append(blocks.pop(rng.integers(len(blocks))))
        else:
            block = random_block(rng, world.bounds, resolution, aligned=rng.random() < 0.5)
            block = Block(block.extents, name=next(names))
            blocks.append(block)
            changed.append(block)
    return World(bounds=world.bounds, blocks=tuple(blocks)), changed


@pytest.mark.parametrize('seed, resolution, margin', [
    (0, 0.1, 0.2), (1, 0.07, 0.0), (2, 0.25, 0.37), (3, 0.1, 0.05), (4, 0.125, 0.2)])
def test_updates_equal_a_full_rebuild(seed, resolution, margin):
    rng = np.random.default_rng(seed)
    world = random_world(seed, resolution, 8, aligned=bool(seed % 2))
    grid = OccupancyMap.from_world(world, resolution, margin)
    names = (f'block-{n}' for n in range(1000))
    for step in range(25):
        world, changed = apply_changes(rng, world, resolution, names)
        previous = grid
        grid = grid.updated(world, changed)
        rebuilt = OccupancyMap.from_world(world, resolution, margin)
        assert np.array_equal(grid.padded_occupied, rebuilt.padded_occupied), step
        assert previous is not grid and not grid.occupied.flags.writeable


def test_update_regions_are_the_changed_blocks_inflated_boxes():
    world = World(bounds=[0, 4, 0, 4, 0, 2])
    grid = OccupancyMap.from_world(world, 0.1, 0.2)
    block = Block([1.0, 1.5, 2.0, 2.2, 0.0, 0.5])
    (first, last), = grid.update_regions([block])
    # Voxels 8..16 along x have their centre within 0.2 m of [1.0, 1.5]; the box looked at has
    # one voxel more on each side (7 and 17, centres 0.25 m away), clipped to the grid at z = 0.
    assert first.tolist() == [7, 17, 0] and last.tolist() == [17, 24, 7]
    changed = grid.updated(World(bounds=world.bounds, blocks=(block,)), [block])
    assert changed.occupied.any() and not grid.occupied.any()
    outside = changed.occupied.copy()
    outside[first[0]:last[0] + 1, first[1]:last[1] + 1, first[2]:last[2] + 1] = False
    assert not outside.any()
    assert grid.update_regions([[10, 11, 0, 1, 0, 1]]) == []  # beyond the bounds and margin


def test_update_with_other_bounds_is_refused():
    grid = OccupancyMap.from_world(World(bounds=[0, 1, 0, 1, 0, 1]), 0.1, 0.2)
    with pytest.raises(OccupancyMapError, match='bounds'):
        grid.updated(World(bounds=[0, 2, 0, 1, 0, 1]), [])
