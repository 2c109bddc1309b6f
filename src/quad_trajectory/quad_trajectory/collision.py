"""Collision repair of a trajectory against the inflated occupancy map (pure core; the map is
quad_world's OccupancyMap, the planner's shared on /occupancy_map, and the check that finds the
offending segments is quad_world.collision's).

Repair (Richter, Bry & Roy 2013): insert the midpoint of the straight segment between the two
waypoints of each offending trajectory segment and re-solve; the curve is pulled ever closer to
the straight segments. That works because they keep a positive clearance: quad_planner's grid
path never cuts a corner and its line-of-sight pruning refuses a segment through an occupied
voxel's edge or corner, so no segment touches an occupied voxel (with the old corner-cutting
path some did, at zero clearance, and no number of rounds sufficed). Measured on 6000 random
missions in the shipped worlds (1500 free start/goal pairs each): at most 6 rounds, 89 % need
none or one. Replacing a segment's points by its grid path after two failed rounds (the
textbook fallback) was tried and made the tail longer: the many new waypoints move the curve
of the neighbouring segments, which then collide in turn.
"""
from __future__ import annotations

import numpy as np

from quad_trajectory.errors import TrajectoryError, TrajectoryErrorCode
from quad_trajectory.waypoints import POSITION_AXES


def check_waypoint_path(waypoints: np.ndarray, occupancy_map) -> None:
    """TrajectoryError(COLLISION) unless every waypoint and every straight segment between
    consecutive ones is free: the repair relies on the segments' midpoints being free."""
    positions = waypoints[:, :POSITION_AXES]
    occupied = np.flatnonzero(occupancy_map.is_occupied(positions))
    if occupied.size:
        i = int(occupied[0])
        raise TrajectoryError(TrajectoryErrorCode.COLLISION,
                              f'waypoint {i} {_format(positions[i])} is occupied or outside '
                              'the bounds in the inflated map')
    blocked = np.flatnonzero(occupancy_map.blocked_chords(positions))
    if blocked.size:
        i = int(blocked[0])
        raise TrajectoryError(TrajectoryErrorCode.COLLISION,
                              f'the straight segment from waypoint {i} {_format(positions[i])}'
                              f' to {i + 1} {_format(positions[i + 1])} touches the inflated '
                              'map: not a collision-free path')


def insert_midpoints(waypoints: np.ndarray, segment_durations: np.ndarray, segments
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Waypoints with the midpoint of each listed segment inserted, and the times with those
    segments' times halved (the total is unchanged)."""
    segments = set(int(i) for i in segments)
    points, times = [waypoints[0]], []
    for i in range(segment_durations.size):
        if i in segments:
            points.append(0.5 * (waypoints[i] + waypoints[i + 1]))
            times.extend([0.5 * segment_durations[i]] * 2)
        else:
            times.append(segment_durations[i])
        points.append(waypoints[i + 1])
    return np.array(points), np.array(times)


def _format(point) -> str:
    return '(' + ', '.join(f'{v:.3f}' for v in point) + ')'


def rounds_needed_message(rounds: int, segments) -> str:
    segments = ', '.join(str(int(i)) for i in segments)
    plural = '' if rounds == 1 else 's'
    return (f'the trajectory still collides with the inflated map in segment(s) {segments} '
            f'after {rounds} repair round{plural}')
