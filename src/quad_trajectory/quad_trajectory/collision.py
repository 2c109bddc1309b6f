"""Collision check of a trajectory against the inflated occupancy map, and the repair step
(pure core; the map is quad_planner's OccupancyMap).

A min-snap curve can leave the corridor of its waypoints' straight segments and cut through an
obstacle although every waypoint and segment is free. The check samples every segment densely
enough that consecutive samples are at most `spacing_fraction` voxel edges apart at the
segment's top speed; a voxel can then only be missed where the curve clips its corner by less
than that, which lies inside the inflation margin (the map is inflated by 0.2 m around 0.1 m
voxels by default, samples 2.5 cm apart). Repair (Richter, Bry & Roy 2013): insert the midpoint
of the straight segment between the two waypoints of each offending trajectory segment (free,
as the waypoints come from a pruned grid path with line of sight) and re-solve.
"""
from __future__ import annotations

import numpy as np

from quad_planner.occupancy import OccupancyMap, resolve_map_settings
from quad_planner.world import load_world
from quad_trajectory.errors import TrajectoryError, TrajectoryErrorCode
from quad_trajectory.polynomial import PiecewisePolynomial

# Speed samples per segment for the sampling density, and the margin on their maximum for the
# peak between them (a septic's speed varies slowly over 1/16 of a segment).
SPEED_SAMPLES_PER_SEGMENT = 16
SPEED_PEAK_MARGIN = 1.25


def load_occupancy_map(world_file: str, resolution: float, margin: float) -> OccupancyMap:
    """The inflated map of a world file; resolution <= 0 / margin < 0 take the world file's
    values, else quad_planner's defaults (the same rule as the planner)."""
    world = load_world(world_file)
    resolution, margin = resolve_map_settings(world, resolution, margin)
    return OccupancyMap.from_world(world, resolution, margin)


def collision_sample_times(trajectory: PiecewisePolynomial, spacing: float) -> np.ndarray:
    """[s] sample times, per segment dense enough that samples are <= `spacing` [m] apart."""
    fractions = np.linspace(0.0, 1.0, SPEED_SAMPLES_PER_SEGMENT)
    probe = (trajectory.breakpoints[:-1, None] + fractions * trajectory.durations[:, None])
    speeds = np.linalg.norm(trajectory.evaluate(probe, 1)[..., :3], axis=-1).max(axis=1)
    lengths = SPEED_PEAK_MARGIN * speeds * trajectory.durations
    counts = np.maximum(np.ceil(lengths / spacing).astype(int), 1) + 1
    pieces = [start + np.linspace(0.0, duration, count) for start, duration, count
              in zip(trajectory.breakpoints[:-1], trajectory.durations, counts)]
    return np.concatenate(pieces)


def colliding_segments(trajectory: PiecewisePolynomial, occupancy_map,
                       spacing_fraction: float) -> np.ndarray:
    """Sorted indices of the segments with a sample in an occupied voxel (or out of bounds)."""
    times = collision_sample_times(trajectory, spacing_fraction * occupancy_map.resolution)
    occupied = occupancy_map.is_occupied(trajectory.evaluate(times)[:, :3])
    return np.unique(trajectory.segment_index(times[occupied]))


def check_waypoint_path(waypoints: np.ndarray, occupancy_map) -> None:
    """TrajectoryError(COLLISION) unless every waypoint and every straight segment between
    consecutive ones is free: the repair relies on the segments' midpoints being free."""
    positions = waypoints[:, :3]
    occupied = np.flatnonzero(occupancy_map.is_occupied(positions))
    if occupied.size:
        i = int(occupied[0])
        raise TrajectoryError(TrajectoryErrorCode.COLLISION,
                              f'waypoint {i} {_format(positions[i])} is occupied or outside '
                              'the bounds in the inflated map')
    for i in range(positions.shape[0] - 1):
        if not occupancy_map.is_segment_free(positions[i], positions[i + 1]):
            raise TrajectoryError(TrajectoryErrorCode.COLLISION,
                                  f'the straight segment from waypoint {i} {_format(positions[i])}'
                                  f' to {i + 1} {_format(positions[i + 1])} crosses the inflated '
                                  'map: not a collision-free path')


def insert_midpoints(waypoints: np.ndarray, segment_times: np.ndarray, segments
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Waypoints with the midpoint of each listed segment inserted, and the times with those
    segments' times halved (the total is unchanged)."""
    segments = set(int(i) for i in segments)
    points, times = [waypoints[0]], []
    for i in range(segment_times.size):
        if i in segments:
            points.append(0.5 * (waypoints[i] + waypoints[i + 1]))
            times.extend([0.5 * segment_times[i]] * 2)
        else:
            times.append(segment_times[i])
        points.append(waypoints[i + 1])
    return np.array(points), np.array(times)


def _format(point) -> str:
    return '(' + ', '.join(f'{v:.3f}' for v in point) + ')'


def rounds_needed_message(rounds: int, segments) -> str:
    segments = ', '.join(str(int(i)) for i in segments)
    plural = '' if rounds == 1 else 's'
    return (f'the trajectory still collides with the inflated map in segment(s) {segments} '
            f'after {rounds} repair round{plural}')
