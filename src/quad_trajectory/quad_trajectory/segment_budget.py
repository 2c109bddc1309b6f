"""A trajectory of at most a given number of segments (quad-traj --max-pieces: the Crazyflie's
trajectory memory holds 31 pieces).

The build's segments are its waypoints' gaps plus what the collision repair inserts. When a
build has too many, waypoints are dropped and the whole build runs again (min-snap, the time
optimisation if on, collision repair and the feasibility stretch, as build_trajectory does
every build): each time the interior waypoint whose removal moves the path least (the
distance from it to the chord joining its neighbours, Douglas-Peucker's measure), among those
whose chord is free in the inflated map when there is one, so that the shorter path stays a
collision-free one for the repair to work on. If the repair then inserts midpoints again, the
next round drops as many more waypoints as the build had segments too many. Start and end are
kept, and so is the yaw of the kept waypoints.
"""
from __future__ import annotations

import numpy as np

from quad_trajectory.builder import TrajectoryResult, build_trajectory
from quad_trajectory.config import TrajectoryConfig
from quad_trajectory.errors import TrajectoryError, TrajectoryErrorCode
from quad_trajectory.waypoints import POSITION_AXES, prepare_waypoints


def chord_distance(points: np.ndarray, index: int) -> float:
    """[m] distance from points[index] to the segment joining its two neighbours."""
    a, b, p = (points[index - 1, :POSITION_AXES], points[index + 1, :POSITION_AXES],
               points[index, :POSITION_AXES])
    chord = b - a
    length_squared = float(chord @ chord)
    along = 0.0 if length_squared == 0 else min(max(float((p - a) @ chord) / length_squared,
                                                    0.0), 1.0)
    return float(np.linalg.norm(p - (a + along * chord)))


def _droppable(points: np.ndarray, occupancy_map) -> list:
    """Interior indices whose neighbours' chord is free (all of them without a map)."""
    indices = list(range(1, points.shape[0] - 1))
    if occupancy_map is None:
        return indices
    return [i for i in indices if not occupancy_map.blocked_chords(
        points[[i - 1, i + 1], :POSITION_AXES])[0]]


def drop_waypoints(points: np.ndarray, count: int, occupancy_map=None) -> np.ndarray:
    """`points` less `count` interior waypoints, the least significant first; TrajectoryError
    (INVALID_PATH) when no more can be dropped."""
    points = np.asarray(points, dtype=np.float64)
    for _ in range(count):
        candidates = _droppable(points, occupancy_map)
        if not candidates:
            raise TrajectoryError(
                TrajectoryErrorCode.INVALID_PATH,
                f'cannot drop another waypoint: {points.shape[0]} remain and '
                + ('only the start and the goal are left' if points.shape[0] <= 2 else
                   "every remaining waypoint's shortcut crosses the inflated map"))
        index = min(candidates, key=lambda i: chord_distance(points, i))
        points = np.delete(points, index, axis=0)
    return points


def build_within_segments(waypoints, max_segments: int,
                          config: TrajectoryConfig = TrajectoryConfig(), occupancy_map=None,
                          vehicle=None) -> tuple[TrajectoryResult, int]:
    """(the build, the waypoints dropped) with at most `max_segments` segments; TrajectoryError
    naming why when no such build exists."""
    if max_segments < 1:
        raise TrajectoryError(TrajectoryErrorCode.INVALID_PATH,
                              f'max_segments must be >= 1, got {max_segments}')
    points = prepare_waypoints(waypoints, config.merge_distance_m)
    original = points.shape[0]
    excess = points.shape[0] - 1 - max_segments
    while True:
        if excess > 0:
            try:
                points = drop_waypoints(points, excess, occupancy_map)
            except TrajectoryError as error:
                raise TrajectoryError(
                    TrajectoryErrorCode.INVALID_PATH,
                    f'no trajectory of at most {max_segments} segments: {error.message}'
                ) from None
        result = build_trajectory(points, config, occupancy_map, vehicle)
        excess = result.trajectory.num_segments - max_segments
        if excess <= 0:
            return result, original - points.shape[0]
