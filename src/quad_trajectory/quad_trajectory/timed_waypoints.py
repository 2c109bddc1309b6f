"""Minimum-snap through waypoints at given times, for a swarm's deconflicted plans (pure core).

A deconflicted plan is a schedule as much as a path: the space-time search reserved each waypoint
at its time, so the smoothing must keep the segment durations it is given (no merging, no
segment-time optimisation, no feasibility stretch, which would move the vehicle in time), and stop
at the last waypoint. This is the Smoother that quad_deconfliction's SwarmPlanner takes; the
deconfliction verifies what it returns against the map and the other vehicles itself.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from quad_trajectory.builder import build_with_durations
from quad_trajectory.config import TrajectoryConfig
from quad_trajectory.errors import TrajectoryError


@dataclasses.dataclass(frozen=True)
class TimedMinSnap:
    """Smoother: min-snap through timed waypoints (quad_deconfliction.planning.Smoother)."""

    config: TrajectoryConfig = TrajectoryConfig()

    def __call__(self, waypoints, segment_durations, start_derivatives=None):
        """The trajectory through `waypoints` (w, 3) [m] with `segment_durations` (w - 1,) [s]
        from `start_derivatives` (3, 3) (velocity, acceleration, jerk; None at rest), at rest
        at the end; ValueError naming the stage when the build fails."""
        config = dataclasses.replace(self.config, free_end=False, optimize_durations=False,
                                     check_feasibility=False)
        start = {} if start_derivatives is None else dict(zip(
            ('start_velocity', 'start_acceleration', 'start_jerk'),
            np.asarray(start_derivatives, dtype=np.float64)))
        try:
            return build_with_durations(waypoints, segment_durations, config, **start).trajectory
        except TrajectoryError as error:
            raise ValueError(f'{error.code.name}: {error.message}') from None
