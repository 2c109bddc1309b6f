"""The space-time search's lattice: moves freed by the voxels they cross, the nearest free node,
reservations that grow as vehicles are added, and a search that keeps clear of another."""
import numpy as np
import pytest

from quad_config.fields import ConfigError
from quad_deconfliction import kernels
from quad_deconfliction.config import DeconflictionConfig
from quad_deconfliction.lattice import Lattice, Reservations, search, timed_waypoints
from quad_deconfliction.motion import Motion
from quad_model.polynomial import PiecewisePolynomial
from quad_world.occupancy import OccupancyMap
from quad_world.world import Block, World


def corridor_map():
    """A 4 x 1 x 1 m corridor at 0.1 m with a wall at x = 2 that leaves a 0.6 m hole."""
    wall = [Block([1.9, 2.1, 0.0, 0.2, 0.0, 1.0]), Block([1.9, 2.1, 0.8, 1.0, 0.0, 1.0])]
    return OccupancyMap.from_world(World([0, 4, 0, 1, 0, 1], wall), 0.1, 0.1)


def test_moves_are_free_only_where_every_voxel_they_cross_is():
    occupancy_map = corridor_map()
    lattice = Lattice.of(occupancy_map, 0.2)
    free = lattice.move_free
    positions = lattice.positions(np.arange(lattice.nodes))
    for m, step in enumerate(kernels_moves()):
        chosen = np.flatnonzero(free[:, m])[:200]
        ends = positions[chosen] + step * lattice.pitch
        chords = np.empty((2 * chosen.size, 3))
        chords[0::2], chords[1::2] = positions[chosen], ends
        # The box test frees no move whose chord touches an occupied voxel.
        assert not occupancy_map.blocked_chords(chords)[0::2].any()
    assert free[:, kernels.WAIT].sum() == (~occupancy_map.occupied[1::2, 1::2, 1::2]).sum()


def kernels_moves():
    from quad_deconfliction.lattice import MOVES
    return MOVES[:kernels.WAIT]


def test_the_nearest_free_node_is_joined_by_a_free_chord():
    lattice = Lattice.of(corridor_map(), 0.2)
    node = lattice.nearest_free([1.0, 0.5, 0.5])
    np.testing.assert_allclose(lattice.positions([node])[0], [0.95, 0.55, 0.55])
    assert lattice.nearest_free([2.0, 0.1, 0.5]) is None  # inside the wall


def line(start, end, duration):
    coefficients = np.zeros((1, 3, 8))
    coefficients[0, :, 0] = start
    coefficients[0, :, 1] = (np.asarray(end, float) - start) / duration
    return PiecewisePolynomial(np.array([duration]), coefficients)


def test_a_search_keeps_clear_of_a_vehicle_coming_the_other_way_through_the_hole():
    lattice = Lattice.of(corridor_map(), 0.2)
    tick = 0.25
    passing = Motion.single(line([3.5, 0.5, 0.5], [0.5, 0.5, 0.5], 3.0))
    table = Reservations.of(lattice, [passing], 0.0, tick, np.array([0.3, 0.3, 0.4]))
    start = lattice.nearest_free([0.5, 0.5, 0.5])
    goal = lattice.nearest_free([3.5, 0.5, 0.5])
    alone, _ = search(lattice, Reservations.of(lattice, [], 0.0, tick, np.ones(3)), start, goal,
                      200, 100_000, 0.1)
    path, _ = search(lattice, table, start, goal, 200, 100_000, 0.1)
    # The passer ends at the start: the vehicle must leave before it comes and keep clear of it
    # (here by dodging inside the hole, which the straight line alone does not).
    assert path is not None and not np.array_equal(path.nodes, alone.nodes)
    times = np.arange(path.nodes.size) * tick
    offsets = lattice.positions(path.nodes) - passing.positions(times)
    assert np.all(np.linalg.norm(offsets / [0.3, 0.3, 0.4], axis=1) >= 1.0)
    waypoints, durations = timed_waypoints(path, lattice, tick, 4, 3)
    assert durations.sum() == pytest.approx(times[-1])
    np.testing.assert_allclose(waypoints[[0, -1]], lattice.positions(path.nodes[[0, -1]]))


def test_the_reservations_grow_with_a_longer_motion_and_hold_its_hover():
    lattice = Lattice.of(corridor_map(), 0.2)
    table = Reservations(lattice, 0.0, 0.25, np.array([0.15, 0.15, 0.15]))
    table.add(Motion.hover([0.5, 0.5, 0.5]))
    short = table.reserved.shape[0]
    table.add(Motion.single(line([3.5, 0.5, 0.5], [2.5, 0.5, 0.5], 2.0)))
    assert table.reserved.shape[0] > short
    hovering = lattice.nearest_free([0.5, 0.5, 0.5])
    assert table.reserved[:, hovering].all()  # hovering for ever, also in the grown rows
    assert table.hover_free_from[hovering] > 10 ** 9


@pytest.mark.parametrize('field, value', [
    ('lattice_spacing_m', 0.0), ('budget_s', -1.0), ('max_repairs', -1), ('ramp_ticks', -2)])
def test_a_bad_setting_is_refused_naming_it(field, value):
    with pytest.raises(ConfigError, match=field):
        DeconflictionConfig(**{field: value})


def test_a_lattice_updated_for_a_new_block_equals_one_built_from_scratch():
    world = World([0, 4, 0, 1, 0, 1])
    before = OccupancyMap.from_world(world, 0.1, 0.1)
    lattice = Lattice.of(before, 0.2)
    block = Block([1.25, 1.6, 0.3, 0.55, 0.2, 0.7], name='new')
    after = before.updated(World([0, 4, 0, 1, 0, 1], (block,)), [block])
    updated = lattice.updated(after)
    rebuilt = Lattice.of(after, 0.2)
    assert not np.array_equal(lattice.move_free, rebuilt.move_free)
    np.testing.assert_array_equal(updated.move_free, rebuilt.move_free)
    removed = updated.updated(before)
    np.testing.assert_array_equal(removed.move_free, lattice.move_free)
