"""Which reference the controller follows at time t: hover, a trajectory, or its end (no rclpy).

The node's rules, kept here so they are testable without ROS:
- before any trajectory is active: hover at the first position (and heading) seen;
- a submitted trajectory becomes active at its start time, replacing the previous one (a newer
  submission replaces a pending one that has not started yet);
- during [start, start + duration]: track it; after its end: hold its final position and yaw.
"""
from __future__ import annotations

import enum
import math

from quad_model.flat_outputs import FlatOutputs, TrajectoryEvaluator
from quad_model.polynomial import PiecewisePolynomial
from quad_model.rotations import heading_of


class ControlMode(enum.IntEnum):
    """The controller's state; the values are those of quad_msgs/ControlStatus."""

    WAITING = 0   # no odometry yet
    HOVERING = 1  # no trajectory: holding the first position seen
    TRACKING = 2  # following the trajectory
    HOLDING = 3   # the trajectory has ended: holding its final reference
    FAULT = 4     # refusing to fly: no commands (a vehicle mismatch)


class ScheduledTrajectory:
    """A trajectory with its start time [s] on the controller's (sim) clock."""

    def __init__(self, trajectory: PiecewisePolynomial, start_time: float):
        if not math.isfinite(start_time):
            raise ValueError(f'trajectory start time must be finite, got {start_time!r}')
        self.evaluator = TrajectoryEvaluator(trajectory)
        self.start_time = float(start_time)
        self.end_time = self.start_time + self.evaluator.duration
        self.final_reference = self.evaluator.end()


class ReferenceSchedule:
    """The reference for each control step; `mode` and `generation` describe the latest one."""

    def __init__(self):
        self.mode = ControlMode.WAITING
        self.active: ScheduledTrajectory | None = None
        self.pending: ScheduledTrajectory | None = None
        self.hover_reference: FlatOutputs | None = None
        self.generation = 0  # incremented each time a trajectory becomes active

    def submit(self, trajectory: PiecewisePolynomial, start_time: float) -> ScheduledTrajectory:
        """Schedule `trajectory` to start at `start_time` [s]; it replaces any pending one."""
        self.pending = ScheduledTrajectory(trajectory, start_time)
        return self.pending

    def reference_at(self, t: float, position, orientation) -> FlatOutputs:
        """The reference at time t [s] for a vehicle at `position` [m] with the unit quaternion
        `orientation` (x, y, z, w): they set the first hover point and heading."""
        pending = self.pending
        if pending is not None and t >= pending.start_time:
            self.active, self.pending = pending, None
            self.generation += 1
        active = self.active
        if active is None:
            if self.hover_reference is None:
                self.hover_reference = FlatOutputs.hover(position, heading_of(orientation))
            self.mode = ControlMode.HOVERING
            return self.hover_reference
        if t <= active.end_time:
            self.mode = ControlMode.TRACKING
            return active.evaluator.at(t - active.start_time)
        self.mode = ControlMode.HOLDING
        return active.final_reference
