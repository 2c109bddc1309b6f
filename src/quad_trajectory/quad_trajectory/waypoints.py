"""Checking and cleaning the waypoints of a trajectory request (pure core)."""
import numpy as np

from quad_trajectory.errors import TrajectoryError, TrajectoryErrorCode

POSITION_AXES = 3
YAW_COLUMN = 3


def _invalid(message: str) -> TrajectoryError:
    return TrajectoryError(TrajectoryErrorCode.INVALID_PATH, message)


def prepare_waypoints(waypoints, merge_distance: float) -> np.ndarray:
    """(m, 3) or (m, 4) float waypoints [m] (and yaw [rad]) ready for the solver.

    TrajectoryError(INVALID_PATH) for fewer than two waypoints, a wrong shape, a non-finite
    value, or two consecutive waypoints at exactly the same position (a malformed path rather
    than rounding). A waypoint closer than `merge_distance` [m] to the previous one is merged
    into it (the last waypoint, the goal, is kept exactly and replaces its near neighbour). A
    yaw column is unwrapped so that no segment turns by more than pi.
    """
    try:
        points = np.array(waypoints, dtype=np.float64)
    except (TypeError, ValueError):
        raise _invalid('waypoints must be a list of [x, y, z] (or [x, y, z, yaw]) numbers') \
            from None
    if points.ndim != 2 or points.shape[1] not in (POSITION_AXES, POSITION_AXES + 1):
        raise _invalid('waypoints must be a list of [x, y, z] (or [x, y, z, yaw]) numbers, '
                       f'got an array of shape {points.shape}')
    if points.shape[0] < 2:
        raise _invalid(f'a trajectory needs at least two waypoints, got {points.shape[0]}')
    bad = np.flatnonzero(~np.all(np.isfinite(points), axis=1))
    if bad.size:
        raise _invalid(f'waypoint {bad[0]} is not finite: {points[bad[0]].tolist()}')
    steps = np.linalg.norm(np.diff(points[:, :POSITION_AXES], axis=0), axis=1)
    repeated = np.flatnonzero(steps == 0.0)
    if repeated.size:
        i = int(repeated[0])
        raise _invalid(f'waypoints {i} and {i + 1} are the same point '
                       f'{points[i, :POSITION_AXES].tolist()}')
    points = _merge_close(points, merge_distance)
    if points.shape[0] < 2:
        raise _invalid(f'fewer than two distinct waypoints: all lie within {merge_distance} m '
                       'of each other')
    if points.shape[1] > YAW_COLUMN:
        points[:, YAW_COLUMN] = np.unwrap(points[:, YAW_COLUMN])
    return points


def _merge_close(points: np.ndarray, merge_distance: float) -> np.ndarray:
    kept = [points[0]]
    for index in range(1, points.shape[0]):
        point = points[index]
        if np.linalg.norm(point[:POSITION_AXES] - kept[-1][:POSITION_AXES]) >= merge_distance:
            kept.append(point)
        elif index == points.shape[0] - 1 and len(kept) > 1:
            kept[-1] = point  # keep the goal exactly
    return np.array(kept)


def start_disagreement(path_start, reference, merge_distance_m: float) -> str:
    """'' when a path's first waypoint [m] is the reference in force at its switch time (within
    merge_distance_m [m]: the planner evaluates the same float64 coefficients), else a sentence
    saying how far the planner's start is from it (the trajectory starts at the reference)."""
    path_start, reference = np.asarray(path_start), np.asarray(reference)
    distance = float(np.linalg.norm(path_start - reference))
    if distance <= merge_distance_m:
        return ''
    point = ', '.join(f'{v:.3f}' for v in path_start)
    at = ', '.join(f'{v:.3f}' for v in reference)
    return (f'the path starts at ({point}), {distance:.3f} m from the reference in force at '
            f'its switch time ({at}), where the trajectory starts: the planner and this node '
            'disagree on the trajectory in force')
