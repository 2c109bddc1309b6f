"""Initial segment durations (pure core): proportional to segment length (the seed's choice), for a
given total time or one derived from speed and acceleration limits."""
import math

import numpy as np

POSITION_AXES = 3


def segment_lengths(waypoints) -> np.ndarray:
    """[m] (n,) straight-line length of each segment, over the position axes x, y, z only."""
    points = np.asarray(waypoints, dtype=np.float64)[:, :POSITION_AXES]
    return np.linalg.norm(np.diff(points, axis=0), axis=1)


def trapezoid_time(length: float, max_speed: float, max_acceleration: float) -> float:
    """[s] rest-to-rest time over `length` [m] with a trapezoidal speed profile at the limits
    (a triangular one when the cruise speed is never reached).

    A lower bound for the smooth trajectory: the feasibility scaling stretches from there, so
    the binding limit ends up active rather than the flight needlessly slow."""
    if length <= max_speed ** 2 / max_acceleration:
        return 2.0 * math.sqrt(length / max_acceleration)
    return length / max_speed + max_speed / max_acceleration


def proportional_durations(waypoints, total_time: float) -> np.ndarray:
    """[s] (n,) segment durations proportional to the segment lengths, summing to `total_time`."""
    if not (math.isfinite(total_time) and total_time > 0):
        raise ValueError(f'total time must be a finite number > 0 s, got {total_time!r}')
    lengths = segment_lengths(waypoints)
    if not np.all(lengths > 0):
        raise ValueError('segment durations proportional to length need segments of length > 0')
    return total_time * lengths / lengths.sum()


def durations_from_limits(waypoints, max_speed: float, max_acceleration: float) -> np.ndarray:
    """[s] (n,) proportional split of the trapezoid time over the whole path length."""
    total = trapezoid_time(float(segment_lengths(waypoints).sum()), max_speed, max_acceleration)
    return proportional_durations(waypoints, total)
