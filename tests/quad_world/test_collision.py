"""The collision check of a trajectory: sample spacing, the derivative bounds, chords through a
voxel corner, the segment that collides, the first collision after a time, the escape from a
start inside the margin."""
import numpy as np
import pytest

from quad_trajectory.minsnap import MinSnapProblem, solve_min_snap
from quad_world.collision import (CHORD_DEVIATION_VOXELS, colliding_segments,
                                  collision_sample_times, collision_times, derivative_bounds,
                                  first_collision)
from quad_world.occupancy import OccupancyMap
from quad_world.world import World


@pytest.fixture(scope='module')
def wall_map():
    # A wall at x in [2, 2.5] with a passage above z = 1.5.
    world = World.from_dict({'bounds': {'extents': [0, 4, 0, 2, 0, 3]},
                             'blocks': [{'extents': [2.0, 2.5, 0.0, 2.0, 0.0, 1.5]}]})
    return OccupancyMap.from_world(world, 0.1, 0.2)


def test_samples_are_no_further_apart_than_the_spacing():
    trajectory = solve_min_snap(MinSnapProblem([[0.0, 0.0, 0.0], [3.0, 0.0, 0.0],
                                                [3.0, 0.1, 0.0]]), [1.0, 0.5]).trajectory
    times = collision_sample_times(trajectory, 0.01)
    points = trajectory.evaluate(times)
    assert np.linalg.norm(np.diff(points, axis=0), axis=1).max() <= 0.01
    assert times[0] == 0.0 and times[-1] == pytest.approx(trajectory.duration)
    assert np.all(np.diff(times) >= 0)


def random_trajectory(seed):
    rng = np.random.default_rng(seed)
    return solve_min_snap(MinSnapProblem(rng.uniform(0.0, 3.0, (6, 3))),
                          rng.uniform(0.3, 3.0, 5)).trajectory


def dense_segment_maxima(trajectory, derivative):
    return np.array([np.linalg.norm(trajectory.evaluate(np.linspace(start, start + duration,
                                                                    4001), derivative)[:, :3],
                                    axis=1).max()
                     for start, duration in zip(trajectory.breakpoints,
                                                trajectory.segment_durations)])


@pytest.mark.parametrize('seed', range(4))
@pytest.mark.parametrize('derivative', [1, 2])
def test_derivative_bounds_hold_and_are_not_vacuous(seed, derivative):
    trajectory = random_trajectory(seed)
    bounds = derivative_bounds(trajectory, derivative)
    maxima = dense_segment_maxima(trajectory, derivative)
    assert np.all(bounds >= maxima * (1 - 1e-9))
    assert np.all(bounds <= 4.0 * maxima)


@pytest.mark.parametrize('seed', range(4))
def test_the_curve_stays_within_the_chord_deviation_of_its_chords(seed):
    trajectory = random_trajectory(seed)
    deviation = 1e-4
    times = collision_sample_times(trajectory, 0.05, deviation)
    points = trajectory.evaluate(times)
    fractions = np.linspace(0.0, 1.0, 9)[1:-1, None]
    between = trajectory.evaluate(times[:-1, None] + fractions.T * np.diff(times)[:, None])
    chords = points[:-1, None] + fractions.T[..., None] * np.diff(points, axis=0)[:, None]
    assert np.linalg.norm(between - chords, axis=-1).max() <= deviation
    assert np.linalg.norm(np.diff(points, axis=0), axis=1).max() <= 0.05


def test_a_curve_clipping_a_voxel_corner_between_samples_is_caught():
    world = World.from_dict({'bounds': {'extents': [0, 1, 0, 1, 0, 1]},
                             'blocks': [{'extents': [0.5, 0.6, 0.5, 0.6, 0.0, 1.0]}]})
    grid = OccupancyMap.from_world(world, 0.1, 0.0)
    # A line 0.3 mm inside the block's corner (0.5, 0.5): about 0.4 mm of it is occupied.
    trajectory = solve_min_snap(MinSnapProblem([[0.2, 0.8003, 0.5], [0.9003, 0.1, 0.5]]),
                                [1.0]).trajectory
    assert grid.is_occupied(trajectory.evaluate(np.linspace(0.0, 1.0, 200001))).any()
    times = collision_sample_times(trajectory, 0.25 * grid.resolution,
                                   CHORD_DEVIATION_VOXELS * grid.resolution)
    assert not grid.is_occupied(trajectory.evaluate(times)).any(), 'no sample is inside'
    np.testing.assert_array_equal(colliding_segments(trajectory, grid, 0.25), [0])
    # 0.3 mm outside the corner, clear.
    clear = solve_min_snap(MinSnapProblem([[0.2, 0.7997, 0.5], [0.8997, 0.1, 0.5]]),
                           [1.0]).trajectory
    assert colliding_segments(clear, grid, 0.25).size == 0


def test_a_trajectory_through_the_wall_collides_in_that_segment(wall_map):
    trajectory = solve_min_snap(MinSnapProblem([[0.5, 1.0, 1.0], [1.5, 1.0, 1.0],
                                                [3.5, 1.0, 1.0]]), [1.0, 2.0]).trajectory
    np.testing.assert_array_equal(colliding_segments(trajectory, wall_map, 0.25), [1])
    over = solve_min_snap(MinSnapProblem([[0.5, 1.0, 2.2], [3.5, 1.0, 2.2]]), [3.0]).trajectory
    assert colliding_segments(over, wall_map, 0.25).size == 0


def test_the_first_collision_after_a_time(wall_map):
    through = solve_min_snap(MinSnapProblem([[0.5, 1.0, 1.0], [1.5, 1.0, 1.0], [3.5, 1.0, 1.0]]),
                             [1.0, 2.0]).trajectory
    first = first_collision(through, wall_map, 0.25)
    position = through.evaluate(first)[:3]
    assert wall_map.is_occupied(position)[0] or first == pytest.approx(
        collision_times(through, wall_map, 0.25)[0])
    # Entering the inflated wall (x >= 1.8): after the first segment, before x reaches 2.
    assert 1.0 < first and 1.75 <= position[0] <= 2.0
    assert first_collision(through, wall_map, 0.25, since=2.9) is None, 'beyond the wall'
    assert first_collision(through, wall_map, 0.25, since=first + 0.01) > first


def test_a_start_inside_the_margin_may_escape_but_not_go_deeper(wall_map):
    # From x = 1.85 (inside the 0.2 m margin of the wall at x = 2) back out to x = 1.2.
    escape = solve_min_snap(MinSnapProblem([[1.85, 1.0, 1.0], [1.2, 1.0, 1.0]]),
                            [1.0]).trajectory
    assert colliding_segments(escape, wall_map, 0.25).tolist() == [0]
    assert colliding_segments(escape, wall_map, 0.25, escape_radius=0.2).size == 0
    # Towards the wall the exemption ends at the radius and the wall itself still collides.
    deeper = solve_min_snap(MinSnapProblem([[1.85, 1.0, 1.0], [2.2, 1.0, 1.0]]),
                            [1.0]).trajectory
    assert colliding_segments(deeper, wall_map, 0.25, escape_radius=0.1).tolist() == [0]
